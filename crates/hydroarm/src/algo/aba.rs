//! Articulated-body algorithm: forward dynamics `q̈ = FD(q, q̇, τ)`, with the added mass inside
//! the articulated inertias (so the solve is implicit in the acceleration, never lagged).

use super::check_len;
use super::rnea::{base_current, bias_force, check_fext, Terms};
use crate::error::Result;
use crate::model::{Data, Model};
use crate::hydro::drag::bodies_drag;
use crate::lanes::spatial::S6;
use crate::spatial::{ang, join, lin, mul6, Vec3, Vec6};

/// The body forces but the drag, which ABA takes for all bodies at once.
const NO_DRAG: Terms = Terms { drag: false, ..Terms::ALL };

/// ABA without size checks; fills `data.x, v, c, g, cv, ic (articulated), pa, u, d, uu, a, qdd`.
///
/// `armature[i]`, when given, is an inertia acting on `q̈_i` alone — an actuator's reflected
/// rotor inertia `G² J_m` — added to the diagonal of the joint-space inertia, `(D' + diag(armature)) q̈`;
/// in the recursion it adds to `D_i` (Featherstone 2008, §7.3 and §9.6).
pub(crate) fn aba_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    fext: Option<&[Vec6]>,
    armature: Option<&[f64]>,
) {
    let n = model.nv();
    let (mut v, mut g, mut u) = (Vec6::zeros(), model.gravity, base_current(model));
    for i in 0..n {
        let joint = &model.joints[i];
        // v_i = X_i v_{i-1} + S_i q̇_i ;  c_i = v_i ×m S_i q̇_i ;  I^A_i = I_i ;  p^A_i = p_i(v_i)
        let x = joint.placement(q[i]);
        v = x.motion_to_child(&v) + joint.motion(qd[i]);
        g = x.r.tr_mul(&g);
        u = u.map(|u| x.r.tr_mul(&u));
        data.x[i] = x;
        data.v[i] = v;
        data.g[i] = g;
        data.c[i] = join(&Vec3::zeros(), &u.unwrap_or_default());
        data.cv[i] = joint.cross_motion(&v, qd[i]);
        data.ic[i] = model.bodies[i].inertia;
        data.pa[i] = bias_force(model, i, &v, u.as_ref(), &g, fext.map(|fe| &fe[i]), NO_DRAG);
        data.work.vr[i] = S6::from(join(&ang(&v), &(lin(&v) - u.unwrap_or_default())));
    }
    // p^A_i -= f_drag,i(v_r,i): every cylinder of the arm at once, in SIMD lanes
    if model.fluid.is_some() {
        bodies_drag(model, &data.work.vr, &mut data.work.drag);
        for (p, d) in data.pa.iter_mut().zip(&data.work.drag) {
            *p -= Vec6::from(*d);
        }
    }
    for i in (0..n).rev() {
        // U_i = I^A_i S_i ;  D_i = S_iᵀ U_i + armature_i ;  u_i = τ_i - S_iᵀ p^A_i
        let joint = &model.joints[i];
        let u = joint.inertia_times_s(&data.ic[i]);
        let d = joint.project(&u) + armature.map_or(0.0, |a| a[i]);
        let uu = tau[i] - model.joints[i].project(&data.pa[i]);
        data.u[i] = u;
        data.d[i] = d;
        data.uu[i] = uu;
        if i > 0 {
            // I^a = I^A_i - U_i U_iᵀ / D_i ;  p^a = p^A_i + I^a c_i + U_i u_i / D_i
            let ia = data.ic[i] - (u / d) * u.transpose();
            let pa = data.pa[i] + mul6(&ia, &data.cv[i]) + u * (uu / d);
            // I^A_{i-1} += X_iᵀ I^a X_i ;  p^A_{i-1} += X_iᵀ p^a
            let ia_parent = data.x[i].inertia_to_parent(&ia);
            let pa_parent = data.x[i].force_to_parent(&pa);
            data.ic[i - 1] += ia_parent;
            data.pa[i - 1] += pa_parent;
        }
    }
    let mut a = Vec6::zeros();
    for i in 0..n {
        // a' = X_i a_{i-1} + c_i ;  q̈_i = (u_i - U_iᵀ a') / D_i ;  a_i = a' + S_i q̈_i
        let ap = data.x[i].motion_to_child(&a) + data.cv[i];
        let qdd = (data.uu[i] - data.u[i].dot(&ap)) / data.d[i];
        a = ap + model.joints[i].motion(qdd);
        data.qdd[i] = qdd;
        data.a[i] = a;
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
