//! Forward kinematics and geometric Jacobians of named frames, on a tree.

use nalgebra::DMatrix;

use super::{check_len, Data};
use crate::error::Result;
use crate::model::Model;
use crate::spatial::{Pose, S6};

/// Joint placements and base-frame poses of every body at `q`, without size checks.
#[inline]
pub(crate) fn kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    for (i, joint) in model.joints.iter().enumerate() {
        // X_i = X_J(q_i) ;  ⁰T_i = ⁰T_λ(i) X_i
        let x = joint.xf_t(q[i]);
        let local = joint.pose_t(&x);
        data.o[i] = match model.parents[i] {
            Some(p) => data.o[p].then(&local),
            None => local,
        };
        data.xf[i] = x;
    }
}

/// Forward kinematics: fills `data.xf` and `data.o` (each body in the base frame), and
/// returns the tool frame's pose in the base frame.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<Pose> {
    check_len("q", q, model.nv())?;
    kinematics(model, data, q);
    Ok(tool_pose(model, data))
}

/// Frame `k`'s pose in the base frame, from the poses in `data` (call after kinematics).
#[inline]
pub fn frame_pose(model: &Model, data: &Data, k: usize) -> Pose {
    let frame = &model.frames[k];
    match frame.body {
        Some(b) => data.o[b].then(&frame.placement),
        None => frame.placement,
    }
}

/// The tool frame in the base frame, from the poses in `data` (call after kinematics).
#[inline]
pub fn tool_pose(model: &Model, data: &Data) -> Pose {
    frame_pose(model, data, model.tool)
}

/// Geometric Jacobian of frame `k`, `6 × n`, base frame, rows `[ω; v]`: the frame's angular
/// velocity and the velocity of its origin per unit joint rate. Columns of joints that do
/// not support the frame are zero.
pub fn frame_jacobian(model: &Model, data: &mut Data, q: &[f64], k: usize) -> Result<DMatrix<f64>> {
    check_len("q", q, model.nv())?;
    kinematics(model, data, q);
    let p = frame_pose(model, data, k).p;
    let mut jac = DMatrix::zeros(6, model.nv());
    let mut body = model.frames[k].body;
    while let Some(j) = body {
        // S_j seen from the base origin, then moved to the frame's origin: v_p = v_O + ω × p
        let s = data.o[j].motion_to_parent(&S6::from(&model.joints[j].s));
        let col = S6::new(s.w, s.w.cross_add(&p, &s.v));
        jac.set_column(j, &crate::spatial::Vec6::from(col));
        body = model.parents[j];
    }
    Ok(jac)
}

/// Geometric Jacobian of the tool frame (see [`frame_jacobian`]).
pub fn jacobian(model: &Model, data: &mut Data, q: &[f64]) -> Result<DMatrix<f64>> {
    frame_jacobian(model, data, q, model.tool)
}
