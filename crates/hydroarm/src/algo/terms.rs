//! The joint torques split into named physical parts that sum to the inverse dynamics.

use super::rnea::{base_current, check_state};
use crate::error::Result;
use crate::hydro::cylinder_drag;
use crate::model::{weight_wrench, Data, Model};
use crate::spatial::{cross_force, cross_motion, join, Vec3, Vec6};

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

/// Split `τ(q, q̇, q̈)` into the parts of [`TorqueTerms`]. One forward pass computes the body
/// velocities and the accelerations due to `q̈` alone (`a^q`) and to the velocities alone
/// (`a^v`, with `a = a^q + a^v`); one backward pass projects each part's body forces.
pub fn torque_terms(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<TorqueTerms> {
    check_state(model, q, qd, qdd, None)?;
    let n = model.nv();
    let mut forces = vec![[Vec6::zeros(); 7]; n];
    let (mut v, mut aq, mut av) = (Vec6::zeros(), Vec6::zeros(), Vec6::zeros());
    let (mut g, mut u) = (model.gravity, base_current(model).unwrap_or_default());
    for i in 0..n {
        let joint = &model.joints[i];
        let body = &model.bodies[i];
        // v_i = X v + S q̇ ;  a^q_i = X a^q + S q̈ ;  a^v_i = X a^v + v_i ×m S q̇
        let x = joint.placement(q[i]);
        let vj = joint.s * qd[i];
        v = x.motion_to_child(&v) + vj;
        aq = x.motion_to_child(&aq) + joint.s * qdd[i];
        av = x.motion_to_child(&av) + cross_motion(&v, &vj);
        g = x.r.tr_mul(&g);
        u = x.r.tr_mul(&u);
        let c = join(&Vec3::zeros(), &u);
        data.x[i] = x;
        let a = aq + av;
        let vr = v - c;
        let f = &mut forces[i];
        f[0] = body.rigid * aq;
        f[1] = body.rigid * av + cross_force(&v, &(body.rigid * v));
        f[2] = -weight_wrench(body.weight, &g);
        f[3] = weight_wrench(body.buoyancy, &g);
        f[4] = body.added * (a + cross_motion(&v, &c)) + cross_force(&vr, &(body.added * vr));
        if let Some(fluid) = &model.fluid {
            for cyl in &model.links[i].cylinders {
                f[5] -= cylinder_drag(cyl, &vr, fluid.density, fluid.kinematic_viscosity);
            }
        }
        f[6] = body.payload * a + cross_force(&v, &(body.payload * v)) - weight_wrench(body.payload_weight, &g)
            + weight_wrench(body.payload_buoyancy, &g);
    }
    let mut parts: [Vec<f64>; 7] = Default::default();
    for p in parts.iter_mut() {
        *p = vec![0.0; n];
    }
    for i in (0..n).rev() {
        // τ^k_i = S_iᵀ f^k_i ;  f^k_{i-1} += X_iᵀ f^k_i, for each part k
        for k in 0..7 {
            parts[k][i] = model.joints[i].s.dot(&forces[i][k]);
            if i > 0 {
                let fp = data.x[i].force_to_parent(&forces[i][k]);
                forces[i - 1][k] += fp;
            }
        }
    }
    Ok(TorqueTerms { parts })
}
