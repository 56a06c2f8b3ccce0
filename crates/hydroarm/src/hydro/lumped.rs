//! Lumped wet bodies: a link's hydrodynamics given as Fossen's coefficients — a 6×6 added
//! mass and linear and quadratic damping — about a point of the link, in axes of their own.
//! This is how measured or published values come (UUV Simulator's `fossen` blocks, Kolano et
//! al.'s per-axis drag of the Reach Alpha 5, a vehicle's hull), beside the cylinders of strip
//! theory, which derive theirs from the geometry.
//!
//! Coefficients are in the lumped frame `L` (origin: the point; axes: the coefficients'),
//! in Fossen's order `ν = [u, v, w, p, q, r]` (linear first), positive (`D ν` resists `ν`),
//! and absolute: they are used as given whenever the arm is in a fluid, whatever its density.
//! The added mass enters the body's `M_A` about the body origin,
//! `M_A,body = Xᵀ P M_L P X`, with `X = ᴸX_B` the motion transform from the body frame to `L`
//! and `P` the swap of Fossen's order to hydroarm's `[ω; v]`; the recursions then give its
//! inertial and Kirchhoff (added Coriolis) terms in the velocity relative to the current, as
//! for the cylinders. The damping wrench on the body is
//! `f = -Xᵀ P (D_L n + Q |n| ∘ n)`, `n = P X v_r`: the velocity of `L` relative to the water in
//! its own axes, Fossen's order (see `docs/hydrodynamics.md`).

use crate::simd::Real;
use crate::spatial::{mul6_by, skew, Mat3, Mat6, Pose, S6};

/// A quadratic damping term between axes, Fossen's order (0-based): the force on axis `i`
/// is `-c · g(n_k) · n_j`, with `g(x) = |x|` (`abs`) or `x` — gz-sim's `<xUabsV>` and `<xUV>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossTerm {
    /// The force's axis.
    pub i: usize,
    /// The velocity it multiplies.
    pub j: usize,
    /// The velocity whose magnitude (or value) scales it.
    pub k: usize,
    /// The coefficient `c` (positive resists where `j = k` and `abs`).
    pub c: f64,
    /// `|n_k|` (true) or `n_k`.
    pub abs: bool,
}

/// A lumped wet body on a link.
#[derive(Clone, Debug, PartialEq)]
pub struct Lumped {
    /// Its frame in the link frame: the point the coefficients are about and their axes.
    pub placement: Pose,
    /// Added mass `M_L`, Fossen's order (`X_u̇ …` as positive magnitudes), symmetric.
    pub added_mass: Mat6,
    /// Linear damping `D_L`, Fossen's order, positive: `f = -D_L n`.
    pub linear: Mat6,
    /// Quadratic damping per axis, Fossen's order, positive: `f_k = -Q_k |n_k| n_k`.
    pub quadratic: [f64; 6],
    /// Quadratic terms between axes (none for most bodies).
    pub cross: Vec<CrossTerm>,
}

/// `P`: Fossen's `[linear; angular]` order to hydroarm's `[angular; linear]` (its own inverse).
fn swap(m: &Mat6) -> Mat6 {
    let mut out = Mat6::zeros();
    for i in 0..6 {
        for j in 0..6 {
            out[((i + 3) % 6, (j + 3) % 6)] = m[(i, j)];
        }
    }
    out
}

impl Lumped {
    /// The same lumped body described in the frame where its link sits at `x`.
    pub fn placed(&self, x: &Pose) -> Lumped {
        Lumped { placement: x.then(&self.placement), ..self.clone() }
    }

    /// `ᴸX_B`: body motion `[ω; v]` (about the body origin, body axes) to the motion of the
    /// lumped frame in its axes: `ω_L = Rᵀ ω`, `v_L = Rᵀ (v + ω × p)`.
    pub fn motion_transform(&self) -> Mat6 {
        let rt: Mat3 = self.placement.rotation().transpose();
        let p = self.placement.origin();
        let mut x = Mat6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&rt);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-rt * skew(&p)));
        x
    }

    /// The added mass about the body origin, body axes, hydroarm's order.
    pub fn added_mass_body(&self) -> Mat6 {
        let x = self.motion_transform();
        let m = x.transpose() * swap(&self.added_mass) * x;
        0.5 * (m + m.transpose())
    }

    /// The damping, ready for [`lumped_damping_t`].
    pub fn damping(&self) -> LumpedDamping {
        let x = self.motion_transform();
        let q = self.quadratic;
        LumpedDamping {
            x,
            xt: x.transpose(),
            linear: swap(&self.linear),
            has_linear: self.linear != Mat6::zeros(),
            quadratic: [q[3], q[4], q[5], q[0], q[1], q[2]],
            cross: self.cross.iter().map(|t| ([(t.i + 3) % 6, (t.j + 3) % 6, (t.k + 3) % 6], t.c, t.abs)).collect(),
        }
    }
}

/// A lumped body's damping, in hydroarm's order, with its transforms.
#[derive(Clone, Debug, PartialEq)]
pub struct LumpedDamping {
    x: Mat6,
    xt: Mat6,
    linear: Mat6,
    has_linear: bool,
    quadratic: [f64; 6],
    /// `([i, j, k], c, abs)` in hydroarm's order.
    cross: Vec<([usize; 3], f64, bool)>,
}

/// The damping wrench on the body (about its origin, body axes) of a lumped body, from the
/// body's velocity relative to the fluid `vr`: `-Xᵀ (D n + Q |n| ∘ n)`, `n = X v_r`.
#[inline(always)]
pub fn lumped_damping_t<T: Real>(d: &LumpedDamping, vr: &S6<T>) -> S6<T> {
    let (x, xt, linear) = (d.x.as_slice(), d.xt.as_slice(), d.linear.as_slice());
    damping_wrench(
        (|k| T::splat(x[k]), |k| T::splat(xt[k])),
        d.has_linear.then_some(|k| T::splat(linear[k])),
        |k| (d.quadratic[k] != 0.0).then(|| T::splat(d.quadratic[k])),
        d.cross.iter().map(|&(ijk, c, abs)| (ijk, T::splat(c), abs)),
        vr,
    )
}

/// `-Xᵀ (D n + Q |n| ∘ n + cross terms)`, `n = X v_r`, from the matrices' entries
/// (column-major: `X`, `Xᵀ`, and `D` where there is one), each axis's quadratic coefficient
/// (`None`: nil) and the cross terms `([i, j, k], c, abs)`: one lumped body's constants in
/// every lane, or a value per lane.
#[inline(always)]
fn damping_wrench<T: Real>(
    (x, xt): (impl Fn(usize) -> T, impl Fn(usize) -> T),
    linear: Option<impl Fn(usize) -> T>,
    quadratic: impl Fn(usize) -> Option<T>,
    cross: impl Iterator<Item = ([usize; 3], T, bool)>,
    vr: &S6<T>,
) -> S6<T> {
    let n = mul6_by(x, vr);
    let mut f = match linear {
        Some(d) => mul6_by(d, &n),
        None => S6::zero(),
    }
    .to_array();
    let n = n.to_array();
    for k in 0..6 {
        if let Some(q) = quadratic(k) {
            f[k] = (q * n[k].abs()).mul_add(n[k], f[k]);
        }
    }
    for ([i, j, k], c, abs) in cross {
        let g = if abs { n[k].abs() } else { n[k] };
        f[i] = (c * g).mul_add(n[j], f[i]);
    }
    -mul6_by(xt, &S6::from_array(f))
}

/// A lumped body's damping with a value per lane (a design study's variants of one arm):
/// the lanes' transforms, linear and quadratic coefficients and cross terms' coefficients,
/// over the same pattern ([`LumpedLanes::share`]).
#[derive(Clone, Debug)]
pub(crate) struct LumpedLanes<T: Real> {
    x: [T; 36],
    xt: [T; 36],
    /// `D`, where some lane has one.
    linear: Option<[T; 36]>,
    /// Each axis's `Q`, where some lane has one.
    quadratic: [Option<T>; 6],
    cross: Vec<([usize; 3], T, bool)>,
}

impl<T: Real> LumpedLanes<T> {
    /// Lane `k` the damping `lane(k)`; all of one pattern.
    pub fn from_lanes<'d>(lane: impl Fn(usize) -> &'d LumpedDamping) -> Self {
        let mat = |f: fn(&LumpedDamping) -> &Mat6| -> [T; 36] { std::array::from_fn(|e| T::from_fn(|k| f(lane(k)).as_slice()[e])) };
        let first = lane(0);
        LumpedLanes {
            x: mat(|d| &d.x),
            xt: mat(|d| &d.xt),
            linear: (0..T::LANES).any(|k| lane(k).has_linear).then(|| mat(|d| &d.linear)),
            quadratic: std::array::from_fn(|a| {
                (0..T::LANES).any(|k| lane(k).quadratic[a] != 0.0).then(|| T::from_fn(|k| lane(k).quadratic[a]))
            }),
            cross: (0..first.cross.len()).map(|c| (first.cross[c].0, T::from_fn(|k| lane(k).cross[c].1), first.cross[c].2)).collect(),
        }
    }

    /// Whether two lumped bodies' damping can share lanes: the same cross terms (axes and
    /// kinds; their coefficients may differ).
    pub fn share(a: &LumpedDamping, b: &LumpedDamping) -> bool {
        a.cross.len() == b.cross.len() && a.cross.iter().zip(&b.cross).all(|(p, q)| p.0 == q.0 && p.2 == q.2)
    }

    /// The damping wrench, as [`lumped_damping_t`], lane by lane.
    #[inline(always)]
    pub fn wrench(&self, vr: &S6<T>) -> S6<T> {
        damping_wrench(
            (|k| self.x[k], |k| self.xt[k]),
            self.linear.as_ref().map(|d| |k: usize| d[k]),
            |k| self.quadratic[k],
            self.cross.iter().copied(),
            vr,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::{Vec3, Vec6};

    fn sample() -> Lumped {
        let r = Pose::rot_axis(&Vec3::new(1.0, 2.0, -0.5).normalize(), 0.7).rotation();
        let a = Mat6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 * 0.1);
        Lumped {
            placement: Pose::new(&r, &Vec3::new(0.1, -0.2, 0.05)),
            added_mass: a * a.transpose() + Mat6::identity(),
            linear: Mat6::from_diagonal(&Vec6::new(1.0, 2.0, 3.0, 0.1, 0.2, 0.3)),
            quadratic: [10.0, 20.0, 30.0, 1.0, 2.0, 3.0],
            cross: vec![CrossTerm { i: 0, j: 1, k: 5, c: 4.0, abs: true }, CrossTerm { i: 4, j: 2, k: 2, c: -1.5, abs: false }],
        }
    }

    #[test]
    fn added_mass_energy_is_the_lumped_frames() {
        // ½ νᵀ M_body ν = ½ n_Lᵀ M_L n_L, n_L the lumped frame's motion in Fossen's order
        let l = sample();
        let nu = Vec6::new(0.3, -1.1, 0.4, 0.2, 0.5, -0.7);
        let mut p = Mat6::zeros();
        for k in 0..6 {
            p[(k, (k + 3) % 6)] = 1.0;
        }
        let nl = p * l.motion_transform() * nu;
        let e_body = nu.dot(&(l.added_mass_body() * nu));
        let e_l = nl.dot(&(l.added_mass * nl));
        assert!((e_body - e_l).abs() < 1e-12 * e_l.abs());
    }

    #[test]
    fn damping_dissipates_and_is_exact_at_the_point() {
        let l = sample();
        let d = l.damping();
        let vr = S6::<f64>::from_array([0.3, -0.2, 0.1, 0.5, 1.2, -0.4]);
        let f = lumped_damping_t(&d, &vr);
        // (cross terms may feed energy between axes: power is checked without them, in the
        // engine's tests)
        let (fa, va) = (f.to_array(), vr.to_array());
        // by hand: the point's velocity in L, Fossen's order, and the wrench moved back
        let r = l.placement.rotation();
        let p = l.placement.origin();
        let w = Vec3::new(va[0], va[1], va[2]);
        let v = Vec3::new(va[3], va[4], va[5]);
        let (vl, wl) = (r.transpose() * (v + w.cross(&p)), r.transpose() * w);
        let n = [vl.x, vl.y, vl.z, wl.x, wl.y, wl.z];
        let lin = l.linear * Vec6::from_row_slice(&n);
        let mut fl: Vec<f64> = (0..6).map(|k| -(lin[k] + l.quadratic[k] * n[k].abs() * n[k])).collect();
        for t in &l.cross {
            fl[t.i] -= t.c * if t.abs { n[t.k].abs() } else { n[t.k] } * n[t.j];
        }
        let (force, moment) = (r * Vec3::new(fl[0], fl[1], fl[2]), r * Vec3::new(fl[3], fl[4], fl[5]));
        let expected = [moment + p.cross(&force), force];
        for k in 0..3 {
            assert!((fa[k] - expected[0][k]).abs() < 1e-12, "moment {k}");
            assert!((fa[k + 3] - expected[1][k]).abs() < 1e-12, "force {k}");
        }
    }
}
