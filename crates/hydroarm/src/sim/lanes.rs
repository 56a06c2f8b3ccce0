//! Runs in SIMD lanes: a group of runs of one arm — the same model, step, length, controller
//! law, rate and model, and drives; each its own reference, gains and initial state — one
//! run per lane, advanced together by RK4. The same loop as [`super::simulate`]'s on a fixed
//! base (a tick: the demand from the state and the reference, the drives' limits, the held
//! torque; RK4 steps to the next tick, the derivative recorded at a sample reused as the next
//! step's first stage), with the dynamics (ABA, the controller's RNEA) over [`Real`] lanes
//! and the per-run parts (reference, friction, limits, the summary) lane by lane.
//!
//! A group gives only its runs' [`RunSummary`]s, accumulated as it goes. Where a lane meets
//! anything the single run would stop on (a state or a torque that is not finite), the
//! group's runs are left to [`super::simulate`], which says what and when.

use super::batch::{RunSummary, SummaryAcc};
use super::control::{Law, ModelChoice};
use super::{Integrator, Simulation};
use crate::algo::aba::aba_t;
use crate::algo::batch::best_width;
use crate::algo::forces::Terms;
use crate::algo::rnea::rnea_t;
use crate::algo::Data;
use crate::model::Model;
use crate::simd::dispatch::Width;
use crate::simd::{F64x2, Real};
#[cfg(target_arch = "x86_64")]
use crate::simd::{F64x4, F64x8};

/// Whether two runs can share a lane group: the same plant and everything that shapes the
/// loop (the step, the samples, the ticks, the law and its model, the drives), RK4, a fixed
/// base. References, gains and initial states may differ.
pub(crate) fn compatible(a: (&Model, &Simulation), b: (&Model, &Simulation)) -> bool {
    let ((ma, sa), (mb, sb)) = (a, b);
    let plain = |m: &Model, s: &Simulation| !m.floating() && s.integrator == Integrator::Rk4;
    plain(ma, sa)
        && plain(mb, sb)
        && (std::ptr::eq(ma, mb) || ma == mb)
        && sa.dt == sb.dt
        && sa.samples() == sb.samples()
        && sa.ticks() == sb.ticks()
        && sa.controller.law == sb.controller.law
        && sa.controller.model == sb.controller.model
        && sa.actuators == sb.actuators
}

/// The lane width a group runs at: the batches' ([`best_width`]).
pub(crate) fn width() -> usize {
    best_width().lanes()
}

/// The summaries of up to [`width`] compatible runs, each checked already; `None` if a lane
/// stopped (leave the runs to [`super::simulate`]).
pub(crate) fn summarise_group(model: &Model, sims: &[&Simulation]) -> Option<Vec<RunSummary>> {
    match best_width() {
        Width::W1 => None,
        Width::W2 => group::<F64x2>(model, sims, Kernels { plant: plant_w2, rnea: rnea_w2 }),
        // SAFETY (the kernels): best_width runs only a width this CPU has (Width::widest
        // checked the features).
        #[cfg(target_arch = "x86_64")]
        Width::W4 => group::<F64x4>(model, sims, Kernels { plant: plant_w4, rnea: rnea_w4 }),
        #[cfg(target_arch = "x86_64")]
        Width::W8 => group::<F64x8>(model, sims, Kernels { plant: plant_w8, rnea: rnea_w8 }),
        #[cfg(not(target_arch = "x86_64"))]
        _ => None,
    }
}

/// The two dynamics calls of a group, each compiled once per width with that width's target
/// features (the recursions inlined into them); the loop around them is light.
struct Kernels<T: Real> {
    plant: unsafe fn(&mut LanePlant<'_, T>, &[T], &mut [T]),
    rnea: RneaKernel<T>,
}

/// The controller's `τ = RNEA(q, q̇, q̈)` of `terms`, into the workspace's `tau`.
type RneaKernel<T> = unsafe fn(&Model, &mut Data<T>, &[T], &[T], &[T], Terms);

unsafe fn plant_w2(p: &mut LanePlant<'_, F64x2>, y: &[F64x2], dy: &mut [F64x2]) {
    p.eval(y, dy)
}

unsafe fn rnea_w2(m: &Model, d: &mut Data<F64x2>, q: &[F64x2], qd: &[F64x2], qdd: &[F64x2], terms: Terms) {
    rnea_t::<F64x2, true>(m, d, q, qd, qdd, |_| None, terms)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn plant_w4(p: &mut LanePlant<'_, F64x4>, y: &[F64x4], dy: &mut [F64x4]) {
    p.eval(y, dy)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn rnea_w4(m: &Model, d: &mut Data<F64x4>, q: &[F64x4], qd: &[F64x4], qdd: &[F64x4], terms: Terms) {
    rnea_t::<F64x4, true>(m, d, q, qd, qdd, |_| None, terms)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn plant_w8(p: &mut LanePlant<'_, F64x8>, y: &[F64x8], dy: &mut [F64x8]) {
    p.eval(y, dy)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn rnea_w8(m: &Model, d: &mut Data<F64x8>, q: &[F64x8], qd: &[F64x8], qdd: &[F64x8], terms: Terms) {
    rnea_t::<F64x8, true>(m, d, q, qd, qdd, |_| None, terms)
}

/// The per-lane scalar series of a group, `W × n`, transposed into `n` lane vectors.
struct Lanes {
    n: usize,
    w: usize,
    rows: Vec<f64>,
}

impl Lanes {
    fn new(n: usize, w: usize) -> Self {
        Lanes { n, w, rows: vec![0.0; n * w] }
    }
    fn row(&mut self, k: usize) -> &mut [f64] {
        &mut self.rows[k * self.n..(k + 1) * self.n]
    }
    #[inline(always)]
    fn transpose<T: Real>(&self, out: &mut [T]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = T::from_fn(|k| self.rows[k * self.n + j]);
        }
        debug_assert_eq!(self.w, T::LANES);
    }
}

/// Every lane's reference as sums of sines with as many terms per joint: each term's
/// amplitude, `ω = 2π f` and phase, and each joint's offset, as lane vectors.
struct LaneSines<T: Real> {
    offset: Vec<T>,
    /// Per joint, its terms `(A, ω, φ)`.
    terms: Vec<Vec<(T, T, T)>>,
}

impl<T: Real> LaneSines<T> {
    fn of<'s>(lane: &impl Fn(usize) -> &'s Simulation, n: usize) -> Option<Self> {
        let sines = |k: usize| match &lane(k).reference {
            super::Reference::Sines { offset, terms } => Some((offset, terms)),
            _ => None,
        };
        let (_, first) = sines(0)?;
        for k in 0..T::LANES {
            let (_, terms) = sines(k)?;
            if terms.len() != n || (0..n).any(|i| terms[i].len() != first[i].len()) {
                return None;
            }
        }
        let at = |k: usize| sines(k).expect("checked above");
        let offset = (0..n).map(|i| T::from_fn(|k| at(k).0[i])).collect();
        let terms = (0..n)
            .map(|i| {
                (0..first[i].len())
                    .map(|j| {
                        let term = |k: usize| at(k).1[i][j];
                        (
                            T::from_fn(|k| term(k).amplitude),
                            T::from_fn(|k| std::f64::consts::TAU * term(k).frequency),
                            T::from_fn(|k| term(k).phase),
                        )
                    })
                    .collect()
            })
            .collect();
        Some(LaneSines { offset, terms })
    }

    /// `q = c + Σ A sin(ω t + φ)`, `q̇ = Σ A ω cos(ω t + φ)`, `q̈ = -Σ A ω² sin(ω t + φ)`
    /// (in the order of [`super::Reference::eval`]'s sums).
    #[inline(always)]
    fn eval(&self, t: f64, q: &mut [T], qd: &mut [T], qdd: &mut [T]) {
        let t = T::splat(t);
        for (i, terms) in self.terms.iter().enumerate() {
            let (mut p, mut v, mut a) = (self.offset[i], T::zero(), T::zero());
            for &(amp, w, phase) in terms {
                let (sn, cs) = (w * t + phase).sin_cos();
                p += amp * sn;
                v += amp * w * cs;
                a -= amp * w * w * sn;
            }
            q[i] = p;
            qd[i] = v;
            qdd[i] = a;
        }
    }
}

/// The plant's `ẏ = f(y)` in lanes under the held command `u`: `τ_net = u - τ_f(q̇)`,
/// `q̈ = ABA(q, q̇, τ_net)` with the rotor inertias on the diagonal.
struct LanePlant<'a, T: Real> {
    model: &'a Model,
    data: Data<T>,
    sim: &'a Simulation,
    armature: Vec<f64>,
    u: Vec<T>,
    tau: Vec<T>,
}

impl<T: Real> LanePlant<'_, T> {
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn eval(&mut self, y: &[T], dy: &mut [T]) {
        let n = self.u.len();
        let (q, qd) = y.split_at(n);
        for i in 0..n {
            let a = &self.sim.actuators[i];
            let (u, v) = (self.u[i], qd[i]);
            self.tau[i] = if a.coulomb == 0.0 && a.viscous == 0.0 { u } else { T::from_fn(|k| u.lane(k) - a.friction(v.lane(k))) };
        }
        aba_t(self.model, &mut self.data, q, qd, &self.tau, |_| None, Some(&self.armature));
        dy[..n].copy_from_slice(qd);
        dy[n..].copy_from_slice(&self.data.qdd[..n]);
    }
}

/// Whether every lane of every value is finite.
#[inline(always)]
fn finite<T: Real>(x: &[T]) -> bool {
    x.iter().all(|v| (0..T::LANES).all(|k| v.lane(k).is_finite()))
}

#[allow(clippy::needless_range_loop)]
fn group<T: Real>(model: &Model, sims: &[&Simulation], kernels: Kernels<T>) -> Option<Vec<RunSummary>> {
    // SAFETY: the kernels were chosen for this CPU (summarise_group).
    let plant_eval = |p: &mut LanePlant<'_, T>, y: &[T], dy: &mut [T]| unsafe { (kernels.plant)(p, y, dy) };
    let n = model.dof();
    let w = T::LANES;
    let runs = sims.len();
    debug_assert!(runs >= 1 && runs <= w);
    // lane k runs sims[k], the spare lanes copies of the last run
    let lane = |k: usize| sims[k.min(runs - 1)];
    let first = sims[0];
    let samples = first.samples();
    let ticks = first.ticks();
    let dt = first.dt;
    let period = ticks as f64 * dt;
    let dry;
    let control_model = match first.controller.model {
        ModelChoice::None => None,
        ModelChoice::Wet => Some(model),
        ModelChoice::Dry => {
            dry = model.with_fluid(None);
            Some(&dry)
        }
    };
    let mut cdata = control_model.map(Data::<T>::for_rnea);
    let mut plant = LanePlant::<T> {
        model,
        data: Data::new(model),
        sim: first,
        armature: first.actuators.iter().map(|a| a.armature()).collect(),
        u: vec![T::zero(); n],
        tau: vec![T::zero(); n],
    };
    let gain = |f: fn(&Simulation) -> &[f64]| -> Vec<T> { (0..n).map(|i| T::from_fn(|k| f(lane(k))[i])).collect() };
    let kp = gain(|s| &s.controller.kp);
    let kd = gain(|s| &s.controller.kd);
    let ki = gain(|s| &s.controller.ki);
    let mut integral = vec![[0.0f64; 8]; n];
    // the references, lane by lane
    let (mut r0, mut r1, mut r2) = (Lanes::new(n, w), Lanes::new(n, w), Lanes::new(n, w));
    // sines in every lane (the seed's kind, an excitation's): evaluated across the lanes
    let sines = LaneSines::<T>::of(&lane, n);
    let mut eval_ref = |t: f64, out: [&mut [T]; 3]| {
        let [q, qd, qdd] = out;
        if let Some(s) = &sines {
            s.eval(t, q, qd, qdd);
            return;
        }
        for k in 0..w {
            lane(k).reference.eval(t, r0.row(k), r1.row(k), r2.row(k));
        }
        r0.transpose(q);
        r1.transpose(qd);
        r2.transpose(qdd);
    };
    let z = || vec![T::zero(); n];
    let (mut qr, mut qdr, mut qddr, mut qf, mut qdf, mut qddf) = (z(), z(), z(), z(), z(), z());
    let mut y = vec![T::zero(); 2 * n];
    eval_ref(0.0, [&mut qr, &mut qdr, &mut qddr]);
    for i in 0..n {
        y[i] = T::from_fn(|k| lane(k).initial.as_ref().map_or(qr[i].lane(k), |(q0, _)| q0[i]));
        y[n + i] = T::from_fn(|k| lane(k).initial.as_ref().map_or(qdr[i].lane(k), |(_, qd0)| qd0[i]));
    }
    let mut acc: Vec<SummaryAcc> = (0..runs).map(|_| SummaryAcc::new(n)).collect();
    let z2 = || vec![T::zero(); 2 * n];
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (z2(), z2(), z2(), z2(), z2());
    let mut demand = z();
    let mut acc_v = z();
    let zero = z();
    let mut f0 = z2();
    let mut k = 0;
    loop {
        // the tick at t_k: demand from the state and the reference, then the drives' limits
        let t = k as f64 * dt;
        eval_ref(t, [&mut qr, &mut qdr, &mut qddr]);
        eval_ref(t + 0.5 * period, [&mut qf, &mut qdf, &mut qddf]);
        {
            let (q, qd) = y.split_at(n);
            let mut model_torque = |q: &[T], qd: &[T], qdd: &[T], drives: bool, terms: Terms, out: &mut [T]| match (control_model, cdata.as_mut()) {
                (Some(cm), Some(cd)) => {
                    // SAFETY: as above.
                    unsafe { (kernels.rnea)(cm, cd, q, qd, qdd, terms) };
                    for i in 0..n {
                        let a = &first.actuators[i];
                        out[i] = if drives {
                            let (qv, qa) = (qd[i], qdd[i]);
                            cd.tau[i] + T::from_fn(|l| a.armature() * qa.lane(l) + a.friction(qv.lane(l)))
                        } else {
                            cd.tau[i]
                        };
                    }
                }
                _ => out.iter_mut().for_each(|o| *o = T::zero()),
            };
            match first.controller.law {
                Law::PdFeedforward => {
                    model_torque(&qf, &qdf, &qddf, true, Terms::ALL, &mut demand);
                    for i in 0..n {
                        demand[i] += kp[i] * (qr[i] - q[i]) + kd[i] * (qdr[i] - qd[i]);
                    }
                }
                Law::ComputedTorque => {
                    for i in 0..n {
                        acc_v[i] = qddr[i] + kp[i] * (qr[i] - q[i]) + kd[i] * (qdr[i] - qd[i]);
                    }
                    model_torque(q, qd, &acc_v, true, Terms::ALL, &mut demand);
                }
                Law::Pid => {
                    let g = Terms { inertia: false, velocity: false, gravity: true, drag: false };
                    model_torque(q, &zero, &zero, false, g, &mut demand);
                    for i in 0..n {
                        let e = qr[i] - q[i];
                        let int = T::from_fn(|l| integral[i][l]);
                        demand[i] += kp[i] * e + ki[i] * int + kd[i] * (qdr[i] - qd[i]);
                    }
                    for i in 0..n {
                        for l in 0..w {
                            let e = qr[i].lane(l) - q[i].lane(l);
                            let tau = demand[i].lane(l);
                            let saturated = tau.abs() >= first.actuators[i].torque_limit && tau * e > 0.0;
                            if !saturated {
                                integral[i][l] += e * period;
                            }
                        }
                    }
                }
            }
            for i in 0..n {
                let a = &first.actuators[i];
                let (d, v) = (demand[i], qd[i]);
                plant.u[i] = T::from_fn(|l| a.limit(d.lane(l), v.lane(l)));
            }
        }
        if !finite(&plant.u) {
            return None;
        }
        // the sample at t_k
        plant_eval(&mut plant, &y, &mut f0);
        if !finite(&f0) {
            return None;
        }
        record(&mut acc, t, &y, &plant.u, &qr, n);
        if k + 1 >= samples {
            break;
        }
        // hold u over the samples up to the next tick (or the end)
        let last = (k + ticks).min(samples - 1);
        for j in k..last {
            // y += h/6 (k1 + 2 k2 + 2 k3 + k4), k1 = f0 (Rk4::step's arithmetic)
            let h = dt;
            k1.copy_from_slice(&f0);
            for m in 0..2 * n {
                tmp[m] = y[m] + k1[m].scale(0.5 * h);
            }
            plant_eval(&mut plant, &tmp, &mut k2);
            for m in 0..2 * n {
                tmp[m] = y[m] + k2[m].scale(0.5 * h);
            }
            plant_eval(&mut plant, &tmp, &mut k3);
            for m in 0..2 * n {
                tmp[m] = y[m] + k3[m].scale(h);
            }
            plant_eval(&mut plant, &tmp, &mut k4);
            for m in 0..2 * n {
                y[m] += (k1[m] + (k2[m] + k3[m]).scale(2.0) + k4[m]).scale(h / 6.0);
            }
            if !finite(&y) {
                return None;
            }
            if j + 1 < last {
                let tj = (j + 1) as f64 * dt;
                eval_ref(tj, [&mut qr, &mut qdr, &mut qddr]);
                plant_eval(&mut plant, &y, &mut f0);
                if !finite(&f0) {
                    return None;
                }
                record(&mut acc, tj, &y, &plant.u, &qr, n);
            }
        }
        k = last;
    }
    Some(acc.into_iter().map(SummaryAcc::finish).collect())
}

/// One sample into each run's summary.
#[inline(always)]
fn record<T: Real>(acc: &mut [SummaryAcc], t: f64, y: &[T], u: &[T], qr: &[T], n: usize) {
    for (l, a) in acc.iter_mut().enumerate() {
        a.push(t, |i| (y[i].lane(l), y[n + i].lane(l), u[i].lane(l), qr[i].lane(l)));
    }
}
