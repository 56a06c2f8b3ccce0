//! The body forces, one stage that RNEA, ABA and the torque breakdown call: weight and
//! buoyancy, the rigid and added-mass velocity terms (Kirchhoff's equations, in the velocity
//! relative to the current) and strip-theory drag. The hydrodynamic kernels themselves
//! ([`crate::hydro`]) see only local quantities: a cylinder, a relative velocity.
//!
//! Gravity is *not* the fictitious base acceleration `a₀ = -g` of dry RNEA: that trick would
//! also accelerate the added mass. Weight and buoyancy enter as body forces instead,
//! `w_i = [h_i × g_i; m_i g_i]` with `(m_i, h_i)` the net (weight minus displaced fluid) mass
//! and first moment (`BodyDynamics::net`). Hydrodynamic forces follow Kirchhoff's equations
//! in the velocity relative to the fluid (Fossen 2011, §6.4 and §10.3).

use super::coeffs::{BodyCoeffs, Coeffs, ModelBody};
use crate::hydro::lumped_damping_t;
use crate::model::{BodyDynamics, Model};
use crate::simd::Real;
use crate::spatial::{mul6_c, mul6_lin_c, mul_rigid_c, RigidInertia, Vec3, S6, V3};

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

/// The terms of `gravity`: `G(q)`, taken at `q̇ = q̈ = 0`.
pub const GRAVITY: Terms = Terms { inertia: false, velocity: false, gravity: true, drag: false };
/// The terms of `bias`: `H(q, q̇)`, taken at `q̈ = 0`.
pub const BIAS: Terms = Terms { inertia: true, velocity: true, gravity: false, drag: false };
/// The terms of `drag`: `T(q, q̇)`, taken at `q̈ = 0`.
pub const DRAG: Terms = Terms { inertia: false, velocity: false, gravity: false, drag: true };

/// The current `u_c` in base coordinates, or `None` in vacuum or still water.
#[inline]
pub(crate) fn base_current(model: &Model) -> Option<Vec3> {
    model.fluid.filter(|f| f.current != Vec3::zeros()).map(|f| f.current)
}

/// Everything acting on body `i` but its inertia times acceleration, as the force the body
/// needs: `p_i = v ×* (I_rb v) + M_A (v ×m c) + v_r ×* (M_A v_r) - w_i - f_drag(v_r) - f_ext`,
/// with `c = [0; u_c]` the current and `v_r = v - c` the velocity relative to the fluid.
/// (`M_A (v ×m c)` is the rate of change of the current's body-frame components: the fluid
/// velocity is constant in the base frame, so `ν̇_r = a + v ×m c`, and `v ×m c = [0; ω × u_c]`.)
/// `u` is the current `u_c` in body coordinates; without one (`None`) the velocity terms are
/// `v ×* ((I_rb + M_A) v)`. Drag is included here only where `terms.drag` asks (the callers
/// take one state's drag for all bodies at once, [`drag_stage`]). The result is added to `p`
/// (`None`: nothing yet), over any [`Real`], with the coefficients `c` of one model or of a
/// model per lane.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn body_force_t<T: Real, C: Coeffs<T>>(
    c: &C,
    i: usize,
    v: &S6<T>,
    u: Option<&V3<T>>,
    g: &V3<T>,
    fext: Option<S6<T>>,
    terms: Terms,
    p: Option<S6<T>>,
) -> S6<T> {
    wet_force_t(&c.body(i), v, u, g, fext, terms, p)
}

/// [`body_force_t`] for a floating base's vehicle (`body` its dynamics, its cylinders those of
/// [`Model::base`]), drag included where `terms.drag` asks.
#[inline(always)]
pub(crate) fn vehicle_force_t<T: Real>(
    model: &Model,
    body: &BodyDynamics,
    v: &S6<T>,
    u: Option<&V3<T>>,
    g: &V3<T>,
    terms: Terms,
    p: Option<S6<T>>,
) -> S6<T> {
    let body = ModelBody { body, cylinders: &model.base.cylinders, fluid: model.fluid.as_ref() };
    wet_force_t(&body, v, u, g, None, terms, p)
}

/// The force a body needs, as [`body_force_t`] says, from its coefficients.
#[inline(always)]
fn wet_force_t<T: Real>(
    body: &impl BodyCoeffs<T>,
    v: &S6<T>,
    u: Option<&V3<T>>,
    g: &V3<T>,
    fext: Option<S6<T>>,
    terms: Terms,
    mut p: Option<S6<T>>,
) -> S6<T> {
    let vr = match u {
        Some(u) => {
            let vr = S6::new(v.w, v.v - *u);
            if terms.velocity {
                let h = body.rigid_mul(v);
                // (no closures here: one left out of line would lose the caller's target features)
                let mut q = match p {
                    Some(p) => v.cross_force_add(&h, &p),
                    None => v.cross_force(&h),
                };
                q += body.added_lin_mul(&v.w.cross(u));
                p = Some(vr.cross_force_add(&body.added_mul(&vr), &q));
            }
            vr
        }
        None => {
            if terms.velocity {
                // (I_rb + M_A) v, in one product when the body is wet
                let h = body.inertia_mul(v);
                p = Some(match p {
                    Some(p) => v.cross_force_add(&h, &p),
                    None => v.cross_force(&h),
                });
            }
            *v
        }
    };
    if terms.drag {
        p = body.sub_drag(&vr, p);
    }
    if terms.gravity {
        // -[h × g; m g] = [g × h; -m g] for the net (weight minus buoyancy) mass m and first
        // moment h
        let (m, h) = body.neg_net();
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

/// `drag[i]`: the drag of every body from its relative velocity `vr[i]`, all
/// cylinders of the arm at once — side by side in SIMD lanes for one state, two at a time
/// for a batch whose lanes are states — then the lumped bodies' damping.
#[inline(always)]
pub(crate) fn drag_stage<T: Real>(model: &Model, vr: &[S6<T>], drag: &mut [S6<T>]) {
    if T::LANES == 1 {
        model.drag_pack.drag(vr, drag);
    } else {
        model.drag_pack.drag_lanes(vr, drag);
    }
    for (i, body) in model.bodies.iter().enumerate() {
        for d in &body.damping {
            drag[i] += lumped_damping_t(d, &vr[i]);
        }
    }
}

/// Gravity wrench `[h × g; m g]` of a mass `m` with first moment `h = m c`, body coordinates.
#[inline(always)]
pub(crate) fn weight_wrench<T: Real>((m, h): (f64, Vec3), g: &V3<T>) -> S6<T> {
    S6::new(V3::splat(&h).cross(g), g.scale(T::splat(m)))
}

/// `I a + v ×* (I v)` for a rigid inertia.
#[inline(always)]
fn rigid_force<T: Real>(r: &RigidInertia, a: &S6<T>, v: &S6<T>) -> S6<T> {
    v.cross_force_add(&mul_rigid_c(r, v), &mul_rigid_c(r, a))
}

/// A body's force split by physical origin, in the order of
/// [`TERM_NAMES`](super::TERM_NAMES), from its velocity `v`, its accelerations due to `q̈`
/// (`aq`) and to the velocities (`av`), gravity `g`, the current `u` and the drag `drag`
/// (all body coordinates; `u` is `None` in still water, where `v_r = v`): the rigid link's
/// `I a^q` and `I a^v + v ×* I v`, its weight, its buoyancy, the added mass's
/// `M_A (a + v ×m c) + v_r ×* (M_A v_r)`, the drag, and the payload's inertia, weight and
/// buoyancy. They sum to what RNEA's body force is.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn body_parts_t<T: Real>(
    body: &BodyDynamics,
    v: &S6<T>,
    aq: &S6<T>,
    av: &S6<T>,
    g: &V3<T>,
    u: Option<&V3<T>>,
    drag: &S6<T>,
) -> [S6<T>; 7] {
    let a = *aq + *av;
    let lr = &body.link_rigid;
    let link_coriolis = v.cross_force_add(&mul_rigid_c(lr, v), &mul_rigid_c(lr, av));
    let added = match (body.wet, u) {
        (false, _) => S6::zero(),
        (true, Some(u)) => {
            let vr = S6::new(v.w, v.v - *u);
            vr.cross_force_add(&mul6_c(&body.added, &vr), &(mul6_c(&body.added, &a) + mul6_lin_c(&body.added, &v.w.cross(u))))
        }
        // still water: v_r = v and no current term
        (true, None) => v.cross_force_add(&mul6_c(&body.added, v), &mul6_c(&body.added, &a)),
    };
    // (only the payload's body holds a mass there)
    let payload = if body.payload_rigid.m > 0.0 {
        rigid_force(&body.payload_rigid, &a, v) - weight_wrench(body.payload_weight, g) + weight_wrench(body.payload_buoyancy, g)
    } else {
        S6::zero()
    };
    [
        mul_rigid_c(lr, aq),
        link_coriolis,
        -weight_wrench(body.weight, g),
        weight_wrench(body.buoyancy, g),
        added,
        -*drag,
        payload,
    ]
}
