//! Controllers and actuators: what turns the measured state and the reference into the
//! torque each joint's drive delivers.

use std::borrow::Cow;

use super::kernels::Kernels;
use super::reference::Reference;
use crate::algo::batch::rnea_batch;
use crate::algo::coeffs::Coeffs;
use crate::algo::{Data, Terms};
use crate::model::Model;
use crate::simd::dispatch::Width;
use crate::simd::Real;

/// Which model a controller uses for its model-based terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelChoice {
    /// No model: the law's model terms are zero.
    None,
    /// The arm in vacuum/air (`model.with_fluid(None)`): no buoyancy, added mass or drag.
    Dry,
    /// The plant's own model, hydrodynamics included.
    Wet,
}

/// The control law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// `τ = τ_ff(q_r, q̇_r, q̈_r) + Kp (q_r - q) + Kd (q̇_r - q̇)`, with the feedforward the
    /// inverse dynamics of the chosen model along the reference (the seed's controller).
    PdFeedforward,
    /// `τ = ID_model(q, q̇, q̈_r + Kp (q_r - q) + Kd (q̇_r - q̇))`: the model's inverse dynamics
    /// at the measured state (computed torque; the model must not be `None`).
    ComputedTorque,
    /// `τ = Kp e + Ki ∫e dt + Kd ė + G_model(q)`: PID with the chosen model's weight and
    /// buoyancy compensated at the measured configuration.
    Pid,
}

/// A controller: law, model, per-joint gains and its rate.
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    /// Control law.
    pub law: Law,
    /// Model of the model-based terms.
    pub model: ModelChoice,
    /// Proportional gains, N m/rad (N/m for prismatic joints). Computed torque: 1/s².
    pub kp: Vec<f64>,
    /// Derivative gains, N m s/rad. Computed torque: 1/s.
    pub kd: Vec<f64>,
    /// Integral gains (PID only), N m/(rad s).
    pub ki: Vec<f64>,
    /// Controller period, s: the command is computed at `k · period` and held (zero-order
    /// hold) until the next tick. A whole multiple of the sample interval `dt`.
    pub period: f64,
}

/// One joint's drive: motor, gearbox and seals, all seen at the joint (output) side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuator {
    /// Gear ratio `G` (motor turns per joint turn), ≥ 1 for a reducer.
    pub gear_ratio: f64,
    /// Rotor inertia `J_m` about the motor axis, kg m²; the joint feels `G² J_m`.
    pub rotor_inertia: f64,
    /// Viscous friction `b`, N m s/rad at the joint.
    pub viscous: f64,
    /// Coulomb (seal and gear) friction `τ_c`, N m at the joint, smoothed as
    /// `τ_c tanh(q̇ / coulomb_velocity)`.
    pub coulomb: f64,
    /// Velocity scale of the Coulomb smoothing, rad/s (positive).
    pub coulomb_velocity: f64,
    /// Largest torque the drive delivers, N m at the joint (`G` times the motor's); `inf` for none.
    pub torque_limit: f64,
    /// Speed limit, rad/s: above it the drive delivers no torque that speeds the joint up
    /// further; `inf` for none.
    pub speed_limit: f64,
}

impl Actuator {
    /// A direct, frictionless, unlimited drive: the seed's idealisation.
    pub const IDEAL: Actuator = Actuator {
        gear_ratio: 1.0,
        rotor_inertia: 0.0,
        viscous: 0.0,
        coulomb: 0.0,
        coulomb_velocity: 0.05,
        torque_limit: f64::INFINITY,
        speed_limit: f64::INFINITY,
    };

    /// Reflected rotor inertia `G² J_m`, kg m².
    #[inline]
    pub fn armature(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.rotor_inertia
    }

    /// Friction torque opposing the motion, `b q̇ + τ_c tanh(q̇ / v_c)`, N m (lane by lane).
    #[inline]
    pub fn friction<T: Real>(&self, qd: T) -> T {
        if self.coulomb == 0.0 {
            return qd.scale(self.viscous);
        }
        T::from_fn(|k| {
            let v = qd.lane(k);
            self.viscous * v + self.coulomb * (v / self.coulomb_velocity).tanh()
        })
    }

    /// The torque the drive delivers for a demand `tau` at joint speed `qd`: clipped to the
    /// torque limit, and cut to zero where it would push the joint beyond its speed limit
    /// (lane by lane).
    #[inline]
    pub fn limit<T: Real>(&self, tau: T, qd: T) -> T {
        T::from_fn(|k| {
            let (tau, qd) = (tau.lane(k).clamp(-self.torque_limit, self.torque_limit), qd.lane(k));
            if qd.abs() >= self.speed_limit && tau * qd > 0.0 {
                0.0
            } else {
                tau
            }
        })
    }
}

/// The controller's memory and workspaces during one run, or during a run per lane (each
/// lane its own gains and integral; the law and its model shared).
pub(crate) struct ControllerState<'m, T: Real = f64, C: Coeffs<T> = Model> {
    law: Law,
    /// The model of the model terms (`None` for `ModelChoice::None`): one, or one per lane.
    model: Option<Cow<'m, C>>,
    kernels: Kernels<T, C>,
    data: Data<T>,
    kp: Vec<T>,
    kd: Vec<T>,
    ki: Vec<T>,
    /// `∫ e dt` per joint (PID).
    integral: Vec<T>,
    acc: Vec<T>,
    zero: Vec<T>,
}

impl<'m, T: Real, C: Coeffs<T>> ControllerState<'m, T, C> {
    /// The state of `controller(k)` in lane `k` (the same law and model in every lane),
    /// whose model terms use `plant` as its [`ModelChoice`] says (the plant itself, or the
    /// plant dry); `data` is a workspace for the RNEA of `kernels`.
    pub fn new<'c>(controller: impl Fn(usize) -> &'c Controller, plant: &'m C, data: Data<T>, kernels: Kernels<T, C>) -> Self {
        let first = controller(0);
        let n = plant.model().dof();
        let model = match first.model {
            ModelChoice::None => None,
            ModelChoice::Wet => Some(Cow::Borrowed(plant)),
            ModelChoice::Dry => Some(Cow::Owned(plant.dry())),
        };
        let gain = |f: fn(&Controller) -> &[f64]| -> Vec<T> { (0..n).map(|i| T::from_fn(|k| f(controller(k))[i])).collect() };
        ControllerState {
            law: first.law,
            model,
            kernels,
            data,
            kp: gain(|c| &c.kp),
            kd: gain(|c| &c.kd),
            ki: gain(|c| &c.ki),
            integral: vec![T::zero(); n],
            acc: vec![T::zero(); n],
            zero: vec![T::zero(); n],
        }
    }

    /// The model a PD + feedforward law takes its feedforward from (`None` for another law,
    /// or without a model): what [`Ahead`] computes the feedforward with.
    pub fn feedforward_model(&self) -> Option<&C> {
        match self.law {
            Law::PdFeedforward => self.model.as_deref(),
            _ => None,
        }
    }

    /// The demanded joint torques at a tick, before the drives' limits.
    ///
    /// `reference = (q_r, q̇_r, q̈_r)` at the tick; `feedforward` is the reference half a
    /// period later, where the held command acts on average (this cancels the zero-order
    /// hold's half-period lag; the reference is known ahead), or the feedforward torque
    /// already computed there. `actuators` are the drives the model terms also compensate
    /// (rotor inertia, friction) when a model is used.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn command(
        &mut self,
        q: &[T],
        qd: &[T],
        reference: (&[T], &[T], &[T]),
        feedforward: Feedforward<'_, T>,
        actuators: &[Actuator],
        period: f64,
        tau: &mut [T],
    ) {
        let n = q.len();
        let (qr, qdr, qddr) = reference;
        match self.law {
            Law::PdFeedforward => {
                // τ = ID(q_r, q̇_r, q̈_r) + A q̈_r + τ_f(q̇_r) + Kp (q_r - q) + Kd (q̇_r - q̇)
                match feedforward {
                    Feedforward::At(qf, qdf, qddf) => self.model_torque(qf, qdf, qddf, actuators, Terms::ALL, tau),
                    Feedforward::Torque(ff) => tau.copy_from_slice(ff),
                }
                for i in 0..n {
                    tau[i] += self.kp[i] * (qr[i] - q[i]) + self.kd[i] * (qdr[i] - qd[i]);
                }
            }
            Law::ComputedTorque => {
                // a = q̈_r + Kp e + Kd ė ;  τ = ID(q, q̇, a) + A a + τ_f(q̇)
                for i in 0..n {
                    self.acc[i] = qddr[i] + self.kp[i] * (qr[i] - q[i]) + self.kd[i] * (qdr[i] - qd[i]);
                }
                let acc = std::mem::take(&mut self.acc);
                self.model_torque(q, qd, &acc, actuators, Terms::ALL, tau);
                self.acc = acc;
            }
            Law::Pid => {
                // τ = Kp e + Ki ∫e + Kd ė + G(q)
                let z = std::mem::take(&mut self.zero);
                self.model_torque(q, &z, &z, &[], Terms { inertia: false, velocity: false, gravity: true, drag: false }, tau);
                self.zero = z;
                for i in 0..n {
                    let e = qr[i] - q[i];
                    tau[i] += self.kp[i] * e + self.ki[i] * self.integral[i] + self.kd[i] * (qdr[i] - qd[i]);
                }
                // ∫e advances by e·period after the command (forward Euler), but not while
                // the drive saturates (anti-windup by conditional integration)
                for i in 0..n {
                    let e = qr[i] - q[i];
                    let at_limit = tau[i].abs().ge(T::splat(actuators[i].torque_limit));
                    let saturated = T::and(at_limit, T::not((tau[i] * e).le(T::zero())));
                    self.integral[i] = T::select(saturated, self.integral[i], self.integral[i] + e.scale(period));
                }
            }
        }
    }

    /// The chosen model's torques (of `terms`) at a state, plus the drives' rotor inertia
    /// and friction when `actuators` is not empty; zero without a model.
    #[inline(always)]
    fn model_torque(&mut self, q: &[T], qd: &[T], qdd: &[T], actuators: &[Actuator], terms: Terms, tau: &mut [T]) {
        let Some(model) = self.model.as_deref() else {
            tau.fill(T::zero());
            return;
        };
        self.kernels.rnea(model, &mut self.data, q, qd, qdd, terms);
        tau.copy_from_slice(&self.data.tau[..tau.len()]);
        add_drives(actuators, qd, qdd, tau);
    }
}

/// `τ += A q̈ + τ_f(q̇)`: the drives' rotor inertia and friction, which a model-based law
/// compensates along with the model's torque.
#[inline(always)]
fn add_drives<T: Real>(actuators: &[Actuator], qd: &[T], qdd: &[T], tau: &mut [T]) {
    for (i, a) in actuators.iter().enumerate() {
        tau[i] += qdd[i].scale(a.armature()) + a.friction(qd[i]);
    }
}

/// A PD + feedforward law's feedforward at a tick.
#[derive(Clone, Copy)]
pub(crate) enum Feedforward<'a, T> {
    /// The reference `(q_r, q̇_r, q̈_r)` at the feedforward point: the model's inverse
    /// dynamics is taken there, one state (or a state per lane) at a time.
    At(&'a [T], &'a [T], &'a [T]),
    /// That feedforward torque, `ID(q_r, q̇_r, q̈_r) + A q̈_r + τ_f(q̇_r)`, already computed
    /// ([`Ahead`]).
    Torque(&'a [T]),
}

/// The ticks of one run ahead, a block at a time: the reference at each tick's feedforward
/// point (half a period after the tick) and, for a PD + feedforward law with a model, the
/// feedforward torque there. That torque depends on the reference alone, not on the state,
/// so a single run takes it with the batch RNEA, a tick per SIMD lane (about a quarter of
/// the cost of one state at a time), instead of at each tick.
pub(crate) struct Ahead {
    n: usize,
    /// Sample interval, samples per tick, the last sample's index and the tick period.
    dt: f64,
    ticks: usize,
    last: usize,
    period: f64,
    /// The tick index of the block's first row (`usize::MAX` before the first block).
    first: usize,
    /// The block's feedforward points' times.
    times: Vec<f64>,
    /// Rows of `n`: the reference at the feedforward points, and the feedforward torques
    /// (empty without a model).
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
}

/// Ticks per block of [`Ahead`].
const AHEAD_TICKS: usize = 128;

impl Ahead {
    /// For a run sampled every `dt` s with `samples` samples and a tick every `ticks` samples.
    pub fn new(n: usize, dt: f64, ticks: usize, samples: usize) -> Ahead {
        let rows = AHEAD_TICKS * n;
        Ahead {
            n,
            dt,
            ticks,
            last: samples - 1,
            period: ticks as f64 * dt,
            first: usize::MAX,
            times: vec![0.0; AHEAD_TICKS],
            q: vec![0.0; rows],
            qd: vec![0.0; rows],
            qdd: vec![0.0; rows],
            tau: vec![0.0; rows],
        }
    }

    /// The tick at sample `k` (a multiple of the tick's samples, or the run's last sample):
    /// its feedforward point `(q_r, q̇_r, q̈_r)` and, when `model` is given, the feedforward
    /// torque `ID_model(q_r, q̇_r, q̈_r) + A q̈_r + τ_f(q̇_r)` there. Ticks are asked in order.
    pub fn at(&mut self, k: usize, reference: &Reference, model: Option<&Model>, actuators: &[Actuator]) -> Tick<'_> {
        let n = self.n;
        // the tick's index: the last sample, when it is not on a tick, is the next tick's
        let j = k.div_ceil(self.ticks);
        if self.first == usize::MAX || j < self.first || j >= self.first + AHEAD_TICKS {
            self.fill(j, reference, model, actuators);
        }
        let r = (j - self.first) * n..(j - self.first + 1) * n;
        Tick {
            q: &self.q[r.clone()],
            qd: &self.qd[r.clone()],
            qdd: &self.qdd[r.clone()],
            tau: model.map(|_| &self.tau[r]),
        }
    }

    /// The block of ticks from `j0`.
    fn fill(&mut self, j0: usize, reference: &Reference, model: Option<&Model>, actuators: &[Actuator]) {
        let n = self.n;
        self.first = j0;
        let rows = (self.last.div_ceil(self.ticks) + 1 - j0).min(AHEAD_TICKS);
        // each tick's time as the loop writes it, `k · dt`, then half a period on
        for (r, t) in self.times[..rows].iter_mut().enumerate() {
            *t = ((j0 + r) * self.ticks).min(self.last) as f64 * self.dt + 0.5 * self.period;
        }
        let s = ..rows * n;
        reference.eval_rows(&self.times[..rows], &mut self.q[s], &mut self.qd[s], &mut self.qdd[s]);
        if let Some(model) = model {
            let s = ..rows * n;
            // four lanes where the CPU has AVX2, as the breakdown's blocks take (bursts of
            // AVX-512 between one-state code cost more than they give: the seed run without
            // its breakdown, 17.4–18.0 ms at four lanes, 19.0–19.1 ms at eight, model 167)
            let width = Width::W4.runs().then_some(Width::W4);
            if rnea_batch(model, &self.q[s], &self.qd[s], &self.qdd[s], Terms::ALL, &mut self.tau[s], width).is_err() {
                // a reference whose values overflow: tick by tick, the overflowing ticks'
                // torques not finite, which the loop reports at their tick as any other
                for r in 0..rows {
                    let s = r * n..(r + 1) * n;
                    let (q, qd, qdd) = (&self.q[s.clone()], &self.qd[s.clone()], &self.qdd[s.clone()]);
                    if rnea_batch(model, q, qd, qdd, Terms::ALL, &mut self.tau[s.clone()], width).is_err() {
                        self.tau[s].fill(f64::NAN);
                    }
                }
            }
            for r in 0..rows {
                let s = r * n..(r + 1) * n;
                add_drives(actuators, &self.qd[s.clone()], &self.qdd[s.clone()], &mut self.tau[s]);
            }
        }
    }
}

/// One tick of [`Ahead`].
pub(crate) struct Tick<'a> {
    pub q: &'a [f64],
    pub qd: &'a [f64],
    pub qdd: &'a [f64],
    pub tau: Option<&'a [f64]>,
}

impl<'a> Tick<'a> {
    /// The law's feedforward: the torque when computed, else the point.
    pub fn feedforward(&self) -> Feedforward<'a, f64> {
        match self.tau {
            Some(tau) => Feedforward::Torque(tau),
            None => Feedforward::At(self.q, self.qd, self.qdd),
        }
    }
}
