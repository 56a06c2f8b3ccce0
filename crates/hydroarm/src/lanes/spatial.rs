//! Spatial algebra over any [`Real`]: the recursions' working types.
//!
//! The same conventions as [`crate::spatial`] (which holds the model's constants as
//! `f64` nalgebra types): spatial vectors `[angular; linear]`, a pose `(R, p)` places a child
//! frame in its parent. Constants of the model enter the products as `f64` and are splatted
//! across the lanes.

use super::Real;
use crate::spatial::{Mat3, Mat6, Pose as PoseF, RigidInertia, Vec3, Vec6};

/// A 3-vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<T>(pub [T; 3]);

/// A 3×3 matrix, by columns: `self.0[j][i]` is row `i`, column `j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct M3<T>(pub [[T; 3]; 3]);

/// A spatial vector `[angular; linear]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct S6<T> {
    /// Angular part (ω, or the moment n).
    pub w: V3<T>,
    /// Linear part (v, or the force f).
    pub v: V3<T>,
}

/// A pose `x_parent = R x_child + p`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose<T> {
    /// Rotation, child → parent coordinates.
    pub r: M3<T>,
    /// Child origin in parent coordinates.
    pub p: V3<T>,
}

/// `a * b + c`.
#[inline(always)]
pub fn fma<T: Real>(a: T, b: T, c: T) -> T {
    a.mul_add(b, c)
}

impl<T: Real> V3<T> {
    /// Zero.
    #[inline(always)]
    pub fn zero() -> Self {
        V3([T::zero(); 3])
    }
    /// From the components.
    #[inline(always)]
    pub fn new(x: T, y: T, z: T) -> Self {
        V3([x, y, z])
    }
    /// A constant of the model in every lane.
    #[inline(always)]
    pub fn splat(x: &Vec3) -> Self {
        V3([T::splat(x[0]), T::splat(x[1]), T::splat(x[2])])
    }
    /// `self · b`.
    #[inline(always)]
    pub fn dot(&self, b: &Self) -> T {
        fma(self.0[0], b.0[0], fma(self.0[1], b.0[1], self.0[2] * b.0[2]))
    }
    /// `self · c` with a constant `c`.
    #[inline(always)]
    pub fn dot_c(&self, c: &Vec3) -> T {
        fma(self.0[0], T::splat(c[0]), fma(self.0[1], T::splat(c[1]), self.0[2].scale(c[2])))
    }
    /// `|self|²`.
    #[inline(always)]
    pub fn norm2(&self) -> T {
        self.dot(self)
    }
    /// `self × b`.
    #[inline(always)]
    pub fn cross(&self, b: &Self) -> Self {
        let (a, b) = (&self.0, &b.0);
        V3([
            fma(a[1], b[2], -(a[2] * b[1])),
            fma(a[2], b[0], -(a[0] * b[2])),
            fma(a[0], b[1], -(a[1] * b[0])),
        ])
    }
    /// `acc + self × b`, in fused multiply-adds.
    #[inline(always)]
    pub fn cross_add(&self, b: &Self, acc: &Self) -> Self {
        let (a, b, c) = (&self.0, &b.0, &acc.0);
        V3([
            fma(a[1], b[2], fma(-a[2], b[1], c[0])),
            fma(a[2], b[0], fma(-a[0], b[2], c[1])),
            fma(a[0], b[1], fma(-a[1], b[0], c[2])),
        ])
    }
    /// `self × c` with a constant `c`.
    #[inline(always)]
    pub fn cross_c(&self, c: &Vec3) -> Self {
        self.cross(&V3::splat(c))
    }
    /// `s self`.
    #[inline(always)]
    pub fn scale(&self, s: T) -> Self {
        V3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    /// `s self + b`.
    #[inline(always)]
    pub fn scale_add(&self, s: T, b: &Self) -> Self {
        V3([fma(self.0[0], s, b.0[0]), fma(self.0[1], s, b.0[1]), fma(self.0[2], s, b.0[2])])
    }
    /// Lane `k` as an nalgebra vector.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Vec3 {
        Vec3::new(self.0[0].lane(k), self.0[1].lane(k), self.0[2].lane(k))
    }
}

impl<T: Real> std::ops::Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        V3([self.0[0] + b.0[0], self.0[1] + b.0[1], self.0[2] + b.0[2]])
    }
}
impl<T: Real> std::ops::Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        V3([self.0[0] - b.0[0], self.0[1] - b.0[1], self.0[2] - b.0[2]])
    }
}
impl<T: Real> std::ops::Neg for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3([-self.0[0], -self.0[1], -self.0[2]])
    }
}
impl<T: Real> std::ops::AddAssign for V3<T> {
    #[inline(always)]
    fn add_assign(&mut self, b: Self) {
        *self = *self + b;
    }
}
impl<T: Real> std::ops::SubAssign for V3<T> {
    #[inline(always)]
    fn sub_assign(&mut self, b: Self) {
        *self = *self - b;
    }
}

impl From<V3<f64>> for Vec3 {
    #[inline(always)]
    fn from(v: V3<f64>) -> Vec3 {
        Vec3::new(v.0[0], v.0[1], v.0[2])
    }
}
impl From<Vec3> for V3<f64> {
    #[inline(always)]
    fn from(v: Vec3) -> V3<f64> {
        V3([v[0], v[1], v[2]])
    }
}

impl<T: Real> M3<T> {
    /// A constant of the model in every lane.
    #[inline(always)]
    pub fn splat(m: &Mat3) -> Self {
        let c0 = [T::splat(m[(0, 0)]), T::splat(m[(1, 0)]), T::splat(m[(2, 0)])];
        let c1 = [T::splat(m[(0, 1)]), T::splat(m[(1, 1)]), T::splat(m[(2, 1)])];
        let c2 = [T::splat(m[(0, 2)]), T::splat(m[(1, 2)]), T::splat(m[(2, 2)])];
        M3([c0, c1, c2])
    }
    /// From three columns.
    #[inline(always)]
    pub fn from_columns(c0: V3<T>, c1: V3<T>, c2: V3<T>) -> Self {
        M3([c0.0, c1.0, c2.0])
    }
    /// Column `j`.
    #[inline(always)]
    pub fn col(&self, j: usize) -> V3<T> {
        V3(self.0[j])
    }
    /// `R x`.
    #[inline(always)]
    pub fn mul(&self, x: &V3<T>) -> V3<T> {
        let (c, x) = (&self.0, &x.0);
        V3([
            fma(c[0][0], x[0], fma(c[1][0], x[1], c[2][0] * x[2])),
            fma(c[0][1], x[0], fma(c[1][1], x[1], c[2][1] * x[2])),
            fma(c[0][2], x[0], fma(c[1][2], x[1], c[2][2] * x[2])),
        ])
    }
    /// `Rᵀ x`.
    #[inline(always)]
    pub fn tr_mul(&self, x: &V3<T>) -> V3<T> {
        V3([self.col(0).dot(x), self.col(1).dot(x), self.col(2).dot(x)])
    }
}

impl From<M3<f64>> for Mat3 {
    #[inline(always)]
    fn from(m: M3<f64>) -> Mat3 {
        Mat3::from_fn(|i, j| m.0[j][i])
    }
}

/// `m x` for a constant 3×3 matrix.
#[inline(always)]
pub fn mul3_c<T: Real>(m: &Mat3, x: &V3<T>) -> V3<T> {
    let (a, x) = (m.as_slice(), &x.0);
    V3([
        fma(T::splat(a[0]), x[0], fma(T::splat(a[3]), x[1], T::splat(a[6]) * x[2])),
        fma(T::splat(a[1]), x[0], fma(T::splat(a[4]), x[1], T::splat(a[7]) * x[2])),
        fma(T::splat(a[2]), x[0], fma(T::splat(a[5]), x[1], T::splat(a[8]) * x[2])),
    ])
}

impl<T: Real> S6<T> {
    /// Zero.
    #[inline(always)]
    pub fn zero() -> Self {
        S6 { w: V3::zero(), v: V3::zero() }
    }
    /// From the angular and linear parts.
    #[inline(always)]
    pub fn new(w: V3<T>, v: V3<T>) -> Self {
        S6 { w, v }
    }
    /// Entry `k` of `[angular; linear]`.
    #[inline(always)]
    pub fn get(&self, k: usize) -> T {
        if k < 3 {
            self.w.0[k]
        } else {
            self.v.0[k - 3]
        }
    }
    /// From the six entries `[angular; linear]`.
    #[inline(always)]
    pub fn from_array(x: [T; 6]) -> Self {
        S6 { w: V3([x[0], x[1], x[2]]), v: V3([x[3], x[4], x[5]]) }
    }
    /// The six entries.
    #[inline(always)]
    pub fn to_array(&self) -> [T; 6] {
        [self.w.0[0], self.w.0[1], self.w.0[2], self.v.0[0], self.v.0[1], self.v.0[2]]
    }
    /// A constant of the model in every lane.
    #[inline(always)]
    pub fn splat(x: &Vec6) -> Self {
        S6 { w: V3::splat(&Vec3::new(x[0], x[1], x[2])), v: V3::splat(&Vec3::new(x[3], x[4], x[5])) }
    }
    /// `self · b`.
    #[inline(always)]
    pub fn dot(&self, b: &Self) -> T {
        fma(self.w.0[0], b.w.0[0], fma(self.w.0[1], b.w.0[1], fma(self.w.0[2], b.w.0[2], self.v.dot(&b.v))))
    }
    /// `self · c` with a constant `c`.
    #[inline(always)]
    pub fn dot_c(&self, c: &Vec6) -> T {
        self.dot(&S6::splat(c))
    }
    /// `s self`.
    #[inline(always)]
    pub fn scale(&self, s: T) -> Self {
        S6 { w: self.w.scale(s), v: self.v.scale(s) }
    }
    /// Motion cross product `self ×m m = [ω × μ; ω × m_l + v × μ]`.
    #[inline(always)]
    pub fn cross_motion(&self, m: &Self) -> Self {
        S6 { w: self.w.cross(&m.w), v: self.v.cross_add(&m.w, &self.w.cross(&m.v)) }
    }
    /// Force cross product `self ×* f = [ω × n + v × f_l; ω × f_l]`.
    #[inline(always)]
    pub fn cross_force(&self, f: &Self) -> Self {
        S6 { w: self.v.cross_add(&f.v, &self.w.cross(&f.w)), v: self.w.cross(&f.v) }
    }
    /// `acc + self ×* f`.
    #[inline(always)]
    pub fn cross_force_add(&self, f: &Self, acc: &Self) -> Self {
        S6 { w: self.v.cross_add(&f.v, &self.w.cross_add(&f.w, &acc.w)), v: self.w.cross_add(&f.v, &acc.v) }
    }
    /// Lane `k` as an nalgebra vector.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Vec6 {
        Vec6::from_fn(|i, _| self.get(i).lane(k))
    }
}

impl<T: Real> std::ops::Add for S6<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        S6 { w: self.w + b.w, v: self.v + b.v }
    }
}
impl<T: Real> std::ops::Sub for S6<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        S6 { w: self.w - b.w, v: self.v - b.v }
    }
}
impl<T: Real> std::ops::Neg for S6<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        S6 { w: -self.w, v: -self.v }
    }
}
impl<T: Real> std::ops::AddAssign for S6<T> {
    #[inline(always)]
    fn add_assign(&mut self, b: Self) {
        *self = *self + b;
    }
}
impl<T: Real> std::ops::SubAssign for S6<T> {
    #[inline(always)]
    fn sub_assign(&mut self, b: Self) {
        *self = *self - b;
    }
}

impl From<S6<f64>> for Vec6 {
    #[inline(always)]
    fn from(s: S6<f64>) -> Vec6 {
        Vec6::from(s.to_array())
    }
}
impl From<Vec6> for S6<f64> {
    #[inline(always)]
    fn from(x: Vec6) -> S6<f64> {
        S6::from_array(x.into())
    }
}
impl From<&Vec6> for S6<f64> {
    #[inline(always)]
    fn from(x: &Vec6) -> S6<f64> {
        S6::from_array((*x).into())
    }
}

/// `m x` for a constant 6×6 matrix, as a sum of its columns.
#[inline(always)]
pub fn mul6_c<T: Real>(m: &Mat6, x: &S6<T>) -> S6<T> {
    let a = m.as_slice();
    let x = x.to_array();
    let mut out = [T::zero(); 6];
    for i in 0..6 {
        out[i] = T::splat(a[i]) * x[0];
    }
    for j in 1..6 {
        for i in 0..6 {
            out[i] = fma(T::splat(a[6 * j + i]), x[j], out[i]);
        }
    }
    S6::from_array(out)
}

/// `m [0; x]` for a constant 6×6 matrix: its last three columns.
#[inline(always)]
pub fn mul6_lin_c<T: Real>(m: &Mat6, x: &V3<T>) -> S6<T> {
    let a = m.as_slice();
    let mut out = [T::zero(); 6];
    for i in 0..6 {
        out[i] = T::splat(a[18 + i]) * x.0[0];
    }
    for j in 1..3 {
        for i in 0..6 {
            out[i] = fma(T::splat(a[6 * (j + 3) + i]), x.0[j], out[i]);
        }
    }
    S6::from_array(out)
}

/// `I v = [i ω + h × v_l; m v_l - h × ω]` for a constant rigid inertia.
#[inline(always)]
pub fn mul_rigid_c<T: Real>(r: &RigidInertia, v: &S6<T>) -> S6<T> {
    // -h × ω = ω × h
    let h = V3::splat(&r.h);
    S6 { w: h.cross_add(&v.v, &mul3_c(&r.i, &v.w)), v: v.w.cross_add(&h, &v.v.scale(T::splat(r.m))) }
}

impl<T: Real> Pose<T> {
    /// A constant of the model in every lane.
    #[inline(always)]
    pub fn splat(x: &PoseF) -> Self {
        Pose { r: M3::splat(&x.r), p: V3::splat(&x.p) }
    }
    /// Motion vector parent → child: `ω' = Rᵀ ω`, `v' = Rᵀ (v + ω × p)`.
    #[inline(always)]
    pub fn motion_to_child(&self, m: &S6<T>) -> S6<T> {
        S6 { w: self.r.tr_mul(&m.w), v: self.r.tr_mul(&m.w.cross_add(&self.p, &m.v)) }
    }
    /// Force vector child → parent: `f = R f'`, `n = R n' + p × f`.
    #[inline(always)]
    pub fn force_to_parent(&self, f: &S6<T>) -> S6<T> {
        let fl = self.r.mul(&f.v);
        S6 { w: self.p.cross_add(&fl, &self.r.mul(&f.w)), v: fl }
    }
}

impl From<Pose<f64>> for PoseF {
    #[inline(always)]
    fn from(x: Pose<f64>) -> PoseF {
        PoseF { r: x.r.into(), p: x.p.into() }
    }
}
