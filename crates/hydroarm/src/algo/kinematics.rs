//! Forward kinematics and the geometric Jacobian of the tool frame.

use nalgebra::DMatrix;

use super::check_len;
use crate::error::Result;
use crate::model::{Data, Model};
use crate::spatial::{join, lin, ang, Pose, Vec6};

/// Joint transforms and world poses of every body at `q`, without size checks.
#[inline]
pub(crate) fn kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    // X_i = pre_i · J_i(q_i + offset_i) · post_i ;  ⁰T_i = ⁰T_{i-1} X_i
    let mut o = Pose::identity();
    for (i, joint) in model.joints.iter().enumerate() {
        let x = joint.placement(q[i]);
        o = o.then(&x);
        data.x[i] = x;
        data.o[i] = o;
    }
}

/// Forward kinematics: fills `data.x` (each body in its parent) and `data.o` (each body in
/// the base frame), and returns the tool frame's pose in the base frame.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<Pose> {
    check_len("q", q, model.nv())?;
    kinematics(model, data, q);
    Ok(tool_pose(model, data))
}

/// The tool frame in the base frame, from the poses in `data` (call after kinematics).
#[inline]
pub fn tool_pose(model: &Model, data: &Data) -> Pose {
    data.o[model.nv() - 1].then(&model.tool)
}

/// Geometric Jacobian of the tool frame, `6 × n`, base frame, rows `[ω; v_tool]`: the tool's
/// angular velocity and the velocity of the tool-frame origin per unit joint rate.
pub fn jacobian(model: &Model, data: &mut Data, q: &[f64]) -> Result<DMatrix<f64>> {
    check_len("q", q, model.nv())?;
    kinematics(model, data, q);
    let p_tool = tool_pose(model, data).p;
    let mut j = DMatrix::zeros(6, model.nv());
    for (i, joint) in model.joints.iter().enumerate() {
        // S_i seen from the base origin, then moved to the tool point: v_t = v_O + ω × p_t
        let s_w = data.o[i].motion_to_parent(&joint.s);
        let col: Vec6 = join(&ang(&s_w), &(lin(&s_w) + ang(&s_w).cross(&p_tool)));
        j.set_column(i, &col);
    }
    Ok(j)
}
