//! A floating base: the vehicle's state read from the generalised coordinates, in Pinocchio's
//! free-flyer convention, and written back.
//!
//! ```text
//! q = [p (3, world), quaternion x y z w (4), joint positions (n)]        nq = 7 + n
//! v = [linear velocity (3), angular velocity (3), joint rates (n)]       nv = 6 + n
//! ```
//!
//! The base's velocities are in its own (body) frame: `ṗ = R v_lin`, `Ṙ = R [ω]×`, `R` the
//! rotation of the quaternion (base → world). The vehicle's entries of `τ` are the wrench on
//! it `[force; moment]` in its frame, about its origin; those of `q̈` the derivative of its
//! body-frame velocity `[v̇_lin; ω̇]` (Featherstone's body-coordinate spatial acceleration).
//! Inside the recursions spatial vectors are `[angular; linear]`, so the base's six entries
//! are swapped at this boundary and nowhere else.

use super::Data;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::simd::Real;
use crate::spatial::{Mat3, Pose, Vec3, S6, V3};

/// How far a quaternion's norm may be from 1 before it is refused (it is normalised within).
pub const QUATERNION_TOLERANCE: f64 = 1e-6;

/// The rotation matrix (body → world) of a unit quaternion `[x, y, z, w]`.
pub fn quaternion_rotation(x: f64, y: f64, z: f64, w: f64) -> Mat3 {
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz, wx, wy, wz) = (x * y, x * z, y * z, w * x, w * y, w * z);
    Mat3::new(
        1.0 - 2.0 * (yy + zz),
        2.0 * (xy - wz),
        2.0 * (xz + wy),
        2.0 * (xy + wz),
        1.0 - 2.0 * (xx + zz),
        2.0 * (yz - wx),
        2.0 * (xz - wy),
        2.0 * (yz + wx),
        1.0 - 2.0 * (xx + yy),
    )
}

/// The base's pose in the world from `q[0..7]`, the quaternion normalised.
pub fn base_pose(q: &[f64]) -> Pose {
    let n = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
    let r = quaternion_rotation(q[3] / n, q[4] / n, q[5] / n, q[6] / n);
    Pose::new(&r, &Vec3::new(q[0], q[1], q[2]))
}

/// Check a floating base's quaternion `q[3..7]` (the caller has checked the length).
pub(crate) fn check_quaternion(q: &[f64]) -> Result<()> {
    let n = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
    if (n - 1.0).abs() > QUATERNION_TOLERANCE {
        return Err(Error::value(
            "q",
            format!("entries 3..7 are the base's quaternion (x, y, z, w) and must have unit norm, got {n}"),
        ));
    }
    Ok(())
}

/// A body-coordinate spatial vector from the base's six entries `[linear; angular]`.
#[inline]
pub(crate) fn from_free_flyer<T: Real>(x: &[T]) -> S6<T> {
    S6::new(V3::new(x[3], x[4], x[5]), V3::new(x[0], x[1], x[2]))
}

/// The base's six entries `[linear; angular]` of a spatial vector `[angular; linear]`.
#[inline]
pub(crate) fn to_free_flyer<T: Real>(f: &S6<T>, out: &mut [T]) {
    out[..3].copy_from_slice(&f.v.0);
    out[3..6].copy_from_slice(&f.w.0);
}

/// Read a floating base's pose from `q` and its velocity and acceleration (or the external
/// wrench, for forward dynamics) from `v` and `a` (`None`: zero) into `data`, with gravity and
/// the current in its axes; return the joints' parts of the three. On a fixed base the
/// arguments come back as they are.
pub(crate) fn split_base<'a>(
    model: &Model,
    data: &mut Data,
    q: &'a [f64],
    v: Option<&'a [f64]>,
    a: Option<&'a [f64]>,
) -> (&'a [f64], &'a [f64], &'a [f64]) {
    let Some(_) = &model.vehicle else {
        return (q, v.unwrap_or(&[]), a.unwrap_or(&[]));
    };
    place_base(model, data, base_pose(q), v, a);
    (&q[7..], v.map_or(&[][..], |v| &v[6..]), a.map_or(&[][..], |a| &a[6..]))
}

/// [`split_base`] from the base's pose itself (a simulation's chart holds it as a rotation
/// matrix, so it need not go through a quaternion): `data`'s base state, with gravity and the
/// current in the base's axes. `v` and `a` are the base's six entries or more.
#[inline(always)]
pub(crate) fn place_base(model: &Model, data: &mut Data, x: Pose, v: Option<&[f64]>, a: Option<&[f64]>) {
    let r = x.r;
    data.base_pose = x;
    data.base_g = r.tr_mul(&model.gravity.into());
    data.base_u = model.fluid.map_or_else(V3::zero, |f| r.tr_mul(&f.current.into()));
    data.base_v = v.map_or_else(S6::zero, from_free_flyer);
    data.base_a = a.map_or_else(S6::zero, from_free_flyer);
}
