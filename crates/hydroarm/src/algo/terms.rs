//! The joint torques split into named physical parts that sum to the inverse dynamics.

use super::forces::{base_current, body_parts_t, drag_stage};
use super::rnea::check_state;
use super::Data;
use crate::error::Result;
use crate::model::Model;
use crate::spatial::{S6, V3};

/// Names of the parts, in the order of [`TorqueTerms::parts`].
pub const TERM_NAMES: [&str; 7] =
    ["rigid_inertia", "rigid_coriolis", "gravity", "buoyancy", "added_mass", "drag", "payload"];

/// Joint torques by physical origin; the parts sum to [`inverse_dynamics`](super::inverse_dynamics).
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueTerms {
    /// One vector of `n` torques per name in [`TERM_NAMES`]:
    /// rigid links' `M(q) q̈`; their Coriolis and centrifugal `C(q, q̇) q̇`; the links' weight;
    /// the links' buoyancy; every added-mass term (acceleration and velocity, relative to
    /// the current); strip drag; the payload (inertia, weight and buoyancy).
    pub parts: [Vec<f64>; 7],
}

/// Split `τ(q, q̇, q̈)` into the parts of [`TERM_NAMES`], written into `out` (`7 × n`, part
/// by part), without size checks. One forward pass computes the body velocities, gravity and
/// current in body axes, and the drag of all bodies at once ([`terms_kinematics`]); a second
/// the accelerations due to `q̈` alone (`a^q`) and to the velocities alone (`a^v`, with
/// `a = a^q + a^v`) and each part's body forces; one backward pass projects them.
pub(crate) fn torque_terms_into(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::dispatch::has_avx2_fma() {
        // SAFETY: the CPU runs AVX2 and FMA.
        return unsafe { terms_avx2(model, data, Some(q), qd, qdd, out) };
    }
    terms_kinematics(model, data, q, qd);
    terms_parts(model, data, qd, qdd, out);
}

/// [`torque_terms_into`] where `data` already holds the kinematics of `(q, q̇)` — `xf, v, g,
/// current, vr` and `drag`, as ABA leaves them for one state (the simulation records the
/// breakdown right after its plant's ABA at the same state).
pub(crate) fn torque_terms_after_aba(model: &Model, data: &mut Data, qd: &[f64], qdd: &[f64], out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::dispatch::has_avx2_fma() {
        // SAFETY: the CPU runs AVX2 and FMA.
        return unsafe { terms_avx2(model, data, None, qd, qdd, out) };
    }
    if model.fluid.is_none() {
        data.drag.iter_mut().for_each(|d| *d = S6::zero());
    }
    terms_parts(model, data, qd, qdd, out);
}

/// The breakdown compiled with AVX2 (the same arithmetic, in VEX instructions); `q: None`
/// when `data` holds the kinematics already.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn terms_avx2(model: &Model, data: &mut Data, q: Option<&[f64]>, qd: &[f64], qdd: &[f64], out: &mut [f64]) {
    match q {
        Some(q) => terms_kinematics(model, data, q, qd),
        None if model.fluid.is_none() => data.drag.iter_mut().for_each(|d| *d = S6::zero()),
        None => {}
    }
    terms_parts(model, data, qd, qdd, out);
}

/// `data.xf, v, g, current, vr, drag` at `(q, q̇)`.
#[inline(always)]
fn terms_kinematics(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    let n = model.nv();
    let g0 = V3::splat(&model.gravity);
    let u0 = base_current(model).map_or_else(V3::zero, |u| V3::splat(&u));
    for i in 0..n {
        let joint = &model.joints[i];
        // v_i = X v_λ + S q̇ ;  g_i = Rᵀ g_λ ;  u_i = Rᵀ u_λ
        let x = joint.xf_t(q[i]);
        let (v, g, u) = match model.parents[i] {
            Some(p) => (
                joint.to_child_t(&x, &data.v[p]) + joint.motion_t(qd[i]),
                joint.rot_to_child_t(&x, &data.g[p]),
                joint.rot_to_child_t(&x, &data.current[p]),
            ),
            None => (joint.motion_t(qd[i]), joint.rot_to_child_t(&x, &g0), joint.rot_to_child_t(&x, &u0)),
        };
        data.xf[i] = x;
        data.v[i] = v;
        data.g[i] = g;
        data.current[i] = u;
        data.vr[i] = S6::new(v.w, v.v - u);
    }
    if model.fluid.is_some() {
        drag_stage(model, &data.vr, &mut data.drag);
    } else {
        data.drag.iter_mut().for_each(|d| *d = S6::zero());
    }
}

/// The accelerations, each part's body forces and their projection, from the kinematics in
/// `data`.
#[inline(always)]
fn terms_parts(model: &Model, data: &mut Data, qd: &[f64], qdd: &[f64], out: &mut [f64]) {
    let n = model.nv();
    for i in 0..n {
        // a^q_i = X a^q_λ + S q̈ ;  a^v_i = X a^v_λ + v_i ×m S q̇
        let joint = &model.joints[i];
        let x = &data.xf[i];
        let (aq, av) = match model.parents[i] {
            Some(p) => (joint.to_child_t(x, &data.aq[p]) + joint.motion_t(qdd[i]), joint.to_child_t(x, &data.av[p])),
            None => (joint.motion_t(qdd[i]), S6::zero()),
        };
        let av = av + joint.cross_motion_t(&data.v[i], qd[i]);
        data.aq[i] = aq;
        data.av[i] = av;
        data.parts[i] = body_parts_t(model, i, &data.v[i], &aq, &av, &data.g[i], &data.current[i], &data.drag[i]);
    }
    for i in (0..n).rev() {
        // τ^k_i = S_iᵀ f^k_i ;  f^k_λ(i) += X_iᵀ f^k_i, for each part k
        let joint = &model.joints[i];
        let parts = data.parts[i];
        for (k, f) in parts.iter().enumerate() {
            out[k * n + i] = joint.project_t(f);
        }
        if let Some(p) = model.parents[i] {
            for (k, f) in parts.iter().enumerate() {
                let fp = joint.to_parent_t(&data.xf[i], f);
                data.parts[p][k] += fp;
            }
        }
    }
}

/// Split `τ(q, q̇, q̈)` into the parts of [`TorqueTerms`].
pub fn torque_terms(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<TorqueTerms> {
    check_state(model, q, qd, qdd, None)?;
    let n = model.nv();
    let mut out = vec![0.0; 7 * n];
    torque_terms_into(model, data, q, qd, qdd, &mut out);
    let mut parts: [Vec<f64>; 7] = Default::default();
    for (k, p) in parts.iter_mut().enumerate() {
        *p = out[k * n..(k + 1) * n].to_vec();
    }
    Ok(TorqueTerms { parts })
}
