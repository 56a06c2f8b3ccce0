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
use crate::spatial::{mul6_by, skew, Mat3, Mat6, Pose, Vec3, S6, V3};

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

    /// The damping, ready for [`lumped_damping_t`]. Where the lumped frame's axes are the
    /// link's up to order and sign (a vehicle's hull in Fossen's axes, turned 180° about
    /// `x`; a link's drag in its own axes), `Rᵀ` is a signed permutation, `(Rᵀ x)_k =
    /// s_k x_σ(k)`, and is folded into the coefficients so that the wrench needs no
    /// rotation: `Q'_σ(k) = Q_k`, `D' = Pᵀ D P` (`P` the permutation on both halves), and a
    /// cross term `(i, j, k, c)` becomes `(σi, σj, σk, c s_i s_j s_k)` (`s_k` left out where
    /// `|n_k|`). The numbers are the same to rounding.
    pub fn damping(&self) -> LumpedDamping {
        let r = self.placement.rotation();
        let p = self.placement.origin();
        let q = self.quadratic;
        let linear = swap(&self.linear);
        let quadratic = [q[3], q[4], q[5], q[0], q[1], q[2]];
        let cross: Vec<_> = self.cross.iter().map(|t| ([(t.i + 3) % 6, (t.j + 3) % 6, (t.k + 3) % 6], t.c, t.abs)).collect();
        let has_linear = self.linear != Mat6::zeros();
        let point = (p != Vec3::zeros()).then_some(p);
        let Some(perm3) = signed_permutation(&r.transpose()) else {
            return LumpedDamping { rotation: Some(r), point, linear, has_linear, quadratic, cross };
        };
        // the same permutation on both halves, [ω; v]
        let perm: [(usize, f64); 6] = std::array::from_fn(|k| (perm3[k % 3].0 + 3 * (k / 3), perm3[k % 3].1));
        let ps = Mat6::from_fn(|row, col| if perm[row].0 == col { perm[row].1 } else { 0.0 });
        let mut folded = [0.0; 6];
        for (k, &(m, _)) in perm.iter().enumerate() {
            folded[m] = quadratic[k];
        }
        let cross = cross
            .iter()
            .map(|&([i, j, k], c, abs)| {
                let sign = perm[i].1 * perm[j].1 * if abs { 1.0 } else { perm[k].1 };
                ([perm[i].0, perm[j].0, perm[k].0], c * sign, abs)
            })
            .collect();
        LumpedDamping { rotation: None, point, linear: ps.transpose() * linear * ps, has_linear, quadratic: folded, cross }
    }
}

/// `Some(σ, s)` where the rotation `m` is a signed permutation, row `k` having its one
/// nonzero `s_k = ±1` in column `σ(k)` (to rounding: a turn by a multiple of 90° leaves
/// sines of about 1e-16, which are dropped).
fn signed_permutation(m: &Mat3) -> Option<[(usize, f64); 3]> {
    const TOL: f64 = 1e-12;
    let mut perm = [(0, 0.0); 3];
    let mut used = [false; 3];
    for (k, slot) in perm.iter_mut().enumerate() {
        let mut big = (0..3).filter(|&c| m[(k, c)].abs() > TOL);
        let (Some(c), None) = (big.next(), big.next()) else { return None };
        if (m[(k, c)].abs() - 1.0).abs() > TOL || used[c] {
            return None;
        }
        used[c] = true;
        *slot = (c, m[(k, c)].signum());
    }
    Some(perm)
}

/// A lumped body's damping, in hydroarm's order, with its placement.
#[derive(Clone, Debug, PartialEq)]
pub struct LumpedDamping {
    /// `R`, the lumped frame's axes in the link's; `None` where it is folded into the
    /// coefficients ([`Lumped::damping`]).
    rotation: Option<Mat3>,
    /// `p`, its origin in the link frame; `None` at the link's origin.
    point: Option<Vec3>,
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
    let linear = d.linear.as_slice();
    damping_wrench(
        d.rotation.as_ref().map(|r| |k: usize| T::splat(r.as_slice()[k])),
        d.point.as_ref().map(V3::splat),
        d.has_linear.then_some(|k| T::splat(linear[k])),
        // (all six, nil ones too: three operations each cost less than a branch each)
        |k| Some(T::splat(d.quadratic[k])),
        d.cross.iter().map(|&(ijk, c, abs)| (ijk, T::splat(c), abs)),
        vr,
    )
}

/// `-Xᵀ (D n + Q |n| ∘ n + cross terms)`, `n = X v_r`, for `X` the motion transform to the
/// lumped frame at `p` with axes `R`: `n = [Rᵀ ω; Rᵀ (v + ω × p)]` and `Xᵀ [m; f] = [R m +
/// p × R f; R f]`. From `R`'s entries (column-major; `None` where it is folded into the
/// coefficients), `p` (`None`: the origin), `D`'s entries where there is one, each axis's
/// quadratic coefficient (`None`: nil) and the cross terms `([i, j, k], c, abs)`: one lumped
/// body's constants in every lane, or a value per lane.
#[inline(always)]
fn damping_wrench<T: Real>(
    rotation: Option<impl Fn(usize) -> T>,
    point: Option<V3<T>>,
    linear: Option<impl Fn(usize) -> T>,
    quadratic: impl Fn(usize) -> Option<T>,
    cross: impl Iterator<Item = ([usize; 3], T, bool)>,
    vr: &S6<T>,
) -> S6<T> {
    let vp = match &point {
        Some(p) => vr.w.cross_add(p, &vr.v),
        None => vr.v,
    };
    let n = match &rotation {
        // Rᵀ x: row i of Rᵀ is column i of R
        Some(r) => {
            let rt = |x: &V3<T>| V3(std::array::from_fn(|i| r(3 * i) * x.0[0] + r(3 * i + 1) * x.0[1] + r(3 * i + 2) * x.0[2]));
            S6::new(rt(&vr.w), rt(&vp))
        }
        None => S6::new(vr.w, vp),
    };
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
    let f = S6::from_array(f);
    let f = match &rotation {
        Some(r) => {
            let rm = |x: &V3<T>| V3(std::array::from_fn(|i| r(i) * x.0[0] + r(i + 3) * x.0[1] + r(i + 6) * x.0[2]));
            S6::new(rm(&f.w), rm(&f.v))
        }
        None => f,
    };
    match &point {
        Some(p) => -S6::new(p.cross_add(&f.v, &f.w), f.v),
        None => -f,
    }
}

/// A lumped body's damping with a value per lane (a design study's variants of one arm):
/// the lanes' transforms, linear and quadratic coefficients and cross terms' coefficients,
/// over the same pattern ([`LumpedLanes::share`]).
#[derive(Clone, Debug)]
pub(crate) struct LumpedLanes<T: Real> {
    /// `R`, where some lane has one (those folded then take the identity).
    rotation: Option<[T; 9]>,
    /// `p`, where some lane has one (the others take zero).
    point: Option<V3<T>>,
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
            rotation: (0..T::LANES).any(|k| lane(k).rotation.is_some()).then(|| {
                std::array::from_fn(|e| T::from_fn(|k| lane(k).rotation.unwrap_or_else(Mat3::identity).as_slice()[e]))
            }),
            point: (0..T::LANES)
                .any(|k| lane(k).point.is_some())
                .then(|| V3(std::array::from_fn(|a| T::from_fn(|k| lane(k).point.map_or(0.0, |p| p[a]))))),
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
            self.rotation.as_ref().map(|r| |k: usize| r[k]),
            self.point,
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

    /// The damping wrench `-Xᵀ P (D_L n + Q |n| ∘ n + cross)`, `n = P X v_r`, by hand, in
    /// hydroarm's order `[moment; force]`.
    fn by_hand(l: &Lumped, va: &[f64; 6]) -> [f64; 6] {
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
        let m = moment + p.cross(&force);
        [m.x, m.y, m.z, force.x, force.y, force.z]
    }

    #[test]
    fn damping_dissipates_and_is_exact_at_the_point() {
        let l = sample();
        let d = l.damping();
        assert!(d.rotation.is_some(), "a general placement keeps its rotation");
        let vr = S6::<f64>::from_array([0.3, -0.2, 0.1, 0.5, 1.2, -0.4]);
        let f = lumped_damping_t(&d, &vr).to_array();
        // (cross terms may feed energy between axes: power is checked without them, in the
        // engine's tests)
        let expected = by_hand(&l, &vr.to_array());
        for k in 0..6 {
            assert!((f[k] - expected[k]).abs() < 1e-12, "entry {k}: {} against {}", f[k], expected[k]);
        }
    }

    #[test]
    fn axis_aligned_frames_fold_into_the_coefficients() {
        // axes along the link's up to order and sign, at the origin or off it: no rotation
        // left, the same wrench (full linear damping, cross terms of both kinds on mixed axes)
        use std::f64::consts::{FRAC_PI_2, PI};
        let mut l = sample();
        l.linear = Mat6::from_fn(|i, j| ((i * 5 + j * 3) % 7) as f64 * 0.3);
        l.cross.push(CrossTerm { i: 3, j: 5, k: 1, c: 0.7, abs: false });
        let at = Pose::translation(Vec3::new(0.07, -0.02, 0.11));
        let turns = [
            Pose::identity(),
            Pose::rot_x(PI),
            Pose::rot_z(FRAC_PI_2),
            Pose::rot_z(-FRAC_PI_2).then(&Pose::rot_x(FRAC_PI_2)),
            Pose::rot_axis(&Vec3::y(), PI).then(&Pose::rot_z(PI)),
            at,
            at.then(&Pose::rot_x(PI)),
            at.then(&Pose::rot_z(FRAC_PI_2)),
        ];
        let vr = S6::<f64>::from_array([0.3, -0.2, 0.1, 0.5, 1.2, -0.4]);
        for (t, turn) in turns.iter().enumerate() {
            let l = Lumped { placement: *turn, ..l.clone() };
            let d = l.damping();
            assert!(d.rotation.is_none(), "turn {t} is folded");
            let f = lumped_damping_t(&d, &vr).to_array();
            let expected = by_hand(&l, &vr.to_array());
            for k in 0..6 {
                assert!((f[k] - expected[k]).abs() < 1e-12, "turn {t}, entry {k}: {} against {}", f[k], expected[k]);
            }
            // one lane folded beside one that is not: the lanes keep the rotation (a turn that
            // permutes the axes permutes the cross terms too, and such lanes don't share)
            let general = Lumped { placement: sample().placement, ..l.clone() }.damping();
            if !LumpedLanes::<f64>::share(&d, &general) {
                assert!(![0, 1, 4, 5, 6].contains(&t), "sign changes keep the cross terms' axes");
                continue;
            }
            let lanes = LumpedLanes::<crate::simd::F64x2>::from_lanes(|k| if k == 0 { &d } else { &general });
            let w = lanes.wrench(&S6::from_array(vr.to_array().map(crate::simd::F64x2::splat))).to_array();
            let g = lumped_damping_t(&general, &vr).to_array();
            for k in 0..6 {
                assert!((w[k].lane(0) - f[k]).abs() < 1e-12 && (w[k].lane(1) - g[k]).abs() < 1e-12, "lanes, turn {t}, entry {k}");
            }
        }
        // turned by other than quarter turns: the rotation is kept
        assert!(Lumped { placement: Pose::rot_x(0.3), ..l.clone() }.damping().rotation.is_some());
    }
}
