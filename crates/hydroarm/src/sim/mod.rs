//! Controlled simulation: a reference, a controller with its own rate (zero-order hold), the
//! joints' drives, and the arm as the plant, integrated by RK4 or adaptive Dormand–Prince —
//! the seed's PD + feedforward experiment and its relatives, entirely in Rust.
//!
//! The plant is
//!
//! ```text
//! (D'(q) + diag(G² J_m)) q̈ = τ - H(q, q̇) - G(q) - T(q, q̇) - b q̇ - τ_c tanh(q̇ / v_c)
//! ```
//!
//! with `τ` the held, limited drive torque. The reflected rotor inertias are added inside the
//! articulated-body recursion (its `D_i`), so the solve stays implicit in `q̈` like the added
//! mass. `docs/simulation.md` gives the details.
//!
//! ```
//! use hydroarm::sim::{simulate, Controller, Law, ModelChoice, Reference, Simulation};
//! let arm = hydroarm::io::load_builtin("lin2010").unwrap();
//! let reference = Reference::sine(&[0.5, 0.3, 0.5], &[0.25, 0.25, 0.5], &[0.0; 3], &[0.0, 0.5, 0.0]);
//! let controller = Controller {
//!     law: Law::PdFeedforward, model: ModelChoice::Wet,
//!     // per joint: the wrist's inertia (4e-4 kg m²) is a thousandth of the shoulder's
//!     kp: vec![40.0, 4.0, 0.4], kd: vec![2.5, 0.25, 0.025], ki: vec![0.0; 3], period: 1e-3,
//! };
//! let sim = Simulation::new(reference, controller, 3, 1.0, 1e-3);
//! let run = simulate(&arm, &sim, None).unwrap();
//! assert_eq!(run.t.len(), 1001);
//! ```

mod batch;
mod control;
mod integrate;
mod kernels;
mod lanes;
pub mod memory;
mod reference;
mod vehicle;

pub use control::{Actuator, Controller, Law, ModelChoice};
pub use reference::{Reference, Sine, Spline};
pub use batch::{simulate_many, summarise_many, RunSummary, SUMMARY_NAMES};
pub use vehicle::{Allocation, VehicleControl, VehicleMode, VehicleTrajectory};

use crate::algo::coeffs::Coeffs;
use crate::algo::terms::{torque_terms_rows, Given, TermsOut, TermsWork};
use crate::algo::TERM_NAMES;
use crate::error::{Error, Result};
use crate::algo::Data;
use crate::model::Model;
use crate::simd::Real;
use control::{Ahead, ControllerState};
use reference::SampleRefs;
use kernels::Kernels;
use integrate::{Dopri5, Rhs, Rk4};

/// Names of the torque breakdown along a run: the arm's parts ([`TERM_NAMES`]), then the
/// drives' rotor inertia `G² J_m q̈` and friction. They sum to the drive torque `τ`.
pub const BREAKDOWN_NAMES: [&str; 9] = [
    TERM_NAMES[0],
    TERM_NAMES[1],
    TERM_NAMES[2],
    TERM_NAMES[3],
    TERM_NAMES[4],
    TERM_NAMES[5],
    TERM_NAMES[6],
    "rotor_inertia",
    "friction",
];

/// How the state is advanced between samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Classical Runge–Kutta, fixed step `dt` (the sample interval).
    Rk4,
    /// Dormand–Prince 5(4), adaptive, local error below `atol + rtol |y|` per step; the
    /// samples come from its dense output, the steps end on the controller's ticks.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (rad, rad/s).
        atol: f64,
    },
}

/// The most steps a run may take (`duration / dt`).
pub const MAX_STEPS: f64 = 1e9;
/// The most a run may record, bytes ([`Simulation::values_per_sample`] × 8 per sample): what
/// does not fit is an error naming `duration` before anything is allocated, never an abort.
pub const MAX_RECORD_BYTES: f64 = 4e9;

/// Everything a run needs besides the arm.
#[derive(Clone, Debug, PartialEq)]
pub struct Simulation {
    /// What the joints should follow.
    pub reference: Reference,
    /// The control law, its gains and rate.
    pub controller: Controller,
    /// One drive per joint.
    pub actuators: Vec<Actuator>,
    /// How the state is advanced.
    pub integrator: Integrator,
    /// Simulated time, s; samples at `k · dt` for `k = 0..=round(duration / dt)`.
    pub duration: f64,
    /// Sample interval, s (also the RK4 step).
    pub dt: f64,
    /// Initial `(q, q̇)`; `None` starts on the reference.
    pub initial: Option<(Vec<f64>, Vec<f64>)>,
    /// Record the torque breakdown ([`BREAKDOWN_NAMES`]) at every sample.
    pub record_terms: bool,
    /// On a floating model, how the vehicle is treated and controlled (`None`: held still).
    pub vehicle: Option<VehicleControl>,
}

impl Simulation {
    /// A run of `duration` s sampled (and RK4-integrated) every `dt` s with ideal drives,
    /// starting on the reference, recording the breakdown.
    pub fn new(reference: Reference, controller: Controller, dof: usize, duration: f64, dt: f64) -> Simulation {
        Simulation {
            reference,
            controller,
            actuators: vec![Actuator::IDEAL; dof],
            integrator: Integrator::Rk4,
            duration,
            dt,
            initial: None,
            record_terms: true,
            vehicle: None,
        }
    }

    /// Number of samples, `round(duration / dt) + 1`.
    pub fn samples(&self) -> usize {
        (self.duration / self.dt).round() as usize + 1
    }

    /// Numbers recorded per sample for an arm of `n` joints: the time, seven series of `n`
    /// (q, q̇, q̈, τ and the reference's three) and the breakdown's if recorded.
    pub fn values_per_sample(&self, n: usize) -> usize {
        1 + 7 * n + if self.record_terms { BREAKDOWN_NAMES.len() * n } else { 0 }
    }

    /// Samples per controller tick.
    pub(crate) fn ticks(&self) -> usize {
        ((self.controller.period / self.dt).round() as usize).max(1)
    }

    /// Check sizes and values against the arm, naming the offending field.
    pub fn check(&self, model: &Model) -> Result<()> {
        let n = model.dof();
        let positive = |arg: &str, x: f64| -> Result<()> {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(Error::value(arg, format!("must be positive and finite, got {x}")))
            }
        };
        positive("dt", self.dt)?;
        positive("duration", self.duration)?;
        if self.duration < self.dt {
            return Err(Error::value("duration", format!("shorter than one step dt = {}", self.dt)));
        }
        let steps = self.duration / self.dt;
        if steps > MAX_STEPS {
            return Err(Error::value(
                "dt",
                format!("{} s in steps of {} s is {steps:.3e} steps, more than a run may take ({MAX_STEPS:.0e})", self.duration, self.dt),
            ));
        }
        let bytes = (steps.round() + 1.0) * self.values_per_sample(n) as f64 * 8.0;
        if bytes > MAX_RECORD_BYTES {
            return Err(Error::value(
                "duration",
                format!(
                    "the run would record {:.0} samples of {} numbers, {:.1} GB, more than the {:.0} GB a run may hold: \
                     shorten it, raise dt, or leave out the torque breakdown",
                    steps.round() + 1.0,
                    self.values_per_sample(n),
                    bytes / 1e9,
                    MAX_RECORD_BYTES / 1e9
                ),
            ));
        }
        if (steps - steps.round()).abs() > 1e-6 * steps.max(1.0) {
            return Err(Error::value("duration", format!("must be a whole number of steps dt = {} (got {steps} steps)", self.dt)));
        }
        if self.reference.dof() != n {
            return Err(Error::value("reference", format!("drives {} joints, the arm has {n}", self.reference.dof())));
        }
        check_reference(&self.reference)?;
        let c = &self.controller;
        positive("controller.period", c.period)?;
        if c.period > self.duration {
            return Err(Error::value(
                "controller.period",
                format!("{} s is longer than the run ({} s): the controller would never act after its first tick", c.period, self.duration),
            ));
        }
        let ratio = c.period / self.dt;
        if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 * ratio {
            return Err(Error::value(
                "controller.period",
                format!("must be a whole multiple of dt = {} (got {} = {ratio} dt)", self.dt, c.period),
            ));
        }
        for (name, gains) in [("controller.kp", &c.kp), ("controller.kd", &c.kd), ("controller.ki", &c.ki)] {
            if gains.len() != n {
                return Err(Error::shape(name, format!("({n},)"), format!("({},)", gains.len())));
            }
            if let Some(i) = gains.iter().position(|g| !(g.is_finite() && *g >= 0.0)) {
                return Err(Error::value(name, format!("entry {i} must be finite and non-negative, got {}", gains[i])));
            }
        }
        if c.law == Law::ComputedTorque && c.model == ModelChoice::None {
            return Err(Error::value("controller.model", "computed torque needs a model (\"dry\" or \"wet\")"));
        }
        if self.actuators.len() != n {
            return Err(Error::shape("actuator", format!("{n} drives"), format!("{}", self.actuators.len())));
        }
        check_actuators(&self.actuators)?;
        match self.integrator {
            Integrator::Rk4 => {}
            Integrator::Dopri5 { rtol, atol } => {
                positive("rtol", rtol)?;
                positive("atol", atol)?;
            }
        }
        if let Some((q0, qd0)) = &self.initial {
            crate::algo::check_len("initial_q", q0, n)?;
            crate::algo::check_len("initial_qd", qd0, n)?;
        }
        if let Some(v) = &self.vehicle {
            if !model.floating() {
                return Err(Error::value("vehicle", "the arm's base does not float: a vehicle controller needs a [vehicle]"));
            }
            v.check()?;
        }
        Ok(())
    }
}

/// Check the drives' values, naming the field and the joint (counted from 1).
pub(crate) fn check_actuators(actuators: &[Actuator]) -> Result<()> {
    for (i, a) in actuators.iter().enumerate() {
        let fields = [
            ("gear_ratio", a.gear_ratio, true),
            ("rotor_inertia", a.rotor_inertia, false),
            ("viscous", a.viscous, false),
            ("coulomb", a.coulomb, false),
            ("coulomb_velocity", a.coulomb_velocity, true),
            ("torque_limit", a.torque_limit, true),
            ("speed_limit", a.speed_limit, true),
        ];
        for (name, x, strict) in fields {
            // limits may be infinite (none); everything else finite
            let sign_ok = if strict { x > 0.0 } else { x >= 0.0 };
            let ok = sign_ok && (x.is_finite() || name.ends_with("limit"));
            if !ok {
                let want = if strict { "positive" } else { "non-negative" };
                let want = if name.ends_with("limit") { format!("{want} (or inf for none)") } else { format!("{want} and finite") };
                return Err(Error::value(format!("actuator.{name}"), format!("joint {}: must be {want}, got {x}", i + 1)));
            }
        }
    }
    Ok(())
}

pub(crate) fn check_reference(r: &Reference) -> Result<()> {
    let finite = |arg: &str, xs: &[f64]| -> Result<()> {
        match xs.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(Error::value(arg, format!("entry {i} is not finite"))),
            None => Ok(()),
        }
    };
    match r {
        Reference::Sines { offset, terms } => {
            finite("reference.offset", offset)?;
            for (i, ts) in terms.iter().enumerate() {
                for s in ts {
                    if !(s.amplitude.is_finite() && s.phase.is_finite() && s.frequency.is_finite() && s.frequency >= 0.0) {
                        return Err(Error::value("reference", format!("joint {i}: a sine needs finite amplitude and phase and a non-negative frequency")));
                    }
                }
            }
        }
        Reference::Quintic { start, goal, t_start, move_time } => {
            finite("reference.start", start)?;
            finite("reference.goal", goal)?;
            if start.len() != goal.len() {
                return Err(Error::shape("reference.goal", format!("({},)", start.len()), format!("({},)", goal.len())));
            }
            finite("reference.t_start", &[*t_start])?;
            if !(move_time.is_finite() && *move_time > 0.0) {
                return Err(Error::value("reference.move_time", format!("must be positive, got {move_time}")));
            }
        }
        Reference::Waypoints(_) => {}
    }
    Ok(())
}

/// A run, sampled at `t`. Arrays are row-major `(samples, n)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Number of joints.
    pub dof: usize,
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// Joint accelerations (the plant's, under the held command).
    pub qdd: Vec<f64>,
    /// Drive torques at the joints: the held, limited command.
    pub tau: Vec<f64>,
    /// Reference positions.
    pub q_ref: Vec<f64>,
    /// Reference velocities.
    pub qd_ref: Vec<f64>,
    /// Reference accelerations.
    pub qdd_ref: Vec<f64>,
    /// The breakdown of `tau`, one `(samples, n)` array per name in [`BREAKDOWN_NAMES`]
    /// (empty unless recorded).
    pub terms: Vec<Vec<f64>>,
    /// Integration steps taken (accepted, for Dormand–Prince).
    pub steps: usize,
    /// Steps rejected by the error control (Dormand–Prince).
    pub rejected: usize,
    /// On a floating model, the vehicle's series.
    pub vehicle: Option<VehicleTrajectory>,
}

impl Trajectory {
    /// An empty run of `n` joints with room for `samples` samples (and the breakdown's, if
    /// `terms`).
    pub(crate) fn with_capacity(n: usize, samples: usize, terms: bool) -> Trajectory {
        let series = || memory::take(samples * n);
        Trajectory {
            dof: n,
            t: memory::take(samples),
            q: series(),
            qd: series(),
            qdd: series(),
            tau: series(),
            q_ref: series(),
            qd_ref: series(),
            qdd_ref: series(),
            terms: if terms { (0..BREAKDOWN_NAMES.len()).map(|_| series()).collect() } else { vec![] },
            steps: 0,
            rejected: 0,
            vehicle: None,
        }
    }

    /// Hand the run's series back for a later run to fill ([`memory`]): a loop of runs that
    /// reads each and drops it spares the next one the first touch of its pages.
    pub fn recycle(self) {
        let Trajectory { t, q, qd, qdd, tau, q_ref, qd_ref, qdd_ref, terms, vehicle, .. } = self;
        for v in [t, q, qd, qdd, tau, q_ref, qd_ref, qdd_ref].into_iter().chain(terms) {
            memory::give(v);
        }
        if let Some(v) = vehicle {
            v.recycle();
        }
    }
}

/// The plant `ẏ = f(y)`, `y = [q; q̇]`, under a held drive torque `u`: one state of one
/// model, or a state and a model per lane ([`lanes`]).
pub(crate) struct Plant<'a, T: Real = f64, C: Coeffs<T> = Model> {
    model: &'a C,
    kernels: Kernels<T, C>,
    data: Data<T>,
    actuators: &'a [Actuator],
    armature: Vec<f64>,
    u: Vec<T>,
    tau: Vec<T>,
}

impl<'a, T: Real, C: Coeffs<T>> Plant<'a, T, C> {
    fn new(model: &'a C, actuators: &'a [Actuator], kernels: Kernels<T, C>) -> Self {
        let n = model.model().dof();
        Plant {
            model,
            kernels,
            data: Data::new(model.model()),
            actuators,
            armature: actuators.iter().map(Actuator::armature).collect(),
            u: vec![T::zero(); n],
            tau: vec![T::zero(); n],
        }
    }
}

impl<T: Real, C: Coeffs<T>> Rhs<T> for Plant<'_, T, C> {
    #[inline(always)]
    #[allow(clippy::needless_range_loop, clippy::manual_memcpy)]
    fn eval(&mut self, y: &[T], dy: &mut [T]) {
        let n = self.u.len();
        let (q, qd) = y.split_at(n);
        // τ_net = u - b q̇ - τ_c tanh(q̇ / v_c) ;  q̈ = (D' + diag A)⁻¹ (τ_net - h)   (ABA)
        for i in 0..n {
            self.tau[i] = self.u[i] - self.actuators[i].friction(qd[i]);
        }
        self.kernels.aba(self.model, &mut self.data, q, qd, &self.tau, Some(&self.armature));
        // (indexed: a few numbers, where `copy_from_slice`'s call into memcpy costs more)
        for i in 0..n {
            dy[i] = qd[i];
            dy[n + i] = self.data.qdd[i];
        }
    }
}

/// The first non-finite entry of a state `[q; q̇]`, as an error at time `t`.
fn non_finite(model: &Model, t: f64, y: &[f64]) -> Option<Error> {
    let n = model.dof();
    let j = y.iter().position(|x| !x.is_finite())?;
    let (what, i) = if j < n { ("position", j) } else { ("velocity", j - n) };
    Some(Error::Simulation {
        time: t,
        message: format!(
            "the {what} of joint {} '{}' is no longer finite ({}); the run diverged (gains too high for the step, or dt too large)",
            i + 1,
            model.joints[i].name,
            y[j]
        ),
    })
}

/// Run `sim` on `model` (the plant). `progress(fraction)` is called about a hundred times
/// along the run; returning `false` stops it with an error.
///
/// The controller ticks every `controller.period`; at each tick it reads the state and the
/// reference, computes the demand, and the drives' limits give the torque held until the
/// next tick. Each sample records the state, the held torque and (if asked) its breakdown.
pub fn simulate(model: &Model, sim: &Simulation, progress: Option<&mut dyn FnMut(f64) -> bool>) -> Result<Trajectory> {
    sim.check(model)?;
    if model.floating() {
        return match &sim.vehicle {
            Some(c) if c.mode != VehicleMode::Held => {
                let (mut out, v) = vehicle::simulate_vehicle(model, sim, c, progress)?;
                out.vehicle = Some(v);
                Ok(out)
            }
            _ => {
                // held still where it starts: today's fixed-base run, and the wrench that holds
                // the vehicle (what thrusters would have to give)
                let held = model.held_still();
                let mut out = simulate_fixed(&held, sim, progress)?;
                out.vehicle = Some(held_vehicle(model, &out));
                Ok(out)
            }
        };
    }
    simulate_fixed(model, sim, progress)
}

/// The vehicle's series of a run with it held still at the origin: its pose, and the wrench
/// that holds it, `τ_0` of the floating model at `v_0 = a_0 = 0`.
fn held_vehicle(model: &Model, out: &Trajectory) -> VehicleTrajectory {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut v = VehicleTrajectory { mode: Some(VehicleMode::Held), ..Default::default() };
    let mut q = vec![0.0; 7 + n];
    q[6] = 1.0;
    let (mut qd, mut qdd) = (vec![0.0; 6 + n], vec![0.0; 6 + n]);
    for k in 0..out.t.len() {
        q[7..].copy_from_slice(&out.q[k * n..(k + 1) * n]);
        qd[6..].copy_from_slice(&out.qd[k * n..(k + 1) * n]);
        qdd[6..].copy_from_slice(&out.qdd[k * n..(k + 1) * n]);
        crate::algo::rnea::rnea_unchecked(model, &mut data, &q, &qd, &qdd, None, crate::algo::Terms::ALL);
        v.pose.extend_from_slice(&q[..7]);
        v.velocity.extend_from_slice(&[0.0; 6]);
        v.error.extend_from_slice(&[0.0; 6]);
        v.demand.extend_from_slice(&data.tau[..6]);
        v.delivered.extend_from_slice(&data.tau[..6]);
    }
    v
}

/// [`simulate`] on a fixed base.
fn simulate_fixed(model: &Model, sim: &Simulation, progress: Option<&mut dyn FnMut(f64) -> bool>) -> Result<Trajectory> {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::dispatch::has_avx2_fma() {
        // SAFETY: the CPU runs AVX2 and FMA.
        return unsafe { simulate_fixed_avx2(model, sim, progress) };
    }
    simulate_fixed_t(model, sim, progress)
}

/// [`simulate_fixed`] compiled with AVX2 and FMA: the loop's own arithmetic (the controller,
/// the integrator's sums, the recording) in VEX instructions with fused products and sums, as
/// the kernels it calls are.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn simulate_fixed_avx2(model: &Model, sim: &Simulation, progress: Option<&mut dyn FnMut(f64) -> bool>) -> Result<Trajectory> {
    simulate_fixed_t(model, sim, progress)
}

/// The body of [`simulate_fixed`].
#[inline(always)]
fn simulate_fixed_t(model: &Model, sim: &Simulation, mut progress: Option<&mut dyn FnMut(f64) -> bool>) -> Result<Trajectory> {
    let n = model.dof();
    let samples = sim.samples();
    let ticks = sim.ticks();
    let mut ctl = ControllerState::new(|_| &sim.controller, model, Data::new(model), Kernels::SCALAR);
    let mut plant = Plant::new(model, &sim.actuators, Kernels::SCALAR);
    let mut out = Trajectory::with_capacity(n, samples, sim.record_terms);
    let mut terms = sim.record_terms.then(|| Breakdown::new(model));
    let (mut qr, mut qdr, mut qddr) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut ahead = Ahead::new(n, sim.dt, ticks, samples);
    let mut refs = SampleRefs::new(n, sim.dt);
    let mut y = vec![0.0; 2 * n];
    match &sim.initial {
        Some((q0, qd0)) => {
            y[..n].copy_from_slice(q0);
            y[n..].copy_from_slice(qd0);
        }
        None => {
            sim.reference.eval(0.0, &mut qr, &mut qdr, &mut qddr);
            y[..n].copy_from_slice(&qr);
            y[n..].copy_from_slice(&qdr);
        }
    }
    let mut rk4 = Rk4::new(2 * n);
    let mut dopri = match sim.integrator {
        Integrator::Dopri5 { rtol, atol } => Some(Dopri5::new(2 * n, rtol, atol, sim.controller.period.min(sim.dt))),
        Integrator::Rk4 => None,
    };
    let period = ticks as f64 * sim.dt;
    let mut demand = vec![0.0; n];
    let report_every = (samples / 100).max(1);
    let mut sample_times = Vec::with_capacity(ticks);
    // f(y) under the held command at the last recorded sample: the first stage of the next step
    let mut f0 = vec![0.0; 2 * n];
    let mut k = 0;
    loop {
        // the tick at t_k: demand from the state and the reference, then the drives' limits
        let t = k as f64 * sim.dt;
        let r = refs.at(&sim.reference, k);
        let tick = ahead.at(k, &sim.reference, ctl.feedforward_model(), &sim.actuators);
        let (q, qd) = y.split_at(n);
        ctl.command(q, qd, r, tick.feedforward(), &sim.actuators, period, &mut demand);
        for i in 0..n {
            plant.u[i] = sim.actuators[i].limit(demand[i], qd[i]);
        }
        if let Some(i) = plant.u.iter().position(|u| !u.is_finite()) {
            return Err(Error::Simulation {
                time: t,
                message: format!("the torque of joint {} '{}' is not finite", i + 1, model.joints[i].name),
            });
        }
        record(model, sim, &mut plant, &mut out, terms.as_mut(), t, &y, r, &mut f0)?;
        if k + 1 >= samples {
            break;
        }
        // hold u over the samples up to the next tick (or the end)
        let last = (k + ticks).min(samples - 1);
        match dopri.as_mut() {
            None => {
                for j in k..last {
                    rk4.step(&mut plant, &mut y, &f0, sim.dt);
                    out.steps += 1;
                    let tj = (j + 1) as f64 * sim.dt;
                    if let Some(e) = non_finite(model, tj, &y) {
                        return Err(e);
                    }
                    if j + 1 < last {
                        // (not at the interval's end: the next tick records it, with its new command)
                        let r = refs.at(&sim.reference, j + 1);
                        record(model, sim, &mut plant, &mut out, terms.as_mut(), tj, &y, r, &mut f0)?;
                    }
                }
            }
            Some(dp) => {
                sample_times.clear();
                sample_times.extend((k + 1..last).map(|j| j as f64 * sim.dt));
                let (t0, t1) = (t, last as f64 * sim.dt);
                let mut pending: Vec<(f64, Vec<f64>)> = Vec::new();
                let before = dp.accepted;
                dp.advance(&mut plant, &mut y, &f0, t0, t1, &sample_times, |ts, ys| pending.push((ts, ys.to_vec())))
                    .map_err(|stop| stop.error(|tf| diverged(model, tf, &y)))?;
                out.steps += dp.accepted - before;
                out.rejected = dp.rejected;
                for (ts, ys) in &pending {
                    if let Some(e) = non_finite(model, *ts, ys) {
                        return Err(e);
                    }
                    sim.reference.eval(*ts, &mut qr, &mut qdr, &mut qddr);
                    record(model, sim, &mut plant, &mut out, terms.as_mut(), *ts, ys, (&qr, &qdr, &qddr), &mut f0)?;
                }
                if let Some(e) = non_finite(model, t1, &y) {
                    return Err(e);
                }
            }
        }
        let k_prev = k;
        k = last;
        if let Some(cb) = progress.as_mut() {
            if k / report_every != k_prev / report_every && !cb(k as f64 / (samples - 1) as f64) {
                return Err(Error::Simulation { time: k as f64 * sim.dt, message: "stopped by the caller".into() });
            }
        }
    }
    if let Some(b) = terms.as_mut() {
        b.flush(model, &mut out.terms);
    }
    Ok(out)
}

/// The error for a Dormand–Prince interval whose error estimate stopped being finite.
fn diverged(model: &Model, t: f64, y: &[f64]) -> Error {
    non_finite(model, t, y).unwrap_or_else(|| Error::Simulation {
        time: t,
        message: "the state stopped being finite within a step (the error estimate is not finite)".into(),
    })
}

/// The torque breakdown of a run's samples, taken a block of samples at a time with a sample
/// per SIMD lane ([`torque_terms_rows`]): each sample's parts depend on its state alone, and
/// the lanes take a block for about 0.6 of what one sample at a time cost, even though one
/// sample could reuse the kinematics of its plant's ABA and the lanes redo them. What the
/// plant's ABA leaves at the sample and the breakdown needs as it is — the bodies' drag, a
/// floating base's state in its axes — it takes from the plant.
pub(crate) struct Breakdown {
    /// The block's states (full: a floating base's entries first) and their count.
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    rows: usize,
    /// The block's body drag wrenches (`6 n` a sample) and a floating base's state (12 a
    /// sample, [`Given::base`]), when every sample brought its plant's.
    drag: Vec<f64>,
    base: Vec<f64>,
    given: bool,
    work: TermsWork,
}

/// Samples per block of [`Breakdown`].
const BREAKDOWN_ROWS: usize = 32;

impl Breakdown {
    pub(crate) fn new(model: &Model) -> Breakdown {
        Breakdown::with_work(model, TermsWork::new(model))
    }

    /// At the lanes of `work` (the tests take two on any CPU).
    pub(crate) fn with_work(model: &Model, work: TermsWork) -> Breakdown {
        let (nq, nv) = (model.nq(), model.nv());
        Breakdown {
            q: vec![0.0; BREAKDOWN_ROWS * nq],
            qd: vec![0.0; BREAKDOWN_ROWS * nv],
            qdd: vec![0.0; BREAKDOWN_ROWS * nv],
            rows: 0,
            drag: vec![0.0; BREAKDOWN_ROWS * 6 * model.dof()],
            base: vec![0.0; if model.floating() { BREAKDOWN_ROWS * 12 } else { 0 }],
            given: true,
            work,
        }
    }

    /// Add a sample's state `(q, v, v̇)` (`nq`, `nv`, `nv`) and, if the plant has just
    /// evaluated its ABA at that `(q, v)`, the plant's workspace `plant` (its drag and base
    /// state are taken from it); a full block's breakdown goes into `terms` (the joints'
    /// entries of each part, [`TERM_NAMES`]' order).
    #[inline(always)]
    pub(crate) fn push(&mut self, model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], plant: Option<&Data>, terms: &mut [Vec<f64>]) {
        let (nq, nv, n, r) = (q.len(), qd.len(), model.dof(), self.rows);
        copy_few(&mut self.q[r * nq..(r + 1) * nq], q);
        copy_few(&mut self.qd[r * nv..(r + 1) * nv], qd);
        copy_few(&mut self.qdd[r * nv..(r + 1) * nv], qdd);
        match plant {
            Some(d) if self.given => {
                if model.fluid.is_some() {
                    for i in 0..n {
                        let (w, v) = (d.drag[i].w.0, d.drag[i].v.0);
                        let o = &mut self.drag[(r * n + i) * 6..(r * n + i + 1) * 6];
                        (o[0], o[1], o[2], o[3], o[4], o[5]) = (w[0], w[1], w[2], v[0], v[1], v[2]);
                    }
                }
                if model.floating() {
                    let (g, u, v) = (d.base_g.0, d.base_u.0, d.base_v.to_array());
                    let o = &mut self.base[r * 12..(r + 1) * 12];
                    (o[0], o[1], o[2], o[3], o[4], o[5]) = (g[0], g[1], g[2], u[0], u[1], u[2]);
                    (o[6], o[7], o[8], o[9], o[10], o[11]) = (v[0], v[1], v[2], v[3], v[4], v[5]);
                }
            }
            _ => self.given = false,
        }
        self.rows += 1;
        if self.rows == BREAKDOWN_ROWS {
            self.flush(model, terms);
        }
    }

    /// The breakdown of the samples held into `terms`.
    pub(crate) fn flush(&mut self, model: &Model, terms: &mut [Vec<f64>]) {
        let (nq, nv, n, r) = (model.nq(), model.nv(), model.dof(), self.rows);
        if r == 0 {
            return;
        }
        let given = match self.given {
            true => Given {
                drag: model.fluid.is_some().then(|| &self.drag[..r * 6 * n]),
                base: model.floating().then(|| &self.base[..r * 12]),
            },
            false => Given::default(),
        };
        let (q, qd, qdd) = (&self.q[..r * nq], &self.qd[..r * nv], &self.qdd[..r * nv]);
        torque_terms_rows(model, &mut self.work, q, qd, qdd, &given, TermsOut::Joints(&mut terms[..TERM_NAMES.len()]));
        self.rows = 0;
        self.given = true;
    }
}

/// `$fixed::<N>($args)` for `N = $len` from 1 to 13 (a sample's few numbers), else `$other`.
macro_rules! by_few {
    ($len:expr, $fixed:ident($($arg:expr),*), $other:expr) => {
        match $len {
            1 => $fixed::<1>($($arg),*),
            2 => $fixed::<2>($($arg),*),
            3 => $fixed::<3>($($arg),*),
            4 => $fixed::<4>($($arg),*),
            5 => $fixed::<5>($($arg),*),
            6 => $fixed::<6>($($arg),*),
            7 => $fixed::<7>($($arg),*),
            8 => $fixed::<8>($($arg),*),
            9 => $fixed::<9>($($arg),*),
            10 => $fixed::<10>($($arg),*),
            11 => $fixed::<11>($($arg),*),
            12 => $fixed::<12>($($arg),*),
            13 => $fixed::<13>($($arg),*),
            _ => $other,
        }
    };
}

/// `to.copy_from_slice(x)` for the few numbers of one sample, as [`push_few`] does.
#[inline(always)]
pub(crate) fn copy_few(to: &mut [f64], x: &[f64]) {
    #[inline(always)]
    fn fixed<const N: usize>(to: &mut [f64], x: &[f64]) {
        let (to, x): (&mut [f64; N], &[f64; N]) = (to.try_into().expect("N is the length"), x.try_into().expect("N is the length"));
        *to = *x;
    }
    by_few!(x.len(), fixed(to, x), to.copy_from_slice(x))
}

/// `v.extend_from_slice(x)` for the few numbers of one sample: up to 13 as a copy of a size
/// known at compile time, which the compiler writes as moves (a call into memcpy, for three
/// numbers, costs more than the copy).
#[inline(always)]
pub(crate) fn push_few(v: &mut Vec<f64>, x: &[f64]) {
    #[inline(always)]
    fn fixed<const N: usize>(v: &mut Vec<f64>, x: &[f64]) {
        let x: &[f64; N] = x.try_into().expect("N is the length");
        v.extend_from_slice(x);
    }
    by_few!(x.len(), fixed(v, x), v.extend_from_slice(x))
}

/// Append one sample: state, held torque, reference, and the plant's `q̈` and (to `terms`,
/// when recorded) its breakdown; `dy` gets `f(y)`, the plant's derivative under the held
/// command.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn record(
    model: &Model,
    sim: &Simulation,
    plant: &mut Plant<'_>,
    out: &mut Trajectory,
    terms: Option<&mut Breakdown>,
    t: f64,
    y: &[f64],
    (qr, qdr, qddr): (&[f64], &[f64], &[f64]),
    dy: &mut [f64],
) -> Result<()> {
    let n = model.dof();
    let (q, qd) = y.split_at(n);
    plant.eval(y, dy);
    let qdd = &dy[n..];
    if let Some(i) = qdd.iter().position(|a| !a.is_finite()) {
        return Err(Error::Simulation {
            time: t,
            message: format!(
                "the acceleration of joint {} '{}' is no longer finite; the run diverged (gains too high for the step, or dt too large)",
                i + 1,
                model.joints[i].name
            ),
        });
    }
    out.t.push(t);
    let series = [(&mut out.q, q), (&mut out.qd, qd), (&mut out.qdd, qdd), (&mut out.tau, &plant.u[..])];
    for (v, x) in series.into_iter().chain([(&mut out.q_ref, qr), (&mut out.qd_ref, qdr), (&mut out.qdd_ref, qddr)]) {
        push_few(v, x);
    }
    if let Some(terms) = terms {
        // τ = Σ_k τ^k(q, q̇, q̈) + G² J_m q̈ + τ_f(q̇)
        // the plant's drag at this (q, q̇), from the evaluation above (in a fluid)
        terms.push(model, q, qd, qdd, Some(&plant.data), &mut out.terms);
        let base = TERM_NAMES.len();
        for i in 0..n {
            out.terms[base].push(plant.armature[i] * qdd[i]);
            out.terms[base + 1].push(sim.actuators[i].friction(qd[i]));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
