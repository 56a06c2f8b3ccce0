//! The model's description in nalgebra's `f64` types: what a user, a model file or the
//! bindings give and take (a centre of mass, an inertia tensor, a cylinder's ends, a 6×6
//! added-mass matrix). The algorithms compute in the generic types of [`super`].

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Spatial motion or force vector, `[angular; linear]`.
pub type Vec6 = Vector6<f64>;
/// 3-vector.
pub type Vec3 = Vector3<f64>;
/// 3×3 matrix.
pub type Mat3 = Matrix3<f64>;
/// 6×6 matrix: spatial inertias (rigid, added) about a body origin.
pub type Mat6 = Matrix6<f64>;

/// Skew-symmetric matrix `[x]×` with `[x]× y = x × y`.
#[inline]
pub fn skew(x: &Vec3) -> Mat3 {
    Mat3::new(0.0, -x[2], x[1], x[2], 0.0, -x[0], -x[1], x[0], 0.0)
}

/// Rigid-body spatial inertia about the frame origin, from mass `m`, centre of mass `c` and
/// the inertia tensor `ic` about the centre of mass (all in the same frame):
/// `I = [Ic + m [c]× [c]×ᵀ, m [c]×; m [c]×ᵀ, m 1]`.
pub fn rigid_inertia(m: f64, c: &Vec3, ic: &Mat3) -> Mat6 {
    RigidInertia::new(m, c, ic).to_matrix()
}

/// A rigid body's spatial inertia in compact form: mass `m`, first moment `h = m c` and the
/// rotational inertia `i` about the frame origin (`Ic + m [c]×[c]×ᵀ`). Products with it
/// ([`super::mul_rigid_c`]) cost half those of the full 6×6 matrix.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RigidInertia {
    /// Mass, kg.
    pub m: f64,
    /// First moment `m c`, kg m.
    pub h: Vec3,
    /// Rotational inertia about the frame origin, kg m².
    pub i: Mat3,
}

impl RigidInertia {
    /// From mass, centre of mass and the inertia tensor about the centre of mass.
    pub fn new(m: f64, c: &Vec3, ic: &Mat3) -> Self {
        let cx = skew(c);
        RigidInertia { m, h: m * c, i: ic + m * cx * cx.transpose() }
    }
    /// The full 6×6 matrix `[i, [h]×; [h]×ᵀ, m 1]`.
    pub fn to_matrix(&self) -> Mat6 {
        let hx = skew(&self.h);
        let mut out = Mat6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.i);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx.transpose());
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&(self.m * Mat3::identity()));
        out
    }
}

impl std::ops::Add for RigidInertia {
    type Output = RigidInertia;
    fn add(self, o: RigidInertia) -> RigidInertia {
        RigidInertia { m: self.m + o.m, h: self.h + o.h, i: self.i + o.i }
    }
}
