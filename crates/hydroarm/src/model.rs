//! The arm: an immutable [`Model`], built once, and the per-thread workspace [`Data`].
//!
//! Bodies are numbered `0..n` in code (body `i` is moved by joint `i`, its parent is `i - 1`,
//! the base is the parent of body 0); the docs and the model file count links from 1, as
//! robotics texts do.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::hydro::drag::DragPack;
use crate::hydro::{cylinder_added_mass, Cylinder, Fluid};
use crate::lanes::spatial::{fma, Pose as LPose, Sym6, M3, S6, V3};
use crate::lanes::Real;
use crate::spatial::{join, rigid_inertia, skew, Mat3, Mat6, Pose, RigidInertia, Vec3, Vec6};

/// Joint type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis by `q` rad.
    Revolute,
    /// Translation along the joint axis by `q` m.
    Prismatic,
}

/// A joint: the placement of body `i` in its parent as `pre · J(q + offset) · post`, where
/// `J` turns about (or slides along) the unit `axis` of the frame after `pre`.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// Revolute or prismatic.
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
    /// The shape of `s`, for the products the recursions take with it.
    subspace: Subspace,
    /// A revolute D-H row as elementary steps, `pre · Rz(q + offset) · post`: the recursions
    /// apply them one by one, a few multiplications each, instead of a general placement.
    steps: Option<Steps>,
}

/// The elementary factors of a revolute D-H row, in a fixed order (no loop and no branch per
/// factor in the recursions; a factor that is the identity costs a few multiplications).
/// `(c, s)` are the cosine and sine of the twist `α`.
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
    Pose(LPose<T>),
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
        let sj = match kind {
            JointKind::Revolute => join(&axis, &Vec3::zeros()),
            JointKind::Prismatic => join(&Vec3::zeros(), &axis),
        };
        let s = post.motion_to_child(&sj);
        let axis_is_z = axis == Vec3::z();
        let post_is_translation = post.r == Mat3::identity();
        let subspace = if s == Vec6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0) {
            Subspace::RevoluteZ
        } else if s == Vec6::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0) {
            Subspace::PrismaticZ
        } else {
            Subspace::General
        };
        Joint { name: name.into(), kind, pre, axis, offset, post, s, axis_is_z, post_is_translation, subspace, steps: None }
    }

    /// Modified D-H row (Craig): `T(i-1,i) = Rx(α) Tx(a) Rz(θ + q) Tz(d)` for a revolute
    /// joint, `Rx(α) Tx(a) Rz(θ) Tz(d + q)` for a prismatic one.
    pub fn mdh(name: &str, kind: JointKind, a: f64, alpha: f64, d: f64, theta: f64) -> Self {
        let base = Pose::rot_x(alpha).then(&Pose::translation(Vec3::new(a, 0.0, 0.0)));
        match kind {
            JointKind::Revolute => Self::general(
                name,
                kind,
                base,
                Vec3::z(),
                theta,
                Pose::translation(Vec3::new(0.0, 0.0, d)),
            )
            .with_steps(Steps::Mdh { c: alpha.cos(), s: alpha.sin(), a, d }),
            JointKind::Prismatic => {
                Self::general(name, kind, base.then(&Pose::rot_z(theta)), Vec3::z(), d, Pose::identity())
            }
        }
    }

    /// Standard D-H row: `T(i-1,i) = Rz(θ + q) Tz(d) Tx(a) Rx(α)` for a revolute joint,
    /// `Rz(θ) Tz(d + q) Tx(a) Rx(α)` for a prismatic one.
    pub fn dh(name: &str, kind: JointKind, a: f64, alpha: f64, d: f64, theta: f64) -> Self {
        let tail = Pose::translation(Vec3::new(a, 0.0, 0.0)).then(&Pose::rot_x(alpha));
        match kind {
            JointKind::Revolute => Self::general(
                name,
                kind,
                Pose::identity(),
                Vec3::z(),
                theta,
                Pose::translation(Vec3::new(0.0, 0.0, d)).then(&tail),
            )
            .with_steps(Steps::Dh { c: alpha.cos(), s: alpha.sin(), a, d }),
            JointKind::Prismatic => Self::general(name, kind, Pose::rot_z(theta), Vec3::z(), d, tail),
        }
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
        self.placement_t(q).into()
    }

    /// Attach the elementary steps of a revolute D-H row; they compose to `pre` and `post`.
    fn with_steps(mut self, steps: Steps) -> Self {
        debug_assert!(self.kind == JointKind::Revolute && self.axis_is_z);
        self.steps = Some(steps);
        self
    }

    /// The joint's placement at `q`, for [`to_child_t`](Self::to_child_t) and the like.
    #[inline(always)]
    pub(crate) fn xf_t<T: Real>(&self, q: T) -> Xf<T> {
        if self.steps.is_some() {
            let (s, c) = (q + T::splat(self.offset)).sin_cos();
            Xf::Rz(c, s)
        } else {
            Xf::Pose(self.placement_t(q))
        }
    }

    /// The placement as a pose.
    #[inline(always)]
    pub(crate) fn pose_t<T: Real>(&self, x: &Xf<T>) -> LPose<T> {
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
                Steps::Mdh { c, s, a, d } => i
                    .shift_axis::<2>(T::splat(d))
                    .conj_rz(*cz, *sz)
                    .shift_axis::<0>(T::splat(a))
                    .conj_rx(T::splat(c), T::splat(s)),
                Steps::Dh { c, s, a, d } => i
                    .conj_rx(T::splat(c), T::splat(s))
                    .shift_axis::<0>(T::splat(a))
                    .shift_axis::<2>(T::splat(d))
                    .conj_rz(*cz, *sz),
            },
            _ => i.to_parent(&self.pose_t(x)),
        }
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
    fn revolute_z<T: Real>(&self, c: T, s: T) -> LPose<T> {
        // pre.r · Rz(x): turn the first two columns of pre.r by x
        let (c0, c1) = (V3::<T>::splat(&self.pre.r.column(0).into()), V3::splat(&self.pre.r.column(1).into()));
        let moved = LPose {
            r: M3::from_columns(c1.scale_add(s, &c0.scale(c)), c0.scale(-s) + c1.scale(c), V3::splat(&self.pre.r.column(2).into())),
            p: V3::splat(&self.pre.p),
        };
        self.then_post(moved)
    }

    /// `moved · post`.
    #[inline(always)]
    fn then_post<T: Real>(&self, moved: LPose<T>) -> LPose<T> {
        let p = moved.p + moved.r.mul(&V3::splat(&self.post.p));
        if self.post_is_translation {
            LPose { r: moved.r, p }
        } else {
            let post = M3::<T>::splat(&self.post.r);
            LPose { r: M3::from_columns(moved.r.mul(&post.col(0)), moved.r.mul(&post.col(1)), moved.r.mul(&post.col(2))), p }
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
    pub(crate) fn placement_t<T: Real>(&self, q: T) -> LPose<T> {
        let x = q + T::splat(self.offset);
        // pre · J(x)
        let moved = match self.kind {
            JointKind::Revolute if self.axis_is_z => {
                let (s, c) = x.sin_cos();
                return self.revolute_z(c, s);
            }
            JointKind::Revolute => {
                // pre.r (1 + s K + (1 - c) K²), K = [axis]×
                let (s, c) = x.sin_cos();
                let k = skew(&self.axis);
                let (r0, r1, r2) = (self.pre.r, self.pre.r * k, self.pre.r * k * k);
                let omc = T::splat(1.0) - c;
                let e = |i: usize, j: usize| fma(T::splat(r2[(i, j)]), omc, fma(T::splat(r1[(i, j)]), s, T::splat(r0[(i, j)])));
                let r = M3([[e(0, 0), e(1, 0), e(2, 0)], [e(0, 1), e(1, 1), e(2, 1)], [e(0, 2), e(1, 2), e(2, 2)]]);
                LPose { r, p: V3::splat(&self.pre.p) }
            }
            JointKind::Prismatic => {
                LPose { r: M3::splat(&self.pre.r), p: V3::splat(&(self.pre.r * self.axis)).scale_add(x, &V3::splat(&self.pre.p)) }
            }
        };
        self.then_post(moved)
    }
}

/// A link's mass properties and wet geometry, in its own body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// Link name.
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, m, body frame.
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, kg m², body axes.
    pub inertia: Mat3,
    /// Wet geometry for strip theory (may be empty: a dry link).
    pub cylinders: Vec<Cylinder>,
    /// Displaced volume, m³ (the cylinders' unless the model file overrides it).
    pub volume: f64,
    /// Centre of buoyancy, m, body frame.
    pub cob: Vec3,
}

impl Link {
    /// A dry link with no wet geometry.
    pub fn dry(name: &str, mass: f64, com: Vec3, inertia: Mat3) -> Self {
        Link { name: name.into(), mass, com, inertia, cylinders: vec![], volume: 0.0, cob: com }
    }

    /// Set the wet geometry; volume and centre of buoyancy become the cylinders'.
    pub fn with_cylinders(mut self, cylinders: Vec<Cylinder>) -> Self {
        let (v, cob) = cylinders_volume(&cylinders);
        self.volume = v;
        self.cob = if v > 0.0 { cob } else { self.com };
        self.cylinders = cylinders;
        self
    }
}

/// Total volume and centroid of a set of cylinders.
pub fn cylinders_volume(cylinders: &[Cylinder]) -> (f64, Vec3) {
    let v: f64 = cylinders.iter().map(Cylinder::volume).sum();
    let moment: Vec3 = cylinders.iter().map(|c| c.volume() * c.centre()).sum();
    (v, if v > 0.0 { moment / v } else { Vec3::zeros() })
}

/// A payload held at the tool frame: its weight follows world gravity.
#[derive(Clone, Debug, PartialEq)]
pub struct Payload {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, m, tool frame.
    pub com: Vec3,
    /// Inertia about its centre of mass, kg m², tool axes.
    pub inertia: Mat3,
    /// Displaced volume, m³ (0: no buoyancy).
    pub volume: f64,
    /// Centre of buoyancy, m, tool frame.
    pub cob: Vec3,
}

/// What a body contributes, precomputed from the links, payload and fluid.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyDynamics {
    /// Rigid spatial inertia of the link about the body origin.
    pub rigid: Mat6,
    /// Rigid spatial inertia of the payload (nonzero on the last body only).
    pub payload: Mat6,
    /// Added-mass matrix `M_A` (zero in vacuum).
    pub added: Mat6,
    /// `rigid + payload` in compact form, for the recursions' products with a dry body.
    pub rigid_body: RigidInertia,
    /// Whether the body has added mass (a wet link).
    pub wet: bool,
    /// `rigid + payload + added`: the inertia the recursions use.
    pub inertia: Mat6,
    /// Link weight as mass and first moment `(m, m c)`.
    pub weight: (f64, Vec3),
    /// Payload weight `(m, m c)` in body coordinates.
    pub payload_weight: (f64, Vec3),
    /// Displaced fluid of the link `(ρ V, ρ V b)` (zero in vacuum).
    pub buoyancy: (f64, Vec3),
    /// Displaced fluid of the payload.
    pub payload_buoyancy: (f64, Vec3),
    /// Net `(m - ρV, m c - ρ V b)` of link and payload: the static load, gravity minus buoyancy.
    pub net: (f64, Vec3),
}

/// The arm, read-only once built. Everything that changes with the state lives in [`Data`].
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Model name.
    pub name: String,
    /// Joints, one per body.
    pub joints: Vec<Joint>,
    /// Links, one per body.
    pub links: Vec<Link>,
    /// Tool frame in the last body's frame.
    pub tool: Pose,
    /// Payload at the tool frame.
    pub payload: Option<Payload>,
    /// Gravitational acceleration, m/s², base frame (e.g. `[0, 0, -9.81]`).
    pub gravity: Vec3,
    /// The surrounding fluid; `None` for vacuum (or air, whose effects are neglected).
    pub fluid: Option<Fluid>,
    /// Per-body dynamics derived from the above.
    pub bodies: Vec<BodyDynamics>,
    /// The cylinders packed for one state's drag in SIMD lanes (derived).
    pub(crate) drag_pack: DragPack,
    /// Warnings found while building (suspicious but usable values).
    pub warnings: Vec<String>,
}

impl Model {
    /// Build a model. Checks what the algorithms rely on (at least one joint, one link per
    /// joint, positive masses, finite values); the model-file loader checks more and says
    /// where.
    pub fn new(
        name: &str,
        joints: Vec<Joint>,
        links: Vec<Link>,
        tool: Pose,
        payload: Option<Payload>,
        gravity: Vec3,
        fluid: Option<Fluid>,
    ) -> Result<Model> {
        if joints.is_empty() {
            return Err(Error::model("link", "a model needs at least one link"));
        }
        if joints.len() != links.len() {
            return Err(Error::model("link", format!("{} joints but {} links", joints.len(), links.len())));
        }
        for (i, l) in links.iter().enumerate() {
            if !(l.mass > 0.0 && l.mass.is_finite()) {
                return Err(Error::model(format!("link[{}].mass", i + 1), format!("must be positive, got {}", l.mass)));
            }
        }
        let mut m = Model {
            name: name.into(),
            joints,
            links,
            tool,
            payload,
            gravity,
            fluid,
            bodies: vec![],
            drag_pack: DragPack::default(),
            warnings: vec![],
        };
        m.derive();
        Ok(m)
    }

    /// Number of joints (degrees of freedom).
    #[inline]
    pub fn nv(&self) -> usize {
        self.joints.len()
    }

    /// A copy of this arm in another fluid (`None`: vacuum/air).
    pub fn with_fluid(&self, fluid: Option<Fluid>) -> Model {
        let mut m = self.clone();
        m.fluid = fluid;
        m.derive();
        m
    }

    /// A copy with a different payload.
    pub fn with_payload(&self, payload: Option<Payload>) -> Model {
        let mut m = self.clone();
        m.payload = payload;
        m.derive();
        m
    }

    /// Recompute what is derived from the links, payload and fluid.
    fn derive(&mut self) {
        self.bodies = self.body_dynamics();
        self.drag_pack = DragPack::new(&self.links, self.fluid.map_or(0.0, |f| f.density));
    }

    fn body_dynamics(&self) -> Vec<BodyDynamics> {
        let n = self.nv();
        let rho = self.fluid.map_or(0.0, |f| f.density);
        (0..n)
            .map(|i| {
                let link = &self.links[i];
                let rigid = rigid_inertia(link.mass, &link.com, &link.inertia);
                let mut rigid_body = RigidInertia::new(link.mass, &link.com, &link.inertia);
                let mut added = Mat6::zeros();
                if rho > 0.0 {
                    for c in &link.cylinders {
                        added += cylinder_added_mass(c, rho);
                    }
                }
                let (mut payload, mut payload_weight, mut payload_buoyancy) =
                    (Mat6::zeros(), (0.0, Vec3::zeros()), (0.0, Vec3::zeros()));
                if let (true, Some(p)) = (i == n - 1, &self.payload) {
                    // payload inertia about its centre, expressed in body axes, at the body point
                    let r = self.tool.r;
                    let c_body = self.tool.apply(&p.com);
                    let i_body = r * p.inertia * r.transpose();
                    payload = rigid_inertia(p.mass, &c_body, &i_body);
                    rigid_body = rigid_body + RigidInertia::new(p.mass, &c_body, &i_body);
                    payload_weight = (p.mass, p.mass * c_body);
                    let b_body = self.tool.apply(&p.cob);
                    payload_buoyancy = (rho * p.volume, rho * p.volume * b_body);
                }
                let weight = (link.mass, link.mass * link.com);
                let buoyancy = (rho * link.volume, rho * link.volume * link.cob);
                let net = (
                    weight.0 + payload_weight.0 - buoyancy.0 - payload_buoyancy.0,
                    weight.1 + payload_weight.1 - buoyancy.1 - payload_buoyancy.1,
                );
                BodyDynamics {
                    rigid,
                    payload,
                    added,
                    rigid_body,
                    wet: added != Mat6::zeros(),
                    inertia: rigid + payload + added,
                    weight,
                    payload_weight,
                    buoyancy,
                    payload_buoyancy,
                    net,
                }
            })
            .collect()
    }
}

/// Gravity wrench `[h × g; m g]` of a mass `m` with first moment `h = m c`, body coordinates.
#[inline]
pub fn weight_wrench((m, h): (f64, Vec3), g: &Vec3) -> Vec6 {
    join(&h.cross(g), &(m * g))
}

/// Per-thread workspace: everything the algorithms compute. Each field says who fills it.
#[derive(Clone, Debug)]
pub struct Data {
    /// `X_i`: body `i` in its parent, at `q` (kinematics).
    pub x: Vec<Pose>,
    /// Body `i` in the base frame (kinematics).
    pub o: Vec<Pose>,
    /// Spatial velocity of body `i`, body coordinates (rnea, aba).
    pub v: Vec<Vec6>,
    /// Spatial acceleration of body `i`, body coordinates (rnea, aba).
    pub a: Vec<Vec6>,
    /// Spatial force transmitted from body `i - 1` to body `i` through joint `i`, body `i`
    /// coordinates (rnea).
    pub f: Vec<Vec6>,
    /// Gravitational acceleration in body `i` coordinates (rnea, aba).
    pub g: Vec<Vec3>,
    /// The fluid's velocity (the current) in body `i` coordinates, as a spatial motion
    /// `[0; u_c]` (rnea, aba).
    pub c: Vec<Vec6>,
    /// Joint torques/forces (rnea).
    pub tau: DVector<f64>,
    /// Force the base applies to body 0 through joint 1, base coordinates (rnea).
    pub f_base: Vec6,
    /// Joint-space mass matrix, added mass included (crba).
    pub m: DMatrix<f64>,
    /// Composite (crba) or articulated (aba) inertia of the subtree at body `i`.
    pub ic: Vec<Mat6>,
    /// Articulated bias force (aba).
    pub pa: Vec<Vec6>,
    /// `U_i = I^A_i S_i` (aba).
    pub u: Vec<Vec6>,
    /// `D_i = S_iᵀ U_i` (aba).
    pub d: Vec<f64>,
    /// `u_i = τ_i - S_iᵀ p^A_i` (aba).
    pub uu: Vec<f64>,
    /// Velocity-product acceleration `v_i ×m S_i q̇_i` (aba).
    pub cv: Vec<Vec6>,
    /// Joint accelerations (aba).
    pub qdd: DVector<f64>,
    /// The recursions' own workspaces (rnea, aba).
    pub(crate) work: crate::algo::rnea::RneaWork<f64>,
    pub(crate) aba: crate::algo::aba::AbaWork<f64>,
    pub(crate) crba: crate::algo::crba::CrbaWork<f64>,
}

impl Data {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Data {
        let n = model.nv();
        Data {
            x: vec![Pose::identity(); n],
            o: vec![Pose::identity(); n],
            v: vec![Vec6::zeros(); n],
            a: vec![Vec6::zeros(); n],
            f: vec![Vec6::zeros(); n],
            g: vec![Vec3::zeros(); n],
            c: vec![Vec6::zeros(); n],
            tau: DVector::zeros(n),
            f_base: Vec6::zeros(),
            m: DMatrix::zeros(n, n),
            ic: vec![Mat6::zeros(); n],
            pa: vec![Vec6::zeros(); n],
            u: vec![Vec6::zeros(); n],
            d: vec![0.0; n],
            uu: vec![0.0; n],
            cv: vec![Vec6::zeros(); n],
            qdd: DVector::zeros(n),
            work: crate::algo::rnea::RneaWork::new(n),
            aba: crate::algo::aba::AbaWork::new(n),
            crba: crate::algo::crba::CrbaWork::new(n),
        }
    }
}
