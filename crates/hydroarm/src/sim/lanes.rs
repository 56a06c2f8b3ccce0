//! Runs in SIMD lanes: a group of runs of one arm — the same structure (tree, wet bodies,
//! kinds of cylinders: [`LaneCoeffs::share`]), step, length, controller law, rate and model,
//! and drives; each its own coefficients, payload, fluid, current, reference, gains and
//! initial state — one run per lane, advanced together by RK4. The same loop as
//! [`super::simulate`]'s on a fixed base (a tick: the demand from the state and the
//! reference, the drives' limits, the held torque; RK4 steps to the next tick, the
//! derivative recorded at a sample reused as the next step's first stage) and the same
//! parts — [`ControllerState`], [`Plant`], [`Rk4`], the drives' friction and limits,
//! [`sum_of_sines`] — over [`Real`] lanes, with the two dynamics calls compiled for the
//! lane width ([`Kernels`]).
//!
//! A group gives only its runs' [`RunSummary`]s, accumulated as it goes. Where a lane meets
//! anything the single run would stop on (a state or a torque that is not finite), the
//! group's runs are left to [`super::simulate`], which says what and when.

use super::batch::{RunSummary, SummaryAcc};
use super::control::{ControllerState, Feedforward};
use super::integrate::{Rhs, Rk4};
use super::kernels::{Kernels, LaneKernels};
use super::reference::sum_of_sines;
use super::{Integrator, Plant, Simulation};
use crate::algo::batch::best_width;
use crate::algo::coeffs::LaneCoeffs;
use crate::algo::Data;
use crate::model::Model;
use crate::simd::dispatch::Width;
use crate::simd::{F64x2, Real};
#[cfg(target_arch = "x86_64")]
use crate::simd::{F64x4, F64x8};

/// Whether two runs can share a lane group: plants of one structure ([`LaneCoeffs::share`])
/// and everything that shapes the loop (the step, the samples, the ticks, the law and its
/// model, the drives), RK4, a fixed base. The plants' coefficients, payloads, fluids and
/// currents, and the references, gains and initial states may differ.
pub(crate) fn compatible(a: (&Model, &Simulation), b: (&Model, &Simulation)) -> bool {
    let ((ma, sa), (mb, sb)) = (a, b);
    let plain = |m: &Model, s: &Simulation| !m.floating() && s.integrator == Integrator::Rk4;
    plain(ma, sa)
        && plain(mb, sb)
        && LaneCoeffs::<f64>::share(ma, mb)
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

/// The summaries of up to [`width`] compatible runs, `(plant, simulation)`, each checked
/// already; `None` if a lane stopped (leave the runs to [`super::simulate`]).
pub(crate) fn summarise_group(runs: &[(&Model, &Simulation)]) -> Option<Vec<RunSummary>> {
    summarise_group_at(best_width(), runs)
}

/// [`summarise_group`] at a given width (`None` also for one lane, or a width this CPU does
/// not run); at most `width.lanes()` runs.
pub(crate) fn summarise_group_at(width: Width, runs: &[(&Model, &Simulation)]) -> Option<Vec<RunSummary>> {
    if !width.runs() || runs.is_empty() || runs.len() > width.lanes() {
        return None;
    }
    match width {
        Width::W1 => None,
        Width::W2 => group::<F64x2>(runs, Kernels::W2),
        // SAFETY (the kernels): best_width gives only a width this CPU runs (Width::runs).
        #[cfg(target_arch = "x86_64")]
        Width::W4 => unsafe { group_w4(runs) },
        #[cfg(target_arch = "x86_64")]
        Width::W8Avx2 => unsafe { group_w8_avx2(runs) },
        #[cfg(target_arch = "x86_64")]
        Width::W8 => unsafe { group_w8(runs) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => None,
    }
}

/// [`group`] in four lanes, its loop (the lane arithmetic between the kernels) compiled
/// with AVX2 too.
///
/// # Safety
/// The CPU must run AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn group_w4(runs: &[(&Model, &Simulation)]) -> Option<Vec<RunSummary>> {
    group::<F64x4>(runs, Kernels::w4())
}

/// [`group`] in eight lanes of two AVX2 vectors each.
///
/// # Safety
/// The CPU must run AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn group_w8_avx2(runs: &[(&Model, &Simulation)]) -> Option<Vec<RunSummary>> {
    group::<F64x8>(runs, Kernels::w8_avx2())
}

/// [`group`] in eight lanes, compiled with AVX-512F.
///
/// # Safety
/// The CPU must run AVX-512F, AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn group_w8(runs: &[(&Model, &Simulation)]) -> Option<Vec<RunSummary>> {
    group::<F64x8>(runs, Kernels::w8())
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

    /// The references at `t` ([`sum_of_sines`] across the lanes).
    #[inline(always)]
    fn eval(&self, t: f64, q: &mut [T], qd: &mut [T], qdd: &mut [T]) {
        for (i, terms) in self.terms.iter().enumerate() {
            (q[i], qd[i], qdd[i]) = sum_of_sines(self.offset[i], terms.iter().copied(), T::splat(t));
        }
    }
}

/// Whether every lane of every value is finite.
#[inline(always)]
fn finite<T: Real>(x: &[T]) -> bool {
    x.iter().all(|v| (0..T::LANES).all(|k| v.lane(k).is_finite()))
}

#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn group<T: Real>(group: &[(&Model, &Simulation)], kernels: LaneKernels<T>) -> Option<Vec<RunSummary>> {
    let w = T::LANES;
    let runs = group.len();
    debug_assert!(runs >= 1 && runs <= w);
    // lane k runs group[k], the spare lanes copies of the last run
    let lane = |k: usize| group[k.min(runs - 1)].1;
    let models: Vec<&Model> = group.iter().map(|(m, _)| *m).collect();
    let model = LaneCoeffs::<T>::new(&models);
    let n = models[0].dof();
    let first = group[0].1;
    let samples = first.samples();
    let ticks = first.ticks();
    let dt = first.dt;
    let period = ticks as f64 * dt;
    let mut ctl = ControllerState::new(|k| &lane(k).controller, &model, Data::<T>::for_rnea(models[0]), kernels);
    let mut plant = Plant::new(&model, &first.actuators, kernels);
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
    let mut rk4 = Rk4::<T>::new(2 * n);
    let mut demand = z();
    let mut f0 = vec![T::zero(); 2 * n];
    let mut k = 0;
    loop {
        // the tick at t_k: demand from the state and the reference, then the drives' limits
        let t = k as f64 * dt;
        eval_ref(t, [&mut qr, &mut qdr, &mut qddr]);
        eval_ref(t + 0.5 * period, [&mut qf, &mut qdf, &mut qddf]);
        let (q, qd) = y.split_at(n);
        ctl.command(q, qd, (&qr, &qdr, &qddr), Feedforward::At(&qf, &qdf, &qddf), &first.actuators, period, &mut demand);
        for i in 0..n {
            plant.u[i] = first.actuators[i].limit(demand[i], qd[i]);
        }
        if !finite(&plant.u) {
            return None;
        }
        // the sample at t_k
        plant.eval(&y, &mut f0);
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
            rk4.step(&mut plant, &mut y, &f0, dt);
            if !finite(&y) {
                return None;
            }
            if j + 1 < last {
                let tj = (j + 1) as f64 * dt;
                eval_ref(tj, [&mut qr, &mut qdr, &mut qddr]);
                plant.eval(&y, &mut f0);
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
