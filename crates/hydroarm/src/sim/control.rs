//! Controllers and actuators: what turns the measured state and the reference into the
//! torque each joint's drive delivers.

use crate::algo::rnea::rnea_unchecked;
use crate::algo::{Data, Terms};
use crate::model::Model;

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

    /// Friction torque opposing the motion, `b q̇ + τ_c tanh(q̇ / v_c)`, N m.
    #[inline]
    pub fn friction(&self, qd: f64) -> f64 {
        if self.coulomb == 0.0 {
            return self.viscous * qd;
        }
        self.viscous * qd + self.coulomb * (qd / self.coulomb_velocity).tanh()
    }

    /// The torque the drive delivers for a demand `tau` at joint speed `qd`: clipped to the
    /// torque limit, and cut to zero where it would push the joint beyond its speed limit.
    #[inline]
    pub fn limit(&self, tau: f64, qd: f64) -> f64 {
        let tau = tau.clamp(-self.torque_limit, self.torque_limit);
        if qd.abs() >= self.speed_limit && tau * qd > 0.0 {
            0.0
        } else {
            tau
        }
    }
}

/// The controller's memory and workspaces during one run.
pub(crate) struct ControllerState<'m> {
    pub controller: &'m Controller,
    /// The model of the model terms (`None` for `ModelChoice::None`).
    pub model: Option<&'m Model>,
    pub data: Data,
    /// `∫ e dt` per joint (PID).
    pub integral: Vec<f64>,
    pub acc: Vec<f64>,
    pub zero: Vec<f64>,
}

impl<'m> ControllerState<'m> {
    pub fn new(controller: &'m Controller, model: Option<&'m Model>, n: usize, data: Data) -> Self {
        ControllerState { controller, model, data, integral: vec![0.0; n], acc: vec![0.0; n], zero: vec![0.0; n] }
    }

    /// The demanded joint torques at a tick, before the drives' limits.
    ///
    /// `reference = (q_r, q̇_r, q̈_r)` at the tick; `feedforward = (q_r, q̇_r, q̈_r)` half a
    /// period later, where the held command acts on average (this cancels the zero-order
    /// hold's half-period lag; the reference is known ahead). `actuators` are the drives
    /// the model terms also compensate (rotor inertia, friction) when a model is used.
    #[allow(clippy::too_many_arguments)]
    pub fn command(
        &mut self,
        q: &[f64],
        qd: &[f64],
        reference: (&[f64], &[f64], &[f64]),
        feedforward: (&[f64], &[f64], &[f64]),
        actuators: &[Actuator],
        period: f64,
        tau: &mut [f64],
    ) {
        let c = self.controller;
        let n = q.len();
        let (qr, qdr, qddr) = reference;
        match c.law {
            Law::PdFeedforward => {
                // τ = ID(q_r, q̇_r, q̈_r) + A q̈_r + τ_f(q̇_r) + Kp (q_r - q) + Kd (q̇_r - q̇)
                let (qf, qdf, qddf) = feedforward;
                self.model_torque(qf, qdf, qddf, actuators, Terms::ALL, tau);
                for i in 0..n {
                    tau[i] += c.kp[i] * (qr[i] - q[i]) + c.kd[i] * (qdr[i] - qd[i]);
                }
            }
            Law::ComputedTorque => {
                // a = q̈_r + Kp e + Kd ė ;  τ = ID(q, q̇, a) + A a + τ_f(q̇)
                for i in 0..n {
                    self.acc[i] = qddr[i] + c.kp[i] * (qr[i] - q[i]) + c.kd[i] * (qdr[i] - qd[i]);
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
                    tau[i] += c.kp[i] * e + c.ki[i] * self.integral[i] + c.kd[i] * (qdr[i] - qd[i]);
                }
                // ∫e advances by e·period after the command (forward Euler), but not while
                // the drive saturates (anti-windup by conditional integration)
                for i in 0..n {
                    let e = qr[i] - q[i];
                    let saturated = tau[i].abs() >= actuators[i].torque_limit && tau[i] * e > 0.0;
                    if !saturated {
                        self.integral[i] += e * period;
                    }
                }
            }
        }
    }

    /// The chosen model's torques (of `terms`) at a state, plus the drives' rotor inertia
    /// and friction when `actuators` is not empty; zero without a model.
    fn model_torque(&mut self, q: &[f64], qd: &[f64], qdd: &[f64], actuators: &[Actuator], terms: Terms, tau: &mut [f64]) {
        let Some(model) = self.model else {
            tau.fill(0.0);
            return;
        };
        rnea_unchecked(model, &mut self.data, q, qd, qdd, None, terms);
        tau.copy_from_slice(self.data.tau.as_slice());
        for (i, a) in actuators.iter().enumerate() {
            tau[i] += a.armature() * qdd[i] + a.friction(qd[i]);
        }
    }
}
