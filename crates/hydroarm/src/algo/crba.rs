//! Composite-rigid-body algorithm on a tree: the joint-space mass matrix `D'(q)`, added mass
//! included, with its branch-induced sparsity (`D'_ij = 0` unless one of `i, j` supports the
//! other).

use nalgebra::DMatrix;

use super::floating::split_base;
use super::rnea::check_q;
use super::Data;
use crate::error::Result;
use crate::joint::{placement_at, placements_t};
use crate::model::Model;
use crate::simd::Real;
use crate::spatial::Sym6;

/// The composite-rigid-body algorithm over any [`Real`]: `data.m` (row-major) and
/// `data.xf, ycrb`.
#[inline(always)]
pub(crate) fn crba_t<T: Real>(model: &Model, data: &mut Data<T>, q: &[T]) {
    let n = model.dof();
    // on a floating base the vehicle's six rows and columns come first
    let (off, nv) = if model.floating() { (6, n + 6) } else { (0, n) };
    placements_t(&model.joints, q, &mut data.xf);
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        placement_at(joint, q[i], &mut data.xf, i);
        data.ycrb[i] = Sym6::splat_c(&body.inertia_sym);
    }
    if !model.chain || model.floating() {
        // entries between bodies on different branches stay zero
        data.m.iter_mut().for_each(|m| *m = T::zero());
    }
    let mut ic0 = model.vehicle.as_ref().map_or_else(Sym6::zero, |v| Sym6::splat_c(&v.body.inertia_sym));
    for i in (0..n).rev() {
        // F = I^c_i S_i ;  M_ii = S_iᵀ F
        let joint = &model.joints[i];
        let mut f = joint.inertia_times_s_t(&data.ycrb[i]);
        let ii = off + i;
        data.m[ii * nv + ii] = joint.project_t(&f);
        // F = X_jᵀ F, j = λ(j) ;  M_ij = M_ji = S_jᵀ F, up the support of i
        let mut j = i;
        while let Some(p) = model.parents[j] {
            f = model.joints[j].to_parent_t(&data.xf[j], &f);
            j = p;
            let mij = model.joints[j].project_t(&f);
            let jj = off + j;
            data.m[ii * nv + jj] = mij;
            data.m[jj * nv + ii] = mij;
        }
        if off > 0 {
            // the vehicle's rows: M_0i = X_rootᵀ F in [force; moment] order
            let f0 = model.joints[j].to_parent_t(&data.xf[j], &f);
            for (r, x) in f0.v.0.iter().chain(f0.w.0.iter()).enumerate() {
                data.m[r * nv + ii] = *x;
                data.m[ii * nv + r] = *x;
            }
        }
        // I^c_λ(i) += X_iᵀ I^c_i X_i  (a root's into the vehicle's)
        let ic = joint.inertia_to_parent_t(&data.xf[i], &data.ycrb[i]);
        match model.parents[i] {
            Some(p) => data.ycrb[p] = data.ycrb[p].add(&ic),
            None if off > 0 => ic0 = ic0.add(&ic),
            None => {}
        }
    }
    if off > 0 {
        // M_00 = I^c_0, the whole system's composite inertia in the vehicle's frame
        for c in 0..6 {
            let col = ic0.col((c + 3) % 6);
            for (r, x) in col.v.0.iter().chain(col.w.0.iter()).enumerate() {
                data.m[r * nv + c] = *x;
            }
        }
    }
}

/// CRBA without size checks, for one state.
pub(crate) fn crba_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    let (q, _, _) = split_base(model, data, q, None, None);
    crba_one(model, data, q);
}

crate::simd::dispatch::one_state_tiers! {
    /// [`crba_t`] for one state, at the CPU's tier.
    fn crba_one = crba_plain | crba_avx2 | crba_avx512(model: &Model, data: &mut Data, q: &[f64]) {
        crba_t(model, data, q);
    }
}

/// The joint-space mass matrix `D'(q)` (rigid links, payload and added mass), symmetric
/// positive definite; on a floating base `nv × nv`, the vehicle's rows and columns first
/// (`[force; moment]` by `[v̇; ω̇]`). Fills `data.m`, `data.ycrb`.
pub fn mass_matrix(model: &Model, data: &mut Data, q: &[f64]) -> Result<DMatrix<f64>> {
    let n = model.nv();
    check_q(model, q)?;
    crba_unchecked(model, data, q);
    // D' is symmetric: the row-major slice is the column-major matrix
    Ok(DMatrix::from_column_slice(n, n, &data.m))
}
