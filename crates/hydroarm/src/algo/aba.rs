//! Articulated-body algorithm: forward dynamics `q̈ = FD(q, q̇, τ)`, with the added mass inside
//! the articulated inertias (so the solve is implicit in the acceleration, never lagged).

use super::check_len;
use super::rnea::{base_current, bias_force_t, check_fext, Terms};
use crate::error::Result;
use crate::hydro::drag::bodies_drag;
use crate::lanes::spatial::{Sym6, M3, S6, V3};
use crate::lanes::Real;
use crate::model::{Data, Model, Xf};
use crate::spatial::{join, Vec3, Vec6};

/// Workspace of [`aba_t`], `n` entries each.
#[derive(Clone, Debug, Default)]
pub(crate) struct AbaWork<T> {
    /// Each body's placement in its parent.
    x: Vec<Xf<T>>,
    /// Velocity, gravity and current (body coordinates).
    v: Vec<S6<T>>,
    g: Vec<V3<T>>,
    c: Vec<V3<T>>,
    /// `c_i = v_i ×m S_i q̇_i`.
    cv: Vec<S6<T>>,
    /// Articulated inertia `I^A_i` and bias force `p^A_i`.
    ia: Vec<Sym6<T>>,
    pa: Vec<S6<T>>,
    /// `U_i`, `D_i`, `u_i`.
    u: Vec<S6<T>>,
    d: Vec<T>,
    uu: Vec<T>,
    /// Acceleration.
    a: Vec<S6<T>>,
    /// Velocity relative to the fluid, and the drag (one state: all bodies at once).
    vr: Vec<S6<T>>,
    drag: Vec<S6<T>>,
}

impl<T: Real> AbaWork<T> {
    /// A workspace for `n` bodies.
    pub(crate) fn new(n: usize) -> Self {
        let s6 = vec![S6::zero(); n];
        let zero3 = V3::zero();
        let zero33 = M3([[T::zero(); 3]; 3]);
        AbaWork {
            x: vec![Xf::Rz(T::zero(), T::zero()); n],
            v: s6.clone(),
            g: vec![zero3; n],
            c: vec![zero3; n],
            cv: s6.clone(),
            ia: vec![Sym6 { a: zero33, b: zero33, c: zero33 }; n],
            pa: s6.clone(),
            u: s6.clone(),
            d: vec![T::zero(); n],
            uu: vec![T::zero(); n],
            a: s6.clone(),
            vr: s6.clone(),
            drag: s6,
        }
    }
}

/// The articulated-body algorithm over any [`Real`]: `qdd` from `(q, q̇, τ)`, with `fext(i)`
/// the external wrench on body `i`.
///
/// `armature[i]`, when given, is an inertia acting on `q̈_i` alone — an actuator's reflected
/// rotor inertia `G² J_m` — added to the diagonal of the joint-space inertia, `(D' + diag(armature)) q̈`;
/// in the recursion it adds to `D_i` (Featherstone 2008, §7.3 and §9.6).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn aba_t<T: Real>(
    model: &Model,
    q: &[T],
    qd: &[T],
    tau: &[T],
    fext: impl Fn(usize) -> Option<S6<T>>,
    armature: Option<&[f64]>,
    w: &mut AbaWork<T>,
    qdd: &mut [T],
) {
    let n = model.nv();
    // one state: the drag of all bodies at once, after the first pass (as in RNEA)
    let drag_after = T::LANES == 1 && model.fluid.is_some();
    let terms = Terms { drag: !drag_after, ..Terms::ALL };
    let mut v = S6::zero();
    let mut g = V3::splat(&model.gravity);
    let mut u = base_current(model).map(|u| V3::splat(&u));
    for i in 0..n {
        let joint = &model.joints[i];
        // v_i = X_i v_{i-1} + S_i q̇_i ;  c_i = v_i ×m S_i q̇_i ;  I^A_i = I_i ;  p^A_i = p_i(v_i)
        let x = joint.xf_t(q[i]);
        v = if i == 0 { joint.motion_t(qd[0]) } else { joint.to_child_t(&x, &v) + joint.motion_t(qd[i]) };
        g = joint.rot_to_child_t(&x, &g);
        if let Some(ui) = u {
            u = Some(joint.rot_to_child_t(&x, &ui));
        }
        w.cv[i] = joint.cross_motion_t(&v, qd[i]);
        w.ia[i] = Sym6::splat(&model.bodies[i].inertia);
        w.pa[i] = bias_force_t(model, i, &v, u.as_ref(), &g, fext(i), terms, None);
        let c = u.unwrap_or_else(V3::zero);
        if drag_after {
            w.vr[i] = S6::new(v.w, v.v - c);
        }
        w.x[i] = x;
        w.v[i] = v;
        w.g[i] = g;
        w.c[i] = c;
    }
    if drag_after {
        // p^A_i -= f_drag,i(v_r,i): every cylinder of the arm at once, in SIMD lanes
        bodies_drag(model, &w.vr, &mut w.drag);
        for (p, d) in w.pa.iter_mut().zip(&w.drag) {
            *p -= *d;
        }
    }
    for i in (0..n).rev() {
        // U_i = I^A_i S_i ;  D_i = S_iᵀ U_i + armature_i ;  u_i = τ_i - S_iᵀ p^A_i
        let joint = &model.joints[i];
        let ui = joint.inertia_times_s_t(&w.ia[i]);
        let d = joint.project_t(&ui) + T::splat(armature.map_or(0.0, |a| a[i]));
        let uu = tau[i] - joint.project_t(&w.pa[i]);
        w.u[i] = ui;
        w.d[i] = d;
        w.uu[i] = uu;
        if i > 0 {
            // I^a = I^A_i - U_i U_iᵀ / D_i ;  p^a = p^A_i + I^a c_i + U_i u_i / D_i
            let inv_d = T::splat(1.0) / d;
            let ia = w.ia[i].sub_outer(&ui, inv_d);
            let pa = w.pa[i] + ia.mul(&w.cv[i]) + ui.scale(uu * inv_d);
            // I^A_{i-1} += X_iᵀ I^a X_i ;  p^A_{i-1} += X_iᵀ p^a
            w.ia[i - 1] = w.ia[i - 1].add(&joint.inertia_to_parent_t(&w.x[i], &ia));
            w.pa[i - 1] += joint.to_parent_t(&w.x[i], &pa);
        }
    }
    let mut a = S6::zero();
    #[allow(clippy::needless_range_loop)]
    for i in 0..n {
        // a' = X_i a_{i-1} + c_i ;  q̈_i = (u_i - U_iᵀ a') / D_i ;  a_i = a' + S_i q̈_i
        let joint = &model.joints[i];
        let ap = if i == 0 { w.cv[0] } else { joint.to_child_t(&w.x[i], &a) + w.cv[i] };
        let qddi = (w.uu[i] - w.u[i].dot(&ap)) / w.d[i];
        a = ap + joint.motion_t(qddi);
        qdd[i] = qddi;
        w.a[i] = a;
    }
}

/// ABA without size checks, for one state: `data.qdd` only (the simulation's plant).
pub(crate) fn aba_qdd(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], tau: &[f64], armature: Option<&[f64]>) {
    aba_t(model, q, qd, tau, |_| None, armature, &mut data.aba, data.qdd.as_mut_slice());
}

/// ABA without size checks; fills `data.x, v, c, g, cv, ic (articulated), pa, u, d, uu, a, qdd`.
/// `armature` as in [`aba_t`].
pub(crate) fn aba_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    fext: Option<&[Vec6]>,
    armature: Option<&[f64]>,
) {
    let fext = |i: usize| fext.map(|fe| S6::from(&fe[i]));
    aba_t(model, q, qd, tau, fext, armature, &mut data.aba, data.qdd.as_mut_slice());
    let w = &data.aba;
    for i in 0..model.nv() {
        data.x[i] = model.joints[i].pose_t(&w.x[i]).into();
        data.v[i] = w.v[i].into();
        data.g[i] = w.g[i].into();
        data.c[i] = join(&Vec3::zeros(), &w.c[i].into());
        data.cv[i] = w.cv[i].into();
        data.ic[i] = w.ia[i].lane(0);
        data.pa[i] = w.pa[i].into();
        data.u[i] = w.u[i].into();
        data.d[i] = w.d[i];
        data.uu[i] = w.uu[i];
        data.a[i] = w.a[i].into();
    }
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
    Ok(data.qdd.as_slice())
}
