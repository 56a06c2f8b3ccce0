//! Joint references `q_ref(t)` with their first two derivatives (the feedforward needs `q̈_ref`).

use crate::error::{Error, Result};

/// One sinusoid `A sin(2π f t + φ)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sine {
    /// Amplitude `A`, rad (m for a prismatic joint).
    pub amplitude: f64,
    /// Frequency `f`, Hz.
    pub frequency: f64,
    /// Phase `φ`, rad.
    pub phase: f64,
}

/// A clamped cubic spline through waypoints of one joint: `C²`, zero velocity at both ends,
/// held at the first and last value outside the waypoints' times.
#[derive(Clone, Debug, PartialEq)]
pub struct Spline {
    /// Waypoint times, s, strictly increasing.
    pub t: Vec<f64>,
    /// Waypoint positions.
    pub y: Vec<f64>,
    /// Second derivatives at the waypoints (the spline's moments `M_k`).
    pub m: Vec<f64>,
}

impl Spline {
    /// The clamped spline (end slopes zero) through `(t_k, y_k)`; `t` strictly increasing,
    /// at least two points (checked by the caller).
    pub fn clamped(t: &[f64], y: &[f64]) -> Spline {
        let n = t.len();
        let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let slope: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
        // tridiagonal system for the moments M_k (end slopes s_0 = s_n = 0):
        //   2 h_0 M_0 + h_0 M_1 = 6 (slope_0 - 0)
        //   h_{k-1} M_{k-1} + 2 (h_{k-1} + h_k) M_k + h_k M_{k+1} = 6 (slope_k - slope_{k-1})
        //   h_{n-2} M_{n-2} + 2 h_{n-2} M_{n-1} = 6 (0 - slope_{n-2})
        let (mut lower, mut diag, mut upper, mut rhs) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        diag[0] = 2.0 * h[0];
        upper[0] = h[0];
        rhs[0] = 6.0 * slope[0];
        for k in 1..n - 1 {
            lower[k] = h[k - 1];
            diag[k] = 2.0 * (h[k - 1] + h[k]);
            upper[k] = h[k];
            rhs[k] = 6.0 * (slope[k] - slope[k - 1]);
        }
        lower[n - 1] = h[n - 2];
        diag[n - 1] = 2.0 * h[n - 2];
        rhs[n - 1] = -6.0 * slope[n - 2];
        // Thomas algorithm (the matrix is strictly diagonally dominant)
        for k in 1..n {
            let w = lower[k] / diag[k - 1];
            diag[k] -= w * upper[k - 1];
            rhs[k] -= w * rhs[k - 1];
        }
        let mut m = vec![0.0; n];
        m[n - 1] = rhs[n - 1] / diag[n - 1];
        for k in (0..n - 1).rev() {
            m[k] = (rhs[k] - upper[k] * m[k + 1]) / diag[k];
        }
        Spline { t: t.to_vec(), y: y.to_vec(), m }
    }

    /// `(y, ẏ, ÿ)` at time `t`.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let n = self.t.len();
        if t <= self.t[0] {
            return (self.y[0], 0.0, 0.0);
        }
        if t >= self.t[n - 1] {
            return (self.y[n - 1], 0.0, 0.0);
        }
        let k = self.t.partition_point(|&tk| tk <= t) - 1;
        let h = self.t[k + 1] - self.t[k];
        let (a, b) = (self.t[k + 1] - t, t - self.t[k]);
        let (mk, mk1) = (self.m[k], self.m[k + 1]);
        // y = M_k a³/6h + M_{k+1} b³/6h + (y_k/h - M_k h/6) a + (y_{k+1}/h - M_{k+1} h/6) b
        let ck = self.y[k] / h - mk * h / 6.0;
        let ck1 = self.y[k + 1] / h - mk1 * h / 6.0;
        let y = mk * a * a * a / (6.0 * h) + mk1 * b * b * b / (6.0 * h) + ck * a + ck1 * b;
        let yd = -mk * a * a / (2.0 * h) + mk1 * b * b / (2.0 * h) - ck + ck1;
        let ydd = (mk * a + mk1 * b) / h;
        (y, yd, ydd)
    }
}

/// A joint-space reference: positions, velocities and accelerations as functions of time.
#[derive(Clone, Debug, PartialEq)]
pub enum Reference {
    /// Per joint `q_i(t) = offset_i + Σ_k A_ik sin(2π f_ik t + φ_ik)` (one term per joint is the
    /// seed's sine).
    Sines {
        /// Offsets, one per joint.
        offset: Vec<f64>,
        /// The sinusoids of each joint.
        terms: Vec<Vec<Sine>>,
    },
    /// Quintic point-to-point move from `start` to `goal` over `[t_start, t_start + move_time]`,
    /// zero velocity and acceleration at both ends, held outside.
    Quintic {
        /// Start positions.
        start: Vec<f64>,
        /// Goal positions.
        goal: Vec<f64>,
        /// When the move begins, s.
        t_start: f64,
        /// How long it lasts, s (positive).
        move_time: f64,
    },
    /// Waypoints through a clamped cubic spline per joint.
    Waypoints(Vec<Spline>),
}

impl Reference {
    /// Per-joint sines of one term each.
    pub fn sine(amplitude: &[f64], frequency: &[f64], phase: &[f64], offset: &[f64]) -> Reference {
        let terms = (0..amplitude.len())
            .map(|i| vec![Sine { amplitude: amplitude[i], frequency: frequency[i], phase: phase[i] }])
            .collect();
        Reference::Sines { offset: offset.to_vec(), terms }
    }

    /// Waypoints `q[k][i]` (time `t[k]`, joint `i`), checked: at least two, times finite and
    /// strictly increasing, positions finite, one per joint.
    pub fn waypoints(t: &[f64], q: &[Vec<f64>], dof: usize) -> Result<Reference> {
        if t.len() < 2 || t.len() != q.len() {
            return Err(Error::value("reference.t", format!("need at least 2 waypoints with one row of q each, got {} times and {} rows", t.len(), q.len())));
        }
        if let Some(k) = t.iter().position(|x| !x.is_finite()) {
            return Err(Error::value("reference.t", format!("entry {k} is not finite")));
        }
        if let Some(k) = t.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::value(
                "reference.t",
                format!("times must increase strictly: t[{}] = {} follows t[{k}] = {}", k + 1, t[k + 1], t[k]),
            ));
        }
        for (k, row) in q.iter().enumerate() {
            if row.len() != dof {
                return Err(Error::value("reference.q", format!("row {k} has {} values, expected {dof} (one per joint)", row.len())));
            }
            if let Some(i) = row.iter().position(|x| !x.is_finite()) {
                return Err(Error::value("reference.q", format!("row {k}, joint {i} is not finite")));
            }
        }
        let splines = (0..dof).map(|i| Spline::clamped(t, &q.iter().map(|r| r[i]).collect::<Vec<_>>())).collect();
        Ok(Reference::Waypoints(splines))
    }

    /// Number of joints it drives.
    pub fn dof(&self) -> usize {
        match self {
            Reference::Sines { offset, .. } => offset.len(),
            Reference::Quintic { start, .. } => start.len(),
            Reference::Waypoints(s) => s.len(),
        }
    }

    /// `q_ref, q̇_ref, q̈_ref` at time `t`, written into the three slices (length `dof`).
    pub fn eval(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        match self {
            Reference::Sines { offset, terms } => {
                for i in 0..offset.len() {
                    // q = c + Σ A sin(ω t + φ) ;  q̇ = Σ A ω cos(ω t + φ) ;  q̈ = -Σ A ω² sin(ω t + φ)
                    let (mut p, mut v, mut a) = (offset[i], 0.0, 0.0);
                    for s in &terms[i] {
                        let w = std::f64::consts::TAU * s.frequency;
                        let (sn, cs) = (w * t + s.phase).sin_cos();
                        p += s.amplitude * sn;
                        v += s.amplitude * w * cs;
                        a -= s.amplitude * w * w * sn;
                    }
                    q[i] = p;
                    qd[i] = v;
                    qdd[i] = a;
                }
            }
            Reference::Quintic { start, goal, t_start, move_time } => {
                // s(τ) = 10τ³ - 15τ⁴ + 6τ⁵, τ = (t - t_start)/T clamped to [0, 1]
                let tau = ((t - t_start) / move_time).clamp(0.0, 1.0);
                let inside = t > *t_start && t < t_start + move_time;
                let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
                let (sd, sdd) = if inside {
                    (
                        30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / move_time,
                        60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (move_time * move_time),
                    )
                } else {
                    (0.0, 0.0)
                };
                for i in 0..start.len() {
                    let d = goal[i] - start[i];
                    q[i] = start[i] + d * s;
                    qd[i] = d * sd;
                    qdd[i] = d * sdd;
                }
            }
            Reference::Waypoints(splines) => {
                for (i, sp) in splines.iter().enumerate() {
                    (q[i], qd[i], qdd[i]) = sp.eval(t);
                }
            }
        }
    }
}
