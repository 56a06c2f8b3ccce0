//! Articulated-body algorithm on a tree: forward dynamics `q̈ = FD(q, q̇, τ)`, with the added
//! mass inside the articulated inertias (so the solve is implicit in the acceleration, never
//! lagged).

use super::forces::{base_current, body_force_t, drag_stage, Terms};
use super::rnea::check_fext;
use super::{check_len, Data};
use crate::error::Result;
use crate::model::Model;
use crate::simd::Real;
use crate::spatial::{Sym6, Vec6, S6, V3};

/// The articulated-body algorithm over any [`Real`]: `data.qdd` from `(q, q̇, τ)`, with
/// `fext(i)` the external wrench on body `i`. Fills `data.xf, v, g, current, vr, drag, c,
/// yaba, pa, u, d, uu, a, qdd`.
///
/// `armature[i]`, when given, is an inertia acting on `q̈_i` alone — an actuator's reflected
/// rotor inertia `G² J_m` — added to the diagonal of the joint-space inertia, `(D' + diag(armature)) q̈`;
/// in the recursion it adds to `D_i` (Featherstone 2008, §7.3 and §9.6).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn aba_t<T: Real>(
    model: &Model,
    data: &mut Data<T>,
    q: &[T],
    qd: &[T],
    tau: &[T],
    fext: impl Fn(usize) -> Option<S6<T>>,
    armature: Option<&[f64]>,
) {
    let n = model.nv();
    // one state: the drag of all bodies at once, after the first pass (as in RNEA)
    let drag_after = T::LANES == 1 && model.fluid.is_some();
    let terms = Terms { drag: !drag_after, ..Terms::ALL };
    let g0 = V3::splat(&model.gravity);
    let u0 = base_current(model).map(|u| V3::splat(&u));
    let (mut v, mut g, mut u) = (S6::zero(), g0, u0.unwrap_or_else(V3::zero));
    for i in 0..n {
        let joint = &model.joints[i];
        // v_i = X_i v_λ(i) + S_i q̇_i ;  c_i = v_i ×m S_i q̇_i ;  I^A_i = I_i ;  p^A_i = p_i(v_i)
        let x = joint.xf_t(q[i]);
        let (vp, gp, up) = match model.parents[i] {
            Some(p) if p + 1 == i => (v, g, u),
            Some(p) => (data.v[p], data.g[p], data.current[p]),
            None => (S6::zero(), g0, u0.unwrap_or_else(V3::zero)),
        };
        v = if model.parents[i].is_none() { joint.motion_t(qd[i]) } else { joint.to_child_t(&x, &vp) + joint.motion_t(qd[i]) };
        g = joint.rot_to_child_t(&x, &gp);
        if u0.is_some() {
            u = joint.rot_to_child_t(&x, &up);
        }
        let ui = if u0.is_some() { Some(&u) } else { None };
        data.c[i] = joint.cross_motion_t(&v, qd[i]);
        data.yaba[i] = Sym6::splat_c(&model.bodies[i].inertia_sym);
        data.pa[i] = body_force_t(model, i, &v, ui, &g, fext(i), terms, None);
        if drag_after {
            data.vr[i] = S6::new(v.w, v.v - u);
        }
        data.xf[i] = x;
        data.v[i] = v;
        data.g[i] = g;
        data.current[i] = u;
    }
    if drag_after {
        // p^A_i -= f_drag,i(v_r,i): every cylinder of the arm at once, in SIMD lanes
        drag_stage(model, &data.vr, &mut data.drag);
        for (p, d) in data.pa.iter_mut().zip(&data.drag) {
            *p -= *d;
        }
    }
    for i in (0..n).rev() {
        // U_i = I^A_i S_i ;  D_i = S_iᵀ U_i + armature_i ;  u_i = τ_i - S_iᵀ p^A_i
        let joint = &model.joints[i];
        let ui = joint.inertia_times_s_t(&data.yaba[i]);
        let d = joint.project_t(&ui) + T::splat(armature.map_or(0.0, |a| a[i]));
        let uu = tau[i] - joint.project_t(&data.pa[i]);
        data.u[i] = ui;
        data.d[i] = d;
        data.uu[i] = uu;
        if let Some(p) = model.parents[i] {
            // I^a = I^A_i - U_i U_iᵀ / D_i ;  p^a = p^A_i + I^a c_i + U_i u_i / D_i
            let inv_d = T::splat(1.0) / d;
            let ia = data.yaba[i].sub_outer(&ui, inv_d);
            let pa = data.pa[i] + ia.mul(&data.c[i]) + ui.scale(uu * inv_d);
            // I^A_λ(i) += X_iᵀ I^a X_i ;  p^A_λ(i) += X_iᵀ p^a
            let iap = joint.inertia_to_parent_t(&data.xf[i], &ia);
            data.yaba[p] = data.yaba[p].add(&iap);
            let pap = joint.to_parent_t(&data.xf[i], &pa);
            data.pa[p] += pap;
        }
    }
    let mut a = S6::zero();
    for i in 0..n {
        // a' = X_i a_λ(i) + c_i ;  q̈_i = (u_i - U_iᵀ a') / D_i ;  a_i = a' + S_i q̈_i
        let joint = &model.joints[i];
        let ap = match model.parents[i] {
            None => data.c[i],
            Some(p) if p + 1 == i => joint.to_child_t(&data.xf[i], &a) + data.c[i],
            Some(p) => joint.to_child_t(&data.xf[i], &data.a[p]) + data.c[i],
        };
        let qddi = (data.uu[i] - data.u[i].dot(&ap)) / data.d[i];
        a = ap + joint.motion_t(qddi);
        data.qdd[i] = qddi;
        data.a[i] = a;
    }
}

/// ABA without size checks, for one state; `armature` as in [`aba_t`]. Fills `data` as
/// [`aba_t`] says.
pub(crate) fn aba_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    fext: Option<&[Vec6]>,
    armature: Option<&[f64]>,
) {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::dispatch::has_avx2_fma() {
        // SAFETY: the CPU runs AVX2 and FMA.
        return unsafe { aba_avx2(model, data, q, qd, tau, fext, armature) };
    }
    let fext = |i: usize| fext.map(|fe| S6::from(&fe[i]));
    aba_t(model, data, q, qd, tau, fext, armature);
}

/// [`aba_t`] for one state compiled with AVX2 (the same arithmetic, in VEX instructions:
/// about 15% fewer of them).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn aba_avx2(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    fext: Option<&[Vec6]>,
    armature: Option<&[f64]>,
) {
    let fext = |i: usize| fext.map(|fe| S6::from(&fe[i]));
    aba_t(model, data, q, qd, tau, fext, armature);
}

/// Forward dynamics: the joint accelerations `q̈ = D'(q)⁻¹ (τ - H - G - T + Jᵀ f_ext)`, by
/// the articulated-body algorithm. Fills `data.qdd`.
pub fn forward_dynamics<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    fext: Option<&[Vec6]>,
) -> Result<&'d [f64]> {
    let n = model.nv();
    check_len("q", q, n)?;
    check_len("qd", qd, n)?;
    check_len("tau", tau, n)?;
    check_fext(fext, n)?;
    aba_unchecked(model, data, q, qd, tau, fext, None);
    Ok(&data.qdd)
}
