//! Spatial (6D) algebra in Featherstone's notation, over any [`Real`] (one `f64`, or a
//! state per SIMD lane): the one algebra of every algorithm.
//!
//! Every spatial vector is `[angular; linear]`: a motion vector is `[ω; v_O]` (angular
//! velocity, velocity of the body point at the frame origin O), a force vector is `[n_O; f]`
//! (moment about O, force). Coordinates are those of the frame the vector is expressed in;
//! the algorithms use body coordinates.
//!
//! A [`Pose`] `(R, p)` places a child frame in its parent: `R` turns child coordinates into
//! parent coordinates and `p` is the child origin in parent coordinates. It is the
//! homogeneous transform `T = [R p; 0 1]` of robotics texts, and it acts on spatial vectors
//! as Featherstone's `X` (parent → child for motion) and `Xᵀ` (child → parent for force),
//! without ever forming a 6×6 matrix.
//!
//! The model's constants (a link's centre of mass, its inertia tensor, a cylinder's ends) are
//! described with nalgebra's `f64` types ([`edge`]: what a user or a file gives, and what the
//! bindings hand back); they enter the products as `f64` and are splatted across the lanes.

pub mod edge;

pub use edge::{rigid_inertia, skew, Mat3, Mat6, RigidInertia, Vec3, Vec6};

use crate::simd::{Pair, Real};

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


/// A 3-vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<T = f64>(pub [T; 3]);

/// A 3×3 matrix, by columns: `self.0[j][i]` is row `i`, column `j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct M3<T>(pub [[T; 3]; 3]);

/// A spatial vector `[angular; linear]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct S6<T = f64> {
    /// Angular part (ω, or the moment n).
    pub w: V3<T>,
    /// Linear part (v, or the force f).
    pub v: V3<T>,
}

/// A pose `x_parent = R x_child + p`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose<T = f64> {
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
    M3::splat(m).mul(x)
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
    mul6_by(|k| T::splat(a[k]), x)
}

/// `m x` for the 6×6 matrix whose entries in column-major order are `a(0), …, a(35)` (a
/// constant in every lane, or a value per lane), as a sum of its columns.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub fn mul6_by<T: Real>(a: impl Fn(usize) -> T, x: &S6<T>) -> S6<T> {
    let x = x.to_array();
    let mut out = [T::zero(); 6];
    for i in 0..6 {
        out[i] = a(i) * x[0];
    }
    for j in 1..6 {
        for i in 0..6 {
            out[i] = fma(a(6 * j + i), x[j], out[i]);
        }
    }
    S6::from_array(out)
}

/// `m [0; x]` for a constant 6×6 matrix: its last three columns.
#[inline(always)]
pub fn mul6_lin_c<T: Real>(m: &Mat6, x: &V3<T>) -> S6<T> {
    let a = m.as_slice();
    mul6_lin_by(|k| T::splat(a[k]), x)
}

/// `m [0; x]` for the matrix of [`mul6_by`].
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub fn mul6_lin_by<T: Real>(a: impl Fn(usize) -> T, x: &V3<T>) -> S6<T> {
    let mut out = [T::zero(); 6];
    for i in 0..6 {
        out[i] = a(18 + i) * x.0[0];
    }
    for j in 1..3 {
        for i in 0..6 {
            out[i] = fma(a(6 * (j + 3) + i), x.0[j], out[i]);
        }
    }
    S6::from_array(out)
}

/// `I v = [i ω + h × v_l; m v_l - h × ω]` for a constant rigid inertia.
#[inline(always)]
pub fn mul_rigid_c<T: Real>(r: &RigidInertia, v: &S6<T>) -> S6<T> {
    mul_rigid(T::splat(r.m), &V3::splat(&r.h), &M3::splat(&r.i), v)
}

/// `I v` for the rigid inertia of mass `m`, first moment `h` and rotational inertia `i`
/// about the frame origin (constants in every lane, or values per lane).
#[inline(always)]
pub fn mul_rigid<T: Real>(m: T, h: &V3<T>, i: &M3<T>, v: &S6<T>) -> S6<T> {
    // -h × ω = ω × h
    S6 { w: h.cross_add(&v.v, &i.mul(&v.w)), v: v.w.cross_add(h, &v.v.scale(m)) }
}

impl<T: Real> Pose<T> {
    /// A constant of the model in every lane.
    #[inline(always)]
    pub fn splat(x: &Pose<f64>) -> Self {
        Pose { r: M3(each3!(|j| each3!(|i| T::splat(x.r.0[j][i])))), p: V3(each3!(|i| T::splat(x.p.0[i]))) }
    }
    /// Composition `self ∘ other`: `other` is placed in `self`'s child frame.
    #[inline(always)]
    pub fn then(&self, other: &Self) -> Self {
        Pose { r: self.r.matmul(&other.r), p: self.p + self.r.mul(&other.p) }
    }
    /// A point from child to parent coordinates.
    #[inline(always)]
    pub fn apply(&self, x: &V3<T>) -> V3<T> {
        self.r.mul(x) + self.p
    }
    /// Motion vector child → parent (`X⁻¹ m`): `ω = R ω'`, `v = R v' + p × ω`.
    #[inline(always)]
    pub fn motion_to_parent(&self, m: &S6<T>) -> S6<T> {
        let w = self.r.mul(&m.w);
        S6 { w, v: self.p.cross_add(&w, &self.r.mul(&m.v)) }
    }
    /// Force vector parent → child (`X⁻ᵀ f`): `f' = Rᵀ f`, `n' = Rᵀ (n - p × f)`.
    #[inline(always)]
    pub fn force_to_child(&self, f: &S6<T>) -> S6<T> {
        S6 { w: self.r.tr_mul(&(f.w - self.p.cross(&f.v))), v: self.r.tr_mul(&f.v) }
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


/// A symmetric spatial inertia (rigid, composite or articulated) `I = [A B; Bᵀ C]` in 3×3
/// blocks, `A` and `C` symmetric: `I [ω; v] = [A ω + B v; Bᵀ ω + C v]`. 21 numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sym6<T = f64> {
    /// Rotational block.
    pub a: Sym3<T>,
    /// Coupling block.
    pub b: M3<T>,
    /// Translational block.
    pub c: Sym3<T>,
}

/// A symmetric 3×3 matrix by its lower triangle, column by column:
/// `[m₀₀, m₁₀, m₂₀, m₁₁, m₂₁, m₂₂]`.
///
/// Its products are [`M3`]'s on the mirrored matrix ([`full`](Self::full)), with the result's
/// lower triangle kept ([`lower`](Self::lower)): inlined, the compiler drops the arithmetic
/// of the three entries that are not kept, so each kept entry is the same expression as in
/// the 3×3 product, and a symmetric block costs two thirds of a general one to transform,
/// to add and to store.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sym3<T>(pub [T; 6]);

impl<T: Real> Sym3<T> {
    /// The lower triangle of `m` (taken as symmetric).
    #[inline(always)]
    pub fn lower(m: &M3<T>) -> Self {
        let m = &m.0;
        Sym3([m[0][0], m[0][1], m[0][2], m[1][1], m[1][2], m[2][2]])
    }
    /// The full matrix, its upper triangle mirrored from the lower.
    #[inline(always)]
    pub fn full(&self) -> M3<T> {
        let [m00, m10, m20, m11, m21, m22] = self.0;
        M3([[m00, m10, m20], [m10, m11, m21], [m20, m21, m22]])
    }
    /// `self x`.
    #[inline(always)]
    pub fn mul(&self, x: &V3<T>) -> V3<T> {
        self.full().mul(x)
    }
    /// Column `j`.
    #[inline(always)]
    pub fn col(&self, j: usize) -> V3<T> {
        self.full().col(j)
    }
    /// `self + n`.
    #[inline(always)]
    pub fn add(&self, n: &Self) -> Self {
        let (m, n) = (&self.0, &n.0);
        Sym3([m[0] + n[0], m[1] + n[1], m[2] + n[2], m[3] + n[3], m[4] + n[4], m[5] + n[5]])
    }
    /// `self - x xᵀ k`, with `xk = k x`.
    #[inline(always)]
    fn sub_outer(&self, xk: &V3<T>, x: &V3<T>) -> Self {
        Sym3::lower(&sub_outer3(&self.full(), xk, x))
    }
    /// `R self Rᵀ` for `R = Rz(c, s)`.
    #[inline(always)]
    pub fn conj_rz(&self, c: T, s: T) -> Self {
        Sym3::lower(&self.full().conj_rz(c, s))
    }
    /// `R self Rᵀ` for `R = Rx(c, s)`.
    #[inline(always)]
    pub fn conj_rx(&self, c: T, s: T) -> Self {
        Sym3::lower(&self.full().conj_rx(c, s))
    }
    /// [`conj_rx`](Self::conj_rx) for a quarter turn (`c = 0`, `s = ±1`).
    #[inline(always)]
    pub fn conj_rx_quarter(&self, s: T) -> Self {
        Sym3::lower(&self.full().conj_rx_quarter(s))
    }
    /// `R self Rᵀ`.
    #[inline(always)]
    fn conj(&self, r: &M3<T>, rt: &M3<T>) -> Self {
        Sym3::lower(&r.matmul(&self.full()).matmul(rt))
    }
    /// Zero.
    #[inline(always)]
    pub fn zero() -> Self {
        Sym3([T::zero(); 6])
    }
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
    /// [`conj_rx`](Self::conj_rx) for a quarter turn, `c = 0` and `s = ±1`: the rows and
    /// columns `y` and `z` swapped, four entries changing sign with `s`.
    #[inline(always)]
    pub fn conj_rx_quarter(&self, s: T) -> Self {
        // R = [1 0 0; 0 0 -s; 0 s 0]: (R M Rᵀ)_ij = M with y → -s z, z → s y
        let m = &self.0;
        M3([[m[0][0], -(s * m[0][2]), s * m[0][1]], [-(s * m[2][0]), m[2][2], -m[2][1]], [s * m[1][0], -m[1][2], m[1][1]]])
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
            a: Sym3::lower(&M3::splat(&m.fixed_view::<3, 3>(0, 0).into_owned())),
            b: M3::splat(&m.fixed_view::<3, 3>(0, 3).into_owned()),
            c: Sym3::lower(&M3::splat(&m.fixed_view::<3, 3>(3, 3).into_owned())),
        }
    }
    /// The 21 numbers in a row: `A`'s lower triangle, `B` column by column, `C`'s.
    #[inline(always)]
    pub fn to_flat(&self) -> [T; 21] {
        let (a, b, c) = (&self.a.0, &self.b.0, &self.c.0);
        [
            a[0], a[1], a[2], a[3], a[4], a[5], b[0][0], b[0][1], b[0][2], b[1][0], b[1][1], b[1][2], b[2][0], b[2][1], b[2][2],
            c[0], c[1], c[2], c[3], c[4], c[5],
        ]
    }
    /// From [`to_flat`](Self::to_flat)'s numbers.
    #[inline(always)]
    pub fn from_flat(x: &[T; 21]) -> Self {
        Sym6 {
            a: Sym3([x[0], x[1], x[2], x[3], x[4], x[5]]),
            b: M3([[x[6], x[7], x[8]], [x[9], x[10], x[11]], [x[12], x[13], x[14]]]),
            c: Sym3([x[15], x[16], x[17], x[18], x[19], x[20]]),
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
        Sym6 { a: self.a.sub_outer(&uk.w, &u.w), b: sub_outer3(&self.b, &uk.w, &u.v), c: self.c.sub_outer(&uk.v, &u.v) }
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
    /// [`conj_rx`](Self::conj_rx) for a quarter turn (`c = 0`, `s = ±1`): no arithmetic
    /// but four sign changes per block.
    #[inline(always)]
    pub fn conj_rx_quarter(&self, s: T) -> Self {
        Sym6 { a: self.a.conj_rx_quarter(s), b: self.b.conj_rx_quarter(s), c: self.c.conj_rx_quarter(s) }
    }
    /// The inertia about the parent's origin, the child's at `t e_k` (0: x, 2: z):
    /// `C_p = C`, `B_p = B + [p]× C`, `A_p = A - B[p]× + [p]×Bᵀ - [p]× C [p]×`.
    #[inline(always)]
    pub fn shift_axis<const K: usize>(&self, t: T) -> Self {
        let k = self.b.mul_axis_cross::<K>(t);
        let pc = self.c.full().axis_cross_mul::<K>(t);
        let pcp = pc.mul_axis_cross::<K>(t);
        // -B[p]× + [p]×Bᵀ = -(K + Kᵀ)
        Sym6 { a: Sym3::lower(&self.a.full().sub(&k.add(&k.transpose())).sub(&pcp)), b: self.b.add(&pc), c: self.c }
    }
    /// `Xᵀ I X` for a general pose (`x_parent = R x_child + p`).
    #[inline(always)]
    pub fn to_parent(&self, x: &Pose<T>) -> Self {
        let (r, rt) = (&x.r, x.r.transpose());
        let (a, b, c) = (self.a.conj(r, &rt).full(), r.matmul(&self.b).matmul(&rt), self.c.conj(r, &rt));
        let pc = cross_cols(&x.p, &c.full());
        let bp = b.add(&pc);
        let cross = cross_cols(&x.p, &b.transpose());
        // - [p]× C [p]× = ([p]× ([p]× C)ᵀ)ᵀ
        let ap = a.add(&cross).add(&cross.transpose()).add(&cross_cols(&x.p, &pc.transpose()).transpose());
        Sym6 { a: Sym3::lower(&ap), b: bp, c }
    }
    /// Lane `k` as a 6×6 matrix.
    pub fn lane(&self, k: usize) -> Mat6 {
        let mut m = Mat6::zeros();
        let (a, c) = (self.a.full(), self.c.full());
        for j in 0..3 {
            for i in 0..3 {
                m[(i, j)] = a.0[j][i].lane(k);
                m[(i, j + 3)] = self.b.0[j][i].lane(k);
                m[(j + 3, i)] = self.b.0[j][i].lane(k);
                m[(i + 3, j + 3)] = c.0[j][i].lane(k);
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

impl From<Mat3> for M3<f64> {
    #[inline(always)]
    fn from(m: Mat3) -> M3<f64> {
        M3(each3!(|j| each3!(|i| m[(i, j)])))
    }
}

impl Default for Pose<f64> {
    fn default() -> Self {
        Self::identity()
    }
}

/// Placements of the model (joint placements, frames, the tool), built from the model's
/// description in `f64`.
impl Pose<f64> {
    /// The identity placement.
    pub fn identity() -> Self {
        Pose { r: Mat3::identity().into(), p: V3::zero() }
    }
    /// From a rotation matrix (child → parent) and the child origin in the parent.
    pub fn new(r: &Mat3, p: &Vec3) -> Self {
        Pose { r: (*r).into(), p: (*p).into() }
    }
    /// Pure translation.
    pub fn translation(p: Vec3) -> Self {
        Pose::new(&Mat3::identity(), &p)
    }
    /// Pure rotation about x by `a` rad.
    pub fn rot_x(a: f64) -> Self {
        let (s, c) = a.sin_cos();
        Pose::rot_x_cs(c, s)
    }
    /// Pure rotation about x with cosine `c` and sine `s`.
    pub fn rot_x_cs(c: f64, s: f64) -> Self {
        Pose::new(&Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c), &Vec3::zeros())
    }
    /// Pure rotation about z by `a` rad.
    pub fn rot_z(a: f64) -> Self {
        let (s, c) = a.sin_cos();
        Pose::new(&Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0), &Vec3::zeros())
    }
    /// Rotation by `a` rad about the unit axis `u` (Rodrigues).
    pub fn rot_axis(u: &Vec3, a: f64) -> Self {
        let (s, c) = a.sin_cos();
        let k = skew(u);
        Pose::new(&(Mat3::identity() + s * k + (1.0 - c) * k * k), &Vec3::zeros())
    }
    /// The rotation, child → parent coordinates.
    pub fn rotation(&self) -> Mat3 {
        self.r.into()
    }
    /// The child origin in parent coordinates.
    pub fn origin(&self) -> Vec3 {
        self.p.into()
    }
    /// Inverse placement.
    pub fn inverse(&self) -> Self {
        let rt = self.r.transpose();
        Pose { r: rt, p: -rt.mul(&self.p) }
    }
    /// A point from child to parent coordinates.
    pub fn point(&self, x: &Vec3) -> Vec3 {
        self.apply(&(*x).into()).into()
    }
    /// A direction (or a tensor's axes) from child to parent coordinates.
    pub fn rotate(&self, x: &Vec3) -> Vec3 {
        self.r.mul(&(*x).into()).into()
    }
    /// Whether the rotation is exactly the identity.
    pub fn is_translation(&self) -> bool {
        self.rotation() == Mat3::identity()
    }
    /// Homogeneous 4×4 matrix `[R p; 0 1]`, row by row.
    pub fn to_matrix(&self) -> [[f64; 4]; 4] {
        let (r, p) = (&self.r, &self.p.0);
        std::array::from_fn(|i| if i < 3 { [r.at(i, 0), r.at(i, 1), r.at(i, 2), p[i]] } else { [0.0, 0.0, 0.0, 1.0] })
    }
    /// Every number of the placement (to check that they are finite).
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.r.0.iter().flatten().chain(self.p.0.iter()).copied()
    }
}

impl<T: Real> Sym6<T> {
    /// A constant of the model in every lane.
    #[inline(always)]
    pub fn splat_c(m: &Sym6<f64>) -> Self {
        let s3 = |m: &Sym3<f64>| {
            let m = &m.0;
            Sym3([T::splat(m[0]), T::splat(m[1]), T::splat(m[2]), T::splat(m[3]), T::splat(m[4]), T::splat(m[5])])
        };
        Sym6 { a: s3(&m.a), b: M3(each3!(|j| each3!(|i| T::splat(m.b.0[j][i])))), c: s3(&m.c) }
    }
    /// Zero.
    #[inline(always)]
    pub fn zero() -> Self {
        Sym6 { a: Sym3::zero(), b: M3([[T::zero(); 3]; 3]), c: Sym3::zero() }
    }
}

impl Sym6<f64> {
    /// From a symmetric 6×6 matrix.
    pub fn from_mat6(m: &Mat6) -> Self {
        Sym6::splat(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose() -> Pose<f64> {
        Pose::rot_axis(&Vec3::new(1.0, 2.0, -0.5).normalize(), 0.7).then(&Pose::translation(Vec3::new(0.3, -0.2, 0.9)))
    }

    fn s6(x: [f64; 6]) -> S6<f64> {
        S6::from_array(x)
    }

    /// Featherstone's 6×6 motion transform `X` (parent → child) of a pose.
    fn motion_matrix(x: &Pose<f64>) -> Mat6 {
        let rt = x.rotation().transpose();
        let mut m = Mat6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&rt);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-rt * skew(&x.origin())));
        m
    }

    #[test]
    fn transforms_match_their_matrices() {
        let x = pose();
        let xm = motion_matrix(&x);
        let m = s6([0.1, -0.4, 0.2, 1.0, 0.5, -0.3]);
        let mv: Vec6 = m.into();
        assert!((Vec6::from(x.motion_to_child(&m)) - xm * mv).norm() < 1e-14);
        assert!((Vec6::from(x.motion_to_parent(&x.motion_to_child(&m))) - mv).norm() < 1e-14);
        let f = s6([0.3, 0.1, -0.7, 2.0, -1.0, 0.4]);
        let fv: Vec6 = f.into();
        assert!((Vec6::from(x.force_to_parent(&f)) - xm.transpose() * fv).norm() < 1e-14);
        assert!((Vec6::from(x.force_to_child(&x.force_to_parent(&f))) - fv).norm() < 1e-14);
        let back = x.then(&x.inverse());
        assert!((back.rotation() - Mat3::identity()).norm() < 1e-15 && back.origin().norm() < 1e-15);
    }

    #[test]
    fn inertia_transform_is_x_transpose_i_x() {
        let x = pose();
        let m = Mat6::from_fn(|r, c| ((r * 7 + c * 3) % 11) as f64 * 0.1 - 0.4);
        let i = m * m.transpose();
        let xm = motion_matrix(&x);
        let want = xm.transpose() * i * xm;
        let got = Sym6::<f64>::splat(&i).to_parent(&x).lane(0);
        assert!((got - want).norm() < 1e-13 * want.norm());
    }

    #[test]
    fn symmetric_blocks_give_the_matrix_products() {
        // the 21-number inertia (its symmetric blocks by their lower triangles) against the
        // 6×6 matrix it stands for
        let m = Mat6::from_fn(|r, c| ((r * 5 + c * 4) % 13) as f64 * 0.1 - 0.6);
        let i = m * m.transpose();
        let sym = Sym6::<f64>::splat(&i);
        assert_eq!(sym.lane(0), i);
        let u = s6([0.3, -1.2, 0.7, 0.05, 2.0, -0.4]);
        let close = |a: &Mat6, b: &Mat6| (a - b).norm() < 1e-14 * b.norm();
        assert!((Vec6::from(sym.mul(&u)) - i * Vec6::from(u)).norm() < 1e-14 * i.norm());
        for k in 0..6 {
            assert_eq!(Vec6::from(sym.col(k)), i.column(k).into_owned());
        }
        let uv = Vec6::from(u);
        assert!(close(&sym.sub_outer(&u, 0.25).lane(0), &(i - 0.25 * uv * uv.transpose())));
        assert!(close(&sym.add(&sym).lane(0), &(2.0 * i)));
        // R I Rᵀ for R = diag(Rz, Rz), diag(Rx, Rx), and a quarter turn about x both ways
        let turn = |r: Mat3| {
            let mut m = Mat6::zeros();
            m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
            m.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
            m
        };
        let (c, s) = (0.6f64, 0.8f64);
        let rz = turn(Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0));
        let rx = |c: f64, s: f64| turn(Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c));
        assert!(close(&sym.conj_rz(c, s).lane(0), &(rz * i * rz.transpose())));
        assert!(close(&sym.conj_rx(c, s).lane(0), &(rx(c, s) * i * rx(c, s).transpose())));
        for s in [1.0, -1.0] {
            assert_eq!(sym.conj_rx_quarter(s), sym.conj_rx(0.0, s));
            assert!(close(&sym.conj_rx_quarter(s).lane(0), &(rx(0.0, s) * i * rx(0.0, s).transpose())));
        }
    }

    #[test]
    fn power_is_invariant() {
        let x = pose();
        let m = s6([0.1, -0.4, 0.2, 1.0, 0.5, -0.3]);
        let f = s6([0.3, 0.1, -0.7, 2.0, -1.0, 0.4]);
        assert!((x.motion_to_child(&m).dot(&f) - m.dot(&x.force_to_parent(&f))).abs() < 1e-14);
    }

    #[test]
    fn cross_products_are_dual() {
        // (v ×m m) · f = -m · (v ×* f)
        let v = s6([0.2, 0.5, -0.1, 0.3, -0.8, 0.6]);
        let m = s6([0.1, -0.4, 0.2, 1.0, 0.5, -0.3]);
        let f = s6([0.3, 0.1, -0.7, 2.0, -1.0, 0.4]);
        assert!((v.cross_motion(&m).dot(&f) + m.dot(&v.cross_force(&f))).abs() < 1e-14);
        assert!(v.dot(&v.cross_force(&f)).abs() < 1e-14);
    }

    #[test]
    fn products_with_constants_are_the_matrix_products() {
        let m = Mat6::from_fn(|r, c| (r * 6 + c) as f64 * 0.1 - 1.0);
        let v = s6([0.2, 0.5, -0.1, 0.3, -0.8, 0.6]);
        let vv: Vec6 = v.into();
        assert!((Vec6::from(mul6_c(&m, &v)) - m * vv).norm() < 1e-14);
        let x = V3::new(0.4, -0.2, 0.9);
        assert!((Vec6::from(mul6_lin_c(&m, &x)) - m * Vec6::new(0.0, 0.0, 0.0, 0.4, -0.2, 0.9)).norm() < 1e-14);
        let c = Vec3::new(0.1, -0.2, 0.3);
        let ic = Mat3::new(0.02, 0.001, 0.0, 0.001, 0.03, -0.002, 0.0, -0.002, 0.04);
        let full = rigid_inertia(2.0, &c, &ic);
        assert!((Vec6::from(mul_rigid_c(&RigidInertia::new(2.0, &c, &ic), &v)) - full * vv).norm() < 1e-15);
        assert!((Vec6::from(Sym6::<f64>::splat(&full).mul(&v)) - full * vv).norm() < 1e-15);
    }

    #[test]
    fn rigid_inertia_kinetic_energy() {
        // ½ vᵀ I v equals ½ m |v_c|² + ½ ωᵀ Ic ω with v_c the velocity of the centre of mass.
        let c = Vec3::new(0.1, -0.2, 0.3);
        let ic = Mat3::new(0.02, 0.001, 0.0, 0.001, 0.03, -0.002, 0.0, -0.002, 0.04);
        let i = rigid_inertia(2.0, &c, &ic);
        let v = Vec6::new(0.2, 0.5, -0.1, 0.3, -0.8, 0.6);
        let (w, l) = (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
        let vc = l + w.cross(&c);
        let t = 0.5 * 2.0 * vc.norm_squared() + 0.5 * w.dot(&(ic * w));
        assert!((0.5 * v.dot(&(i * v)) - t).abs() < 1e-14);
    }
}
