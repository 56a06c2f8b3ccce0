//! Joint references `q_ref(t)` with their first two derivatives (the feedforward needs `q̈_ref`).

use crate::error::{Error, Result};
use crate::simd::{F64x2, Real};
#[cfg(target_arch = "x86_64")]
use crate::simd::F64x4;

/// `q = c + Σ A sin(ω t + φ)`, `q̇ = Σ A ω cos(ω t + φ)`, `q̈ = -Σ A ω² sin(ω t + φ)` of the
/// terms `(A, ω, φ)`, for one reference or a reference per lane ([`super::lanes`]): one
/// arithmetic, so lanes and single runs follow the same reference.
#[inline(always)]
pub(crate) fn sum_of_sines<T: Real>(offset: T, terms: impl Iterator<Item = (T, T, T)>, t: T) -> (T, T, T) {
    let (mut p, mut v, mut a) = (offset, T::zero(), T::zero());
    for (amp, w, phase) in terms {
        let (sn, cs) = (w * t + phase).sin_cos();
        p += amp * sn;
        v += amp * w * cs;
        a -= amp * w * w * sn;
    }
    (p, v, a)
}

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

/// A cubic spline through waypoints of one joint that starts and ends at rest: `C²`, zero
/// velocity **and** zero acceleration at both ends, held at the first and last value outside
/// the waypoints' times, so that the reference — and the torque that tracks it — has no step
/// where the motion starts or stops.
///
/// A cubic spline through `n` points has two free conditions; rest at both ends asks four.
/// The other two come from two extra knots whose positions are free (Biagiotti and
/// Melchiorri, *Trajectory Planning for Automatic Machines and Robots*, 2008, §4.4.4): at the
/// middle of the first and of the last interval (at a third and two thirds of the one
/// interval of two waypoints). Their positions follow from the end conditions, and the
/// moments `M_k` from a tridiagonal system.
#[derive(Clone, Debug, PartialEq)]
pub struct Spline {
    /// Knot times, s, strictly increasing: the waypoints' and the two extra knots.
    pub t: Vec<f64>,
    /// Positions at the knots (the waypoints', and the extra knots' as solved for).
    pub y: Vec<f64>,
    /// Second derivatives at the knots (the spline's moments `M_k`; zero at both ends).
    pub m: Vec<f64>,
}

impl Spline {
    /// The spline through `(t_k, y_k)` at rest at both ends (velocity and acceleration zero);
    /// `t` strictly increasing, at least two points (checked by the caller).
    #[allow(clippy::needless_range_loop)]
    pub fn rest_to_rest(t: &[f64], y: &[f64]) -> Spline {
        let n = t.len();
        // the knots: the waypoints with an extra one in the first and in the last interval
        let (a, b) = if n == 2 {
            (t[0] + (t[1] - t[0]) / 3.0, t[1] - (t[1] - t[0]) / 3.0)
        } else {
            (0.5 * (t[0] + t[1]), 0.5 * (t[n - 2] + t[n - 1]))
        };
        let mut tk = Vec::with_capacity(n + 2);
        let mut yk = Vec::with_capacity(n + 2);
        tk.extend([t[0], a]);
        yk.extend([y[0], 0.0]);
        tk.extend_from_slice(&t[1..n - 1]);
        yk.extend_from_slice(&y[1..n - 1]);
        tk.extend([b, t[n - 1]]);
        yk.extend([0.0, y[n - 1]]);
        let k = n + 2;
        let h: Vec<f64> = tk.windows(2).map(|w| w[1] - w[0]).collect();
        // M_0 = M_{K-1} = 0 (acceleration), and the end slopes zero give the extra positions:
        //   ẏ(t_0) = (Y_1 - Y_0)/h_0 - h_0 (2 M_0 + M_1)/6 = 0        ⇒  Y_1 = Y_0 + (h_0²/6) M_1
        //   ẏ(t_K) = (Y_K - Y_{K-1})/h + h (M_{K-1} + 2 M_K)/6 = 0    ⇒  Y_{K-1} = Y_K + (h²/6) M_{K-1}
        // (indices K-1, K here are k-2, k-1 below)
        let (alpha, beta) = (h[0] * h[0] / 6.0, h[k - 2] * h[k - 2] / 6.0);
        // the moment equation at each inner knot j = 1..k-2:
        //   h_{j-1} M_{j-1} + 2 (h_{j-1} + h_j) M_j + h_j M_{j+1}
        //     = 6 (Y_{j+1}/h_j - Y_j (1/h_j + 1/h_{j-1}) + Y_{j-1}/h_{j-1})
        // with Y_1 and Y_{k-2} replaced as above (their M terms moved to the left)
        let m_in = k - 2;
        let (mut lower, mut diag, mut upper, mut rhs) = (vec![0.0; m_in], vec![0.0; m_in], vec![0.0; m_in], vec![0.0; m_in]);
        for j in 1..=k - 2 {
            let r = j - 1;
            lower[r] = h[j - 1];
            diag[r] = 2.0 * (h[j - 1] + h[j]);
            upper[r] = h[j];
            // the coefficients of Y_{j-1}, Y_j, Y_{j+1} on the right
            let coef = [(j - 1, 6.0 / h[j - 1]), (j, -6.0 * (1.0 / h[j] + 1.0 / h[j - 1])), (j + 1, 6.0 / h[j])];
            for (i, c) in coef {
                if i == 1 {
                    // c Y_1 = c Y_0 + c α M_1
                    rhs[r] += c * yk[0];
                    add_at(&mut lower, &mut diag, &mut upper, r, 0, -c * alpha);
                } else if i == k - 2 {
                    rhs[r] += c * yk[k - 1];
                    add_at(&mut lower, &mut diag, &mut upper, r, k - 3, -c * beta);
                } else {
                    rhs[r] += c * yk[i];
                }
            }
        }
        // (M_0 and M_{k-1} are zero: the first lower and last upper coefficients drop out)
        lower[0] = 0.0;
        upper[m_in - 1] = 0.0;
        // Thomas algorithm
        for r in 1..m_in {
            let w = lower[r] / diag[r - 1];
            diag[r] -= w * upper[r - 1];
            rhs[r] -= w * rhs[r - 1];
        }
        let mut m = vec![0.0; k];
        m[k - 2] = rhs[m_in - 1] / diag[m_in - 1];
        for r in (0..m_in - 1).rev() {
            m[r + 1] = (rhs[r] - upper[r] * m[r + 2]) / diag[r];
        }
        yk[1] = yk[0] + alpha * m[1];
        yk[k - 2] = yk[k - 1] + beta * m[k - 2];
        Spline { t: tk, y: yk, m }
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

/// Add `c` to row `r`'s coefficient of inner unknown `col` (`M_{col+1}`) of a tridiagonal
/// system held as its three diagonals (`col` is `r - 1`, `r` or `r + 1`).
fn add_at(lower: &mut [f64], diag: &mut [f64], upper: &mut [f64], r: usize, col: usize, c: f64) {
    match col as isize - r as isize {
        -1 => lower[r] += c,
        0 => diag[r] += c,
        1 => upper[r] += c,
        _ => unreachable!("an end position enters only its neighbours' equations"),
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
    /// Waypoints through a cubic spline per joint, at rest at both ends ([`Spline`]).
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
        let splines = (0..dof).map(|i| Spline::rest_to_rest(t, &q.iter().map(|r| r[i]).collect::<Vec<_>>())).collect();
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

    /// [`Reference::eval`] at each of `times`, into rows of `dof` (`times.len() × dof`, row
    /// by row): sums of sines a time per SIMD lane, four at a time with AVX2, else two (the
    /// same arithmetic lane by lane as one time's: the same bits), anything else time by time.
    pub fn eval_rows(&self, times: &[f64], q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let n = self.dof();
        debug_assert!(q.len() == times.len() * n && qd.len() == q.len() && qdd.len() == q.len());
        if let Reference::Sines { offset, terms } = self {
            #[cfg(target_arch = "x86_64")]
            if crate::simd::dispatch::has_avx2_fma() {
                // SAFETY: the CPU runs AVX2 and FMA.
                return unsafe { sines_rows_avx2(offset, terms, times, q, qd, qdd) };
            }
            return sines_rows::<F64x2>(offset, terms, times, q, qd, qdd);
        }
        for (r, &t) in times.iter().enumerate() {
            let s = r * n..(r + 1) * n;
            self.eval(t, &mut q[s.clone()], &mut qd[s.clone()], &mut qdd[s]);
        }
    }

    /// `q_ref, q̇_ref, q̈_ref` at time `t`, written into the three slices (length `dof`).
    pub fn eval(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        match self {
            Reference::Sines { offset, terms } => {
                #[cfg(target_arch = "x86_64")]
                if crate::simd::dispatch::has_avx2_fma() {
                    // SAFETY: the CPU runs AVX2 and FMA.
                    return unsafe { sines_one_avx2(offset, terms, t, q, qd, qdd) };
                }
                sines_one(offset, terms, t, q, qd, qdd);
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

/// [`Reference::eval`] of sums of sines at one time `t`.
#[inline(always)]
fn sines_one(offset: &[f64], terms: &[Vec<Sine>], t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
    for i in 0..offset.len() {
        let sines = terms[i].iter().map(|s| (s.amplitude, std::f64::consts::TAU * s.frequency, s.phase));
        (q[i], qd[i], qdd[i]) = sum_of_sines(offset[i], sines, t);
    }
}

/// [`sines_one`] compiled with AVX2 and FMA, as [`sines_rows_avx2`] is: where the lanes'
/// products and sums fuse (`.cargo/config.toml`), one time's fuse the same way, and the two
/// give the same bits.
///
/// # Safety
/// The CPU must run AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn sines_one_avx2(offset: &[f64], terms: &[Vec<Sine>], t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
    sines_one(offset, terms, t, q, qd, qdd)
}

/// [`Reference::eval_rows`] of sums of sines at `T::LANES` times at once (the last group
/// padded with the last time).
#[inline(always)]
fn sines_rows<T: Real>(offset: &[f64], terms: &[Vec<Sine>], times: &[f64], q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
    let n = offset.len();
    let rows = times.len();
    for r0 in (0..rows).step_by(T::LANES) {
        let t = T::from_fn(|k| times[(r0 + k).min(rows - 1)]);
        for i in 0..n {
            let sines = terms[i].iter().map(|s| (T::splat(s.amplitude), T::splat(std::f64::consts::TAU * s.frequency), T::splat(s.phase)));
            let (p, v, a) = sum_of_sines(T::splat(offset[i]), sines, t);
            for k in 0..T::LANES.min(rows - r0) {
                let j = (r0 + k) * n + i;
                (q[j], qd[j], qdd[j]) = (p.lane(k), v.lane(k), a.lane(k));
            }
        }
    }
}

/// [`sines_rows`] in four lanes, compiled with AVX2.
///
/// # Safety
/// The CPU must run AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn sines_rows_avx2(offset: &[f64], terms: &[Vec<Sine>], times: &[f64], q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
    sines_rows::<F64x4>(offset, terms, times, q, qd, qdd)
}

/// Samples per block of [`SampleRefs`].
const SAMPLE_BLOCK: usize = 128;

/// A run's reference at its samples `t_k = k · dt`, a block of samples at a time
/// ([`Reference::eval_rows`]: for sums of sines, a sample per SIMD lane).
pub(crate) struct SampleRefs {
    n: usize,
    dt: f64,
    /// The block's first sample (`usize::MAX` before the first block).
    first: usize,
    times: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl SampleRefs {
    /// For a reference of `n` joints sampled every `dt` s.
    pub(crate) fn new(n: usize, dt: f64) -> SampleRefs {
        let z = || vec![0.0; SAMPLE_BLOCK * n];
        SampleRefs { n, dt, first: usize::MAX, times: vec![0.0; SAMPLE_BLOCK], q: z(), qd: z(), qdd: z() }
    }

    /// `(q_ref, q̇_ref, q̈_ref)` at sample `k`, as `reference.eval(k as f64 * dt)` gives them.
    #[inline]
    pub(crate) fn at(&mut self, reference: &Reference, k: usize) -> (&[f64], &[f64], &[f64]) {
        if k < self.first || k - self.first >= SAMPLE_BLOCK {
            self.first = k;
            for (j, t) in self.times.iter_mut().enumerate() {
                *t = (k + j) as f64 * self.dt;
            }
            reference.eval_rows(&self.times, &mut self.q, &mut self.qd, &mut self.qdd);
        }
        let r = (k - self.first) * self.n..(k - self.first + 1) * self.n;
        (&self.q[r.clone()], &self.qd[r.clone()], &self.qdd[r])
    }
}
