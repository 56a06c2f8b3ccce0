//! The joint torques split into named physical parts that sum to the inverse dynamics.

use super::floating::{from_free_flyer, split_base, to_free_flyer};
use super::forces::{base_current, body_parts_t, drag_stage, vehicle_force_t, DRAG};
use super::rnea::check_state;
use super::Data;
use crate::error::Result;
use crate::joint::placements_t;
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

/// `data.xf, v, g, current, vr, drag` at `(q, q̇)` (the joints' parts; a floating base's
/// state is read into `data` first).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn terms_kinematics(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) {
    let n = model.dof();
    let (q, qd, _) = split_base(model, data, q, Some(qd), None);
    let floating = model.floating();
    let (g0, u0, v0) = if floating {
        (data.base_g, data.base_u, data.base_v)
    } else {
        (V3::splat(&model.gravity), base_current(model).map_or_else(V3::zero, |u| V3::splat(&u)), S6::zero())
    };
    placements_t(&model.joints, q, &mut data.xf);
    for i in 0..n {
        let joint = &model.joints[i];
        // v_i = X v_λ + S q̇ ;  g_i = Rᵀ g_λ ;  u_i = Rᵀ u_λ   (λ of a root: the base, v_0)
        let x = data.xf[i];
        let (vp, gp, up) = match model.parents[i] {
            Some(p) => (data.v[p], data.g[p], data.current[p]),
            None => (v0, g0, u0),
        };
        let v = joint.to_child_t(&x, &vp) + joint.motion_t(qd[i]);
        let (g, u) = (joint.rot_to_child_t(&x, &gp), joint.rot_to_child_t(&x, &up));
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
/// `data`; `out` is `7 × nv`, part by part, a floating base's six entries first in each.
#[inline(always)]
fn terms_parts(model: &Model, data: &mut Data, qd: &[f64], qdd: &[f64], out: &mut [f64]) {
    let n = model.dof();
    let nv = model.nv();
    let off = nv - n;
    // a floating base's acceleration a_0 (given) belongs with q̈'s part
    let a0 = if off > 0 { from_free_flyer(&qdd[..6]) } else { S6::zero() };
    let (qd, qdd) = (&qd[off..], &qdd[off..]);
    for i in 0..n {
        // a^q_i = X a^q_λ + S q̈ ;  a^v_i = X a^v_λ + v_i ×m S q̇   (λ of a root: a^q_0 = a_0, a^v_0 = 0)
        let joint = &model.joints[i];
        let x = &data.xf[i];
        let (aq, av) = match model.parents[i] {
            Some(p) => (joint.to_child_t(x, &data.aq[p]) + joint.motion_t(qdd[i]), joint.to_child_t(x, &data.av[p])),
            None => (joint.to_child_t(x, &a0) + joint.motion_t(qdd[i]), S6::zero()),
        };
        let av = av + joint.cross_motion_t(&data.v[i], qd[i]);
        data.aq[i] = aq;
        data.av[i] = av;
        data.parts[i] =
            body_parts_t(&model.bodies[i], &data.v[i], &aq, &av, &data.g[i], &data.current[i], &data.drag[i]);
    }
    // the vehicle's own parts, with its drag
    let mut base_parts = [S6::zero(); 7];
    if let Some(vehicle) = &model.vehicle {
        let (v0, g0, u0) = (data.base_v, data.base_g, data.base_u);
        let drag0 = -vehicle_force_t(model, &vehicle.body, &v0, Some(&u0), &g0, DRAG, None);
        base_parts = body_parts_t(&vehicle.body, &v0, &a0, &S6::zero(), &g0, &u0, &drag0);
    }
    for i in (0..n).rev() {
        // τ^k_i = S_iᵀ f^k_i ;  f^k_λ(i) += X_iᵀ f^k_i, for each part k
        let joint = &model.joints[i];
        let parts = data.parts[i];
        for (k, f) in parts.iter().enumerate() {
            out[k * nv + off + i] = joint.project_t(f);
        }
        match model.parents[i] {
            Some(p) => {
                for (k, f) in parts.iter().enumerate() {
                    let fp = joint.to_parent_t(&data.xf[i], f);
                    data.parts[p][k] += fp;
                }
            }
            None if off > 0 => {
                for (k, f) in parts.iter().enumerate() {
                    base_parts[k] += joint.to_parent_t(&data.xf[i], f);
                }
            }
            None => {}
        }
    }
    if off > 0 {
        for (k, f) in base_parts.iter().enumerate() {
            to_free_flyer(f, &mut out[k * nv..k * nv + 6]);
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
