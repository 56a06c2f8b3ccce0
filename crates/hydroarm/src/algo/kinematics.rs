//! Forward kinematics and geometric Jacobians of named frames, on a tree.

use nalgebra::DMatrix;

use super::floating::split_base;
use super::rnea::check_q;
use super::Data;
use crate::error::Result;
use crate::joint::{placements_t, Xf};
use crate::model::Model;
use crate::spatial::{Pose, S6, V3};

/// Joint placements and poses of every body at `q` (in the base frame; in the world on a
/// floating base), without size checks.
#[inline]
pub(crate) fn kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    let (q, _, _) = split_base(model, data, q, None, None);
    placements_t(&model.joints, q, &mut data.xf);
    let base = model.floating().then_some(data.base_pose);
    compose_poses(model, data, base.as_ref());
}

/// `data.o` from the placements in `data.xf`: every body's pose in the frame where the base
/// sits at `base` (`None`: the base's own frame).
#[inline]
fn compose_poses(model: &Model, data: &mut Data, base: Option<&Pose>) {
    for (i, joint) in model.joints.iter().enumerate() {
        // X_i = X_J(q_i) ;  ⁰T_i = ⁰T_λ(i) X_i
        let local = joint.pose_t(&data.xf[i]);
        data.o[i] = match (model.parents[i], base) {
            (Some(p), _) => data.o[p].then(&local),
            (None, Some(b)) => b.then(&local),
            (None, None) => local,
        };
    }
}

/// The weight and buoyancy of the whole system as the wrench on a floating base: the base's
/// six entries of `G(q)`, `[force; moment]` in its frame about its origin, without size
/// checks, from gravity in the base's axes `g₀` and the joints' placements `xf` (of one
/// state, [`placements_t`]'s at the joints' positions). With `(m_i, h_i)` each body's net
/// (weight less buoyancy) mass and first moment in its own frame and `(R_i, p_i)` its
/// placement in its parent:
///
/// ```text
/// τ₀ = [-M g₀;  g₀ × H],   (M, H) the subtree of the base, where a subtree at body i has
/// M_i = m_i + Σ_children M_c,   H_i = h_i + Σ_children (R_c H_c + M_c p_c)
/// ```
///
/// one backward pass of a scalar and a 3-vector where RNEA takes two passes of wrenches (the
/// vehicle's station keeping takes it at every tick, from the placements its tick's ABA
/// takes too). `net` is its workspace (`Data::net`).
#[inline(always)]
pub(crate) fn base_gravity(model: &Model, xf: &[Xf<f64>], net: &mut [(f64, V3<f64>)], g0: &V3<f64>) -> [f64; 6] {
    let vehicle = model.vehicle.as_ref().expect("a floating model");
    for (n, body) in net.iter_mut().zip(&model.bodies) {
        *n = (body.net.0, V3::from(body.net.1));
    }
    let (m0, h0) = vehicle.body.net;
    let (mut m, mut h) = (m0, V3::from(h0));
    for i in (0..model.dof()).rev() {
        let (mi, hi) = net[i];
        let x = model.joints[i].pose_t(&xf[i]);
        let moved = x.r.mul(&hi) + x.p.scale(mi);
        match model.parents[i] {
            Some(p) => {
                let (mp, hp) = &mut net[p];
                *mp += mi;
                *hp += moved;
            }
            None => {
                m += mi;
                h += moved;
            }
        }
    }
    let (f, n) = (g0.scale(-m), g0.cross(&h));
    [f.0[0], f.0[1], f.0[2], n.0[0], n.0[1], n.0[2]]
}

/// Forward kinematics: fills `data.xf` and `data.o` (each body in the base frame, or in the
/// world on a floating base), and returns the tool frame's pose there.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<Pose> {
    check_q(model, q)?;
    kinematics(model, data, q);
    Ok(tool_pose(model, data))
}

/// Frame `k`'s pose in the base frame (the world on a floating base), from the poses in
/// `data` (call after kinematics).
#[inline]
pub fn frame_pose(model: &Model, data: &Data, k: usize) -> Pose {
    let frame = &model.frames[k];
    match frame.body {
        Some(b) => data.o[b].then(&frame.placement),
        None if model.floating() => data.base_pose.then(&frame.placement),
        None => frame.placement,
    }
}

/// The tool frame in the base frame, from the poses in `data` (call after kinematics).
#[inline]
pub fn tool_pose(model: &Model, data: &Data) -> Pose {
    frame_pose(model, data, model.tool)
}

/// Geometric Jacobian of frame `k`, `6 × nv`, base frame (the world on a floating base),
/// rows `[ω; v]`: the frame's angular velocity and the velocity of its origin per unit joint
/// rate (and, on a floating base, per unit of the vehicle's body-frame `[v_lin; ω]` in the
/// first six columns). Columns of joints that do not support the frame are zero.
pub fn frame_jacobian(model: &Model, data: &mut Data, q: &[f64], k: usize) -> Result<DMatrix<f64>> {
    check_q(model, q)?;
    kinematics(model, data, q);
    let p = frame_pose(model, data, k).p;
    let off = model.nv() - model.dof();
    let mut jac = DMatrix::zeros(6, model.nv());
    // a motion `s` of the frame's support seen from the origin, moved to the frame's origin:
    // v_p = v_O + ω × p
    let column = |s: S6| crate::spatial::Vec6::from(S6::new(s.w, s.w.cross_add(&p, &s.v)));
    let mut body = model.frames[k].body;
    while let Some(j) = body {
        let s = data.o[j].motion_to_parent(&S6::from(&model.joints[j].s));
        jac.set_column(off + j, &column(s));
        body = model.parents[j];
    }
    if off > 0 {
        // the vehicle's six unit motions, [v_lin; ω] in its frame
        for c in 0..6 {
            let mut e = [0.0; 6];
            e[(c + 3) % 6] = 1.0;
            jac.set_column(c, &column(data.base_pose.motion_to_parent(&S6::from_array(e))));
        }
    }
    Ok(jac)
}

/// Geometric Jacobian of the tool frame (see [`frame_jacobian`]).
pub fn jacobian(model: &Model, data: &mut Data, q: &[f64]) -> Result<DMatrix<f64>> {
    frame_jacobian(model, data, q, model.tool)
}
