//! Recursive Newton–Euler inverse dynamics, in water or in vacuum.
//!
//! Gravity is *not* the fictitious base acceleration `a₀ = -g` of dry RNEA: that trick would
//! also accelerate the added mass. Weight and buoyancy enter as body forces instead,
//! `w_i = [h_i × g_i; m_i g_i]` with `(m_i, h_i)` the net (weight minus displaced fluid) mass
//! and first moment (`BodyDynamics::net`). Hydrodynamic forces follow Kirchhoff's equations
//! in the velocity relative to the fluid (Fossen 2011, §6.4 and §10.3).

use super::check_len;
use crate::error::{Error, Result};
use crate::hydro::cylinder_drag;
use crate::model::{weight_wrench, Data, Model};
use crate::spatial::{ang, cross_force, join, lin, mul6, mul6_lin, Vec3, Vec6};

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

/// Everything acting on body `i` but its inertia times acceleration, as the force the body
/// needs: `p_i = v ×* (I_rb v) + M_A (v ×m c) + v_r ×* (M_A v_r) - w_i - f_drag(v_r) - f_ext`,
/// with `c = [0; u_c]` the current and `v_r = v - c` the velocity relative to the fluid.
/// (`M_A (v ×m c)` is the rate of change of the current's body-frame components: the fluid
/// velocity is constant in the base frame, so `ν̇_r = a + v ×m c`, and `v ×m c = [0; ω × u_c]`.)
/// `u` is the current `u_c` in body coordinates; without one (`None`) the velocity terms are
/// `v ×* ((I_rb + M_A) v)`.
#[inline(always)]
pub(crate) fn bias_force(
    model: &Model,
    i: usize,
    v: &Vec6,
    u: Option<&Vec3>,
    g: &Vec3,
    fext: Option<&Vec6>,
    terms: Terms,
) -> Vec6 {
    let body = &model.bodies[i];
    let mut p = Vec6::zeros();
    let vr = match u {
        Some(u) => {
            let vr = join(&ang(v), &(lin(v) - u));
            if terms.velocity {
                p += cross_force(v, &body.rigid_body.mul(v))
                    + mul6_lin(&body.added, &ang(v).cross(u))
                    + cross_force(&vr, &mul6(&body.added, &vr));
            }
            vr
        }
        None => {
            if terms.velocity {
                // (I_rb + M_A) v, in one product when the body is wet
                let h = if body.wet { mul6(&body.inertia, v) } else { body.rigid_body.mul(v) };
                p += cross_force(v, &h);
            }
            *v
        }
    };
    if let (true, Some(fluid)) = (terms.drag, &model.fluid) {
        for cyl in &model.links[i].cylinders {
            p -= cylinder_drag(cyl, &vr, fluid.density, fluid.kinematic_viscosity);
        }
    }
    if terms.gravity {
        p -= weight_wrench(body.net, g);
    }
    if let Some(f) = fext {
        p -= f;
    }
    p
}

/// The current `u_c` in base coordinates, or `None` in vacuum or still water.
#[inline]
pub(crate) fn base_current(model: &Model) -> Option<Vec3> {
    model.fluid.filter(|f| f.current != Vec3::zeros()).map(|f| f.current)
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
    let n = model.nv();
    let (mut v, mut a) = (Vec6::zeros(), Vec6::zeros());
    let mut g = model.gravity;
    let mut u = base_current(model);
    for i in 0..n {
        let joint = &model.joints[i];
        // X_i = X_J(q_i) ;  v_i = X_i v_{i-1} + S_i q̇_i ;  a_i = X_i a_{i-1} + S_i q̈_i + v_i ×m S_i q̇_i
        let x = joint.placement(q[i]);
        v = x.motion_to_child(&v) + joint.motion(qd[i]);
        a = x.motion_to_child(&a) + joint.motion(qdd[i]) + joint.cross_motion(&v, qd[i]);
        // g_i = Rᵀ g_{i-1} ;  u_i = Rᵀ u_{i-1} (the uniform current, a pure translation field)
        g = x.r.tr_mul(&g);
        u = u.map(|u| x.r.tr_mul(&u));
        // f_i = I_i a_i + p_i(v_i, v_i - c_i)
        let mut f = bias_force(model, i, &v, u.as_ref(), &g, fext.map(|fe| &fe[i]), terms);
        if terms.inertia {
            let body = &model.bodies[i];
            f += if body.wet { mul6(&body.inertia, &a) } else { body.rigid_body.mul(&a) };
        }
        data.x[i] = x;
        data.v[i] = v;
        data.a[i] = a;
        data.g[i] = g;
        data.c[i] = join(&Vec3::zeros(), &u.unwrap_or_default());
        data.f[i] = f;
    }
    for i in (0..n).rev() {
        // τ_i = S_iᵀ f_i ;  f_{i-1} += X_iᵀ f_i
        data.tau[i] = model.joints[i].project(&data.f[i]);
        let f_parent = data.x[i].force_to_parent(&data.f[i]);
        if i > 0 {
            data.f[i - 1] += f_parent;
        } else {
            data.f_base = f_parent;
        }
    }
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
    rnea(model, data, q, &z, &z, None, Terms { inertia: false, velocity: false, gravity: true, drag: false })
}

/// `H(q, q̇)`: Coriolis and centrifugal torques, rigid and added mass (with a current, the
/// added-mass terms in the relative velocity, which remain at `q̇ = 0`). No weight, no drag.
pub fn bias<'d>(model: &Model, data: &'d mut Data, q: &[f64], qd: &[f64]) -> Result<&'d [f64]> {
    let z = vec![0.0; model.nv()];
    rnea(model, data, q, qd, &z, None, Terms { inertia: true, velocity: true, gravity: false, drag: false })
}

/// `T(q, q̇)`: the torques that overcome strip-theory drag (zero in vacuum).
pub fn drag<'d>(model: &Model, data: &'d mut Data, q: &[f64], qd: &[f64]) -> Result<&'d [f64]> {
    let z = vec![0.0; model.nv()];
    rnea(model, data, q, qd, &z, None, Terms { inertia: false, velocity: false, gravity: false, drag: true })
}

/// The wrench the arm applies to the vehicle it is mounted on, base frame, about the base
/// origin, `[moment; force]`, while it moves with `(q, q̇, q̈)`: minus the force the base
/// transmits to the first link through joint 1 (the fluid's forces on the links are not
/// included: they act on the links, not the base).
pub fn base_wrench(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<Vec6> {
    rnea(model, data, q, qd, qdd, None, Terms::ALL)?;
    Ok(-data.f_base)
}
