//! Composite-rigid-body algorithm on a tree: the joint-space mass matrix `D'(q)`, added mass
//! included, with its branch-induced sparsity (`D'_ij = 0` unless one of `i, j` supports the
//! other).

use nalgebra::DMatrix;

use super::{check_len, Data};
use crate::error::Result;
use crate::model::Model;
use crate::simd::Real;
use crate::spatial::Sym6;

/// The composite-rigid-body algorithm over any [`Real`]: `data.m` (row-major) and
/// `data.xf, ycrb`.
#[inline(always)]
pub(crate) fn crba_t<T: Real>(model: &Model, data: &mut Data<T>, q: &[T]) {
    let n = model.nv();
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        data.xf[i] = joint.xf_t(q[i]);
        data.ycrb[i] = Sym6::splat_c(&body.inertia_sym);
    }
    if !model.chain {
        // entries between bodies on different branches stay zero
        data.m.iter_mut().for_each(|m| *m = T::zero());
    }
    for i in (0..n).rev() {
        // F = I^c_i S_i ;  M_ii = S_iᵀ F
        let joint = &model.joints[i];
        let mut f = joint.inertia_times_s_t(&data.ycrb[i]);
        data.m[i * n + i] = joint.project_t(&f);
        // F = X_jᵀ F, j = λ(j) ;  M_ij = M_ji = S_jᵀ F, up the support of i
        let mut j = i;
        while let Some(p) = model.parents[j] {
            f = model.joints[j].to_parent_t(&data.xf[j], &f);
            j = p;
            let mij = model.joints[j].project_t(&f);
            data.m[i * n + j] = mij;
            data.m[j * n + i] = mij;
        }
        // I^c_λ(i) += X_iᵀ I^c_i X_i
        if let Some(p) = model.parents[i] {
            let ic = joint.inertia_to_parent_t(&data.xf[i], &data.ycrb[i]);
            data.ycrb[p] = data.ycrb[p].add(&ic);
        }
    }
}

/// CRBA without size checks, for one state.
pub(crate) fn crba_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::dispatch::has_avx2_fma() {
        // SAFETY: the CPU runs AVX2 and FMA.
        return unsafe { crba_avx2(model, data, q) };
    }
    crba_t(model, data, q);
}

/// [`crba_t`] for one state compiled with AVX2 (the same arithmetic, in VEX instructions).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn crba_avx2(model: &Model, data: &mut Data, q: &[f64]) {
    crba_t(model, data, q);
}

/// The joint-space mass matrix `D'(q)` (rigid links, payload and added mass), symmetric
/// positive definite. Fills `data.m`, `data.ycrb`.
pub fn mass_matrix(model: &Model, data: &mut Data, q: &[f64]) -> Result<DMatrix<f64>> {
    let n = model.nv();
    check_len("q", q, n)?;
    crba_unchecked(model, data, q);
    // D' is symmetric: the row-major slice is the column-major matrix
    Ok(DMatrix::from_column_slice(n, n, &data.m))
}
