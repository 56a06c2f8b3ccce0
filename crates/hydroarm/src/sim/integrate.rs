//! Integrators over one hold interval of the controller, where the right-hand side
//! `ẏ = f(y)` does not depend on time (the command is held; the reference is not in it).
// the loops index stages and components as the tableau's sums are written
#![allow(clippy::needless_range_loop)]

/// A time-invariant right-hand side `ẏ = f(y)`.
pub(crate) trait Rhs {
    /// Write `f(y)` into `dy`.
    fn eval(&mut self, y: &[f64], dy: &mut [f64]);
}

/// Workspace of the classical fourth-order Runge–Kutta step.
pub(crate) struct Rk4 {
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
}

impl Rk4 {
    pub fn new(m: usize) -> Self {
        Rk4 { k: std::array::from_fn(|_| vec![0.0; m]), tmp: vec![0.0; m] }
    }

    /// One step of size `h`, in place, given `f0 = f(y)` (the caller has it from recording
    /// the sample): `y += h/6 (k1 + 2 k2 + 2 k3 + k4)`, `k1 = f0`, `k2 = f(y + h/2 k1)`,
    /// `k3 = f(y + h/2 k2)`, `k4 = f(y + h k3)`.
    pub fn step(&mut self, f: &mut impl Rhs, y: &mut [f64], f0: &[f64], h: f64) {
        let [k1, k2, k3, k4] = &mut self.k;
        let tmp = &mut self.tmp;
        k1.copy_from_slice(f0);
        for j in 0..y.len() {
            tmp[j] = y[j] + 0.5 * h * k1[j];
        }
        f.eval(tmp, k2);
        for j in 0..y.len() {
            tmp[j] = y[j] + 0.5 * h * k2[j];
        }
        f.eval(tmp, k3);
        for j in 0..y.len() {
            tmp[j] = y[j] + h * k3[j];
        }
        f.eval(tmp, k4);
        for j in 0..y.len() {
            y[j] += h / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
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
    /// Steps accepted and rejected, for the record.
    pub accepted: usize,
    pub rejected: usize,
}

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
            accepted: 0,
            rejected: 0,
        }
    }

    /// Integrate `y` from `t0` to `t1` (the right-hand side fixed over the interval), given
    /// `f0 = f(y)`, calling `sample(t, y)` at each of `samples` (increasing, in `(t0, t1]`)
    /// from the dense output. Returns `Err(t)` with the time reached if the state stops being
    /// finite.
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
    ) -> Result<(), f64> {
        let m = y.len();
        let mut t = t0;
        let mut next = 0;
        // FSAL: k1 of the first step is f(y0); afterwards the last stage of the previous step
        self.k[0].copy_from_slice(f0);
        while t < t1 {
            let last = self.h >= t1 - t;
            let h = if last { t1 - t } else { self.h };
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
                return Err(t);
            }
            // h_new = h · clamp(0.9 err^(-1/5), 0.2, 5)
            let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
            if err > 1.0 {
                self.rejected += 1;
                self.h = h * factor.min(1.0);
                continue;
            }
            self.accepted += 1;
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
            if !last {
                self.h = h * factor;
            }
        }
        Ok(())
    }
}
