//! Spatial algebra over any [`Real`]: the recursions' working types.
//!
//! The same conventions as [`crate::spatial`] (which holds the model's constants as
//! `f64` nalgebra types): spatial vectors `[angular; linear]`, a pose `(R, p)` places a child
//! frame in its parent. Constants of the model enter the products as `f64` and are splatted
//! across the lanes.

use super::{Pair, Real};

/// `[e(0), e(1), e(2)]` with `$j` the index: an array built in place (`[0, 1, 2].map(f)` is
/// a call that is not always inlined, and one left out of line loses the caller's target
/// features).
macro_rules! each3 {
    (|$j:ident| $e:expr) => {
        [
            {
                let $j = 0usize;
                $e
            },
            {
                let $j = 1usize;
                $e
            },
            {
                let $j = 2usize;
                $e
            },
        ]
    };
}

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

/// A symmetric spatial inertia (rigid, composite or articulated) `I = [A B; Bᵀ C]` in 3×3
/// blocks, `A` and `C` symmetric: `I [ω; v] = [A ω + B v; Bᵀ ω + C v]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sym6<T> {
    /// Rotational block.
    pub a: M3<T>,
    /// Coupling block.
    pub b: M3<T>,
    /// Translational block.
    pub c: M3<T>,
}

impl<T: Real> M3<T> {
    /// Entry at row `i`, column `j`.
    #[inline(always)]
    pub fn at(&self, i: usize, j: usize) -> T {
        self.0[j][i]
    }
    /// The transpose.
    #[inline(always)]
    pub fn transpose(&self) -> Self {
        let m = &self.0;
        M3([[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]])
    }
    /// `self + n`.
    #[inline(always)]
    pub fn add(&self, n: &Self) -> Self {
        M3(each3!(|j| (V3(self.0[j]) + V3(n.0[j])).0))
    }
    /// `self - n`.
    #[inline(always)]
    pub fn sub(&self, n: &Self) -> Self {
        M3(each3!(|j| (V3(self.0[j]) - V3(n.0[j])).0))
    }
    /// `self · n`.
    #[inline(always)]
    pub fn matmul(&self, n: &Self) -> Self {
        M3::from_columns(self.mul(&n.col(0)), self.mul(&n.col(1)), self.mul(&n.col(2)))
    }
    /// `R self Rᵀ` for `R = Rz` with cosine `c` and sine `s`.
    #[inline(always)]
    pub fn conj_rz(&self, c: T, s: T) -> Self {
        // rows: r0' = c r0 - s r1, r1' = s r0 + c r1 ; then the same on the columns
        let m = &self.0;
        let l: [[T; 3]; 3] = each3!(|j| [fma(c, m[j][0], -(s * m[j][1])), fma(s, m[j][0], c * m[j][1]), m[j][2]]);
        M3([
            [fma(c, l[0][0], -(s * l[1][0])), fma(c, l[0][1], -(s * l[1][1])), fma(c, l[0][2], -(s * l[1][2]))],
            [fma(s, l[0][0], c * l[1][0]), fma(s, l[0][1], c * l[1][1]), fma(s, l[0][2], c * l[1][2])],
            l[2],
        ])
    }
    /// `R self Rᵀ` for `R = Rx` with cosine `c` and sine `s`.
    #[inline(always)]
    pub fn conj_rx(&self, c: T, s: T) -> Self {
        let m = &self.0;
        let l: [[T; 3]; 3] = each3!(|j| [m[j][0], fma(c, m[j][1], -(s * m[j][2])), fma(s, m[j][1], c * m[j][2])]);
        M3([
            l[0],
            [fma(c, l[1][0], -(s * l[2][0])), fma(c, l[1][1], -(s * l[2][1])), fma(c, l[1][2], -(s * l[2][2]))],
            [fma(s, l[1][0], c * l[2][0]), fma(s, l[1][1], c * l[2][1]), fma(s, l[1][2], c * l[2][2])],
        ])
    }
    /// `[t e_k]× self` for the axis `k` (0: x, 2: z).
    #[inline(always)]
    fn axis_cross_mul<const K: usize>(&self, t: T) -> Self {
        let m = &self.0;
        let z = T::zero();
        // [t e_x]× rows (0, -t r2, t r1) ; [t e_z]× rows (-t r1, t r0, 0)
        M3(each3!(|j| match K {
            0 => [z, -(t * m[j][2]), t * m[j][1]],
            _ => [-(t * m[j][1]), t * m[j][0], z],
        }))
    }
    /// `self [t e_k]×`.
    #[inline(always)]
    fn mul_axis_cross<const K: usize>(&self, t: T) -> Self {
        let m = &self.0;
        let z = [T::zero(); 3];
        // [t e_x]× columns (0, t e_z, -t e_y) ; [t e_z]× columns (t e_y, -t e_x, 0)
        match K {
            0 => M3([z, V3(m[2]).scale(t).0, V3(m[1]).scale(-t).0]),
            _ => M3([V3(m[1]).scale(t).0, V3(m[0]).scale(-t).0, z]),
        }
    }
}

/// `m - x yᵀ` (column `j`: `m_j - y_j x`).
#[inline(always)]
fn sub_outer3<T: Real>(m: &M3<T>, x: &V3<T>, y: &V3<T>) -> M3<T> {
    M3(each3!(|j| x.scale_add(-y.0[j], &V3(m.0[j])).0))
}

/// `[p]× m`, column by column.
#[inline(always)]
fn cross_cols<T: Real>(p: &V3<T>, m: &M3<T>) -> M3<T> {
    M3(each3!(|j| p.cross(&m.col(j)).0))
}

impl<T: Real> Sym6<T> {
    /// A constant of the model in every lane.
    #[inline(always)]
    pub fn splat(m: &Mat6) -> Self {
        Sym6 {
            a: M3::splat(&m.fixed_view::<3, 3>(0, 0).into_owned()),
            b: M3::splat(&m.fixed_view::<3, 3>(0, 3).into_owned()),
            c: M3::splat(&m.fixed_view::<3, 3>(3, 3).into_owned()),
        }
    }
    /// `I x`.
    #[inline(always)]
    pub fn mul(&self, x: &S6<T>) -> S6<T> {
        let bt = self.b.transpose();
        S6 { w: self.a.mul(&x.w) + self.b.mul(&x.v), v: bt.mul(&x.w) + self.c.mul(&x.v) }
    }
    /// Column `k` of the 6×6 matrix.
    #[inline(always)]
    pub fn col(&self, k: usize) -> S6<T> {
        if k < 3 {
            // [A e_k; Bᵀ e_k]
            S6 { w: self.a.col(k), v: V3([self.b.at(k, 0), self.b.at(k, 1), self.b.at(k, 2)]) }
        } else {
            S6 { w: self.b.col(k - 3), v: self.c.col(k - 3) }
        }
    }
    /// `self + o`.
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        Sym6 { a: self.a.add(&o.a), b: self.b.add(&o.b), c: self.c.add(&o.c) }
    }
    /// `self - u uᵀ k`.
    #[inline(always)]
    pub fn sub_outer(&self, u: &S6<T>, k: T) -> Self {
        let uk = u.scale(k);
        Sym6 { a: sub_outer3(&self.a, &uk.w, &u.w), b: sub_outer3(&self.b, &uk.w, &u.v), c: sub_outer3(&self.c, &uk.v, &u.v) }
    }
    /// `R I Rᵀ` blockwise for `R = Rz(c, s)`: the inertia seen in the axes before the rotation.
    #[inline(always)]
    pub fn conj_rz(&self, c: T, s: T) -> Self {
        Sym6 { a: self.a.conj_rz(c, s), b: self.b.conj_rz(c, s), c: self.c.conj_rz(c, s) }
    }
    /// The same for `R = Rx(c, s)`.
    #[inline(always)]
    pub fn conj_rx(&self, c: T, s: T) -> Self {
        Sym6 { a: self.a.conj_rx(c, s), b: self.b.conj_rx(c, s), c: self.c.conj_rx(c, s) }
    }
    /// The inertia about the parent's origin, the child's at `t e_k` (0: x, 2: z):
    /// `C_p = C`, `B_p = B + [p]× C`, `A_p = A - B[p]× + [p]×Bᵀ - [p]× C [p]×`.
    #[inline(always)]
    pub fn shift_axis<const K: usize>(&self, t: T) -> Self {
        let k = self.b.mul_axis_cross::<K>(t);
        let pc = self.c.axis_cross_mul::<K>(t);
        let pcp = pc.mul_axis_cross::<K>(t);
        // -B[p]× + [p]×Bᵀ = -(K + Kᵀ)
        Sym6 { a: self.a.sub(&k.add(&k.transpose())).sub(&pcp), b: self.b.add(&pc), c: self.c }
    }
    /// `Xᵀ I X` for a general pose (`x_parent = R x_child + p`).
    #[inline(always)]
    pub fn to_parent(&self, x: &Pose<T>) -> Self {
        let (r, rt) = (&x.r, x.r.transpose());
        let (a, b, c) = (r.matmul(&self.a).matmul(&rt), r.matmul(&self.b).matmul(&rt), r.matmul(&self.c).matmul(&rt));
        let pc = cross_cols(&x.p, &c);
        let bp = b.add(&pc);
        let cross = cross_cols(&x.p, &b.transpose());
        // - [p]× C [p]× = ([p]× ([p]× C)ᵀ)ᵀ
        let ap = a.add(&cross).add(&cross.transpose()).add(&cross_cols(&x.p, &pc.transpose()).transpose());
        Sym6 { a: ap, b: bp, c }
    }
    /// Lane `k` as a 6×6 matrix.
    pub fn lane(&self, k: usize) -> Mat6 {
        let mut m = Mat6::zeros();
        for j in 0..3 {
            for i in 0..3 {
                m[(i, j)] = self.a.0[j][i].lane(k);
                m[(i, j + 3)] = self.b.0[j][i].lane(k);
                m[(j + 3, i)] = self.b.0[j][i].lane(k);
                m[(i + 3, j + 3)] = self.c.0[j][i].lane(k);
            }
        }
        m
    }
}

impl<T: Real> V3<T> {
    /// Two vectors side by side.
    #[inline(always)]
    pub fn pair(a: &V3<T>, b: &V3<T>) -> V3<Pair<T>> {
        V3([Pair(a.0[0], b.0[0]), Pair(a.0[1], b.0[1]), Pair(a.0[2], b.0[2])])
    }
}

impl<T: Real> S6<T> {
    /// Two spatial vectors side by side.
    #[inline(always)]
    pub fn pair(a: &S6<T>, b: &S6<T>) -> S6<Pair<T>> {
        S6 { w: V3::pair(&a.w, &b.w), v: V3::pair(&a.v, &b.v) }
    }
}

impl<T: Real> S6<Pair<T>> {
    /// The two halves.
    #[inline(always)]
    pub fn unpair(&self) -> (S6<T>, S6<T>) {
        let (w, v) = (&self.w.0, &self.v.0);
        (
            S6 { w: V3([w[0].0, w[1].0, w[2].0]), v: V3([v[0].0, v[1].0, v[2].0]) },
            S6 { w: V3([w[0].1, w[1].1, w[2].1]), v: V3([v[0].1, v[1].1, v[2].1]) },
        )
    }
}
