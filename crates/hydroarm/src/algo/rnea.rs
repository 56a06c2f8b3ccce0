//! Recursive Newton–Euler inverse dynamics on a tree, in water or in vacuum.

use super::coeffs::{BodyCoeffs, Coeffs};
use super::forces::{body_force_t, vehicle_force_t, weight_wrench, Terms, BIAS, DRAG, GRAVITY};
use super::floating::{check_quaternion, split_base};
use super::{check_len, Data};
use crate::error::{Error, Result};
use crate::joint::{placement_at, placements_t};
use crate::model::Model;
use crate::simd::Real;
use crate::spatial::{mul6_c, Vec6, S6, V3};

/// The recursion, over any [`Real`] (one state, or a state per lane): the torques
/// `data.tau` of the parts selected by `terms`, with `fext(i)` the external wrench on body `i`.
/// Fills `data.xf, v, a, g, current, vr, drag, f, tau`, and `f_base` unless `BATCH`.
///
/// A `BATCH` keeps nothing but the torques, so in vacuum gravity may ride in the
/// accelerations. The drag is computed after the forward pass, for all bodies at once
/// ([`drag_stage`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn rnea_t<T: Real, const BATCH: bool, C: Coeffs<T>>(
    coeffs: &C,
    data: &mut Data<T>,
    q: &[T],
    qd: &[T],
    qdd: &[T],
    fext: impl Fn(usize) -> Option<S6<T>>,
    terms: Terms,
) {
    // a chain carries each body's quantities to the next in registers
    if coeffs.model().chain {
        rnea_tree::<T, BATCH, true, C>(coeffs, data, q, qd, qdd, fext, terms)
    } else {
        rnea_tree::<T, BATCH, false, C>(coeffs, data, q, qd, qdd, fext, terms)
    }
}

/// [`rnea_t`] for a serial chain (`CHAIN`: `λ(i) = i - 1`) or any tree.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn rnea_tree<T: Real, const BATCH: bool, const CHAIN: bool, C: Coeffs<T>>(
    coeffs: &C,
    data: &mut Data<T>,
    q: &[T],
    qd: &[T],
    qdd: &[T],
    fext: impl Fn(usize) -> Option<S6<T>>,
    terms: Terms,
) {
    let model = coeffs.model();
    let n = model.dof();
    // a floating base moves: its state is in `data` (set by the checked entry points), its
    // wrench goes first in τ
    let floating = model.vehicle.is_some();
    let off = if floating { 6 } else { 0 };
    let drag_after = terms.drag && model.fluid.is_some();
    // In vacuum the weight of every body is its rigid inertia times [0; g], so it can ride in
    // the accelerations as Featherstone's fictitious base acceleration a_0 = [0; -g], where
    // nobody records them. (Never in a fluid: the trick would accelerate the added mass.)
    let gravity_in_a = BATCH && !floating && terms.gravity && terms.inertia && model.fluid.is_none();
    let body_terms = Terms { drag: terms.drag && !drag_after, gravity: terms.gravity && !gravity_in_a, ..terms };
    let current = coeffs.current();
    let (g0, u0) = if floating { (data.base_g, data.base_u) } else { (coeffs.gravity(), current.unwrap_or_else(V3::zero)) };
    let (v0, a0) = (data.base_v, data.base_a);
    // the previous body's v, a, g, u: its child's parent on a chain (and, before the first
    // body, the base's)
    let (mut v, mut a, mut g, mut u) = (v0, a0, g0, u0);
    // each slot as its own slice: disjoint, and of length n (no bounds checks, no reloads of
    // one Vec's header after a store through another)
    let (xf, vs, as_, fs, gs, cs) =
        (&mut data.xf[..n], &mut data.v[..n], &mut data.a[..n], &mut data.f[..n], &mut data.g[..n], &mut data.current[..n]);
    let (vr, drag, tau) = (&mut data.vr[..n], &mut data.drag[..n], &mut data.tau[off..off + n]);
    // X_i = X_J(q_i), every joint's
    placements_t(&model.joints, q, xf);
    for i in 0..n {
        let joint = &model.joints[i];
        let x = placement_at(joint, q[i], xf, i);
        // X_i = X_J(q_i) ;  v_i = X_i v_λ(i) + S_i q̇_i ;  a_i = X_i a_λ(i) + S_i q̈_i + v_i ×m S_i q̇_i
        // (a root on a still base: v_i = S_i q̇_i, a_i = S_i q̈_i, or X_i [0; -g] + S_i q̈_i
        // with gravity in the accelerations; on a floating base λ(i) is the vehicle, v_0, a_0)
        let parent = if CHAIN { i.checked_sub(1) } else { model.parents[i] };
        let (vp, ap, gp, up) = match parent {
            _ if CHAIN => (v, a, g, u),
            Some(p) => (vs[p], as_[p], gs[p], cs[p]),
            None => (v0, a0, g0, u0),
        };
        if parent.is_none() && !floating {
            v = joint.motion_t(qd[i]);
            a = joint.motion_t(qdd[i]);
            if gravity_in_a {
                a.v -= joint.rot_to_child_t(&x, &gp);
            }
        } else {
            v = joint.to_child_t(&x, &vp) + joint.motion_t(qd[i]);
            a = joint.to_child_t(&x, &ap) + joint.motion_t(qdd[i]) + joint.cross_motion_t(&v, qd[i]);
        }
        // g_i = Rᵀ g_λ(i) ;  u_i = Rᵀ u_λ(i) (the uniform current, a pure translation field)
        // (no closures in this loop: one left out of line would lose the batch's target features)
        if !gravity_in_a {
            g = joint.rot_to_child_t(&x, &gp);
        }
        if current.is_some() {
            u = joint.rot_to_child_t(&x, &up);
        }
        let ui = if current.is_some() { Some(&u) } else { None };
        // f_i = I_i a_i + p_i(v_i, v_i - c_i)
        let ia = if terms.inertia { Some(coeffs.body(i).inertia_mul(&a)) } else { None };
        fs[i] = body_force_t(coeffs, i, &v, ui, &g, fext(i), body_terms, ia);
        if drag_after {
            vr[i] = S6::new(v.w, v.v - u);
        }
        if !(BATCH && CHAIN) {
            // (a batch on a chain keeps no kinematics)
            vs[i] = v;
            as_[i] = a;
            gs[i] = g;
            cs[i] = u;
        }
    }
    if drag_after {
        // f_i -= f_drag,i(v_r,i)
        coeffs.drag_stage(vr, drag);
        for (f, d) in fs.iter_mut().zip(drag.iter()) {
            *f -= *d;
        }
    }
    let mut f_base = S6::zero();
    if !BATCH && terms.gravity && !floating {
        // a still base holds what is welded to it: -[h × g; m g]
        f_base = -weight_wrench(model.base_net, &g0);
    }
    for i in (0..n).rev() {
        // τ_i = S_iᵀ f_i ;  f_λ(i) += X_iᵀ f_i
        let joint = &model.joints[i];
        let f = fs[i];
        tau[i] = joint.project_t(&f);
        match if CHAIN { i.checked_sub(1) } else { model.parents[i] } {
            Some(p) => {
                let fp = joint.to_parent_t(&xf[i], &f);
                fs[p] += fp;
            }
            None if !BATCH => f_base += joint.to_parent_t(&xf[i], &f),
            None => {}
        }
    }
    if !BATCH {
        data.f_base = f_base;
    }
    if let (false, Some(vehicle)) = (BATCH, &model.vehicle) {
        // f_0 = I_0 a_0 + p_0(v_0, v_0 - c_0) + Σ_roots X_iᵀ f_i: the wrench on the vehicle,
        // [force; moment] first in τ
        let ui = if current.is_some() { Some(&u0) } else { None };
        let ia = if terms.inertia { Some(mul6_c(&vehicle.body.inertia, &a0)) } else { None };
        let f0 = vehicle_force_t(model, &vehicle.body, &v0, ui, &g0, terms, ia) + f_base;
        let t = &mut data.tau[..6];
        t[..3].copy_from_slice(&f0.v.0);
        t[3..].copy_from_slice(&f0.w.0);
    }
}

/// RNEA without size checks, for one state; fills `data` as [`rnea_t`] says.
pub(crate) fn rnea_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    fext: Option<&[Vec6]>,
    terms: Terms,
) {
    // (a floating base's state goes into `data`; the joints' parts come back)
    let (q, qd, qdd) = split_base(model, data, q, Some(qd), Some(qdd));
    rnea_one(model, data, q, qd, qdd, fext, terms);
}

crate::simd::dispatch::one_state_tiers! {
    /// [`rnea_t`] for one state, at the CPU's tier.
    fn rnea_one = rnea_plain | rnea_avx2 | rnea_avx512(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64], fext: Option<&[Vec6]>, terms: Terms) {
        let fext = |i: usize| fext.map(|fe| S6::from(&fe[i]));
        rnea_t::<f64, false, Model>(model, data, q, qd, qdd, fext, terms);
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
    check_q(model, q)?;
    check_len("qd", qd, model.nv())?;
    check_len("qdd", qdd, model.nv())?;
    check_fext(fext, model.dof())
}

/// Check a configuration: `nq` finite values, a floating base's quaternion of unit norm.
pub(crate) fn check_q(model: &Model, q: &[f64]) -> Result<()> {
    check_len("q", q, model.nq())?;
    if model.floating() {
        check_quaternion(q)?;
    }
    Ok(())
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
    Ok(&data.tau)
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
/// transmits to its child links through their joints, and to the links welded to it (their
/// weight minus buoyancy). The fluid's forces on the moving links are not included: they act
/// on the links, not the base. On a floating base the links welded to it are part of the
/// vehicle (its body, its entry of `τ`): the wrench is the moving arm's on that body, and
/// `q̇, q̈` include the vehicle's motion.
pub fn base_wrench(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<Vec6> {
    rnea(model, data, q, qd, qdd, None, Terms::ALL)?;
    Ok(-Vec6::from(data.f_base))
}
