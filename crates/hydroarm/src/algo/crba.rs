//! Composite-rigid-body algorithm: the joint-space mass matrix `D'(q)`, added mass included.

use nalgebra::DMatrix;

use super::check_len;
use crate::error::Result;
use crate::lanes::spatial::{Sym6, M3};
use crate::lanes::Real;
use crate::model::{Data, Model, Xf};

/// Workspace of [`crba_t`], `n` entries each.
#[derive(Clone, Debug, Default)]
pub(crate) struct CrbaWork<T> {
    /// Each body's placement in its parent.
    x: Vec<Xf<T>>,
    /// Composite inertia `I^c_i` of the subtree at body `i`.
    ic: Vec<Sym6<T>>,
}

impl<T: Real> CrbaWork<T> {
    /// A workspace for `n` bodies.
    pub(crate) fn new(n: usize) -> Self {
        let z = M3([[T::zero(); 3]; 3]);
        CrbaWork { x: vec![Xf::Rz(T::zero(), T::zero()); n], ic: vec![Sym6 { a: z, b: z, c: z }; n] }
    }
}

/// The composite-rigid-body algorithm over any [`Real`]: `m[i][j] = D'_ij`, row by row.
#[inline(always)]
pub(crate) fn crba_t<T: Real>(model: &Model, q: &[T], w: &mut CrbaWork<T>, m: &mut [T]) {
    let n = model.nv();
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        w.x[i] = joint.xf_t(q[i]);
        w.ic[i] = Sym6::splat(&body.inertia);
    }
    for i in (0..n).rev() {
        // F = I^c_i S_i ;  M_ii = S_iᵀ F ;  M_ji = S_jᵀ (X_{j+1}ᵀ ⋯ X_iᵀ F) for j < i
        let joint = &model.joints[i];
        let mut f = joint.inertia_times_s_t(&w.ic[i]);
        m[i * n + i] = joint.project_t(&f);
        for j in (0..i).rev() {
            f = model.joints[j + 1].to_parent_t(&w.x[j + 1], &f);
            let mij = model.joints[j].project_t(&f);
            m[i * n + j] = mij;
            m[j * n + i] = mij;
        }
        // I^c_{i-1} += X_iᵀ I^c_i X_i
        if i > 0 {
            w.ic[i - 1] = w.ic[i - 1].add(&joint.inertia_to_parent_t(&w.x[i], &w.ic[i]));
        }
    }
}

/// CRBA without size checks; fills `data.x, ic, m`.
pub(crate) fn crba_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    let n = model.nv();
    // D' is symmetric: the row-major slice of `crba_t` is the column-major matrix
    crba_t(model, q, &mut data.crba, data.m.as_mut_slice());
    for i in 0..n {
        data.x[i] = model.joints[i].pose_t(&data.crba.x[i]).into();
        data.ic[i] = data.crba.ic[i].lane(0);
    }
}

/// The joint-space mass matrix `D'(q)` (rigid links, payload and added mass), symmetric
/// positive definite. Fills `data.m`.
pub fn mass_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>> {
    check_len("q", q, model.nv())?;
    crba_unchecked(model, data, q);
    Ok(&data.m)
}
