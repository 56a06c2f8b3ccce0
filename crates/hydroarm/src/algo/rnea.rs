//! Recursive Newton–Euler inverse dynamics, in water or in vacuum.
//!
//! Gravity is *not* the fictitious base acceleration `a₀ = -g` of dry RNEA: that trick would
//! also accelerate the added mass. Weight and buoyancy enter as body forces instead,
//! `w_i = [h_i × g_i; m_i g_i]` with `(m_i, h_i)` the net (weight minus displaced fluid) mass
//! and first moment (`BodyDynamics::net`). Hydrodynamic forces follow Kirchhoff's equations
//! in the velocity relative to the fluid (Fossen 2011, §6.4 and §10.3).

use super::check_len;
use crate::error::{Error, Result};
use crate::hydro::drag::{bodies_drag, bodies_drag_lanes, cylinder_drag_t};
use crate::lanes::spatial::{mul6_c, mul6_lin_c, mul_rigid_c, S6, V3};
use crate::lanes::Real;
use crate::model::{Data, Joint, Model, Xf};
use crate::spatial::{join, Vec3, Vec6};

/// Which parts of the dynamics a recursion includes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Terms {
    /// `I a`: inertia (rigid, payload and added) times acceleration.
    pub inertia: bool,
    /// Velocity products: `v ×* I v` and the added-mass terms in the relative velocity.
    pub velocity: bool,
    /// Weight minus buoyancy.
    pub gravity: bool,
    /// Strip-theory drag.
    pub drag: bool,
}

impl Terms {
    /// Everything: the full dynamics.
    pub const ALL: Terms = Terms { inertia: true, velocity: true, gravity: true, drag: true };
}

/// The terms of [`gravity`]: `G(q)`, taken at `q̇ = q̈ = 0`.
pub const GRAVITY: Terms = Terms { inertia: false, velocity: false, gravity: true, drag: false };
/// The terms of [`bias`]: `H(q, q̇)`, taken at `q̈ = 0`.
pub const BIAS: Terms = Terms { inertia: true, velocity: true, gravity: false, drag: false };
/// The terms of [`drag`]: `T(q, q̇)`, taken at `q̈ = 0`.
pub const DRAG: Terms = Terms { inertia: false, velocity: false, gravity: false, drag: true };

/// Everything acting on body `i` but its inertia times acceleration, as the force the body
/// needs: `p_i = v ×* (I_rb v) + M_A (v ×m c) + v_r ×* (M_A v_r) - w_i - f_drag(v_r) - f_ext`,
/// with `c = [0; u_c]` the current and `v_r = v - c` the velocity relative to the fluid.
/// (`M_A (v ×m c)` is the rate of change of the current's body-frame components: the fluid
/// velocity is constant in the base frame, so `ν̇_r = a + v ×m c`, and `v ×m c = [0; ω × u_c]`.)
/// `u` is the current `u_c` in body coordinates; without one (`None`) the velocity terms are
/// `v ×* ((I_rb + M_A) v)`. The result is added to `p` (`None`: nothing yet), over any [`Real`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn bias_force_t<T: Real>(
    model: &Model,
    i: usize,
    v: &S6<T>,
    u: Option<&V3<T>>,
    g: &V3<T>,
    fext: Option<S6<T>>,
    terms: Terms,
    mut p: Option<S6<T>>,
) -> S6<T> {
    let body = &model.bodies[i];
    let vr = match u {
        Some(u) => {
            let vr = S6::new(v.w, v.v - *u);
            if terms.velocity {
                let h = mul_rigid_c(&body.rigid_body, v);
                // (no closures here: one left out of line would lose the caller's target features)
                let mut q = match p {
                    Some(p) => v.cross_force_add(&h, &p),
                    None => v.cross_force(&h),
                };
                q += mul6_lin_c(&body.added, &v.w.cross(u));
                p = Some(vr.cross_force_add(&mul6_c(&body.added, &vr), &q));
            }
            vr
        }
        None => {
            if terms.velocity {
                // (I_rb + M_A) v, in one product when the body is wet
                let h = if body.wet { mul6_c(&body.inertia, v) } else { mul_rigid_c(&body.rigid_body, v) };
                p = Some(match p {
                    Some(p) => v.cross_force_add(&h, &p),
                    None => v.cross_force(&h),
                });
            }
            *v
        }
    };
    if let (true, Some(fluid)) = (terms.drag, &model.fluid) {
        for cyl in &model.links[i].cylinders {
            let f = cylinder_drag_t(cyl, &vr, fluid.density, fluid.kinematic_viscosity);
            p = Some(match p {
                Some(p) => p - f,
                None => -f,
            });
        }
    }
    if terms.gravity {
        // -[h × g; m g] = [g × h; -m g] for the net (weight minus buoyancy) mass m and first
        // moment h
        let (m, h) = body.net;
        let (h, m) = (V3::splat(&h), T::splat(-m));
        p = Some(match p {
            Some(p) => S6::new(g.cross_add(&h, &p.w), g.scale_add(m, &p.v)),
            None => S6::new(g.cross(&h), g.scale(m)),
        });
    }
    if let Some(f) = fext {
        p = Some(match p {
            Some(p) => p - f,
            None => -f,
        });
    }
    p.unwrap_or_else(S6::zero)
}

/// The current `u_c` in base coordinates, or `None` in vacuum or still water.
#[inline]
pub(crate) fn base_current(model: &Model) -> Option<Vec3> {
    model.fluid.filter(|f| f.current != Vec3::zeros()).map(|f| f.current)
}

/// What a caller of [`rnea_t`] keeps of each body besides the torques (the scalar path
/// fills [`Data`]; a batch keeps nothing).
pub(crate) trait Record<T: Real> {
    /// Whether [`base`](Self::base) wants the base force (else it is not computed).
    const BASE: bool;
    /// Whether [`body`](Self::body) wants the true accelerations and gravity (else, in
    /// vacuum, gravity may ride in the accelerations).
    const KINEMATICS: bool;
    /// Body `i`'s placement, velocity, acceleration, gravity and current (forward pass).
    #[allow(clippy::too_many_arguments)]
    fn body(&mut self, i: usize, joint: &Joint, x: &Xf<T>, v: &S6<T>, a: &S6<T>, g: &V3<T>, u: Option<&V3<T>>);
    /// The force transmitted to body `i` through joint `i` (backward pass).
    fn force(&mut self, i: usize, f: &S6<T>);
    /// The force the base applies to body 0, base coordinates.
    fn base(&mut self, f: &S6<T>);
}

/// Keep nothing.
pub(crate) struct Nothing;

impl<T: Real> Record<T> for Nothing {
    const BASE: bool = false;
    const KINEMATICS: bool = false;
    #[inline(always)]
    fn body(&mut self, _: usize, _: &Joint, _: &Xf<T>, _: &S6<T>, _: &S6<T>, _: &V3<T>, _: Option<&V3<T>>) {}
    #[inline(always)]
    fn force(&mut self, _: usize, _: &S6<T>) {}
    #[inline(always)]
    fn base(&mut self, _: &S6<T>) {}
}

/// Fill a [`Data`]'s per-body fields.
struct Fill<'d>(&'d mut Data);

impl Record<f64> for Fill<'_> {
    const BASE: bool = true;
    const KINEMATICS: bool = true;
    #[inline(always)]
    fn body(&mut self, i: usize, joint: &Joint, x: &Xf<f64>, v: &S6<f64>, a: &S6<f64>, g: &V3<f64>, u: Option<&V3<f64>>) {
        let d = &mut *self.0;
        d.x[i] = joint.pose_t(x).into();
        d.v[i] = (*v).into();
        d.a[i] = (*a).into();
        d.g[i] = (*g).into();
        d.c[i] = join(&Vec3::zeros(), &u.map_or(Vec3::zeros(), |u| (*u).into()));
    }
    #[inline(always)]
    fn force(&mut self, i: usize, f: &S6<f64>) {
        self.0.f[i] = (*f).into();
    }
    #[inline(always)]
    fn base(&mut self, f: &S6<f64>) {
        self.0.f_base = (*f).into();
    }
}

/// Workspace of [`rnea_t`], `n` entries each.
#[derive(Clone, Debug, Default)]
pub(crate) struct RneaWork<T> {
    /// Each body's placement in its parent.
    pub x: Vec<Xf<T>>,
    /// The force each body needs, then (backward pass) the force through its joint.
    pub f: Vec<S6<T>>,
    /// Each body's velocity relative to the fluid (one state: its drag comes afterwards).
    pub vr: Vec<S6<T>>,
    /// The drag wrench on each body (one state).
    pub drag: Vec<S6<T>>,
}

impl<T: Real> RneaWork<T> {
    /// A workspace for `n` bodies.
    pub fn new(n: usize) -> Self {
        RneaWork {
            x: vec![Xf::Rz(T::zero(), T::zero()); n],
            f: vec![S6::zero(); n],
            vr: vec![S6::zero(); n],
            drag: vec![S6::zero(); n],
        }
    }
}

/// The recursion, over any [`Real`] (one state, or a state per lane): the torques `tau` of
/// the parts selected by `terms`, with `fext(i)` the external wrench on body `i`.
///
/// The drag is computed after the forward pass: for one state, every cylinder of the arm side
/// by side in SIMD lanes ([`bodies_drag`]); for a batch, whose lanes are states, the
/// cylinders two at a time ([`bodies_drag_lanes`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn rnea_t<T: Real, R: Record<T>>(
    model: &Model,
    q: &[T],
    qd: &[T],
    qdd: &[T],
    fext: impl Fn(usize) -> Option<S6<T>>,
    terms: Terms,
    work: &mut RneaWork<T>,
    tau: &mut [T],
    rec: &mut R,
) {
    let n = model.nv();
    let drag_after = terms.drag && model.fluid.is_some();
    // In vacuum the weight of every body is its rigid inertia times [0; g], so it can ride in
    // the accelerations as Featherstone's fictitious base acceleration a_0 = [0; -g], where
    // nobody records them. (Never in a fluid: the trick would accelerate the added mass.)
    let gravity_in_a = !R::KINEMATICS && terms.gravity && terms.inertia && model.fluid.is_none();
    let body_terms = Terms { drag: terms.drag && !drag_after, gravity: terms.gravity && !gravity_in_a, ..terms };
    let mut v = S6::zero();
    let mut a = S6::zero();
    let mut g = V3::splat(&model.gravity);
    let mut u = base_current(model).map(|u| V3::splat(&u));
    for i in 0..n {
        let joint = &model.joints[i];
        // X_i = X_J(q_i) ;  v_i = X_i v_{i-1} + S_i q̇_i ;  a_i = X_i a_{i-1} + S_i q̈_i + v_i ×m S_i q̇_i
        // (the base is still: for body 0, v_0 = S_0 q̇_0 and a_0 = S_0 q̈_0)
        let x = joint.xf_t(q[i]);
        if i == 0 {
            v = joint.motion_t(qd[0]);
            a = joint.motion_t(qdd[0]);
            if gravity_in_a {
                // X_0 [0; -g] = [0; -R_0ᵀ g]
                a.v -= joint.rot_to_child_t(&x, &g);
            }
        } else {
            v = joint.to_child_t(&x, &v) + joint.motion_t(qd[i]);
            a = joint.to_child_t(&x, &a) + joint.motion_t(qdd[i]) + joint.cross_motion_t(&v, qd[i]);
        }
        // g_i = Rᵀ g_{i-1} ;  u_i = Rᵀ u_{i-1} (the uniform current, a pure translation field)
        // (no closures in this loop: one left out of line would lose the batch's target features)
        if !gravity_in_a {
            g = joint.rot_to_child_t(&x, &g);
        }
        if let Some(ui) = u {
            u = Some(joint.rot_to_child_t(&x, &ui));
        }
        // f_i = I_i a_i + p_i(v_i, v_i - c_i)
        let body = &model.bodies[i];
        let ia = if !terms.inertia {
            None
        } else if body.wet {
            Some(mul6_c(&body.inertia, &a))
        } else {
            Some(mul_rigid_c(&body.rigid_body, &a))
        };
        work.f[i] = bias_force_t(model, i, &v, u.as_ref(), &g, fext(i), body_terms, ia);
        if drag_after {
            work.vr[i] = match u {
                Some(ui) => S6::new(v.w, v.v - ui),
                None => v,
            };
        }
        rec.body(i, joint, &x, &v, &a, &g, u.as_ref());
        work.x[i] = x;
    }
    if drag_after {
        // f_i -= f_drag,i(v_r,i)
        if T::LANES == 1 {
            bodies_drag(model, &work.vr, &mut work.drag);
        } else {
            bodies_drag_lanes(model, &work.vr, &mut work.drag);
        }
        for (f, d) in work.f.iter_mut().zip(&work.drag) {
            *f -= *d;
        }
    }
    for i in (0..n).rev() {
        // τ_i = S_iᵀ f_i ;  f_{i-1} += X_iᵀ f_i
        let joint = &model.joints[i];
        let f = work.f[i];
        tau[i] = joint.project_t(&f);
        rec.force(i, &f);
        if i > 0 {
            work.f[i - 1] += joint.to_parent_t(&work.x[i], &f);
        } else if R::BASE {
            rec.base(&joint.to_parent_t(&work.x[i], &f));
        }
    }
}

/// RNEA without size checks; fills `data.x, v, a, f, g, c, tau, f_base`.
pub(crate) fn rnea_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    fext: Option<&[Vec6]>,
    terms: Terms,
) {
    let mut work = std::mem::take(&mut data.work);
    let mut tau = std::mem::take(&mut data.tau);
    let fext = |i: usize| fext.map(|fe| S6::from(&fe[i]));
    rnea_t(model, q, qd, qdd, fext, terms, &mut work, tau.as_mut_slice(), &mut Fill(data));
    data.work = work;
    data.tau = tau;
}

/// Check optional external wrenches: one per body, finite.
pub(crate) fn check_fext(fext: Option<&[Vec6]>, n: usize) -> Result<()> {
    if let Some(fe) = fext {
        if fe.len() != n {
            return Err(Error::shape("fext", format!("({n}, 6)"), format!("({}, 6)", fe.len())));
        }
        if let Some(k) = fe.iter().position(|f| !f.iter().all(|x| x.is_finite())) {
            return Err(Error::value("fext", format!("row {k} is not finite")));
        }
    }
    Ok(())
}

/// Check the sizes of a state and optional external wrenches.
pub(crate) fn check_state(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], fext: Option<&[Vec6]>) -> Result<()> {
    let n = model.nv();
    check_len("q", q, n)?;
    check_len("qd", qd, n)?;
    check_len("qdd", qdd, n)?;
    check_fext(fext, n)
}

/// Recursive Newton–Euler: the joint torques `τ = D'(q) q̈ + H(q, q̇) + G(q) + T(q, q̇) - Jᵀ f_ext`
/// of the parts selected by `terms`. `fext[i]` is an external wrench on body `i`, body
/// coordinates, about the body origin. Fills `data` as [`Data`] documents.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    fext: Option<&[Vec6]>,
    terms: Terms,
) -> Result<&'d [f64]> {
    check_state(model, q, qd, qdd, fext)?;
    rnea_unchecked(model, data, q, qd, qdd, fext, terms);
    Ok(data.tau.as_slice())
}

/// Inverse dynamics, everything included: `τ = D'(q) q̈ + H(q, q̇) + G(q) + T(q, q̇)`.
///
/// ```
/// let arm = hydroarm::io::load_builtin("lin2010").unwrap();
/// let mut data = hydroarm::Data::new(&arm);
/// let tau = hydroarm::inverse_dynamics(&arm, &mut data, &[0.1, 0.2, 0.3], &[0.0; 3], &[0.0; 3]).unwrap();
/// assert_eq!(tau.len(), 3);
/// ```
pub fn inverse_dynamics<'d>(model: &Model, data: &'d mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<&'d [f64]> {
    rnea(model, data, q, qd, qdd, None, Terms::ALL)
}

/// `G(q)`: the torques that hold the arm still against weight and buoyancy (payload included).
pub fn gravity<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    let z = vec![0.0; model.nv()];
    rnea(model, data, q, &z, &z, None, GRAVITY)
}

/// `H(q, q̇)`: Coriolis and centrifugal torques, rigid and added mass (with a current, the
/// added-mass terms in the relative velocity, which remain at `q̇ = 0`). No weight, no drag.
pub fn bias<'d>(model: &Model, data: &'d mut Data, q: &[f64], qd: &[f64]) -> Result<&'d [f64]> {
    let z = vec![0.0; model.nv()];
    rnea(model, data, q, qd, &z, None, BIAS)
}

/// `T(q, q̇)`: the torques that overcome strip-theory drag (zero in vacuum).
pub fn drag<'d>(model: &Model, data: &'d mut Data, q: &[f64], qd: &[f64]) -> Result<&'d [f64]> {
    let z = vec![0.0; model.nv()];
    rnea(model, data, q, qd, &z, None, DRAG)
}

/// The wrench the arm applies to the vehicle it is mounted on, base frame, about the base
/// origin, `[moment; force]`, while it moves with `(q, q̇, q̈)`: minus the force the base
/// transmits to the first link through joint 1 (the fluid's forces on the links are not
/// included: they act on the links, not the base).
pub fn base_wrench(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<Vec6> {
    rnea(model, data, q, qd, qdd, None, Terms::ALL)?;
    Ok(-data.f_base)
}
