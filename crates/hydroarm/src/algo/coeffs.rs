//! What the recursions read of a model beyond its tree: each body's inertias, net weight,
//! added mass and drag, and the gravity and current — for one model ([`Model`] itself, its
//! constants in every SIMD lane), or a model per lane ([`LaneCoeffs`]: the variants of one
//! arm in a design study, each lane its own coefficients, payload, fluid and current, over
//! one structure).
//!
//! The tree — joints, parents, which bodies are wet, the cylinders' kinds, the lumped bodies'
//! cross terms — is always [`Coeffs::model`]'s, shared by every lane.

use super::aba::LeafInertia;
use super::forces::{base_current, drag_stage};
use crate::hydro::drag::{add_pair_drag, fixed_cd_drag, CylLanes};
use crate::hydro::lumped::LumpedLanes;
use crate::hydro::{cylinder_drag_t, lumped_damping_t, Cylinder, DragCoefficient, Fluid};
use crate::model::{BodyDynamics, Model};
use crate::simd::{Pair, Real};
use crate::spatial::{mul6_by, mul6_c, mul6_lin_by, mul6_lin_c, mul_rigid, mul_rigid_c, Mat6, Sym3, Sym6, M3, S6, V3};

/// The coefficients of a recursion's bodies, over [`Real`] lanes.
pub(crate) trait Coeffs<T: Real>: Clone {
    /// One body's coefficients.
    type Body<'a>: BodyCoeffs<T>
    where
        Self: 'a;
    /// The tree, and everything the lanes share.
    fn model(&self) -> &Model;
    /// Body `i`'s coefficients.
    fn body(&self, i: usize) -> Self::Body<'_>;
    /// Gravity, base coordinates.
    fn gravity(&self) -> V3<T>;
    /// The current, base coordinates (`None` in vacuum or still water, in every lane).
    fn current(&self) -> Option<V3<T>>;
    /// `drag[i]`: the drag of body `i` from its velocity relative to the fluid `vr[i]`, every
    /// body at once (see [`drag_stage`]).
    fn drag_stage(&self, vr: &[S6<T>], drag: &mut [S6<T>]);
    /// The same arm(s) in vacuum (a controller's dry model).
    fn dry(&self) -> Self;
    /// Body `i`'s [`LeafInertia`], if it is a leaf on a turning joint and its coefficients
    /// are the same in every lane.
    #[inline(always)]
    fn leaf(&self, _i: usize) -> Option<&LeafInertia> {
        None
    }
}

/// One body's coefficients.
pub(crate) trait BodyCoeffs<T: Real> {
    /// `I_rb + M_A` as a symmetric spatial inertia.
    fn inertia_sym(&self) -> Sym6<T>;
    /// `(I_rb + M_A) a` where the body is wet, `I_rb a` where it is not.
    fn inertia_mul(&self, a: &S6<T>) -> S6<T>;
    /// `I_rb v`.
    fn rigid_mul(&self, v: &S6<T>) -> S6<T>;
    /// `M_A v`.
    fn added_mul(&self, v: &S6<T>) -> S6<T>;
    /// `M_A [0; x]`.
    fn added_lin_mul(&self, x: &V3<T>) -> S6<T>;
    /// The net (weight minus buoyancy) mass, negated, and first moment: `(-m, h)`.
    fn neg_net(&self) -> (T, V3<T>);
    /// `p` less the drag of the body's cylinders and lumped bodies at the relative velocity
    /// `vr` (in order; nothing in vacuum), `None` for nothing yet.
    fn sub_drag(&self, vr: &S6<T>, p: Option<S6<T>>) -> Option<S6<T>>;
}

/// `p - f`, `None` for nothing yet.
#[inline(always)]
fn minus<T: Real>(p: Option<S6<T>>, f: S6<T>) -> Option<S6<T>> {
    Some(match p {
        Some(p) => p - f,
        None => -f,
    })
}

/// A body of one model: its dynamics, its cylinders and the fluid.
#[derive(Clone, Copy)]
pub(crate) struct ModelBody<'a> {
    pub body: &'a BodyDynamics,
    pub cylinders: &'a [Cylinder],
    pub fluid: Option<&'a Fluid>,
}

impl<T: Real> BodyCoeffs<T> for ModelBody<'_> {
    #[inline(always)]
    fn inertia_sym(&self) -> Sym6<T> {
        Sym6::splat_c(&self.body.inertia_sym)
    }
    #[inline(always)]
    fn inertia_mul(&self, a: &S6<T>) -> S6<T> {
        if self.body.wet {
            mul6_c(&self.body.inertia, a)
        } else {
            mul_rigid_c(&self.body.rigid_body, a)
        }
    }
    #[inline(always)]
    fn rigid_mul(&self, v: &S6<T>) -> S6<T> {
        mul_rigid_c(&self.body.rigid_body, v)
    }
    #[inline(always)]
    fn added_mul(&self, v: &S6<T>) -> S6<T> {
        mul6_c(&self.body.added, v)
    }
    #[inline(always)]
    fn added_lin_mul(&self, x: &V3<T>) -> S6<T> {
        mul6_lin_c(&self.body.added, x)
    }
    #[inline(always)]
    fn neg_net(&self) -> (T, V3<T>) {
        let (m, h) = self.body.net;
        (T::splat(-m), V3::splat(&h))
    }
    #[inline(always)]
    fn sub_drag(&self, vr: &S6<T>, mut p: Option<S6<T>>) -> Option<S6<T>> {
        if let Some(fluid) = self.fluid {
            for cyl in self.cylinders {
                p = minus(p, cylinder_drag_t(cyl, vr, fluid.density, fluid.kinematic_viscosity));
            }
            for d in &self.body.damping {
                p = minus(p, lumped_damping_t(d, vr));
            }
        }
        p
    }
}

impl<T: Real> Coeffs<T> for Model {
    type Body<'a> = ModelBody<'a>;
    #[inline(always)]
    fn model(&self) -> &Model {
        self
    }
    #[inline(always)]
    fn body(&self, i: usize) -> ModelBody<'_> {
        ModelBody { body: &self.bodies[i], cylinders: &self.links[i].cylinders, fluid: self.fluid.as_ref() }
    }
    #[inline(always)]
    fn gravity(&self) -> V3<T> {
        V3::splat(&self.gravity)
    }
    #[inline(always)]
    fn current(&self) -> Option<V3<T>> {
        base_current(self).map(|u| V3::splat(&u))
    }
    #[inline(always)]
    fn drag_stage(&self, vr: &[S6<T>], drag: &mut [S6<T>]) {
        drag_stage(self, vr, drag)
    }
    #[inline(always)]
    fn leaf(&self, i: usize) -> Option<&LeafInertia> {
        self.leaves[i].as_ref()
    }
    fn dry(&self) -> Model {
        self.with_fluid(None)
    }
}

/// A cylinder of a body over the lanes: of fixed `Cd`, each lane its own geometry and
/// coefficients, with axial friction in some lane; or of a `Cd` that follows the Reynolds
/// number, the same cylinder in the same fluid in every lane.
#[derive(Clone, Debug)]
enum LaneCylinder<T: Real> {
    Fixed(CylLanes<T>, bool),
    /// The cylinder, the fluid's density and kinematic viscosity.
    Reynolds(Cylinder, f64, f64),
}

impl<T: Real> LaneCylinder<T> {
    #[inline(always)]
    fn drag(&self, vr: &S6<T>) -> S6<T> {
        match self {
            LaneCylinder::Fixed(g, axial) => fixed_cd_drag(g, *axial, vr),
            LaneCylinder::Reynolds(c, rho, nu) => cylinder_drag_t(c, vr, *rho, *nu),
        }
    }
}

/// A body's coefficients, a value per lane.
#[derive(Clone, Debug)]
pub(crate) struct LaneBody<T: Real> {
    wet: bool,
    inertia_sym: Sym6<T>,
    /// `I_rb + M_A`, column-major.
    inertia: [T; 36],
    /// `I_rb`: mass, first moment, rotational inertia about the origin.
    rigid: (T, V3<T>, M3<T>),
    /// `M_A`, column-major.
    added: [T; 36],
    neg_net: (T, V3<T>),
    cylinders: Vec<LaneCylinder<T>>,
    /// The lumped bodies' damping.
    damping: Vec<LumpedLanes<T>>,
    /// Whether the arm is in a fluid.
    fluid: bool,
}

impl<T: Real> BodyCoeffs<T> for &LaneBody<T> {
    #[inline(always)]
    fn inertia_sym(&self) -> Sym6<T> {
        self.inertia_sym
    }
    #[inline(always)]
    fn inertia_mul(&self, a: &S6<T>) -> S6<T> {
        if self.wet {
            mul6_by(|k| self.inertia[k], a)
        } else {
            self.rigid_mul(a)
        }
    }
    #[inline(always)]
    fn rigid_mul(&self, v: &S6<T>) -> S6<T> {
        let (m, h, i) = &self.rigid;
        mul_rigid(*m, h, i, v)
    }
    #[inline(always)]
    fn added_mul(&self, v: &S6<T>) -> S6<T> {
        mul6_by(|k| self.added[k], v)
    }
    #[inline(always)]
    fn added_lin_mul(&self, x: &V3<T>) -> S6<T> {
        mul6_lin_by(|k| self.added[k], x)
    }
    #[inline(always)]
    fn neg_net(&self) -> (T, V3<T>) {
        self.neg_net
    }
    #[inline(always)]
    fn sub_drag(&self, vr: &S6<T>, mut p: Option<S6<T>>) -> Option<S6<T>> {
        if self.fluid {
            for c in &self.cylinders {
                p = minus(p, c.drag(vr));
            }
            for d in &self.damping {
                p = minus(p, d.wrench(vr));
            }
        }
        p
    }
}

/// The coefficients of a model per lane: lane `k` runs `models[k]`, all of one structure
/// ([`LaneCoeffs::share`]).
#[derive(Clone, Debug)]
pub(crate) struct LaneCoeffs<T: Real> {
    models: Vec<Model>,
    gravity: V3<T>,
    current: Option<V3<T>>,
    bodies: Vec<LaneBody<T>>,
    /// The drag stage: the cylinders of fixed `Cd` two at a time, `(body, body, lanes,
    /// axial)`, then the one left over and those whose `Cd` follows the Reynolds number, in
    /// the order of [`DragPack::drag_lanes`](crate::hydro::DragPack::drag_lanes).
    pairs: Vec<(usize, usize, CylLanes<Pair<T>>, bool)>,
    rest: Vec<(usize, LaneCylinder<T>)>,
}

/// A value per lane from `f` of each lane's model.
#[inline]
fn per_lane<T: Real>(models: &[Model], f: impl Fn(&Model) -> f64) -> T {
    T::from_fn(|k| f(&models[k]))
}

/// A 6×6 matrix per lane, column-major.
fn mat6_lanes<T: Real>(models: &[Model], f: impl Fn(&Model) -> &Mat6) -> [T; 36] {
    std::array::from_fn(|k| per_lane(models, |m| f(m).as_slice()[k]))
}

impl<T: Real> LaneCoeffs<T> {
    /// The lanes of `models` (`T::LANES` of them, or fewer: the spare lanes repeat the last),
    /// which must [`share`](Self::share) one structure.
    pub fn new(models: &[&Model]) -> Self {
        assert!(!models.is_empty() && models.len() <= T::LANES);
        debug_assert!(models.iter().all(|m| Self::share(models[0], m)));
        let models: Vec<Model> = (0..T::LANES).map(|k| models[k.min(models.len() - 1)].clone()).collect();
        let ms = &models[..];
        let v3 = |f: &dyn Fn(&Model) -> [f64; 3]| V3(std::array::from_fn(|c| per_lane::<T>(ms, |m| f(m)[c])));
        let m3 = |f: &dyn Fn(&Model) -> M3<f64>| M3(std::array::from_fn(|j| std::array::from_fn(|r| per_lane::<T>(ms, |m| f(m).0[j][r]))));
        let first = &ms[0];
        let fluid = first.fluid.is_some();
        let current = base_current(first).map(|_| v3(&|m| m.fluid.map_or([0.0; 3], |f| f.current.into())));
        let cylinder = |i: usize, c: usize| -> LaneCylinder<T> {
            let cyl = first.links[i].cylinders[c];
            match cyl.cd {
                DragCoefficient::Fixed(_) => {
                    let g = CylLanes::from_lanes(|k| (&ms[k].links[i].cylinders[c], ms[k].fluid.map_or(0.0, |f| f.density)));
                    let axial = ms.iter().any(|m| m.links[i].cylinders[c].cf != 0.0);
                    LaneCylinder::Fixed(g, axial)
                }
                DragCoefficient::Dnv => {
                    let (rho, nu) = first.fluid.map_or((0.0, 0.0), |f| (f.density, f.kinematic_viscosity));
                    LaneCylinder::Reynolds(cyl, rho, nu)
                }
            }
        };
        let bodies = (0..first.dof())
            .map(|i| {
                let block = |f: fn(&Sym6<f64>) -> M3<f64>| m3(&|m| f(&m.bodies[i].inertia_sym));
                LaneBody {
                    wet: first.bodies[i].wet,
                    inertia_sym: Sym6 {
                        a: Sym3::lower(&block(|s| s.a.full())),
                        b: block(|s| s.b),
                        c: Sym3::lower(&block(|s| s.c.full())),
                    },
                    inertia: mat6_lanes(ms, |m| &m.bodies[i].inertia),
                    rigid: (
                        per_lane(ms, |m| m.bodies[i].rigid_body.m),
                        v3(&|m| m.bodies[i].rigid_body.h.into()),
                        m3(&|m| M3::from(m.bodies[i].rigid_body.i)),
                    ),
                    added: mat6_lanes(ms, |m| &m.bodies[i].added),
                    neg_net: (per_lane(ms, |m| -m.bodies[i].net.0), v3(&|m| m.bodies[i].net.1.into())),
                    cylinders: (0..first.links[i].cylinders.len()).map(|c| cylinder(i, c)).collect(),
                    damping: (0..first.bodies[i].damping.len())
                        .map(|d| LumpedLanes::from_lanes(|k| &ms[k].bodies[i].damping[d]))
                        .collect(),
                    fluid,
                }
            })
            .collect();
        // the drag stage's order: the fixed-Cd cylinders of every body, two at a time
        let all: Vec<(usize, usize)> =
            (0..first.dof()).flat_map(|i| (0..first.links[i].cylinders.len()).map(move |c| (i, c))).collect();
        let fixed = |&(i, c): &(usize, usize)| matches!(first.links[i].cylinders[c].cd, DragCoefficient::Fixed(_));
        let (fixed, reynolds): (Vec<_>, Vec<_>) = all.into_iter().partition(fixed);
        let (mut pairs, mut rest) = (Vec::new(), Vec::new());
        if fluid {
            let mut two = fixed.chunks_exact(2);
            for p in &mut two {
                let ((i, a), (j, b)) = (p[0], p[1]);
                if let (LaneCylinder::Fixed(ga, xa), LaneCylinder::Fixed(gb, xb)) = (cylinder(i, a), cylinder(j, b)) {
                    pairs.push((i, j, CylLanes::pair(&ga, &gb), xa || xb));
                }
            }
            rest = two.remainder().iter().chain(&reynolds).map(|&(i, c)| (i, cylinder(i, c))).collect();
        }
        LaneCoeffs { gravity: v3(&|m| m.gravity.into()), current, bodies, pairs, rest, models }
    }

    /// Whether two models share the structure a lane group needs: the same fixed-base tree
    /// (joints, parents), the same bodies wet, each body the same number of cylinders of the
    /// same kinds and as many lumped bodies with the same cross terms
    /// ([`LumpedLanes::share`]), a fluid (and a current) in both or neither; and where a
    /// cylinder's `Cd` follows the Reynolds number, that cylinder and the fluid's density and
    /// viscosity the same.
    /// Masses, inertias, payloads, the cylinders' geometry, `Cd`, `Ca` and `Cf`, the lumped
    /// bodies' placements, added mass and damping, the fluid's density, the current and
    /// gravity may differ.
    pub fn share(a: &Model, b: &Model) -> bool {
        if std::ptr::eq(a, b) || a == b {
            return true;
        }
        let reynolds = |c: &Cylinder| matches!(c.cd, DragCoefficient::Dnv);
        // (what such a cylinder's Cd reads of the fluid; the current enters through v_r)
        let viscous = |m: &Model| m.fluid.map(|f| (f.density, f.kinematic_viscosity));
        a.vehicle.is_none()
            && b.vehicle.is_none()
            && a.joints == b.joints
            && a.parents == b.parents
            && a.chain == b.chain
            && a.fluid.is_some() == b.fluid.is_some()
            && base_current(a).is_some() == base_current(b).is_some()
            && a.bodies.iter().zip(&b.bodies).all(|(x, y)| {
                x.wet == y.wet
                    && x.damping.len() == y.damping.len()
                    && x.damping.iter().zip(&y.damping).all(|(p, q)| LumpedLanes::<f64>::share(p, q))
            })
            && a.links.iter().zip(&b.links).all(|(x, y)| {
                x.cylinders.len() == y.cylinders.len()
                    && x.cylinders.iter().zip(&y.cylinders).all(|(p, q)| {
                        reynolds(p) == reynolds(q) && (!reynolds(p) || (p == q && viscous(a) == viscous(b)))
                    })
            })
    }
}

impl<T: Real> Coeffs<T> for LaneCoeffs<T> {
    type Body<'a> = &'a LaneBody<T>;
    #[inline(always)]
    fn model(&self) -> &Model {
        &self.models[0]
    }
    #[inline(always)]
    fn body(&self, i: usize) -> &LaneBody<T> {
        &self.bodies[i]
    }
    #[inline(always)]
    fn gravity(&self) -> V3<T> {
        self.gravity
    }
    #[inline(always)]
    fn current(&self) -> Option<V3<T>> {
        self.current
    }
    /// As [`DragPack::drag_lanes`](crate::hydro::DragPack::drag_lanes), each lane its own
    /// cylinders, then the lumped bodies' damping.
    #[inline(always)]
    fn drag_stage(&self, vr: &[S6<T>], drag: &mut [S6<T>]) {
        for o in drag.iter_mut() {
            *o = S6::zero();
        }
        for (i, j, g, axial) in &self.pairs {
            add_pair_drag(g, *axial, (*i, *j), vr, drag);
        }
        for (i, c) in &self.rest {
            drag[*i] += c.drag(&vr[*i]);
        }
        for (i, body) in self.bodies.iter().enumerate() {
            for d in &body.damping {
                drag[i] += d.wrench(&vr[i]);
            }
        }
    }
    fn dry(&self) -> Self {
        let dry: Vec<Model> = self.models.iter().map(|m| m.with_fluid(None)).collect();
        LaneCoeffs::new(&dry.iter().collect::<Vec<_>>())
    }
}
