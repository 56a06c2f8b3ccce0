//! The vehicle and its arm simulated together: the floating base integrated on its manifold,
//! a station-keeping controller, thrust allocation with saturation, and first-order thrusters.
//!
//! The state is `y = [ξ (6), q_joints (n), v (6 + n), thrusts (m, with thrust dynamics)]`.
//! The vehicle's pose is carried in a chart centred on its pose at the last controller tick,
//! `p = p_c + δp`, `R = R_c Exp(θ)`, `ξ = (δp, θ)`, whose rates are
//!
//! ```text
//! δṗ = R v_lin ;  θ̇ = J_r(θ)⁻¹ ω ;  J_r(θ)⁻¹ = I + ½[θ]× + (1/θ² - (1 + cos θ)/(2θ sin θ)) [θ]×²
//! ```
//!
//! so any Runge–Kutta method keeps its order on the manifold (Munthe-Kaas) and the quaternion
//! is a unit by construction: the chart is moved to the new pose at every tick, where `θ` is
//! small (a tick's rotation).
//!
//! The arm's controller is today's, on the model of the arm held still (`Model::held_still`):
//! the arm does not know that its base moves. The vehicle's controller holds the pose it
//! starts at:
//!
//! ```text
//! τ_v = τ_ff - Kp e - Ki ∫e dt - Kd ν        (vehicle frame, [force; moment])
//! e = [Rᵀ (p - p_ref); 2 sgn(w) vec(q_ref⁻¹ ⊗ q)]
//! ```
//!
//! with the feedforward `τ_ff` the whole system's weight and buoyancy on the vehicle at the
//! measured configuration (station keeping) or, in addition, the arm's predicted reaction: the
//! wrench that holds the vehicle still while the arm follows its reference (feedforward).
//! Thrust allocation is the weighted least-norm solution of `B f = τ_v`, thrusters that
//! saturate fixed at their limit and the rest solved again.

use nalgebra::{DMatrix, DVector, DVectorView, DVectorViewMut};

use super::control::{Ahead, ControllerState};
use super::reference::SampleRefs;
use super::kernels::Kernels;
use super::integrate::{Dopri5, Rhs, Rk4};
use super::{push_few, Actuator, Breakdown, Integrator, Simulation, Trajectory};
use crate::algo::aba::{aba_floating_at, place_joints};
use crate::algo::floating::quaternion_rotation;
use crate::algo::kinematics::base_gravity;
use crate::algo::rnea::rnea_unchecked;
use crate::algo::{Data, Terms, TERM_NAMES};
use crate::error::{Error, Result};
use crate::joint::Xf;
use crate::model::{Model, Thruster};
use crate::spatial::{Pose, Vec3, M3, V3};

/// How a run on a floating model treats the vehicle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VehicleMode {
    /// Held still where it starts: the fixed-base model of today (the arm's reaction is
    /// recorded as the wrench the mounting takes).
    Held,
    /// Free, held by station keeping: PID on the pose error plus the system's weight and
    /// buoyancy compensated.
    StationKeeping,
    /// Station keeping with the arm's predicted reaction as feedforward.
    Feedforward,
}

impl VehicleMode {
    /// The name the model file uses.
    pub fn name(self) -> &'static str {
        match self {
            VehicleMode::Held => "held",
            VehicleMode::StationKeeping => "station_keeping",
            VehicleMode::Feedforward => "feedforward",
        }
    }
}

/// The vehicle's controller: mode, gains (vehicle frame, `[x y z roll pitch yaw]`) and
/// whether the thrusters lag.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleControl {
    /// How the vehicle is treated.
    pub mode: VehicleMode,
    /// Proportional gains, N/m and N m/rad.
    pub kp: [f64; 6],
    /// Derivative gains, N s/m and N m s/rad.
    pub kd: [f64; 6],
    /// Integral gains, N/(m s) and N m/(rad s).
    pub ki: [f64; 6],
    /// Whether the thrusters' first-order lags (their `time_constant`) are simulated.
    pub thrust_dynamics: bool,
}

impl VehicleControl {
    /// Gains of a second-order loop per axis at `bandwidth` Hz with damping `zeta` on the
    /// axis's inertia `m_k` (the floating mass matrix's diagonal, added mass and the arm
    /// included): `Kp = m ω²`, `Kd = 2 ζ ω m`, `Ki = Kp ω / 10`.
    pub fn from_bandwidth(model: &Model, q0: &[f64], mode: VehicleMode, bandwidth: f64, zeta: f64) -> VehicleControl {
        let mut data = Data::new(model);
        crate::algo::crba::crba_unchecked(model, &mut data, q0);
        let nv = model.nv();
        let w = std::f64::consts::TAU * bandwidth;
        let m: [f64; 6] = std::array::from_fn(|k| data.m[k * nv + k]);
        VehicleControl {
            mode,
            kp: m.map(|m| m * w * w),
            kd: m.map(|m| 2.0 * zeta * w * m),
            ki: m.map(|m| m * w * w * w / 10.0),
            thrust_dynamics: true,
        }
    }

    /// Check the gains, naming the field.
    pub(crate) fn check(&self) -> Result<()> {
        for (name, g) in [("vehicle.kp", &self.kp), ("vehicle.kd", &self.kd), ("vehicle.ki", &self.ki)] {
            if let Some(i) = g.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(Error::value(name, format!("entry {i} must be finite and non-negative, got {}", g[i])));
            }
        }
        Ok(())
    }
}

/// Weighted least-norm thrust allocation with saturation.
pub struct Allocation {
    /// `B`: column `k` the wrench `[force; moment]` (vehicle frame) of a unit thrust of
    /// thruster `k`.
    b: DMatrix<f64>,
    min: Vec<f64>,
    max: Vec<f64>,
    /// Weights (thrust cost), one per thruster.
    weight: Vec<f64>,
    /// `W^-1/2 (B W^-1/2)⁺`: the solution with every thruster free, kept.
    all_free: DMatrix<f64>,
}

impl Allocation {
    /// The allocation of `thrusters`, all weighted alike.
    pub fn new(thrusters: &[Thruster]) -> Allocation {
        let m = thrusters.len();
        let mut b = DMatrix::zeros(6, m);
        for (k, t) in thrusters.iter().enumerate() {
            // [moment; force] about the origin → [force; moment]
            let w = t.unit_wrench();
            for r in 0..6 {
                b[(r, k)] = w[(r + 3) % 6];
            }
        }
        // each thruster's cost in units of its capacity: Σ (f_k / f_max,k)², so that a weaker
        // thruster is asked less
        let weight: Vec<f64> = thrusters.iter().map(|t| 1.0 / t.max.max(-t.min).powi(2)).collect();
        let all_free = Self::solution(&b, &weight, &(0..m).collect::<Vec<_>>());
        Allocation { b, min: thrusters.iter().map(|t| t.min).collect(), max: thrusters.iter().map(|t| t.max).collect(), weight, all_free }
    }

    /// `W_f^-1/2 (B_f W_f^-1/2)⁺` over the thrusters `free`: `f_free = S τ`.
    fn solution(b: &DMatrix<f64>, weight: &[f64], free: &[usize]) -> DMatrix<f64> {
        if free.is_empty() {
            return DMatrix::zeros(0, 6);
        }
        let bf = DMatrix::from_fn(6, free.len(), |r, c| b[(r, free[c])] / weight[free[c]].sqrt());
        let mut pinv = bf.pseudo_inverse(1e-9).expect("a pseudo-inverse exists for any matrix");
        for (c, &k) in free.iter().enumerate() {
            let w = 1.0 / weight[k].sqrt();
            pinv.row_mut(c).scale_mut(w);
        }
        pinv
    }

    /// The wrench `[force; moment]` of thrusts `f`.
    #[inline(always)]
    pub fn wrench(&self, f: &[f64]) -> [f64; 6] {
        let mut w = [0.0; 6];
        for (k, fk) in f.iter().enumerate() {
            for (r, wr) in w.iter_mut().enumerate() {
                *wr += self.b[(r, k)] * fk;
            }
        }
        w
    }

    /// Thrusts for the demanded wrench `tau` (`[force; moment]`): `f = W⁻¹ Bᵀ (B W⁻¹ Bᵀ)⁺ τ`
    /// over the free thrusters, `W = diag(1 / f_max²)` (each thrust's cost relative to its
    /// capacity); those beyond a limit are fixed there and the rest solved for
    /// what remains, until none is beyond (at most `m` rounds). Directions the thrusters
    /// cannot push are left out (the pseudo-inverse).
    #[inline(always)]
    pub fn allocate(&self, tau: &[f64; 6], out: &mut [f64]) {
        let m = self.weight.len();
        // every thruster free, the kept solution: done unless a thrust is beyond a limit (the
        // first round below, without its allocations)
        self.all_free.mul_to(&DVectorView::from_slice(tau, 6), &mut DVectorViewMut::from_slice(out, m));
        if out.iter().zip(self.min.iter().zip(&self.max)).all(|(f, (lo, hi))| f >= lo && f <= hi) {
            return;
        }
        let mut fixed: Vec<Option<f64>> = vec![None; m];
        for _ in 0..=m {
            let free: Vec<usize> = (0..m).filter(|&k| fixed[k].is_none()).collect();
            let mut rest = DVector::from_column_slice(tau);
            for (k, f) in fixed.iter().enumerate() {
                if let Some(f) = f {
                    rest -= self.b.column(k) * *f;
                }
            }
            let mut f = vec![0.0; m];
            if !free.is_empty() {
                let x = if free.len() == m { &self.all_free * rest } else { Self::solution(&self.b, &self.weight, &free) * rest };
                for (c, &k) in free.iter().enumerate() {
                    f[k] = x[c];
                }
            }
            let mut changed = false;
            for k in 0..m {
                match fixed[k] {
                    Some(v) => f[k] = v,
                    None if f[k] > self.max[k] => {
                        fixed[k] = Some(self.max[k]);
                        changed = true;
                    }
                    None if f[k] < self.min[k] => {
                        fixed[k] = Some(self.min[k]);
                        changed = true;
                    }
                    None => {}
                }
            }
            if !changed {
                out.copy_from_slice(&f);
                return;
            }
        }
        for k in 0..m {
            out[k] = fixed[k].unwrap_or(0.0).clamp(self.min[k], self.max[k]);
        }
    }
}

/// The chart of the vehicle's pose: its centre, `(p_c, q_c)` (quaternion `x y z w`), and the
/// centre's rotation matrix `R_c`.
#[derive(Clone, Copy, Debug)]
struct Chart {
    p: Vec3,
    quat: [f64; 4],
    rot: M3<f64>,
}

/// `a ⊗ b` for quaternions `x y z w`.
#[inline(always)]
fn quat_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let (ax, ay, az, aw) = (a[0], a[1], a[2], a[3]);
    let (bx, by, bz, bw) = (b[0], b[1], b[2], b[3]);
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// The quaternion of the rotation vector `θ`.
#[inline(always)]
fn quat_exp(th: &Vec3) -> [f64; 4] {
    let a2 = th.norm_squared();
    // within a tick the chart's θ is small (|ω| dt): the series, exact to rounding below
    // 1e-2 rad (the first term left out is a⁸/10⁷), spare the sine and cosine
    let (k, c) = if a2 < 1e-4 {
        (0.5 - a2 / 48.0 + a2 * a2 / 3840.0 - a2 * a2 * a2 / 645120.0, 1.0 - a2 / 8.0 + a2 * a2 / 384.0 - a2 * a2 * a2 / 46080.0)
    } else {
        let a = a2.sqrt();
        let (s, c) = (0.5 * a).sin_cos();
        (s / a, c)
    };
    [k * th[0], k * th[1], k * th[2], c]
}

/// `Exp(θ)`, the rotation matrix of the rotation vector `θ` (Rodrigues):
/// `I + a [θ]× + b [θ]×²`, `a = sin|θ| / |θ|`, `b = (1 - cos|θ|) / |θ|²`.
#[inline(always)]
fn rot_exp(th: &Vec3) -> M3<f64> {
    let t2 = th.norm_squared();
    // the series below 1e-2 rad, as in `quat_exp` (the first term left out is t⁸/9!)
    let (a, b) = if t2 < 1e-4 {
        (1.0 - t2 / 6.0 + t2 * t2 / 120.0 - t2 * t2 * t2 / 5040.0, 0.5 - t2 / 24.0 + t2 * t2 / 720.0 - t2 * t2 * t2 / 40320.0)
    } else {
        let t = t2.sqrt();
        let (s, c) = t.sin_cos();
        (s / t, (1.0 - c) / t2)
    };
    // [θ]×² = θ θᵀ - |θ|² I
    let (x, y, z) = (th[0], th[1], th[2]);
    M3([
        [1.0 + b * (x * x - t2), a * z + b * x * y, -a * y + b * x * z],
        [-a * z + b * x * y, 1.0 + b * (y * y - t2), a * x + b * y * z],
        [a * y + b * x * z, -a * x + b * y * z, 1.0 + b * (z * z - t2)],
    ])
}

impl Chart {
    /// The chart centred on the pose `(p, quaternion)`.
    fn at(p: Vec3, quat: [f64; 4]) -> Chart {
        let r = quaternion_rotation(quat[0], quat[1], quat[2], quat[3]);
        Chart { p, quat, rot: r.into() }
    }

    /// The vehicle's pose at chart coordinates `ξ = y[0..6]` as a pose, `(R_c Exp(θ), p_c + δp)`:
    /// what the dynamics take, without the quaternion's round trip.
    #[inline(always)]
    fn base(&self, y: &[f64]) -> Pose {
        // (at the centre, each tick's first stage, the rotation is the centre's)
        let r = if y[3..6].iter().all(|&x| x == 0.0) { self.rot } else { self.rot.matmul(&rot_exp(&Vec3::new(y[3], y[4], y[5]))) };
        Pose { r, p: V3([self.p[0] + y[0], self.p[1] + y[1], self.p[2] + y[2]]) }
    }

    /// The vehicle's pose `[p; quaternion]` at chart coordinates `ξ = y[0..6]`.
    #[inline(always)]
    fn pose(&self, y: &[f64]) -> [f64; 7] {
        if y[..6].iter().all(|&x| x == 0.0) {
            // at the centre (each tick's state, once recentred)
            let (p, x) = (&self.p, &self.quat);
            return [p[0], p[1], p[2], x[0], x[1], x[2], x[3]];
        }
        let th = Vec3::new(y[3], y[4], y[5]);
        let quat = quat_mul(&self.quat, &quat_exp(&th));
        let norm = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
        std::array::from_fn(|k| if k < 3 { self.p[k] + y[k] } else { quat[k - 3] / norm })
    }

    /// The configuration `q` at chart coordinates `ξ = y[0..6]` and joints `y[6..6+n]`.
    #[inline(always)]
    fn point(&self, y: &[f64], n: usize, q: &mut [f64]) {
        q[..7].copy_from_slice(&self.pose(y));
        q[7..7 + n].copy_from_slice(&y[6..6 + n]);
    }

    /// Move the centre to the point `y` stands for, and `y`'s chart coordinates to zero.
    #[inline(always)]
    fn recentre(&mut self, y: &mut [f64]) {
        let x = self.pose(y);
        *self = Chart::at(Vec3::new(x[0], x[1], x[2]), [x[3], x[4], x[5], x[6]]);
        y[..6].iter_mut().for_each(|x| *x = 0.0);
    }
}

/// The coefficient `c(θ)` of `J_r(θ)⁻¹ = I + [θ]×/2 + c [θ]×²`, the inverse of SO(3)'s right
/// Jacobian, from `t2 = |θ|²`.
#[inline(always)]
fn jr_inv_c(t2: f64) -> f64 {
    // 1/θ² - (1 + cos θ)/(2θ sin θ) = 1/12 + θ²/720 + θ⁴/30240 + θ⁶/1209600 + …
    if t2 < 1e-2 {
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 * t2 * t2 / 1209600.0
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin())
    }
}

/// `J_r(θ)⁻¹ ω = ω + θ × ω / 2 + c θ × (θ × ω)`.
#[inline(always)]
fn jr_inv_mul(th: &V3<f64>, w: &V3<f64>) -> V3<f64> {
    let tw = th.cross(w);
    let c = jr_inv_c(th.dot(th));
    th.cross(&tw).scale(c) + tw.scale(0.5) + *w
}

/// The coupled plant: vehicle and arm under held joint torques and thrust commands.
struct Plant<'a> {
    model: &'a Model,
    data: Data,
    actuators: &'a [Actuator],
    armature: Vec<f64>,
    alloc: &'a Allocation,
    thrusters: &'a [Thruster],
    /// Thrusters lag (their states are in `y`).
    lag: bool,
    /// Held joint torques.
    u: Vec<f64>,
    /// Held thrust commands (or, without thrusters, the demanded wrench itself).
    cmd: Vec<f64>,
    /// The wrench the held commands deliver, `B f` (set with them: without lag it is the
    /// same at every stage of the step).
    held: [f64; 6],
    chart: Chart,
    q: Vec<f64>,
    tau: Vec<f64>,
    /// `data.xf` holds the placements of the next evaluation's joints (the tick's, which
    /// [`place_joints`] computed once for its station keeping and its sample).
    placed: bool,
}

impl Plant<'_> {
    fn n(&self) -> usize {
        self.model.dof()
    }

    /// Take new commands: `held = B f` (the wrench itself without thrusters).
    #[inline(always)]
    fn hold(&mut self) {
        self.held = if self.thrusters.is_empty() { std::array::from_fn(|r| self.cmd[r]) } else { self.alloc.wrench(&self.cmd) };
    }

    /// The thrusts acting at `y` (its thruster states, or the commands).
    fn thrusts<'y>(&'y self, y: &'y [f64]) -> &'y [f64] {
        let n = self.n();
        if self.lag {
            &y[12 + 2 * n..]
        } else {
            &self.cmd
        }
    }
}

impl Rhs for Plant<'_> {
    #[inline(always)]
    fn eval(&mut self, y: &[f64], dy: &mut [f64]) {
        let n = self.n();
        let base = self.chart.base(y);
        let v = &y[6 + n..12 + 2 * n];
        // τ_0 = B f (or the wrench itself without thrusters) ;  τ_j = u - friction(q̇)
        let w = if self.lag {
            self.alloc.wrench(&y[12 + 2 * n..])
        } else {
            self.held
        };
        self.tau[..6].copy_from_slice(&w);
        for i in 0..n {
            self.tau[6 + i] = self.u[i] - self.actuators[i].friction(v[6 + i]);
        }
        let vb: &[f64; 6] = v[..6].try_into().expect("the base's six entries");
        let placed = std::mem::take(&mut self.placed);
        aba_floating_at(self.model, &mut self.data, base, vb, &y[6..6 + n], &v[6..], &self.tau, Some(&self.armature), placed);
        // δṗ = R v_lin ;  θ̇ = J_r(θ)⁻¹ ω ;  q̇_j = v_j ;  v̇ = ABA ;  ḟ = (f_cmd - f) / T
        let dp = self.data.base_pose.r.mul(&V3([vb[0], vb[1], vb[2]]));
        let dth = jr_inv_mul(&V3([y[3], y[4], y[5]]), &V3([vb[3], vb[4], vb[5]]));
        dy[..3].copy_from_slice(&dp.0);
        dy[3..6].copy_from_slice(&dth.0);
        dy[6..6 + n].copy_from_slice(&v[6..]);
        dy[6 + n..12 + 2 * n].copy_from_slice(&self.data.qdd);
        if self.lag {
            for (k, t) in self.thrusters.iter().enumerate() {
                let f = y[12 + 2 * n + k];
                dy[12 + 2 * n + k] = if t.time_constant > 0.0 { (self.cmd[k] - f) / t.time_constant } else { 0.0 };
            }
        }
    }
}

/// The vehicle's series of a run (row-major, one row per sample).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VehicleTrajectory {
    /// How the vehicle was treated.
    pub mode: Option<VehicleMode>,
    /// Pose `[p (3, world); quaternion x y z w (4)]`; `samples × 7`.
    pub pose: Vec<f64>,
    /// Body-frame velocity `[v_lin; ω]`; `samples × 6`.
    pub velocity: Vec<f64>,
    /// Pose error `[Rᵀ(p - p_ref); attitude error (rotation vector)]`, vehicle frame; `samples × 6`.
    pub error: Vec<f64>,
    /// The wrench demanded of the thrusters, `[force; moment]`, vehicle frame; `samples × 6`.
    /// (Held: the wrench the mounting gives the vehicle to hold it.)
    pub demand: Vec<f64>,
    /// The wrench the thrusters deliver; `samples × 6`.
    pub delivered: Vec<f64>,
    /// Each thruster's thrust, N; `samples × m`.
    pub thrust: Vec<f64>,
    /// Thruster names.
    pub thruster_names: Vec<String>,
}

impl VehicleTrajectory {
    /// Hand the series back for a later run ([`super::memory`]), as
    /// [`Trajectory::recycle`](super::Trajectory::recycle) does.
    pub fn recycle(self) {
        for v in [self.pose, self.velocity, self.error, self.demand, self.delivered, self.thrust] {
            super::memory::give(v);
        }
    }
}

/// The vehicle's controller state: its reference pose and integral.
struct VehicleController<'a> {
    control: &'a VehicleControl,
    p_ref: Vec3,
    quat_ref: [f64; 4],
    integral: [f64; 6],
    /// The error at the last command (the tick's sample records it).
    last_error: [f64; 6],
    data: Data,
    /// The feedforward's state `(q, v, a)`.
    ff: (Vec<f64>, Vec<f64>, Vec<f64>),
}

impl VehicleController<'_> {
    /// The pose error at `q` (`[position; attitude]`, vehicle frame), `r` the rotation of
    /// `q`'s quaternion.
    #[inline(always)]
    fn error(&self, q: &[f64], r: &M3<f64>) -> [f64; 6] {
        let ep = r.tr_mul(&V3([q[0] - self.p_ref[0], q[1] - self.p_ref[1], q[2] - self.p_ref[2]])).0;
        let inv = [-self.quat_ref[0], -self.quat_ref[1], -self.quat_ref[2], self.quat_ref[3]];
        let qe = quat_mul(&inv, &[q[3], q[4], q[5], q[6]]);
        let s = if qe[3] < 0.0 { -2.0 } else { 2.0 };
        [ep[0], ep[1], ep[2], s * qe[0], s * qe[1], s * qe[2]]
    }

    /// The demanded wrench at `(q, v)` with the arm's reference `(q_r, q̇_r, q̈_r)`; `r` the
    /// rotation of `q`'s quaternion, `xf` the joints' placements at `q` (the tick's, [`place_joints`]).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn command(
        &mut self,
        model: &Model,
        q: &[f64],
        r: &M3<f64>,
        xf: &[Xf<f64>],
        v: &[f64],
        reference: (&[f64], &[f64], &[f64]),
        period: f64,
        out: &mut [f64; 6],
    ) {
        let e = self.error(q, r);
        self.last_error = e;
        for (i, ek) in self.integral.iter_mut().zip(&e) {
            *i += ek * period;
        }
        // the feedforward: what holds the vehicle still, from the model — against weight and
        // buoyancy, and with the arm's reference motion (its reaction) where asked
        let ff = if self.control.mode == VehicleMode::Feedforward {
            let (qr, qdr, qddr) = reference;
            let (qf, vf, af) = &mut self.ff;
            qf.copy_from_slice(q);
            qf[7..].copy_from_slice(qr);
            vf[6..].copy_from_slice(qdr);
            af[6..].copy_from_slice(qddr);
            rnea_unchecked(model, &mut self.data, qf, vf, af, None, Terms::ALL);
            std::array::from_fn(|k| self.data.tau[k])
        } else {
            base_gravity(model, xf, &mut self.data.net, &r.tr_mul(&model.gravity.into()))
        };
        let c = self.control;
        for (k, o) in out.iter_mut().enumerate() {
            *o = ff[k] - c.kp[k] * e[k] - c.ki[k] * self.integral[k] - c.kd[k] * v[k];
        }
    }
}

/// Run `sim` on the floating `model` with its vehicle free (station keeping). The caller has
/// checked `sim` against the model.
pub(crate) fn simulate_vehicle(
    model: &Model,
    sim: &Simulation,
    control: &VehicleControl,
    progress: Option<&mut dyn FnMut(f64) -> bool>,
) -> Result<(Trajectory, VehicleTrajectory)> {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::dispatch::has_avx2_fma() {
        // SAFETY: the CPU runs AVX2 and FMA.
        return unsafe { simulate_vehicle_avx2(model, sim, control, progress) };
    }
    simulate_vehicle_t(model, sim, control, progress)
}

/// [`simulate_vehicle`] compiled with AVX2 and FMA: the loop's own arithmetic (the chart, the
/// controllers, the allocation, the integrator's sums, the recording) in VEX instructions
/// with fused products and sums, as the kernels it calls are.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn simulate_vehicle_avx2(
    model: &Model,
    sim: &Simulation,
    control: &VehicleControl,
    progress: Option<&mut dyn FnMut(f64) -> bool>,
) -> Result<(Trajectory, VehicleTrajectory)> {
    simulate_vehicle_t(model, sim, control, progress)
}

/// The body of [`simulate_vehicle`].
#[inline(always)]
fn simulate_vehicle_t(
    model: &Model,
    sim: &Simulation,
    control: &VehicleControl,
    mut progress: Option<&mut dyn FnMut(f64) -> bool>,
) -> Result<(Trajectory, VehicleTrajectory)> {
    let n = model.dof();
    let nv = model.nv();
    let vehicle = model.vehicle.as_ref().expect("a floating model");
    let thrusters = &vehicle.thrusters;
    let mt = thrusters.len();
    let lag = control.thrust_dynamics && thrusters.iter().any(|t| t.time_constant > 0.0);
    let alloc = Allocation::new(thrusters);
    let samples = sim.samples();
    let ticks = sim.ticks();
    let period = ticks as f64 * sim.dt;
    // the arm's controller sees the arm on a still base, as today
    let held = model.held_still();
    let mut ctl = ControllerState::new(|_| &sim.controller, &held, Data::new(&held), Kernels::SCALAR);
    // the vehicle starts at the model's origin, still, upright: its reference pose
    let mut vc = VehicleController {
        control,
        p_ref: Vec3::zeros(),
        quat_ref: [0.0, 0.0, 0.0, 1.0],
        integral: [0.0; 6],
        last_error: [0.0; 6],
        data: Data::new(model),
        ff: (vec![0.0; 7 + n], vec![0.0; nv], vec![0.0; nv]),
    };
    let mut plant = Plant {
        model,
        data: Data::new(model),
        actuators: &sim.actuators,
        armature: sim.actuators.iter().map(Actuator::armature).collect(),
        alloc: &alloc,
        thrusters,
        lag,
        u: vec![0.0; n],
        cmd: vec![0.0; if mt > 0 { mt } else { 6 }],
        held: [0.0; 6],
        chart: Chart::at(Vec3::zeros(), [0.0, 0.0, 0.0, 1.0]),
        q: vec![0.0; 7 + n],
        tau: vec![0.0; nv],
        placed: false,
    };
    let dim = 12 + 2 * n + if lag { mt } else { 0 };
    let mut y = vec![0.0; dim];
    let (mut qr, mut qdr, mut qddr) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut ahead = Ahead::new(n, sim.dt, ticks, samples);
    let mut refs = SampleRefs::new(n, sim.dt);
    match &sim.initial {
        Some((q0, qd0)) => {
            y[6..6 + n].copy_from_slice(q0);
            y[12 + n..12 + 2 * n].copy_from_slice(qd0);
        }
        None => {
            sim.reference.eval(0.0, &mut qr, &mut qdr, &mut qddr);
            y[6..6 + n].copy_from_slice(&qr);
            y[12 + n..12 + 2 * n].copy_from_slice(&qdr);
        }
    }
    let mut out = Trajectory::with_capacity(n, samples, sim.record_terms);
    let mut vout = VehicleTrajectory {
        mode: Some(control.mode),
        pose: super::memory::take(samples * 7),
        velocity: super::memory::take(samples * 6),
        error: super::memory::take(samples * 6),
        demand: super::memory::take(samples * 6),
        delivered: super::memory::take(samples * 6),
        thrust: super::memory::take(samples * mt),
        thruster_names: thrusters.iter().map(|t| t.name.clone()).collect(),
    };
    let mut rk4 = Rk4::new(dim);
    let mut dopri = match sim.integrator {
        Integrator::Dopri5 { rtol, atol } => Some(Dopri5::new(dim, rtol, atol, sim.controller.period.min(sim.dt))),
        Integrator::Rk4 => None,
    };
    let mut demand = vec![0.0; n];
    let mut wrench = [0.0; 6];
    let report_every = (samples / 100).max(1);
    let mut sample_times = Vec::with_capacity(ticks);
    let mut f0 = vec![0.0; dim];
    let mut terms = sim.record_terms.then(|| Breakdown::new(model));
    let (mut q, mut v) = (vec![0.0; 7 + n], vec![0.0; nv]);
    let mut k = 0;
    loop {
        let t = k as f64 * sim.dt;
        // the chart moves to the vehicle's pose at each tick
        plant.chart.recentre(&mut y);
        plant.chart.point(&y, n, &mut q);
        let r = refs.at(&sim.reference, k);
        let tick = ahead.at(k, &sim.reference, ctl.feedforward_model(), &sim.actuators);
        v.copy_from_slice(&y[6 + n..12 + 2 * n]);
        ctl.command(&q[7..], &v[6..], r, tick.feedforward(), &sim.actuators, period, &mut demand);
        for i in 0..n {
            plant.u[i] = sim.actuators[i].limit(demand[i], v[6 + i]);
        }
        // the joints placed once at the tick's q: the station keeping's weight and buoyancy
        // and the sample's ABA (the next evaluation, at the same q) take them
        place_joints(model, &mut plant.data, &q[7..]);
        plant.placed = true;
        // (the chart is centred on the tick's pose: its rotation is `q`'s)
        vc.command(model, &q, &plant.chart.rot, &plant.data.xf, &v, (tick.q, tick.qd, tick.qdd), period, &mut wrench);
        if mt > 0 {
            alloc.allocate(&wrench, &mut plant.cmd);
        } else {
            plant.cmd.copy_from_slice(&wrench);
        }
        plant.hold();
        if let Some(bad) = plant.u.iter().chain(plant.cmd.iter()).position(|x| !x.is_finite()) {
            return Err(Error::Simulation { time: t, message: format!("the command (entry {bad}) is not finite; the run diverged") });
        }
        if k == 0 && lag {
            // the vehicle starts trimmed, its station held before the run: lagging thrusters
            // deliver the first command already (not nothing, which would drop it at the start)
            y[12 + 2 * n..].copy_from_slice(&plant.cmd);
        }
        // (at the tick: the pose error the command has just taken)
        record(&mut plant, sim, &mut out, &mut vout, &vc, Some(&vc.last_error), t, &y, r, &wrench, &mut f0, terms.as_mut())?;
        if k + 1 >= samples {
            break;
        }
        let last = (k + ticks).min(samples - 1);
        match dopri.as_mut() {
            None => {
                for j in k..last {
                    rk4.step(&mut plant, &mut y, &f0, sim.dt);
                    out.steps += 1;
                    let tj = (j + 1) as f64 * sim.dt;
                    check_finite(tj, &y)?;
                    if j + 1 < last {
                        let r = refs.at(&sim.reference, j + 1);
                        record(&mut plant, sim, &mut out, &mut vout, &vc, None, tj, &y, r, &wrench, &mut f0, terms.as_mut())?;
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
                    .map_err(|stop| stop.error(|tf| Error::Simulation { time: tf, message: "the state stopped being finite within a step".into() }))?;
                out.steps += dp.accepted - before;
                out.rejected = dp.rejected;
                for (ts, ys) in &pending {
                    check_finite(*ts, ys)?;
                    sim.reference.eval(*ts, &mut qr, &mut qdr, &mut qddr);
                    record(&mut plant, sim, &mut out, &mut vout, &vc, None, *ts, ys, (&qr, &qdr, &qddr), &wrench, &mut f0, terms.as_mut())?;
                }
                check_finite(t1, &y)?;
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
    Ok((out, vout))
}

fn check_finite(t: f64, y: &[f64]) -> Result<()> {
    match y.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(j) => Err(Error::Simulation {
            time: t,
            message: format!("state entry {j} is no longer finite; the run diverged (gains too high for the step, or dt too large)"),
        }),
    }
}

/// Append one sample of the coupled run; `error` is its pose error where the caller has it
/// (at a tick, the command's), else it is computed.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn record(
    plant: &mut Plant<'_>,
    sim: &Simulation,
    out: &mut Trajectory,
    vout: &mut VehicleTrajectory,
    vc: &VehicleController<'_>,
    error: Option<&[f64; 6]>,
    t: f64,
    y: &[f64],
    (qr, qdr, qddr): (&[f64], &[f64], &[f64]),
    demand: &[f64; 6],
    dy: &mut [f64],
    terms: Option<&mut Breakdown>,
) -> Result<()> {
    let model = plant.model;
    let n = model.dof();
    plant.eval(y, dy);
    plant.chart.point(y, n, &mut plant.q);
    let acc = &dy[6 + n..12 + 2 * n];
    if acc.iter().any(|a| !a.is_finite()) {
        return Err(Error::Simulation { time: t, message: "an acceleration is no longer finite; the run diverged".into() });
    }
    let v = &y[6 + n..12 + 2 * n];
    let q = &plant.q;
    out.t.push(t);
    push_few(&mut out.q, &q[7..]);
    push_few(&mut out.qd, &v[6..]);
    push_few(&mut out.qdd, &acc[6..]);
    push_few(&mut out.tau, &plant.u);
    push_few(&mut out.q_ref, qr);
    push_few(&mut out.qd_ref, qdr);
    push_few(&mut out.qdd_ref, qddr);
    push_few(&mut vout.pose, &q[..7]);
    push_few(&mut vout.velocity, &v[..6]);
    // (by reference: a copy of the six numbers, two overlapping 32-byte moves, read back at
    // once by the push stalls on store forwarding)
    let computed;
    let error = match error {
        Some(e) => e,
        None => {
            computed = vc.error(q, &plant.data.base_pose.r);
            &computed
        }
    };
    push_few(&mut vout.error, error);
    push_few(&mut vout.demand, demand);
    push_few(&mut vout.delivered, &plant.tau[..6]);
    if !plant.thrusters.is_empty() {
        push_few(&mut vout.thrust, plant.thrusts(y));
    }
    if let Some(terms) = terms {
        // the joints' entries of the floating breakdown; the plant's drag on the arm's bodies
        // and its base state at this (q, v), from the evaluation above
        terms.push(model, q, v, acc, Some(&plant.data), &mut out.terms);
        let base = TERM_NAMES.len();
        for i in 0..n {
            out.terms[base].push(plant.armature[i] * acc[6 + i]);
            out.terms[base + 1].push(sim.actuators[i].friction(v[6 + i]));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::floating::base_pose;
    use crate::sim::ModelChoice;
    use crate::spatial::{skew, Mat3};

    /// `J_r(θ)⁻¹` as a matrix.
    fn jr_inv(th: &Vec3) -> Mat3 {
        let k = skew(th);
        Mat3::identity() + 0.5 * k + jr_inv_c(th.norm_squared()) * k * k
    }

    #[test]
    fn jr_inv_mul_is_the_matrix_product() {
        for a in [0.0, 1e-4, 0.05, 0.2, 1.5] {
            let th = Vec3::new(0.3, -0.5, 0.8).normalize() * a;
            let w = Vec3::new(0.4, 0.5, -0.6);
            let got = jr_inv_mul(&th.into(), &w.into());
            let want = jr_inv(&th) * w;
            assert!((Vec3::new(got.0[0], got.0[1], got.0[2]) - want).norm() < 1e-15, "a = {a}");
        }
    }

    #[test]
    fn allocation_meets_a_feasible_wrench_with_least_norm_and_respects_limits() {
        let t = |p: [f64; 3], d: [f64; 3]| Thruster {
            name: "t".into(),
            position: Vec3::from(p),
            direction: Vec3::from(d).normalize(),
            min: -10.0,
            max: 10.0,
            time_constant: 0.0,
        };
        let s = std::f64::consts::FRAC_1_SQRT_2;
        // BlueROV2 Heavy-like: four vectored horizontal, four vertical
        let ts = vec![
            t([0.15, -0.1, 0.0], [s, s, 0.0]),
            t([0.15, 0.1, 0.0], [s, -s, 0.0]),
            t([-0.15, -0.1, 0.0], [-s, s, 0.0]),
            t([-0.15, 0.1, 0.0], [-s, -s, 0.0]),
            t([0.12, -0.22, 0.0], [0.0, 0.0, 1.0]),
            t([0.12, 0.22, 0.0], [0.0, 0.0, 1.0]),
            t([-0.12, -0.22, 0.0], [0.0, 0.0, 1.0]),
            t([-0.12, 0.22, 0.0], [0.0, 0.0, 1.0]),
        ];
        let a = Allocation::new(&ts);
        let mut f = vec![0.0; 8];
        let tau = [3.0, -2.0, 5.0, 0.1, -0.2, 0.3];
        a.allocate(&tau, &mut f);
        let w = a.wrench(&f);
        for r in 0..6 {
            assert!((w[r] - tau[r]).abs() < 1e-9, "{w:?} vs {tau:?}");
        }
        // least norm: in the row space of B, f = B⁺ B f
        let b = &a.b;
        let fv = DVector::from_vec(f.clone());
        let back = b.clone().pseudo_inverse(1e-12).unwrap() * (b * &fv);
        assert!((back - fv).norm() < 1e-9);
        // beyond the limits: every thrust within them, the wrench as close as they allow
        a.allocate(&[200.0, 0.0, 0.0, 0.0, 0.0, 0.0], &mut f);
        assert!(f.iter().all(|x| (-10.0..=10.0).contains(x)), "{f:?}");
        let w = a.wrench(&f);
        assert!(w[0] > 20.0, "{w:?}");
    }

    #[test]
    fn the_small_angle_series_equal_the_closed_forms() {
        for a in [1e-5, 1e-3, 5e-3, 9.9e-3, 0.05, 0.09] {
            let th = Vec3::new(0.3, -0.5, 0.8).normalize() * a;
            let q = quat_exp(&th);
            let (s, c) = (0.5 * a).sin_cos();
            let want = [s / a * th[0], s / a * th[1], s / a * th[2], c];
            for k in 0..4 {
                assert!((q[k] - want[k]).abs() < 4e-16, "a = {a}: {q:?} vs {want:?}");
            }
            let c_series = (jr_inv(&th) - Mat3::identity() - 0.5 * skew(&th)).norm() / (skew(&th) * skew(&th)).norm();
            let c_closed = 1.0 / (a * a) - (1.0 + a.cos()) / (2.0 * a * a.sin());
            // (the closed form itself loses digits to cancellation, about ε/a², at small angles)
            assert!((c_series - c_closed).abs() < 1e-12 + 4.0 * f64::EPSILON / (a * a), "a = {a}: {c_series} vs {c_closed}");
        }
    }

    #[test]
    fn the_chart_keeps_a_unit_quaternion_and_its_rates_match_the_body_velocity() {
        let c = Chart::at(Vec3::new(1.0, 2.0, 3.0), unit([0.1, -0.2, 0.3, 0.9274]));
        let y = [0.0, 0.0, 0.0, 0.3, -0.1, 0.2];
        let mut q = vec![0.0; 7];
        c.point(&y, 0, &mut q);
        let norm: f64 = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-15);
        // θ̇ = J_r⁻¹ ω: moving θ by J_r⁻¹ ω h turns R by Exp(ω h) on the right, to first order
        let w = Vec3::new(0.4, 0.5, -0.6);
        let h = 1e-6;
        let th = Vec3::new(y[3], y[4], y[5]);
        let th2 = th + jr_inv(&th) * w * h;
        let mut q2 = vec![0.0; 7];
        c.point(&[0.0, 0.0, 0.0, th2[0], th2[1], th2[2]], 0, &mut q2);
        let (r1, r2) = (base_pose(&q).rotation(), base_pose(&q2).rotation());
        let d = r1.transpose() * r2;
        let got = Vec3::new(d[(2, 1)] - d[(1, 2)], d[(0, 2)] - d[(2, 0)], d[(1, 0)] - d[(0, 1)]) / (2.0 * h);
        assert!((got - w).norm() < 1e-6, "{got} vs {w}");
    }

    fn unit(q: [f64; 4]) -> [f64; 4] {
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        q.map(|x| x / n)
    }

    #[test]
    fn the_charts_pose_as_a_matrix_is_its_quaternions() {
        // `base` (what the dynamics take) against `point` (what the run records), both sides
        // of the series' threshold
        let c = Chart::at(Vec3::new(1.0, -2.0, 0.5), unit([0.1, -0.2, 0.3, 0.9274]));
        for a in [0.0, 1e-7, 1e-3, 9.9e-3, 1.01e-2, 0.3, 2.5] {
            let th = Vec3::new(0.3, -0.5, 0.8).normalize() * a;
            let y = [0.01, 0.02, -0.03, th[0], th[1], th[2]];
            let mut q = vec![0.0; 7];
            c.point(&y, 0, &mut q);
            let (want, got) = (base_pose(&q), c.base(&y));
            assert!((want.rotation() - got.rotation()).abs().max() < 4e-16, "a = {a}");
            assert_eq!(want.p, got.p, "a = {a}");
        }
        // at the centre the rotation is the centre's, as the series gives it at θ = 0
        let y = [0.0; 6];
        let (exp, centre) = (c.rot.matmul(&rot_exp(&Vec3::zeros())), c.base(&y));
        assert_eq!((exp, c.p), (centre.r, Vec3::new(centre.p.0[0], centre.p.0[1], centre.p.0[2])));
    }

    use crate::sim::{simulate, Controller, Law, Reference};

    /// A run of `duration` s with the joints unforced (no gains, no model) and the vehicle
    /// under `control`.
    fn unforced(model: &Model, control: VehicleControl, duration: f64, dt: f64, integrator: Integrator) -> Simulation {
        let n = model.dof();
        let reference = Reference::sine(&vec![0.3; n], &vec![0.4; n], &vec![0.0; n], &vec![0.2; n]);
        let controller = Controller { law: Law::PdFeedforward, model: ModelChoice::None, kp: vec![0.0; n], kd: vec![0.0; n], ki: vec![0.0; n], period: dt };
        let mut sim = Simulation::new(reference, controller, n, duration, dt);
        sim.integrator = integrator;
        sim.vehicle = Some(control);
        sim.record_terms = false;
        sim
    }

    fn free(mode: VehicleMode) -> VehicleControl {
        VehicleControl { mode, kp: [0.0; 6], kd: [0.0; 6], ki: [0.0; 6], thrust_dynamics: false }
    }

    /// The system's momentum in the world: `[linear; angular about the origin]`.
    fn momentum(model: &Model, q: &[f64], v: &[f64]) -> [f64; 6] {
        let mut data = Data::new(model);
        crate::algo::crba::crba_unchecked(model, &mut data, q);
        let nv = model.nv();
        let h: Vec<f64> = (0..6).map(|r| (0..nv).map(|c| data.m[r * nv + c] * v[c]).sum()).collect();
        let x = base_pose(q);
        let r = x.rotation();
        let l = r * Vec3::new(h[0], h[1], h[2]);
        let a = r * Vec3::new(h[3], h[4], h[5]) + x.origin().cross(&l);
        [l[0], l[1], l[2], a[0], a[1], a[2]]
    }

    #[test]
    fn momentum_is_conserved_in_vacuum_without_gravity_over_ten_seconds() {
        let mut m = crate::tests_floating::random_vehicle(3, 4, false);
        m.gravity = Vec3::zeros();
        let m = m.with_fluid(None);
        let mut sim = unforced(&m, free(VehicleMode::StationKeeping), 10.0, 0.01, Integrator::Dopri5 { rtol: 1e-12, atol: 1e-12 });
        // start moving: the vehicle and the joints
        let n = m.dof();
        sim.initial = Some((vec![0.3; n], vec![0.8, -0.5, 0.6, 0.4][..n].to_vec()));
        let run = simulate(&m, &sim, None).unwrap();
        let v = run.vehicle.as_ref().unwrap();
        let at = |k: usize| {
            let mut q = v.pose[k * 7..(k + 1) * 7].to_vec();
            q.extend_from_slice(&run.q[k * n..(k + 1) * n]);
            let mut vv = v.velocity[k * 6..(k + 1) * 6].to_vec();
            vv.extend_from_slice(&run.qd[k * n..(k + 1) * n]);
            momentum(&m, &q, &vv)
        };
        let h0 = at(0);
        let last = run.t.len() - 1;
        let h1 = at(last);
        let scale = h0.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        assert!(scale > 0.1, "the system should move: {h0:?}");
        for k in 0..6 {
            assert!((h1[k] - h0[k]).abs() < 1e-9 * scale, "momentum {k}: {} -> {}", h0[k], h1[k]);
        }
        // the vehicle moved and turned, its quaternion a unit throughout
        assert!(v.pose.chunks(7).all(|p| (p[3..].iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs() < 1e-14));
        assert!(v.pose[last * 7..last * 7 + 3].iter().any(|x| x.abs() > 1e-3));
    }

    #[test]
    fn a_vehicle_with_added_mass_five_times_its_own_is_held_stably_at_one_millisecond() {
        // gz-sim#1462 and #1923: added mass as a lagged force goes unstable once it exceeds
        // the rigid mass; inside the mass matrix it is an ordinary case
        let mut m = crate::tests_floating::random_vehicle(5, 3, true);
        let rigid = m.base.mass;
        for b in m.base.lumped.iter_mut() {
            b.added_mass = crate::spatial::Mat6::identity() * 5.0 * rigid;
        }
        // (the wrench demanded is given as it is: no thrusters)
        m.vehicle.as_mut().unwrap().thrusters.clear();
        let m = m.with_fluid(m.fluid);
        let q0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.2, 0.2, 0.2];
        let control = VehicleControl::from_bandwidth(&m, &q0, VehicleMode::StationKeeping, 0.5, 1.0);
        let n = m.dof();
        let reference = Reference::sine(&vec![0.5; n], &vec![0.5; n], &vec![0.0; n], &vec![0.2; n]);
        let held = m.held_still();
        let mut data = Data::new(&held);
        crate::algo::crba::crba_unchecked(&held, &mut data, &[0.2; 3]);
        let w = std::f64::consts::TAU * 3.0;
        let kp: Vec<f64> = (0..n).map(|i| data.m[i * n + i] * w * w).collect();
        let kd: Vec<f64> = (0..n).map(|i| 2.0 * data.m[i * n + i] * w).collect();
        let controller = Controller { law: Law::PdFeedforward, model: ModelChoice::Wet, kp, kd, ki: vec![0.0; n], period: 1e-3 };
        let mut sim = Simulation::new(reference, controller, n, 5.0, 1e-3);
        sim.vehicle = Some(control);
        let run = simulate(&m, &sim, None).unwrap();
        let v = run.vehicle.unwrap();
        let worst = v.error.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        assert!(worst < 0.5, "the vehicle should stay near its station: {worst}");
        let tracking = run.q.iter().zip(&run.q_ref).fold(0.0f64, |a, (x, r)| a.max((x - r).abs()));
        assert!(tracking < 0.2, "the arm should track: {tracking}");
    }

    #[test]
    fn lagging_thrusters_start_trimmed() {
        // the first sample's delivered wrench is the first demand: the station was held
        // before the run, the thrusters do not start from nothing
        let mut m = crate::tests_floating::random_vehicle(9, 2, true);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let v = m.vehicle.as_mut().unwrap();
        v.thrusters = [
            ([0.3, 0.2, 0.0], [s, s, 0.0]),
            ([0.3, -0.2, 0.0], [s, -s, 0.0]),
            ([-0.3, 0.2, 0.0], [-s, s, 0.0]),
            ([-0.3, -0.2, 0.0], [-s, -s, 0.0]),
            ([0.2, 0.3, 0.0], [0.0, 0.0, 1.0]),
            ([0.2, -0.3, 0.0], [0.0, 0.0, 1.0]),
            ([-0.2, 0.3, 0.0], [0.0, 0.0, 1.0]),
            ([-0.2, -0.3, 0.0], [0.0, 0.0, 1.0]),
        ]
        .iter()
        .map(|(p, d)| Thruster { name: "t".into(), position: Vec3::from(*p), direction: Vec3::from(*d), min: -500.0, max: 500.0, time_constant: 0.1 })
        .collect();
        let q0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.2, 0.2];
        let control = VehicleControl::from_bandwidth(&m, &q0, VehicleMode::StationKeeping, 0.5, 1.0);
        let mut sim = unforced(&m, control, 0.05, 1e-3, Integrator::Rk4);
        sim.initial = Some((vec![0.2; 2], vec![0.0; 2]));
        let run = simulate(&m, &sim, None).unwrap();
        let v = run.vehicle.unwrap();
        for r in 0..6 {
            assert!((v.delivered[r] - v.demand[r]).abs() < 1e-9 * (1.0 + v.demand[r].abs()), "axis {r}: {:?} vs {:?}", &v.delivered[..6], &v.demand[..6]);
        }
    }

    #[test]
    fn a_held_vehicle_runs_the_fixed_base_model_and_records_the_holding_wrench() {
        // (in still water: a hull held in a current would feel its drag, which a fixed base's
        // static load leaves out)
        let m = crate::tests_floating::random_vehicle(7, 3, true);
        let m = m.with_fluid(m.fluid.map(|f| crate::hydro::Fluid { current: Vec3::zeros(), ..f }));
        let sim = unforced(&m, free(VehicleMode::Held), 0.5, 1e-3, Integrator::Rk4);
        let run = simulate(&m, &sim, None).unwrap();
        let mut fixed_sim = sim.clone();
        fixed_sim.vehicle = None;
        let held = m.held_still();
        let fixed = simulate(&held, &fixed_sim, None).unwrap();
        assert_eq!(run.q, fixed.q);
        let v = run.vehicle.unwrap();
        assert_eq!(v.mode, Some(VehicleMode::Held));
        // the holding wrench is minus what the arm and the vehicle's own net weight put on the
        // mounting: the held model's base wrench (the vehicle welded to its base), reordered
        let n = m.dof();
        let mut data = Data::new(&held);
        for k in [0, run.t.len() / 2, run.t.len() - 1] {
            let sl = |x: &[f64]| x[k * n..(k + 1) * n].to_vec();
            let w = crate::base_wrench(&held, &mut data, &sl(&run.q), &sl(&run.qd), &sl(&run.qdd)).unwrap();
            for r in 0..3 {
                let (f, t) = (v.demand[k * 6 + r], v.demand[k * 6 + 3 + r]);
                assert!((f + w[3 + r]).abs() < 1e-9 * (1.0 + w.norm()), "sample {k} force {r}: {f} vs {}", -w[3 + r]);
                assert!((t + w[r]).abs() < 1e-9 * (1.0 + w.norm()), "sample {k} moment {r}: {t} vs {}", -w[r]);
            }
        }
    }
}
