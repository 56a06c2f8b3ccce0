//! Joints: how a body is placed in its parent and how it moves there. The joint knows its
//! own algebra — its placement as elementary steps, its motion subspace `S`, the products
//! `S x`, `Sᵀ f`, `v ×m S q̇` and `I S` — so that the algorithms never look inside it.

use crate::simd::{math, Real};
use crate::spatial::{fma, skew, Pose, Sym6, Vec3, Vec6, M3, S6, V3};

/// Joint type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis by `q` rad, within position limits where they are given.
    Revolute,
    /// Rotation about the joint axis by `q` rad, without position limits (a wrist that turns
    /// endlessly): the same dynamics as [`Revolute`](Self::Revolute).
    Continuous,
    /// Translation along the joint axis by `q` m.
    Prismatic,
    /// No motion: the link is welded to its parent. A model merges it into its parent when it
    /// is built (`Model::tree`), keeping its frame by name; no algorithm sees one.
    Fixed,
}

impl JointKind {
    /// Number of position coordinates (`nq`). A 6-degree-of-freedom joint (a floating base,
    /// with a unit quaternion) will have `nq = 7`, `nv = 6`.
    pub fn nq(self) -> usize {
        match self {
            JointKind::Fixed => 0,
            _ => 1,
        }
    }
    /// Number of velocity coordinates (`nv`).
    pub fn nv(self) -> usize {
        self.nq()
    }
    /// Whether the joint turns (revolute or continuous).
    pub fn turns(self) -> bool {
        matches!(self, JointKind::Revolute | JointKind::Continuous)
    }
    /// The name the model file uses.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }
}

/// A joint: the placement of body `i` in its parent as `pre · J(q + offset) · post`, where
/// `J` turns about (or slides along) the unit `axis` of the frame after `pre`.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// Revolute, continuous, prismatic or fixed.
    pub kind: JointKind,
    /// Fixed placement before the joint's motion.
    pub pre: Pose,
    /// Unit joint axis, in the frame after `pre`.
    pub axis: Vec3,
    /// Joint offset added to `q` (D-H `theta` of a revolute, `d` of a prismatic joint).
    pub offset: f64,
    /// Fixed placement after the joint's motion, ending in the body frame.
    pub post: Pose,
    /// Motion subspace `S`, body coordinates (constant): the body's spatial velocity per unit `q̇`.
    pub s: Vec6,
    /// `axis` is exactly `z` (every D-H row): `placement` turns two columns of `pre` instead
    /// of composing a Rodrigues rotation.
    axis_is_z: bool,
    /// `post` is a pure translation (modified D-H rows, general placements).
    post_is_translation: bool,
    /// `post` is the identity (a URDF joint's: its child frame is the joint's).
    post_is_identity: bool,
    /// The shape of `s`, for the products the recursions take with it.
    subspace: Subspace,
    /// A revolute D-H row as elementary steps, `pre · Rz(q + offset) · post`: the recursions
    /// apply them one by one, a few multiplications each, instead of a general placement.
    steps: Option<Steps>,
}

/// The elementary factors of a revolute D-H row, in a fixed order (no loop per factor in the
/// recursions; a factor that is the identity costs a few multiplications, except in the
/// inertia's transform, where a zero offset, a zero twist and a quarter turn skip their
/// arithmetic: that is most of the transform on a typical table). `(c, s)` are the cosine
/// and sine of the twist `α`, exact for multiples of a quarter turn ([`twist`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Steps {
    /// Modified (Craig): `Rx(α) Tx(a) · Rz(q + θ) · Tz(d)`.
    Mdh { c: f64, s: f64, a: f64, d: f64 },
    /// Standard: `Rz(q + θ) · Tz(d) Tx(a) Rx(α)`.
    Dh { c: f64, s: f64, a: f64, d: f64 },
}

/// Motion vector through `Rx(α)` (parent → child).
#[inline(always)]
fn rx_to_child<T: Real>(c: f64, s: f64, m: &S6<T>) -> S6<T> {
    let (c, s) = (T::splat(c), T::splat(s));
    S6::new(rot_x_tr(c, s, &m.w), rot_x_tr(c, s, &m.v))
}

/// The cosine and sine of a D-H twist `α`, a multiple of a quarter turn made exact: the
/// rounding of `π/2` leaves `cos(π/2) = 6e-17`, and [`Joint::inertia_to_parent_t`] takes a
/// cheaper path for `c = 0` or `s = 0`, and none for `α = 0`.
fn twist(alpha: f64) -> (f64, f64) {
    let (s, c) = alpha.sin_cos();
    let tiny = 8.0 * f64::EPSILON;
    if c.abs() <= tiny {
        (0.0, s.signum())
    } else if s.abs() <= tiny {
        (c.signum(), 0.0)
    } else {
        (c, s)
    }
}

/// A spatial inertia seen through `Rx(α)`, `R I Rᵀ` (child → parent): nothing for `α = 0`,
/// sign changes for a quarter turn, the general conjugation otherwise. (The two special cases
/// give the general formula's numbers: with `s = 0`, `c = 1` it returns `I`; with `c = 0` its
/// products by `c` are zeros.)
#[inline(always)]
fn tilt_to_parent<T: Real>(c: f64, s: f64, i: &Sym6<T>) -> Sym6<T> {
    if s == 0.0 && c == 1.0 {
        *i
    } else if c == 0.0 {
        i.conj_rx_quarter(T::splat(s))
    } else {
        i.conj_rx(T::splat(c), T::splat(s))
    }
}

/// A spatial inertia about the parent's origin, the child's at `t e_k` (`K`: 0 for x, 2 for
/// z): nothing to do for `t = 0`.
#[inline(always)]
fn shift_to_parent<T: Real, const K: usize>(t: f64, i: &Sym6<T>) -> Sym6<T> {
    if t == 0.0 {
        *i
    } else {
        i.shift_axis::<K>(T::splat(t))
    }
}

/// Motion vector through `Tx(a)`: `v + ω × (a, 0, 0)`.
#[inline(always)]
fn tx_to_child<T: Real>(a: f64, m: &S6<T>) -> S6<T> {
    let (a, w, v) = (T::splat(a), &m.w.0, &m.v.0);
    S6::new(m.w, V3::new(v[0], fma(a, w[2], v[1]), fma(-a, w[1], v[2])))
}

/// Motion vector through `Tz(d)`: `v + ω × (0, 0, d)`.
#[inline(always)]
fn tz_to_child<T: Real>(d: f64, m: &S6<T>) -> S6<T> {
    let (d, w, v) = (T::splat(d), &m.w.0, &m.v.0);
    S6::new(m.w, V3::new(fma(d, w[1], v[0]), fma(-d, w[0], v[1]), v[2]))
}

/// Force vector back through `Rx(α)` (child → parent).
#[inline(always)]
fn rx_to_parent<T: Real>(c: f64, s: f64, f: &S6<T>) -> S6<T> {
    let (c, s) = (T::splat(c), T::splat(s));
    S6::new(rot_x(c, s, &f.w), rot_x(c, s, &f.v))
}

/// Force vector back through `Tx(a)`: `n + (a, 0, 0) × f`.
#[inline(always)]
fn tx_to_parent<T: Real>(a: f64, f: &S6<T>) -> S6<T> {
    let (a, n, l) = (T::splat(a), &f.w.0, &f.v.0);
    S6::new(V3::new(n[0], fma(-a, l[2], n[1]), fma(a, l[1], n[2])), f.v)
}

/// Force vector back through `Tz(d)`: `n + (0, 0, d) × f`.
#[inline(always)]
fn tz_to_parent<T: Real>(d: f64, f: &S6<T>) -> S6<T> {
    let (d, n, l) = (T::splat(d), &f.w.0, &f.v.0);
    S6::new(V3::new(fma(-d, l[1], n[0]), fma(d, l[0], n[1]), n[2]), f.v)
}

/// `Rx x` for `Rx` the rotation with cosine `c` and sine `s`.
#[inline(always)]
fn rot_x<T: Real>(c: T, s: T, x: &V3<T>) -> V3<T> {
    let x = &x.0;
    V3::new(x[0], fma(c, x[1], -(s * x[2])), fma(s, x[1], c * x[2]))
}

/// `Rxᵀ x`.
#[inline(always)]
fn rot_x_tr<T: Real>(c: T, s: T, x: &V3<T>) -> V3<T> {
    let x = &x.0;
    V3::new(x[0], fma(c, x[1], s * x[2]), fma(c, x[2], -(s * x[1])))
}

/// `Rz x`.
#[inline(always)]
fn rot_z<T: Real>(c: T, s: T, x: &V3<T>) -> V3<T> {
    let x = &x.0;
    V3::new(fma(c, x[0], -(s * x[1])), fma(s, x[0], c * x[1]), x[2])
}

/// `Rzᵀ x`.
#[inline(always)]
fn rot_z_tr<T: Real>(c: T, s: T, x: &V3<T>) -> V3<T> {
    let x = &x.0;
    V3::new(fma(c, x[0], s * x[1]), fma(c, x[1], -(s * x[0])), x[2])
}

/// A joint's placement at `q`, as the recursions carry it from the forward to the backward
/// pass: the cosine and sine of a revolute D-H row's angle (its steps do the rest), or the
/// placement itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Xf<T> {
    /// `Rz(q + offset)` between the joint's steps, as `(cos, sin)`.
    Rz(T, T),
    /// Any other joint.
    Pose(Pose<T>),
}

/// `X(x)ᵀ I X(x)` of a constant symmetric `I` through a turning joint, as the trigonometric
/// polynomial it is in the joint's angle `x = q + offset`: `X`'s entries are affine in
/// `(cos x, sin x)`, each entry of the product a quadratic form in them, and so
///
/// ```text
/// Xᵀ I X = K₀ + K_c cos x + K_s sin x + K_2c cos 2x + K_2s sin 2x
/// ```
///
/// with constant `K` ([`Joint::inertia_poly`]; [`Sym6::to_flat`]'s order). Four fused
/// products an entry, none waiting on another, where the transform takes a chain of them.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct InertiaPoly(pub(crate) [[f64; 21]; 5]);

impl InertiaPoly {
    /// The polynomial's basis at the angle of cosine `c` and sine `s`: `(c, s, cos 2x, sin 2x)`.
    #[inline(always)]
    pub(crate) fn basis<T: Real>(c: T, s: T) -> [T; 4] {
        [c, s, fma(c, c, -(s * s)), (c + c) * s]
    }
    /// Entry `j` (flat) at the angle of [`basis`](Self::basis) `b`.
    #[inline(always)]
    pub(crate) fn entry<T: Real>(&self, j: usize, b: &[T; 4]) -> T {
        let [k0, kc, ks, k2c, k2s] = &self.0;
        let k = |x: &[f64; 21]| T::splat(x[j]);
        fma(b[3], k(k2s), fma(b[2], k(k2c), fma(b[1], k(ks), fma(b[0], k(kc), k(k0)))))
    }
}

/// Special forms of a joint's motion subspace: most joints turn about, or slide along, the
/// body's own `z` axis, and products with `S` then cost a few multiplications.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Subspace {
    /// `S = [e_z; 0]`.
    RevoluteZ,
    /// `S = [0; e_z]`.
    PrismaticZ,
    /// Any other `S`.
    General,
}

impl Joint {
    /// A joint from a general placement: `pre`, then motion about/along `axis`.
    pub fn general(name: &str, kind: JointKind, pre: Pose, axis: Vec3, offset: f64, post: Pose) -> Self {
        let axis = axis.normalize();
        // S is the joint-frame motion [u; 0] (revolute) or [0; u] (prismatic), seen in the
        // body frame at the end of `post`
        // (a fixed joint has no motion: S = 0)
        let u = V3::from(axis);
        let sj = match kind {
            JointKind::Revolute | JointKind::Continuous => S6::new(u, V3::zero()),
            JointKind::Prismatic => S6::new(V3::zero(), u),
            JointKind::Fixed => S6::zero(),
        };
        let s: Vec6 = post.motion_to_child(&sj).into();
        let axis_is_z = axis == Vec3::z();
        let post_is_translation = post.is_translation();
        let post_is_identity = post == Pose::identity();
        let subspace = if s == Vec6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0) {
            Subspace::RevoluteZ
        } else if s == Vec6::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0) {
            Subspace::PrismaticZ
        } else {
            Subspace::General
        };
        Joint { name: name.into(), kind, pre, axis, offset, post, s, axis_is_z, post_is_translation, post_is_identity, subspace, steps: None }
    }

    /// Modified D-H row (Craig): `T(i-1,i) = Rx(α) Tx(a) Rz(θ + q) Tz(d)` for a revolute
    /// joint, `Rx(α) Tx(a) Rz(θ) Tz(d + q)` for a prismatic one.
    /// A fixed row is the revolute one at `q = 0`.
    pub fn mdh(name: &str, kind: JointKind, a: f64, alpha: f64, d: f64, theta: f64) -> Self {
        let (c, s) = twist(alpha);
        let base = Pose::rot_x_cs(c, s).then(&Pose::translation(Vec3::new(a, 0.0, 0.0)));
        match kind {
            JointKind::Fixed => Self::fixed(name, Self::mdh(name, JointKind::Revolute, a, alpha, d, theta).placement(0.0)),
            JointKind::Revolute | JointKind::Continuous => Self::general(
                name,
                kind,
                base,
                Vec3::z(),
                theta,
                Pose::translation(Vec3::new(0.0, 0.0, d)),
            )
            .with_steps(Steps::Mdh { c, s, a, d }),
            JointKind::Prismatic => {
                Self::general(name, kind, base.then(&Pose::rot_z(theta)), Vec3::z(), d, Pose::identity())
            }
        }
    }

    /// Standard D-H row: `T(i-1,i) = Rz(θ + q) Tz(d) Tx(a) Rx(α)` for a revolute joint,
    /// `Rz(θ) Tz(d + q) Tx(a) Rx(α)` for a prismatic one.
    /// A fixed row is the revolute one at `q = 0`.
    pub fn dh(name: &str, kind: JointKind, a: f64, alpha: f64, d: f64, theta: f64) -> Self {
        let (c, s) = twist(alpha);
        let tail = Pose::translation(Vec3::new(a, 0.0, 0.0)).then(&Pose::rot_x_cs(c, s));
        match kind {
            JointKind::Fixed => Self::fixed(name, Self::dh(name, JointKind::Revolute, a, alpha, d, theta).placement(0.0)),
            JointKind::Revolute | JointKind::Continuous => Self::general(
                name,
                kind,
                Pose::identity(),
                Vec3::z(),
                theta,
                Pose::translation(Vec3::new(0.0, 0.0, d)).then(&tail),
            )
            .with_steps(Steps::Dh { c, s, a, d }),
            JointKind::Prismatic => Self::general(name, kind, Pose::rot_z(theta), Vec3::z(), d, tail),
        }
    }

    /// A fixed joint: the link welded to its parent at `placement`.
    pub fn fixed(name: &str, placement: Pose) -> Self {
        Self::general(name, JointKind::Fixed, placement, Vec3::z(), 0.0, Pose::identity())
    }

    /// The same joint with a fixed placement `t` before it: the joint of a link whose parent
    /// was merged into its own parent at `t` (a fixed joint). The D-H steps are kept only
    /// where `t` is the identity.
    pub fn placed_after(&self, t: &Pose) -> Joint {
        if *t == Pose::identity() {
            return self.clone();
        }
        let mut j = Self::general(&self.name, self.kind, t.then(&self.pre), self.axis, self.offset, self.post);
        j.steps = None;
        j
    }

    /// `S x`: the body's spatial velocity (or acceleration) from a joint rate (acceleration) `x`.
    #[inline]
    pub fn motion(&self, x: f64) -> Vec6 {
        self.motion_t(x).into()
    }

    /// `v ×m (S q̇)`: the velocity-product acceleration of the joint's own motion.
    #[inline]
    pub fn cross_motion(&self, v: &Vec6, qd: f64) -> Vec6 {
        self.cross_motion_t(&S6::from(v), qd).into()
    }

    /// `Sᵀ f`: the joint torque (force) that a body force `f` needs.
    #[inline]
    pub fn project(&self, f: &Vec6) -> f64 {
        self.project_t(&S6::from(f))
    }

    /// Placement of the body frame in its parent at joint position `q`:
    /// `pre · J(q + offset) · post`.
    #[inline]
    pub fn placement(&self, q: f64) -> Pose {
        self.placement_t(q)
    }

    /// Attach the elementary steps of a revolute D-H row; they compose to `pre` and `post`.
    fn with_steps(mut self, steps: Steps) -> Self {
        debug_assert!(self.kind.turns() && self.axis_is_z);
        self.steps = Some(steps);
        self
    }

    /// The joint's placement at `q`, for [`to_child_t`](Self::to_child_t) and the like.
    #[inline(always)]
    pub(crate) fn xf_t<T: Real>(&self, q: T) -> Xf<T> {
        let (s, c) = self.trig_t(q);
        self.xf_trig_t(q, s, c)
    }

    /// The sine and cosine of a turning joint's angle `q + offset` (`(0, 1)` for any other).
    #[inline(always)]
    fn trig_t<T: Real>(&self, q: T) -> (T, T) {
        if self.kind.turns() {
            (q + T::splat(self.offset)).sin_cos()
        } else {
            (T::zero(), T::splat(1.0))
        }
    }

    /// [`xf_t`](Self::xf_t) from the sine and cosine of the angle, as [`trig_t`](Self::trig_t) gives them.
    #[inline(always)]
    fn xf_trig_t<T: Real>(&self, q: T, s: T, c: T) -> Xf<T> {
        if self.steps.is_some() {
            Xf::Rz(c, s)
        } else {
            Xf::Pose(self.placement_trig_t(q, s, c))
        }
    }

    /// The placement as a pose.
    #[inline(always)]
    pub(crate) fn pose_t<T: Real>(&self, x: &Xf<T>) -> Pose<T> {
        match (x, &self.steps) {
            (Xf::Rz(c, s), Some(_)) => self.revolute_z(*c, *s),
            (Xf::Pose(p), _) => *p,
            (Xf::Rz(..), None) => unreachable!("only joints with steps carry Rz"),
        }
    }

    /// Motion vector parent → child (`X m`).
    #[inline(always)]
    pub(crate) fn to_child_t<T: Real>(&self, x: &Xf<T>, m: &S6<T>) -> S6<T> {
        match (x, &self.steps) {
            (Xf::Rz(c, s), Some(steps)) => {
                let rz = |m: &S6<T>| S6::new(rot_z_tr(*c, *s, &m.w), rot_z_tr(*c, *s, &m.v));
                match *steps {
                    Steps::Mdh { c, s, a, d } => tz_to_child(d, &rz(&tx_to_child(a, &rx_to_child(c, s, m)))),
                    Steps::Dh { c, s, a, d } => rx_to_child(c, s, &tx_to_child(a, &tz_to_child(d, &rz(m)))),
                }
            }
            _ => self.pose_t(x).motion_to_child(m),
        }
    }

    /// A 3-vector (gravity, the current) into the child's axes (`Rᵀ x`).
    #[inline(always)]
    pub(crate) fn rot_to_child_t<T: Real>(&self, x: &Xf<T>, v: &V3<T>) -> V3<T> {
        match (x, &self.steps) {
            (Xf::Rz(cz, sz), Some(steps)) => match *steps {
                Steps::Mdh { c, s, .. } => rot_z_tr(*cz, *sz, &rot_x_tr(T::splat(c), T::splat(s), v)),
                Steps::Dh { c, s, .. } => rot_x_tr(T::splat(c), T::splat(s), &rot_z_tr(*cz, *sz, v)),
            },
            (Xf::Pose(p), _) => p.r.tr_mul(v),
            _ => unreachable!("only joints with steps carry Rz"),
        }
    }

    /// Force vector child → parent (`Xᵀ f`).
    #[inline(always)]
    pub(crate) fn to_parent_t<T: Real>(&self, x: &Xf<T>, f: &S6<T>) -> S6<T> {
        match (x, &self.steps) {
            (Xf::Rz(c, s), Some(steps)) => {
                let rz = |f: &S6<T>| S6::new(rot_z(*c, *s, &f.w), rot_z(*c, *s, &f.v));
                match *steps {
                    Steps::Mdh { c, s, a, d } => rx_to_parent(c, s, &tx_to_parent(a, &rz(&tz_to_parent(d, f)))),
                    Steps::Dh { c, s, a, d } => rz(&tz_to_parent(d, &tx_to_parent(a, &rx_to_parent(c, s, f)))),
                }
            }
            _ => self.pose_t(x).force_to_parent(f),
        }
    }

    /// `Xᵀ I X`: a spatial inertia of the body seen from its parent (composite, articulated).
    #[inline(always)]
    pub(crate) fn inertia_to_parent_t<T: Real>(&self, x: &Xf<T>, i: &Sym6<T>) -> Sym6<T> {
        match (x, &self.steps) {
            (Xf::Rz(cz, sz), Some(steps)) => match *steps {
                Steps::Mdh { c, s, a, d } => {
                    // Tz(d), Rz(q), Tx(a), Rx(α) in turn, from the child's side
                    let i = shift_to_parent::<_, 2>(d, i).conj_rz(*cz, *sz);
                    tilt_to_parent(c, s, &shift_to_parent::<_, 0>(a, &i))
                }
                Steps::Dh { c, s, a, d } => {
                    // Rx(α), Tx(a), Tz(d), Rz(q) in turn, from the child's side
                    let i = shift_to_parent::<_, 0>(a, &tilt_to_parent(c, s, i));
                    shift_to_parent::<_, 2>(d, &i).conj_rz(*cz, *sz)
                }
            },
            _ => i.to_parent(&self.pose_t(x)),
        }
    }

    /// `X(x)ᵀ I X(x)` of a constant symmetric `I` as the polynomial [`InertiaPoly`] in the
    /// angle `x = q + offset` of a turning joint (`None` for any other): its five
    /// coefficients read off the transform at five angles,
    ///
    /// ```text
    /// f(0) = K₀ + K_c + K_2c      f(π) = K₀ - K_c + K_2c      f(π/4) = K₀ + (K_c + K_s)/√2 + K_2s
    /// f(π/2) = K₀ + K_s - K_2c    f(3π/2) = K₀ - K_s - K_2c
    /// ```
    pub(crate) fn inertia_poly(&self, i: &Sym6<f64>) -> Option<InertiaPoly> {
        if !self.kind.turns() {
            return None;
        }
        let f = |c: f64, s: f64| self.inertia_to_parent_t(&self.xf_trig_t(0.0, s, c), i).to_flat();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let (f0, f1, f2, f3, f4) = (f(1.0, 0.0), f(0.0, 1.0), f(-1.0, 0.0), f(0.0, -1.0), f(h, h));
        let mut k = [[0.0; 21]; 5];
        for j in 0..21 {
            let (kc, ks) = (0.5 * (f0[j] - f2[j]), 0.5 * (f1[j] - f3[j]));
            let (even, odd) = (0.5 * (f0[j] + f2[j]), 0.5 * (f1[j] + f3[j]));
            let k0 = 0.5 * (even + odd);
            k[0][j] = k0;
            k[1][j] = kc;
            k[2][j] = ks;
            k[3][j] = 0.5 * (even - odd);
            k[4][j] = f4[j] - k0 - h * (kc + ks);
        }
        Some(InertiaPoly(k))
    }

    /// How a turning joint's placement gives back the cosine and sine of its angle:
    /// `R = R_pre R_u(x) R_post` and, for a unit `w ⊥ u` and `w' = u × w`,
    /// `R_u(x) w = cos x w + sin x w'`, so `cos x = aᵀ R m` and `sin x = bᵀ R m` with the
    /// constants `a = R_pre w`, `b = R_pre w'`, `m = R_postᵀ w`: returns `(a, b, m)`.
    pub(crate) fn angle_forms(&self) -> Option<[Vec3; 3]> {
        if !self.kind.turns() {
            return None;
        }
        let u = self.axis;
        let w = if u.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
        let w = (w - u * u.dot(&w)).normalize();
        let (pre, post) = (self.pre.rotation(), self.post.rotation());
        Some([pre * w, pre * u.cross(&w), post.transpose() * w])
    }

    /// `I S` for a spatial inertia `I` (composite or articulated): a column of `I` for a
    /// joint about or along `z`.
    #[inline(always)]
    pub(crate) fn inertia_times_s_t<T: Real>(&self, i: &Sym6<T>) -> S6<T> {
        match self.subspace {
            Subspace::RevoluteZ => i.col(2),
            Subspace::PrismaticZ => i.col(5),
            Subspace::General => i.mul(&S6::splat(&self.s)),
        }
    }

    /// `pre · Rz · post` for a revolute joint about `z`, from the cosine and sine of its angle.
    #[inline(always)]
    fn revolute_z<T: Real>(&self, c: T, s: T) -> Pose<T> {
        // pre.r · Rz(x): turn the first two columns of pre.r by x
        let pre = Pose::<T>::splat(&self.pre);
        let (c0, c1) = (pre.r.col(0), pre.r.col(1));
        let moved = Pose { r: M3::from_columns(c1.scale_add(s, &c0.scale(c)), c0.scale(-s) + c1.scale(c), pre.r.col(2)), p: pre.p };
        self.then_post(moved)
    }

    /// `moved · post`.
    #[inline(always)]
    fn then_post<T: Real>(&self, moved: Pose<T>) -> Pose<T> {
        if self.post_is_identity {
            return moved;
        }
        let post = Pose::<T>::splat(&self.post);
        let p = moved.p + moved.r.mul(&post.p);
        if self.post_is_translation {
            Pose { r: moved.r, p }
        } else {
            Pose { r: moved.r.matmul(&post.r), p }
        }
    }

    /// [`motion`](Self::motion) over any [`Real`].
    #[inline(always)]
    pub(crate) fn motion_t<T: Real>(&self, x: T) -> S6<T> {
        let z = T::zero();
        match self.subspace {
            Subspace::RevoluteZ => S6::new(V3::new(z, z, x), V3::zero()),
            Subspace::PrismaticZ => S6::new(V3::zero(), V3::new(z, z, x)),
            Subspace::General => S6::splat(&self.s).scale(x),
        }
    }

    /// [`cross_motion`](Self::cross_motion) over any [`Real`].
    #[inline(always)]
    pub(crate) fn cross_motion_t<T: Real>(&self, v: &S6<T>, qd: T) -> S6<T> {
        let z = T::zero();
        let (w, l) = (&v.w.0, &v.v.0);
        match self.subspace {
            Subspace::RevoluteZ => S6::new(V3::new(w[1] * qd, -(w[0] * qd), z), V3::new(l[1] * qd, -(l[0] * qd), z)),
            Subspace::PrismaticZ => S6::new(V3::zero(), V3::new(w[1] * qd, -(w[0] * qd), z)),
            Subspace::General => v.cross_motion(&S6::splat(&self.s).scale(qd)),
        }
    }

    /// [`project`](Self::project) over any [`Real`].
    #[inline(always)]
    pub(crate) fn project_t<T: Real>(&self, f: &S6<T>) -> T {
        match self.subspace {
            Subspace::RevoluteZ => f.w.0[2],
            Subspace::PrismaticZ => f.v.0[2],
            Subspace::General => f.dot_c(&self.s),
        }
    }

    /// [`placement`](Self::placement) over any [`Real`].
    #[inline(always)]
    pub(crate) fn placement_t<T: Real>(&self, q: T) -> Pose<T> {
        let (s, c) = self.trig_t(q);
        self.placement_trig_t(q, s, c)
    }

    /// [`placement_t`](Self::placement_t) from the sine and cosine of a turning joint's
    /// angle (unused for any other).
    #[inline(always)]
    fn placement_trig_t<T: Real>(&self, q: T, s: T, c: T) -> Pose<T> {
        let x = q + T::splat(self.offset);
        let pre = Pose::<T>::splat(&self.pre);
        // pre · J(x)
        let moved = match self.kind {
            JointKind::Revolute | JointKind::Continuous if self.axis_is_z => {
                return self.revolute_z(c, s);
            }
            JointKind::Revolute | JointKind::Continuous => {
                // pre.r (1 + s K + (1 - c) K²), K = [axis]×
                let k = skew(&self.axis);
                let r = self.pre.rotation();
                let (r0, r1, r2) = (r, r * k, r * k * k);
                let omc = T::splat(1.0) - c;
                let e = |i: usize, j: usize| fma(T::splat(r2[(i, j)]), omc, fma(T::splat(r1[(i, j)]), s, T::splat(r0[(i, j)])));
                let r = M3([[e(0, 0), e(1, 0), e(2, 0)], [e(0, 1), e(1, 1), e(2, 1)], [e(0, 2), e(1, 2), e(2, 2)]]);
                Pose { r, p: pre.p }
            }
            JointKind::Prismatic => Pose { r: pre.r, p: pre.r.mul(&V3::splat(&self.axis)).scale_add(x, &pre.p) },
            JointKind::Fixed => pre,
        };
        self.then_post(moved)
    }
}

/// For one state, every joint's placement at `q` into `xf`, as [`Joint::xf_t`] gives it
/// joint by joint: the turning joints' sines and cosines from the vector kernel
/// ([`math::sin_cos`]), four joints to its lanes, in one call instead of one per joint (the
/// same arithmetic lane by lane: the same bits). A batch, whose lanes are states already,
/// takes each joint's at its turn in the recursion, in registers ([`placement_at`]); here
/// it does nothing.
#[inline(always)]
pub(crate) fn placements_t<T: Real>(joints: &[Joint], q: &[T], xf: &mut [Xf<T>]) {
    if T::LANES > 1 {
        return;
    }
    let (q, xf) = (&q[..joints.len()], &mut xf[..joints.len()]);
    const W: usize = 4;
    for ((joints, xf), q) in joints.chunks(W).zip(xf.chunks_mut(W)).zip(q.chunks(W)) {
        // the angles gathered lane by lane in registers (a vector loaded from scalars just
        // stored waits for the stores to retire: store forwarding fails)
        let m = joints.len();
        let angle: [f64; W] =
            std::array::from_fn(|k| if k < m && joints[k].kind.turns() { q[k].lane(0) + joints[k].offset } else { 0.0 });
        let (s, c) = math::sin_cos(angle);
        for (k, ((joint, x), &qi)) in joints.iter().zip(xf.iter_mut()).zip(q).enumerate() {
            let (s, c) = if joint.kind.turns() { (T::splat(s[k]), T::splat(c[k])) } else { (T::zero(), T::splat(1.0)) };
            *x = joint.xf_trig_t(qi, s, c);
        }
    }
}

/// Joint `i`'s placement in a recursion after [`placements_t`]: the one it left in `xf` for
/// one state; for a batch computed here and kept in `xf`.
#[inline(always)]
pub(crate) fn placement_at<T: Real>(joint: &Joint, q: T, xf: &mut [Xf<T>], i: usize) -> Xf<T> {
    if T::LANES == 1 {
        xf[i]
    } else {
        let x = joint.xf_t(q);
        xf[i] = x;
        x
    }
}
