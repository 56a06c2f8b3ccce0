//! Integrators over one hold interval of the controller, where the right-hand side
//! `ẏ = f(y)` does not depend on time (the command is held; the reference is not in it).
// the loops index stages and components as the tableau's sums are written
#![allow(clippy::needless_range_loop)]

use crate::simd::Real;

/// A time-invariant right-hand side `ẏ = f(y)`, of one state or of a state per lane.
pub(crate) trait Rhs<T: Real = f64> {
    /// Write `f(y)` into `dy`.
    fn eval(&mut self, y: &[T], dy: &mut [T]);
}

/// Workspace of the classical fourth-order Runge–Kutta step.
pub(crate) struct Rk4<T: Real = f64> {
    /// `k2, k3, k4` (`k1` is the caller's `f0`).
    k: [Vec<T>; 3],
    tmp: Vec<T>,
}

impl<T: Real> Rk4<T> {
    pub fn new(m: usize) -> Self {
        Rk4 { k: std::array::from_fn(|_| vec![T::zero(); m]), tmp: vec![T::zero(); m] }
    }

    /// One step of size `h`, in place, given `f0 = f(y)` (the caller has it from recording
    /// the sample): `y += h/6 (k1 + 2 k2 + 2 k3 + k4)`, `k1 = f0`, `k2 = f(y + h/2 k1)`,
    /// `k3 = f(y + h/2 k2)`, `k4 = f(y + h k3)`.
    #[inline(always)]
    pub fn step(&mut self, f: &mut impl Rhs<T>, y: &mut [T], f0: &[T], h: f64) {
        let [k2, k3, k4] = &mut self.k;
        let tmp = &mut self.tmp;
        let k1 = f0;
        for j in 0..y.len() {
            tmp[j] = y[j] + k1[j].scale(0.5 * h);
        }
        f.eval(tmp, k2);
        for j in 0..y.len() {
            tmp[j] = y[j] + k2[j].scale(0.5 * h);
        }
        f.eval(tmp, k3);
        for j in 0..y.len() {
            tmp[j] = y[j] + k3[j].scale(h);
        }
        f.eval(tmp, k4);
        for j in 0..y.len() {
            y[j] += (k1[j] + (k2[j] + k3[j]).scale(2.0) + k4[j]).scale(h / 6.0);
        }
    }
}

// Dormand & Prince (1980) 5(4) tableau (nodes c = 0, 1/5, 3/10, 4/5, 8/9, 1, 1: unused, the
// right-hand side being autonomous); the error weights are b5 - b4 (Hairer, Nørsett &
// Wanner, *Solving ODEs I*, §II.5, table 5.2), the dense output is Hairer's `dopri5`
// continuous extension of order 4.
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
const E: [f64; 7] = [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// The most steps (accepted and rejected) one hold interval may take.
pub(crate) const MAX_TRIES: usize = 1_000_000;

/// Why [`Dopri5::advance`] stopped short of the interval's end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Stop {
    /// The error estimate stopped being finite at this time.
    NotFinite(f64),
    /// The step size fell to `step` at `time` (to rounding, or past [`MAX_TRIES`] tries).
    StepTooSmall { time: f64, step: f64 },
}

impl Stop {
    /// As a simulation error (`what`: the error for a state that stopped being finite).
    pub(crate) fn error(self, not_finite: impl FnOnce(f64) -> crate::error::Error) -> crate::error::Error {
        match self {
            Stop::NotFinite(t) => not_finite(t),
            Stop::StepTooSmall { time, step } => crate::error::Error::Simulation {
                time,
                message: format!(
                    "the adaptive step fell to {step:.3e} s: the run is too stiff for the tolerance (loosen rtol/atol, or use rk4 with a small dt)"
                ),
            },
        }
    }
}

/// Adaptive Dormand–Prince 5(4) with error control per step and dense output.
pub(crate) struct Dopri5 {
    /// Relative and absolute tolerances of the local error.
    pub rtol: f64,
    pub atol: f64,
    /// The step size to try next (kept across hold intervals).
    pub h: f64,
    k: [Vec<f64>; 7],
    y1: Vec<f64>,
    tmp: Vec<f64>,
    /// Dense-output coefficients of the last accepted step.
    r: [Vec<f64>; 5],
    /// The error norm of the last accepted step, at least 1e-4 (Hairer's `facold`, the
    /// proportional part of the step-size rule; kept across hold intervals).
    err_old: f64,
    /// Whether the step just tried was rejected: the accepted retry may not grow the step.
    reject: bool,
    /// Steps accepted and rejected, for the record.
    pub accepted: usize,
    pub rejected: usize,
}

// Hairer's `dopri5` step-size rule, with its defaults: safety factor, the bounds of h_new / h,
// and the Lund stabilisation (PI control) β.
const SAFE: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
const BETA: f64 = 0.04;
/// The exponent of the current error, `1/5 - 0.75 β` (1/5 without the PI part).
const EXPO: f64 = 0.2 - 0.75 * BETA;

impl Dopri5 {
    pub fn new(m: usize, rtol: f64, atol: f64, h: f64) -> Self {
        Dopri5 {
            rtol,
            atol,
            h,
            k: std::array::from_fn(|_| vec![0.0; m]),
            y1: vec![0.0; m],
            tmp: vec![0.0; m],
            r: std::array::from_fn(|_| vec![0.0; m]),
            err_old: 1e-4,
            reject: false,
            accepted: 0,
            rejected: 0,
        }
    }

    /// Hairer's step-size rule (his `dopri5.f`, with its defaults; *Solving ODEs I* §II.4),
    /// given the error norm `err` of a step of size `h`; returns whether the step is accepted
    /// and sets the size of the next try:
    /// - rejected (`err > 1`): `h · max(0.9 err^-α, 0.2)`, `α = 1/5 - 0.75 β`;
    /// - accepted: `h · clamp(0.9 err^-α err_old^β, 0.2, 10)` (PI control: `err_old` is the
    ///   previous accepted step's error, at least 1e-4), and no larger than `h` right after a
    ///   rejection (which would most likely be rejected again);
    /// - accepted and `cut` (shortened to end on the interval's end): the step size it would
    ///   give says nothing about the solution's scale, and the next interval goes on with
    ///   the step size and `err_old` of the last full step.
    fn control(&mut self, h: f64, err: f64, cut: bool) -> bool {
        // (err = 0: fac11 = 0, the quotients are infinite and the bounds give the factor)
        let fac11 = err.powf(EXPO);
        if err > 1.0 {
            self.rejected += 1;
            self.reject = true;
            self.h = h * (SAFE / fac11).max(FAC_MIN);
            return false;
        }
        self.accepted += 1;
        if !cut {
            let mut h_new = h * (SAFE * self.err_old.powf(BETA) / fac11).clamp(FAC_MIN, FAC_MAX);
            if self.reject {
                h_new = h_new.min(h);
            }
            self.h = h_new;
            self.err_old = err.max(1e-4);
        }
        self.reject = false;
        true
    }

    /// Integrate `y` from `t0` to `t1` (the right-hand side fixed over the interval), given
    /// `f0 = f(y)`, calling `sample(t, y)` at each of `samples` (increasing, in `(t0, t1]`)
    /// from the dense output. Stops with [`Stop`] if the state stops being finite, or if the
    /// step size falls to rounding or the interval takes more than [`MAX_TRIES`] tries (a
    /// problem too stiff for the tolerance: never a hang).
    #[allow(clippy::too_many_arguments)]
    pub fn advance(
        &mut self,
        f: &mut impl Rhs,
        y: &mut [f64],
        f0: &[f64],
        t0: f64,
        t1: f64,
        samples: &[f64],
        mut sample: impl FnMut(f64, &[f64]),
    ) -> Result<(), Stop> {
        let m = y.len();
        let mut t = t0;
        let mut next = 0;
        let mut tries = 0usize;
        // FSAL: k1 of the first step is f(y0); afterwards the last stage of the previous step
        self.k[0].copy_from_slice(f0);
        while t < t1 {
            // a step that would end within 1 % of t1 is stretched to it (Hairer's rule: no sliver
            // step after it); one that would pass t1 is cut there
            let last = t + 1.01 * self.h >= t1;
            let h = if last { t1 - t } else { self.h };
            // Hairer's "step size too small" (0.1 |h| ≤ |t| u), and a bound on the work
            tries += 1;
            if (!last && 0.1 * h <= t.abs() * f64::EPSILON) || h <= 0.0 || tries > MAX_TRIES {
                return Err(Stop::StepTooSmall { time: t, step: h });
            }
            // a step cut at t1 says little about the step size to use: it leaves the controller's
            // state as it was (the hold intervals chain, so the next one starts where this left)
            let cut = last && h < self.h;
            // stages: k_s = f(y + h Σ_{j<s} a_sj k_j), s = 2..7 (stage 7 at the 5th-order solution)
            for s in 1..7 {
                for j in 0..m {
                    let mut acc = 0.0;
                    for (l, a) in A[s].iter().enumerate().take(s) {
                        acc += a * self.k[l][j];
                    }
                    self.tmp[j] = y[j] + h * acc;
                }
                if s == 6 {
                    self.y1.copy_from_slice(&self.tmp);
                }
                let (tmp, k) = (&self.tmp, &mut self.k[s]);
                f.eval(tmp, k);
            }
            // err = ‖h Σ e_s k_s / (atol + rtol max(|y0|, |y1|))‖_rms
            let mut err = 0.0;
            for j in 0..m {
                let mut e = 0.0;
                for s in 0..7 {
                    e += E[s] * self.k[s][j];
                }
                let scale = self.atol + self.rtol * y[j].abs().max(self.y1[j].abs());
                err += (h * e / scale).powi(2);
            }
            let err = (err / m as f64).sqrt();
            if !err.is_finite() {
                return Err(Stop::NotFinite(t));
            }
            if !self.control(h, err, cut) {
                continue;
            }
            // dense output: y(t + θh) = r0 + θ (r1 + (1-θ) (r2 + θ (r3 + (1-θ) r4)))
            for j in 0..m {
                let dy = self.y1[j] - y[j];
                let bspl = h * self.k[0][j] - dy;
                self.r[0][j] = y[j];
                self.r[1][j] = dy;
                self.r[2][j] = bspl;
                self.r[3][j] = dy - h * self.k[6][j] - bspl;
                let mut d = 0.0;
                for s in 0..7 {
                    d += D[s] * self.k[s][j];
                }
                self.r[4][j] = h * d;
            }
            let t_new = if last { t1 } else { t + h };
            while next < samples.len() && samples[next] <= t_new {
                let th = (samples[next] - t) / h;
                for j in 0..m {
                    let r = &self.r;
                    self.tmp[j] = r[0][j] + th * (r[1][j] + (1.0 - th) * (r[2][j] + th * (r[3][j] + (1.0 - th) * r[4][j])));
                }
                sample(samples[next], &self.tmp);
                next += 1;
            }
            y.copy_from_slice(&self.y1);
            let (k0, rest) = self.k.split_at_mut(1);
            k0[0].copy_from_slice(&rest[5]);
            t = t_new;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ẋ = v, v̇ = -x`: the solution from `(1, 0)` is `(cos t, -sin t)`.
    struct Oscillator;

    impl Rhs for Oscillator {
        fn eval(&mut self, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = -y[0];
        }
    }

    /// A stiff pair: `y₀` decays onto `y₁` at a rate of 1e9 /s while `y₁` drifts slowly; an
    /// explicit method is held to steps of a few nanoseconds by its stability.
    struct Stiff;

    impl Rhs for Stiff {
        fn eval(&mut self, y: &[f64], dy: &mut [f64]) {
            dy[0] = -1e9 * (y[0] - y[1]);
            dy[1] = 1.0;
        }
    }

    #[test]
    fn a_run_too_stiff_for_its_steps_stops_with_an_error_not_a_hang() {
        // a second of it would take ~3e8 steps: past MAX_TRIES, an error naming the step
        let mut dp = Dopri5::new(2, 1e-10, 1e-12, 1e-3);
        let mut y = [1.0, 0.0];
        let f0 = [-1e9, 1.0];
        let stop = dp.advance(&mut Stiff, &mut y, &f0, 0.0, 1.0, &[], |_, _| {}).unwrap_err();
        let Stop::StepTooSmall { time, step } = stop else { panic!("{stop:?}") };
        assert!(time > 0.0 && time < 1.0 && step < 1e-7, "{time} {step}");
        let e = stop.error(|_| unreachable!()).to_string();
        assert!(e.contains("too stiff"), "{e}");
    }

    /// One step of size `h` from `(1, 0)` (tolerances so loose that it is accepted), sampled
    /// at `θ h` from the dense output: the errors at `θ h` and at `h`.
    fn one_step(h: f64, theta: f64) -> (f64, f64) {
        let mut dp = Dopri5::new(2, 1.0, 1.0, h);
        let mut y = [1.0, 0.0];
        let mut mid = [0.0; 2];
        dp.advance(&mut Oscillator, &mut y, &[0.0, -1.0], 0.0, h, &[theta * h], |_, ys| mid.copy_from_slice(ys)).unwrap();
        assert_eq!((dp.accepted, dp.rejected), (1, 0));
        let t = theta * h;
        let e_mid = (mid[0] - t.cos()).hypot(mid[1] + t.sin());
        let e_end = (y[0] - h.cos()).hypot(y[1] + h.sin());
        (e_mid, e_end)
    }

    #[test]
    fn the_step_is_of_order_5_and_the_dense_output_of_order_4() {
        // local errors: O(h^6) at the step's end, O(h^5) inside it; halving h divides them by
        // 64 and 32 (measured from h = 0.2: 64.7 at the end; 32.3, 32.8, 34.7 at θ = 0.3, 0.5,
        // 0.8). An interpolant of lower order (a cubic Hermite one: 16) fails this.
        for theta in [0.3, 0.5, 0.8] {
            let (m1, e1) = one_step(0.2, theta);
            let (m2, e2) = one_step(0.1, theta);
            assert!((e1 / e2 - 64.0).abs() < 6.0, "end: {e1:e} / {e2:e}");
            assert!((m1 / m2 - 32.0).abs() < 5.0, "θ = {theta}: {m1:e} / {m2:e}");
        }
        // the interpolant meets the step's end
        let (m, e) = one_step(0.2, 1.0);
        assert!((m - e).abs() < 1e-16, "{m:e} vs {e:e}");
    }

    #[test]
    fn the_step_size_rule_is_hairers() {
        let mut dp = Dopri5::new(1, 1e-6, 1e-6, 0.1);
        // rejected: shrink by 0.9 err^-0.17, at most fivefold
        assert!(!dp.control(0.1, 2.0, false));
        assert!((dp.h - 0.1 * 0.9 * 2f64.powf(-EXPO)).abs() < 1e-15);
        assert!(!dp.control(0.1, 1e6, false));
        assert_eq!(dp.h, 0.1 * FAC_MIN);
        // accepted right after a rejection: no growth, however small the error
        assert!(dp.control(0.02, 1e-3, false));
        assert_eq!(dp.h, 0.02);
        // then: grow by 0.9 err^-0.17 err_old^0.04, at most tenfold (also for err = 0)
        assert!(dp.control(0.02, 0.5, false));
        let want = 0.02 * 0.9 * 0.5f64.powf(-EXPO) * 1e-3f64.powf(BETA);
        assert!((dp.h - want).abs() < 1e-15, "{} vs {want}", dp.h);
        assert!(dp.control(0.02, 0.0, false));
        assert_eq!(dp.h, 0.02 * FAC_MAX);
        // a step cut at the interval's end changes neither the step size nor err_old
        let (h, old) = (dp.h, dp.err_old);
        assert!(dp.control(1e-4, 1e-9, true));
        assert_eq!((dp.h, dp.err_old), (h, old));
        assert_eq!((dp.accepted, dp.rejected), (4, 2));
    }

    #[test]
    fn the_global_error_is_proportional_to_the_tolerance() {
        // over 20 s (about 3 periods) the error at the end scales with rtol = atol: 1000 times
        // tighter gives errors 1000 times smaller (measured 6.5e-6 and 6.2e-9) in 1000^(1/5) ≈ 4
        // times the steps (81 and 314, none rejected); a controller that ignored the tolerance
        // or used a wrong error exponent would fail it
        let run = |tol: f64| {
            let mut dp = Dopri5::new(2, tol, tol, 1e-3);
            let mut y = [1.0, 0.0];
            dp.advance(&mut Oscillator, &mut y, &[0.0, -1.0], 0.0, 20.0, &[], |_, _| {}).unwrap();
            ((y[0] - 20f64.cos()).hypot(y[1] + 20f64.sin()), dp.accepted, dp.rejected)
        };
        let (e6, n6, r6) = run(1e-6);
        let (e9, n9, r9) = run(1e-9);
        assert!(e6 < 2e-5 && e9 < 2e-8, "{e6:e}, {e9:e}");
        assert!((300.0..3000.0).contains(&(e6 / e9)), "{e6:e} / {e9:e}");
        let ratio = n9 as f64 / n6 as f64;
        assert!((3.0..5.5).contains(&ratio), "steps {n6} -> {n9}");
        assert!(r6 + r9 <= 2, "rejected {r6}, {r9}");
    }
}
