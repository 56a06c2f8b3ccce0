//! The joint torques split into named physical parts that sum to the inverse dynamics.

use super::floating::{from_free_flyer, split_base, to_free_flyer};
use super::forces::{base_current, body_parts_t, drag_stage, vehicle_force_t, DRAG};
use super::rnea::check_state;
use super::Data;
use crate::error::Result;
use crate::joint::{placement_at, placements_t};
use crate::model::Model;
use crate::simd::{F64x2, F64x4, Real};
use crate::spatial::{S6, V3};

/// Names of the parts, in the order of [`TorqueTerms::parts`].
pub const TERM_NAMES: [&str; 7] =
    ["rigid_inertia", "rigid_coriolis", "gravity", "buoyancy", "added_mass", "drag", "payload"];

/// Joint torques by physical origin; the parts sum to [`inverse_dynamics`](super::inverse_dynamics).
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueTerms {
    /// One vector of `n` torques per name in [`TERM_NAMES`]:
    /// rigid links' `M(q) q̈`; their Coriolis and centrifugal `C(q, q̇) q̇`; the links' weight;
    /// the links' buoyancy; every added-mass term (acceleration and velocity, relative to
    /// the current); strip drag; the payload (inertia, weight and buoyancy).
    pub parts: [Vec<f64>; 7],
}

crate::simd::dispatch::one_state_tiers! {
    /// Split `τ(q, q̇, q̈)` into the parts of [`TERM_NAMES`], written into `out` (`7 × n`,
    /// part by part), without size checks, at the CPU's tier. One forward pass computes the
    /// body velocities, gravity and current in body axes, and the drag of all bodies at once
    /// ([`terms_kinematics`]); a second the accelerations due to `q̈` alone (`a^q`) and to
    /// the velocities alone (`a^v`, with `a = a^q + a^v`) and each part's body forces; one
    /// backward pass projects them.
    fn torque_terms_into = terms_plain | terms_avx2 | terms_avx512(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        let (qj, qdj, _) = split_base(model, data, q, Some(qd), None);
        terms_kinematics(model, data, qj, qdj, true);
        terms_parts(model, data, qd, qdd, true, out);
    }
}

/// The breakdown of many states, `(q, q̇, q̈)` row-major (`rows × nq`, `rows × nv`,
/// `rows × nv`), into `out` (`rows × 7 nv`: each row its parts, part by part, as
/// [`torque_terms_into`] writes one), without size checks: a state per SIMD lane, four at a
/// time with AVX2 and FMA, else two. `work` is its workspace.
///
/// Not eight: this runs in short blocks between the one-state code of a simulation, and
/// there bursts of AVX-512 cost more than they give (the seed run with its breakdown,
/// `examples/bench_simulate`: 22.1–22.8 ms at eight lanes, 20.2–20.8 ms at four; Xeon
/// family 6 model 167).
///
/// `given` brings what a simulation's plant has just computed at each row's `(q, q̇)`, for
/// the breakdown to take instead of computing it again; `out` takes whole rows, or each
/// part's joints' entries alone ([`TermsOut`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn torque_terms_rows(
    model: &Model,
    work: &mut TermsWork,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    given: &Given<'_>,
    out: TermsOut<'_>,
) {
    #[cfg(target_arch = "x86_64")]
    if work.four {
        // SAFETY: the CPU runs AVX2 and FMA (`TermsWork::new` asked).
        return unsafe { terms_rows_w4(model, work, q, qd, qdd, given, out) };
    }
    let w2 = work.w2.get_or_insert_with(|| Data::new(model));
    terms_rows(model, w2, &mut work.one, &mut work.lanes2, q, qd, qdd, given, out);
}

/// Where [`torque_terms_rows`] writes.
pub(crate) enum TermsOut<'a> {
    /// `rows × 7 nv`: each row its parts, part by part, as [`torque_terms_into`] writes one.
    Rows(&'a mut [f64]),
    /// Each part's joints' entries appended to its series (`[TERM_NAMES.len()]` or more),
    /// row after row, straight from the lanes: a simulation records the joints' alone (a
    /// floating base's entries are not computed).
    Joints(&'a mut [Vec<f64>]),
}

/// What [`torque_terms_rows`] may be given of each row, as `Data` holds it after an ABA or
/// RNEA at the row's `(q, q̇)`.
#[derive(Clone, Copy, Default)]
pub(crate) struct Given<'a> {
    /// The body drag wrenches (`rows × 6 n`, body by body, `[n; f]` in body axes: `Data::drag`).
    pub drag: Option<&'a [f64]>,
    /// A floating base's gravity, current and velocity in its axes (`rows × 12`:
    /// `Data::base_g`, `base_u`, `base_v` as `[ω; v]`).
    pub base: Option<&'a [f64]>,
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn terms_rows_w4(
    model: &Model,
    work: &mut TermsWork,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    given: &Given<'_>,
    out: TermsOut<'_>,
) {
    let w4 = work.w4.get_or_insert_with(|| Data::new(model));
    terms_rows(model, w4, &mut work.one, &mut work.lanes4, q, qd, qdd, given, out);
}

/// The workspaces of [`torque_terms_rows`]: its recursion's at the width it runs (made at
/// first use), a state's (for each lane's base state) and the lanes' inputs and outputs.
pub(crate) struct TermsWork {
    /// Four lanes (the CPU runs AVX2 and FMA), else two.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    four: bool,
    w2: Option<Data<F64x2>>,
    w4: Option<Data<F64x4>>,
    one: Data,
    lanes2: Vec<F64x2>,
    lanes4: Vec<F64x4>,
}

impl TermsWork {
    pub(crate) fn new(model: &Model) -> TermsWork {
        TermsWork { four: crate::simd::dispatch::has_avx2_fma(), w2: None, w4: None, one: Data::new(model), lanes2: vec![], lanes4: vec![] }
    }

    /// Two lanes, as on a CPU without AVX2 (for the tests).
    #[cfg(test)]
    pub(crate) fn two_lanes(model: &Model) -> TermsWork {
        TermsWork { four: false, ..TermsWork::new(model) }
    }
}

/// [`torque_terms_rows`] at `T::LANES` lanes: rows taken `T::LANES` at a time into lane
/// vectors (the last group padded with its last row), each lane's base state read by
/// [`split_base`], the recursion over the lanes, and each lane written back to its row.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn terms_rows<T: Real>(
    model: &Model,
    data: &mut Data<T>,
    one: &mut Data,
    lanes: &mut Vec<T>,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    given: &Given<'_>,
    mut out: TermsOut<'_>,
) {
    let (nq, nv, n) = (model.nq(), model.nv(), model.dof());
    let drag = given.drag;
    let off = nv - n;
    let m = TERM_NAMES.len() * nv;
    let rows = q.len() / nq;
    let joints_only = matches!(out, TermsOut::Joints(_));
    let w = T::LANES;
    lanes.clear();
    lanes.resize(nq + 2 * nv + m, T::zero());
    let (lq, rest) = lanes.split_at_mut(nq);
    let (lqd, rest) = rest.split_at_mut(nv);
    let (lqdd, lout) = rest.split_at_mut(nv);
    for r0 in (0..rows).step_by(w) {
        let row = |k: usize| (r0 + k).min(rows - 1);
        for (x, l, width) in [(q, &mut *lq, nq), (qd, &mut *lqd, nv), (qdd, &mut *lqdd, nv)] {
            for (j, lj) in l.iter_mut().enumerate() {
                *lj = T::from_fn(|k| x[row(k) * width + j]);
            }
        }
        if off > 0 {
            // each lane's base: its pose, gravity and current in its axes, its velocity
            // (room for eight lanes, the widest type)
            const MAX_LANES: usize = 8;
            debug_assert!(w <= MAX_LANES);
            let mut g = [[0.0; 3]; MAX_LANES];
            let mut u = [[0.0; 3]; MAX_LANES];
            let mut v = [[0.0; 6]; MAX_LANES];
            for k in 0..w {
                let r = row(k);
                match given.base {
                    Some(b) => {
                        let b = &b[r * 12..(r + 1) * 12];
                        g[k] = [b[0], b[1], b[2]];
                        u[k] = [b[3], b[4], b[5]];
                        v[k] = [b[6], b[7], b[8], b[9], b[10], b[11]];
                    }
                    None => {
                        split_base(model, one, &q[r * nq..(r + 1) * nq], Some(&qd[r * nv..(r + 1) * nv]), None);
                        (g[k], u[k], v[k]) = (one.base_g.0, one.base_u.0, one.base_v.to_array());
                    }
                }
            }
            data.base_g = V3(std::array::from_fn(|c| T::from_fn(|k| g[k][c])));
            data.base_u = V3(std::array::from_fn(|c| T::from_fn(|k| u[k][c])));
            data.base_v = S6::from_array(std::array::from_fn(|c| T::from_fn(|k| v[k][c])));
        }
        terms_kinematics(model, data, &lq[nq - n..], &lqd[off..], drag.is_none());
        if let Some(drag) = drag {
            for (i, d) in data.drag[..n].iter_mut().enumerate() {
                let at = |c: usize| T::from_fn(|k| drag[row(k) * 6 * n + 6 * i + c]);
                *d = S6::from_array([at(0), at(1), at(2), at(3), at(4), at(5)]);
            }
        }
        terms_parts(model, data, lqd, lqdd, !joints_only, lout);
        let filled = w.min(rows - r0);
        match &mut out {
            TermsOut::Rows(out) => {
                for k in 0..filled {
                    let o = &mut out[(r0 + k) * m..(r0 + k + 1) * m];
                    for (o, l) in o.iter_mut().zip(lout.iter()) {
                        *o = l.lane(k);
                    }
                }
            }
            TermsOut::Joints(series) => {
                for (series, part) in series.iter_mut().zip(lout.chunks_exact(nv)) {
                    let part = &part[off..];
                    for k in 0..filled {
                        series.extend(part.iter().map(|l| l.lane(k)));
                    }
                }
            }
        }
    }
}

/// `data.xf, v, g, current, vr`, and `drag` (`with_drag`) at the joints' `(q, q̇)`, over any
/// [`Real`]; a floating base's state is in `data` already (`base_g, base_u, base_v`).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn terms_kinematics<T: Real>(model: &Model, data: &mut Data<T>, q: &[T], qd: &[T], with_drag: bool) {
    let n = model.dof();
    let floating = model.floating();
    let (g0, u0, v0) = if floating {
        (data.base_g, data.base_u, data.base_v)
    } else {
        (V3::splat(&model.gravity), base_current(model).map_or_else(V3::zero, |u| V3::splat(&u)), S6::zero())
    };
    placements_t(&model.joints, q, &mut data.xf);
    for i in 0..n {
        let joint = &model.joints[i];
        // v_i = X v_λ + S q̇ ;  g_i = Rᵀ g_λ ;  u_i = Rᵀ u_λ   (λ of a root: the base, v_0)
        let x = placement_at(joint, q[i], &mut data.xf, i);
        let (vp, gp, up) = match model.parents[i] {
            Some(p) => (data.v[p], data.g[p], data.current[p]),
            None => (v0, g0, u0),
        };
        let v = joint.to_child_t(&x, &vp) + joint.motion_t(qd[i]);
        let (g, u) = (joint.rot_to_child_t(&x, &gp), joint.rot_to_child_t(&x, &up));
        data.v[i] = v;
        data.g[i] = g;
        data.current[i] = u;
        data.vr[i] = S6::new(v.w, v.v - u);
    }
    // (without: the caller has them)
    if with_drag {
        if model.fluid.is_some() {
            drag_stage(model, &data.vr, &mut data.drag);
        } else {
            data.drag.iter_mut().for_each(|d| *d = S6::zero());
        }
    }
}

/// The accelerations, each part's body forces and their projection, from the kinematics in
/// `data`, over any [`Real`]; `qd`, `qdd` and `out` are of `nv` (`7 × nv`, part by part), a
/// floating base's six entries first in each (left as they were unless `base`).
#[inline(always)]
fn terms_parts<T: Real>(model: &Model, data: &mut Data<T>, qd: &[T], qdd: &[T], base: bool, out: &mut [T]) {
    let n = model.dof();
    let nv = model.nv();
    let off = nv - n;
    let base = base && off > 0;
    // a floating base's acceleration a_0 (given) belongs with q̈'s part
    let a0 = if off > 0 { from_free_flyer(&qdd[..6]) } else { S6::zero() };
    let (qd, qdd) = (&qd[off..], &qdd[off..]);
    // still water, fixed base: no current in any body's axes
    let still = !model.floating() && base_current(model).is_none();
    for i in 0..n {
        // a^q_i = X a^q_λ + S q̈ ;  a^v_i = X a^v_λ + v_i ×m S q̇   (λ of a root: a^q_0 = a_0, a^v_0 = 0)
        let joint = &model.joints[i];
        let x = &data.xf[i];
        let (aq, av) = match model.parents[i] {
            Some(p) => (joint.to_child_t(x, &data.aq[p]) + joint.motion_t(qdd[i]), joint.to_child_t(x, &data.av[p])),
            None => (joint.to_child_t(x, &a0) + joint.motion_t(qdd[i]), S6::zero()),
        };
        let av = av + joint.cross_motion_t(&data.v[i], qd[i]);
        data.aq[i] = aq;
        data.av[i] = av;
        data.parts[i] =
            body_parts_t(&model.bodies[i], &data.v[i], &aq, &av, &data.g[i], (!still).then_some(&data.current[i]), &data.drag[i]);
    }
    // the vehicle's own parts, with its drag
    let mut base_parts = [S6::zero(); 7];
    if let (Some(vehicle), true) = (&model.vehicle, base) {
        let (v0, g0, u0) = (data.base_v, data.base_g, data.base_u);
        let drag0 = -vehicle_force_t(model, &vehicle.body, &v0, Some(&u0), &g0, DRAG, None);
        base_parts = body_parts_t(&vehicle.body, &v0, &a0, &S6::zero(), &g0, Some(&u0), &drag0);
    }
    for i in (0..n).rev() {
        // τ^k_i = S_iᵀ f^k_i ;  f^k_λ(i) += X_iᵀ f^k_i, for each part k
        let joint = &model.joints[i];
        // (the parent's slot before the body's: `p < i`; borrowed, not copied — seven lane
        // vectors of six are a kilobyte and more)
        let (before, from) = data.parts.split_at_mut(i);
        let parts = &from[0];
        for (k, f) in parts.iter().enumerate() {
            out[k * nv + off + i] = joint.project_t(f);
        }
        match model.parents[i] {
            Some(p) => {
                let x = &data.xf[i];
                for (f, fp) in parts.iter().zip(before[p].iter_mut()) {
                    *fp += joint.to_parent_t(x, f);
                }
            }
            None if base => {
                for (k, f) in parts.iter().enumerate() {
                    base_parts[k] += joint.to_parent_t(&data.xf[i], f);
                }
            }
            None => {}
        }
    }
    if base {
        for (k, f) in base_parts.iter().enumerate() {
            to_free_flyer(f, &mut out[k * nv..k * nv + 6]);
        }
    }
}

/// Split `τ(q, q̇, q̈)` into the parts of [`TorqueTerms`].
pub fn torque_terms(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<TorqueTerms> {
    check_state(model, q, qd, qdd, None)?;
    let n = model.nv();
    let mut out = vec![0.0; 7 * n];
    torque_terms_into(model, data, q, qd, qdd, &mut out);
    let mut parts: [Vec<f64>; 7] = Default::default();
    for (k, p) in parts.iter_mut().enumerate() {
        *p = out[k * n..(k + 1) * n].to_vec();
    }
    Ok(TorqueTerms { parts })
}
