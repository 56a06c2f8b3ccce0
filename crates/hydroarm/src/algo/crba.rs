//! Composite-rigid-body algorithm: the joint-space mass matrix `D'(q)`, added mass included.

use nalgebra::DMatrix;

use super::check_len;
use super::kinematics::kinematics;
use crate::error::Result;
use crate::model::{Data, Model};

/// CRBA without size checks; fills `data.x, o, ic, m`.
pub(crate) fn crba_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    let n = model.nv();
    kinematics(model, data, q);
    for i in 0..n {
        data.ic[i] = model.bodies[i].inertia;
    }
    for i in (0..n).rev() {
        // F = I^c_i S_i ;  M_ii = S_iᵀ F ;  M_ji = S_jᵀ (X_{j+1}ᵀ ⋯ X_iᵀ F) for j < i
        let mut f = model.joints[i].inertia_times_s(&data.ic[i]);
        data.m[(i, i)] = model.joints[i].project(&f);
        for j in (0..i).rev() {
            f = data.x[j + 1].force_to_parent(&f);
            let mij = model.joints[j].project(&f);
            data.m[(i, j)] = mij;
            data.m[(j, i)] = mij;
        }
        // I^c_{i-1} += X_iᵀ I^c_i X_i
        if i > 0 {
            let ic_parent = data.x[i].inertia_to_parent(&data.ic[i]);
            data.ic[i - 1] += ic_parent;
        }
    }
}

/// The joint-space mass matrix `D'(q)` (rigid links, payload and added mass), symmetric
/// positive definite. Fills `data.m`.
pub fn mass_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>> {
    check_len("q", q, model.nv())?;
    crba_unchecked(model, data, q);
    Ok(&data.m)
}
