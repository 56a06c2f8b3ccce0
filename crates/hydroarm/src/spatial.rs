//! Spatial (6D) algebra in Featherstone's notation.
//!
//! Every spatial vector is `[angular; linear]`:
//! a motion vector is `[ω; v_O]` (angular velocity, velocity of the body point at the
//! frame origin O), a force vector is `[n_O; f]` (moment about O, force). Coordinates are
//! those of the frame the vector is expressed in; the algorithms use body coordinates.
//!
//! A [`Pose`] `(R, p)` places a child frame in its parent: `R` turns child coordinates into
//! parent coordinates and `p` is the child origin in parent coordinates. It is the
//! homogeneous transform `T = [R p; 0 1]` of robotics texts, and it acts on spatial vectors
//! as Featherstone's `X` (parent → child for motion) and `X^T` (child → parent for force),
//! without ever forming a 6×6 matrix.

use nalgebra::{Matrix3, Matrix4, Matrix6, Vector3, Vector6};

/// Spatial motion or force vector, `[angular; linear]`.
pub type Vec6 = Vector6<f64>;
/// 3-vector.
pub type Vec3 = Vector3<f64>;
/// 3×3 matrix.
pub type Mat3 = Matrix3<f64>;
/// 6×6 matrix: spatial inertias (rigid, added, articulated) and transforms.
pub type Mat6 = Matrix6<f64>;

/// Angular part of a spatial vector.
#[inline]
pub fn ang(v: &Vec6) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

/// Linear part of a spatial vector.
#[inline]
pub fn lin(v: &Vec6) -> Vec3 {
    Vec3::new(v[3], v[4], v[5])
}

/// Join angular and linear parts.
#[inline]
pub fn join(a: &Vec3, l: &Vec3) -> Vec6 {
    Vec6::new(a[0], a[1], a[2], l[0], l[1], l[2])
}

/// Skew-symmetric matrix `[x]×` with `[x]× y = x × y`.
#[inline]
pub fn skew(x: &Vec3) -> Mat3 {
    Mat3::new(0.0, -x[2], x[1], x[2], 0.0, -x[0], -x[1], x[0], 0.0)
}

/// Motion cross product `v ×m m = [ω × μ; ω × m_l + v_l × μ]` (Featherstone's `crm(v) m`).
#[inline]
pub fn cross_motion(v: &Vec6, m: &Vec6) -> Vec6 {
    let (w, vl) = (ang(v), lin(v));
    let (mw, ml) = (ang(m), lin(m));
    join(&w.cross(&mw), &(w.cross(&ml) + vl.cross(&mw)))
}

/// Force cross product `v ×* f = [ω × n + v_l × f_l; ω × f_l]` (Featherstone's `crf(v) f`).
#[inline]
pub fn cross_force(v: &Vec6, f: &Vec6) -> Vec6 {
    let (w, vl) = (ang(v), lin(v));
    let (n, fl) = (ang(f), lin(f));
    join(&(w.cross(&n) + vl.cross(&fl)), &w.cross(&fl))
}

/// `m v` for a 6×6 matrix, as a sum of its columns (contiguous in nalgebra's column-major
/// storage): the form the compiler vectorises, several times faster than the generic product.
#[inline(always)]
pub fn mul6(m: &Mat6, v: &Vec6) -> Vec6 {
    let a = m.as_slice();
    let mut out = [0.0; 6];
    for j in 0..6 {
        let vj = v[j];
        for i in 0..6 {
            out[i] += a[6 * j + i] * vj;
        }
    }
    Vec6::from(out)
}

/// `m [0; x]` for a 6×6 matrix: the product with a pure linear motion (its last three columns).
#[inline(always)]
pub fn mul6_lin(m: &Mat6, x: &Vec3) -> Vec6 {
    let a = m.as_slice();
    let mut out = [0.0; 6];
    for j in 0..3 {
        let xj = x[j];
        for i in 0..6 {
            out[i] += a[6 * (j + 3) + i] * xj;
        }
    }
    Vec6::from(out)
}

/// Rigid-body spatial inertia about the frame origin, from mass `m`, centre of mass `c` and
/// the inertia tensor `ic` about the centre of mass (all in the same frame):
/// `I = [Ic + m [c]× [c]×ᵀ, m [c]×; m [c]×ᵀ, m 1]`.
pub fn rigid_inertia(m: f64, c: &Vec3, ic: &Mat3) -> Mat6 {
    let cx = skew(c);
    let mut out = Mat6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(ic + m * cx * cx.transpose()));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(m * cx));
    out.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(m * cx.transpose()));
    out.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(m * Mat3::identity()));
    out
}

/// A rigid body's spatial inertia in compact form: mass `m`, first moment `h = m c` and the
/// rotational inertia `i` about the frame origin (`Ic + m [c]×[c]×ᵀ`). Products with it cost
/// half those of the full 6×6 matrix ([`rigid_inertia`]).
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
    /// `I v = [i ω + h × v_l; m v_l - h × ω]`.
    #[inline]
    pub fn mul(&self, v: &Vec6) -> Vec6 {
        let (w, vl) = (ang(v), lin(v));
        join(&(self.i * w + self.h.cross(&vl)), &(self.m * vl - self.h.cross(&w)))
    }
    /// The full 6×6 matrix.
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

/// Placement of a child frame in its parent: `x_parent = R x_child + p`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Rotation, child coordinates → parent coordinates.
    pub r: Mat3,
    /// Child origin in parent coordinates.
    pub p: Vec3,
}

impl Default for Pose {
    fn default() -> Self {
        Self::identity()
    }
}

impl Pose {
    /// The identity placement.
    pub fn identity() -> Self {
        Pose { r: Mat3::identity(), p: Vec3::zeros() }
    }
    /// Pure translation.
    pub fn translation(p: Vec3) -> Self {
        Pose { r: Mat3::identity(), p }
    }
    /// Pure rotation about x by `a` rad.
    pub fn rot_x(a: f64) -> Self {
        let (s, c) = a.sin_cos();
        Pose { r: Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c), p: Vec3::zeros() }
    }
    /// Pure rotation about z by `a` rad.
    pub fn rot_z(a: f64) -> Self {
        let (s, c) = a.sin_cos();
        Pose { r: Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0), p: Vec3::zeros() }
    }
    /// Rotation by `a` rad about the unit axis `u` (Rodrigues).
    pub fn rot_axis(u: &Vec3, a: f64) -> Self {
        let (s, c) = a.sin_cos();
        let k = skew(u);
        Pose { r: Mat3::identity() + s * k + (1.0 - c) * k * k, p: Vec3::zeros() }
    }
    /// Composition `self ∘ other`: `other` is placed in `self`'s child frame.
    #[inline]
    pub fn then(&self, other: &Pose) -> Pose {
        Pose { r: self.r * other.r, p: self.p + self.r * other.p }
    }
    /// Inverse placement.
    pub fn inverse(&self) -> Pose {
        let rt = self.r.transpose();
        Pose { r: rt, p: -(rt * self.p) }
    }
    /// Transform a point from child to parent coordinates.
    #[inline]
    pub fn apply(&self, x: &Vec3) -> Vec3 {
        self.r * x + self.p
    }
    /// Homogeneous 4×4 matrix `[R p; 0 1]`.
    pub fn to_matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.r);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.p);
        m
    }
    /// Motion vector from parent to child coordinates (`X m`):
    /// `ω' = Rᵀ ω`, `v' = Rᵀ (v + ω × p)`.
    #[inline]
    pub fn motion_to_child(&self, m: &Vec6) -> Vec6 {
        let w = ang(m);
        join(&self.r.tr_mul(&w), &self.r.tr_mul(&(lin(m) + w.cross(&self.p))))
    }
    /// Motion vector from child to parent coordinates (`X⁻¹ m`):
    /// `ω = R ω'`, `v = R v' + p × ω`.
    #[inline]
    pub fn motion_to_parent(&self, m: &Vec6) -> Vec6 {
        let w = self.r * ang(m);
        join(&w, &(self.r * lin(m) + self.p.cross(&w)))
    }
    /// Force vector from child to parent coordinates (`Xᵀ f`):
    /// `f = R f'`, `n = R n' + p × (R f')`.
    #[inline]
    pub fn force_to_parent(&self, f: &Vec6) -> Vec6 {
        let fl = self.r * lin(f);
        join(&(self.r * ang(f) + self.p.cross(&fl)), &fl)
    }
    /// Force vector from parent to child coordinates (`X⁻ᵀ f`).
    #[inline]
    pub fn force_to_child(&self, f: &Vec6) -> Vec6 {
        let fl = lin(f);
        join(&self.r.tr_mul(&(ang(f) - self.p.cross(&fl))), &self.r.tr_mul(&fl))
    }
    /// The 6×6 motion transform `X` (parent → child).
    pub fn motion_matrix(&self) -> Mat6 {
        let rt = self.r.transpose();
        let mut x = Mat6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&rt);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-rt * skew(&self.p)));
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose() -> Pose {
        Pose::rot_axis(&Vec3::new(1.0, 2.0, -0.5).normalize(), 0.7)
            .then(&Pose::translation(Vec3::new(0.3, -0.2, 0.9)))
    }

    #[test]
    fn transforms_match_their_matrices() {
        let x = pose();
        let xm = x.motion_matrix();
        let m = Vec6::new(0.1, -0.4, 0.2, 1.0, 0.5, -0.3);
        assert!((x.motion_to_child(&m) - xm * m).norm() < 1e-14);
        assert!((x.motion_to_parent(&x.motion_to_child(&m)) - m).norm() < 1e-14);
        let f = Vec6::new(0.3, 0.1, -0.7, 2.0, -1.0, 0.4);
        assert!((x.force_to_parent(&f) - xm.transpose() * f).norm() < 1e-14);
        assert!((x.force_to_child(&x.force_to_parent(&f)) - f).norm() < 1e-14);
    }

    #[test]
    fn inertia_transform_is_x_transpose_i_x() {
        let x = pose();
        let m = Mat6::from_fn(|r, c| ((r * 7 + c * 3) % 11) as f64 * 0.1 - 0.4);
        let i = m * m.transpose();
        let xm = x.motion_matrix();
        let want = xm.transpose() * i * xm;
        // the recursions' blockwise congruence (`lanes::spatial::Sym6`)
        let got = crate::lanes::spatial::Sym6::<f64>::splat(&i).to_parent(&crate::lanes::spatial::Pose::splat(&x)).lane(0);
        assert!((got - want).norm() < 1e-13 * want.norm());
    }

    #[test]
    fn power_is_invariant() {
        let x = pose();
        let m = Vec6::new(0.1, -0.4, 0.2, 1.0, 0.5, -0.3);
        let f = Vec6::new(0.3, 0.1, -0.7, 2.0, -1.0, 0.4);
        let p_child = x.motion_to_child(&m).dot(&f);
        let p_parent = m.dot(&x.force_to_parent(&f));
        assert!((p_child - p_parent).abs() < 1e-14);
    }

    #[test]
    fn cross_products_are_dual() {
        // (v ×m m) · f = -m · (v ×* f)
        let v = Vec6::new(0.2, 0.5, -0.1, 0.3, -0.8, 0.6);
        let m = Vec6::new(0.1, -0.4, 0.2, 1.0, 0.5, -0.3);
        let f = Vec6::new(0.3, 0.1, -0.7, 2.0, -1.0, 0.4);
        assert!((cross_motion(&v, &m).dot(&f) + m.dot(&cross_force(&v, &f))).abs() < 1e-14);
        assert!(v.dot(&cross_force(&v, &f)).abs() < 1e-14);
    }

    #[test]
    fn mul6_is_the_matrix_product() {
        let m = Mat6::from_fn(|r, c| (r * 6 + c) as f64 * 0.1 - 1.0);
        let v = Vec6::new(0.2, 0.5, -0.1, 0.3, -0.8, 0.6);
        assert!((mul6(&m, &v) - m * v).norm() < 1e-14);
        let x = Vec3::new(0.4, -0.2, 0.9);
        assert!((mul6_lin(&m, &x) - m * join(&Vec3::zeros(), &x)).norm() < 1e-14);
    }

    #[test]
    fn compact_rigid_inertia_equals_the_matrix() {
        let c = Vec3::new(0.1, -0.2, 0.3);
        let ic = Mat3::new(0.02, 0.001, 0.0, 0.001, 0.03, -0.002, 0.0, -0.002, 0.04);
        let full = rigid_inertia(2.0, &c, &ic);
        let compact = RigidInertia::new(2.0, &c, &ic);
        assert!((compact.to_matrix() - full).norm() < 1e-15);
        let v = Vec6::new(0.2, 0.5, -0.1, 0.3, -0.8, 0.6);
        assert!((compact.mul(&v) - full * v).norm() < 1e-15);
    }

    #[test]
    fn rigid_inertia_kinetic_energy() {
        // ½ vᵀ I v equals ½ m |v_c|² + ½ ωᵀ Ic ω with v_c the velocity of the centre of mass.
        let c = Vec3::new(0.1, -0.2, 0.3);
        let ic = Mat3::new(0.02, 0.001, 0.0, 0.001, 0.03, -0.002, 0.0, -0.002, 0.04);
        let i = rigid_inertia(2.0, &c, &ic);
        let v = Vec6::new(0.2, 0.5, -0.1, 0.3, -0.8, 0.6);
        let vc = lin(&v) + ang(&v).cross(&c);
        let t = 0.5 * 2.0 * vc.norm_squared() + 0.5 * ang(&v).dot(&(ic * ang(&v)));
        assert!((0.5 * v.dot(&(i * v)) - t).abs() < 1e-14);
    }
}
