//! Strip-theory (Morison) drag on a cylinder, integrated exactly along its length.
//!
//! Along a rigid cylinder `x(s) = x₀ + s e`, `s ∈ [0, L]`, the velocity relative to the fluid
//! is `u(s) = v_r + ω × x(s)` and its part normal to the axis is affine in `s`:
//! `u_n(s) = A + s B` with `A = (v_r + ω × x₀)_⊥`, `B = ω × e`. The drag per unit length is
//! `-½ ρ Cd D |u_n| u_n`, so the force and the moment need only
//! `J_k = ∫₀ᴸ s^k |A + s B| ds`, `k = 0, 1, 2`: `∫ |u_n| u_n = A J₀ + B J₁` and
//! `∫ s |u_n| u_n = A J₁ + B J₂`.
//!
//! `|A + s B| = √c √((s - s₀)² + h²)` with `c = |B|²`, `s₀ = -A·B / c`, `h = |A × B| / c`:
//! the integrand is analytic except at the branch points `s₀ ± i h`. When they lie near the
//! cylinder (the normal velocity vanishes, or nearly, on or close to it), the closed-form
//! antiderivatives are used; they are well conditioned there because every quantity in them
//! is of the order of `L`. Further out they lose about `(distance / L)³` ulps to
//! cancellation, but the integrand is then so smooth that `n`-point Gauss–Legendre
//! quadrature is exact to rounding: its error is bounded by `(64/15) M ρ⁻²ⁿ / (ρ² - 1)`
//! where `ρ` is the Bernstein-ellipse parameter of the branch points (Trefethen,
//! *Approximation Theory and Approximation Practice*, Thm 19.3). Four nodes bring that bound
//! below 1e-17 (in units of `M`, the integrand's size on the ellipse) beyond `ρ = 57.95`;
//! inside, the closed form is used, and there it stays within 1.2e-12 of a converged
//! reference (the boundary sweep test). Two methods only, so that a SIMD lane group, which
//! evaluates every method one of its lanes needs ([`Real::any`]), evaluates at most two.
//!
//! The same kernel runs on one state (`f64`), on a batch (a state per lane) and on the
//! cylinders of one state side by side (a cylinder per lane).

use std::sync::OnceLock;

use super::{dnv_cd_infinite, dnv_length_factor, Cylinder, DragCoefficient, Fluid};
use crate::simd::dispatch::has_avx2_fma;
use crate::simd::{F64x4, Pair, Real};
use crate::spatial::{fma, Vec3, Vec6, S6, V3};

/// `(ρ_min, n)`: `n` Gauss–Legendre nodes integrate to 1e-17 (`(64/15) ρ⁻²ⁿ/(ρ²-1)`) when the
/// Bernstein parameter of the branch points is at least `ρ_min`; the first row that applies
/// is used, and below the last the closed form. Two rules only: a batch evaluates, for its
/// lanes, every method that one of them needs.
const GL_RULES: [(f64, usize); 1] = [(57.95, 4)];

/// Gauss–Legendre nodes and weights on [-1, 1], by Newton's method on `P_n` (n ≥ 1).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // P_n(z) = p1 and P_{n-1}(z) = p0 by the three-term recurrence
            let (mut p0, mut p1) = (0.0, 1.0);
            for k in 1..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// A Gauss–Legendre rule on [0, 1] and the Bernstein ellipse beyond which it applies.
struct GlRule {
    /// Reciprocals of the squared semi-axes `((ρ + 1/ρ)/2)², ((ρ - 1/ρ)/2)²` of `E_ρ` for the
    /// rule's `ρ_min`.
    inv_axes2: (f64, f64),
    /// Nodes on [0, 1].
    u: Vec<f64>,
    /// Weights on [0, 1].
    w: Vec<f64>,
}

/// The rules of [`GL_RULES`], computed once.
fn gl_rules() -> &'static [GlRule] {
    static RULES: OnceLock<Vec<GlRule>> = OnceLock::new();
    RULES.get_or_init(|| {
        GL_RULES
            .iter()
            .map(|&(rho, n)| {
                let (x, w) = gauss_legendre(n);
                let (a, b) = (0.5 * (rho + 1.0 / rho), 0.5 * (rho - 1.0 / rho));
                GlRule {
                    inv_axes2: (1.0 / (a * a), 1.0 / (b * b)),
                    u: x.iter().map(|x| 0.5 * (x + 1.0)).collect(),
                    w: w.iter().map(|w| 0.5 * w).collect(),
                }
            })
            .collect()
    })
}

/// `J_k = ∫₀ᴸ s^k |a + s b| ds` for `k = 0, 1, 2` (see the module docs for the method).
#[inline]
pub fn strip_moments(a: &Vec3, b: &Vec3, l: f64) -> [f64; 3] {
    strip_moments_t::<f64>(&V3::from(*a), &V3::from(*b), l, 1.0 / l)
}

/// [`strip_moments`] over any [`Real`], lane by lane (`inv_l = 1 / l`): each lane takes its
/// own method, and each method is evaluated when some lane needs it.
#[inline(always)]
pub(crate) fn strip_moments_t<T: Real>(a: &V3<T>, b: &V3<T>, l: T, inv_l: T) -> [T; 3] {
    let zero = T::zero();
    let c = b.norm2();
    let aa = a.norm2();
    // B = 0 to rounding: |u_n| = |A| all along
    let b_zero = (c * l * l).le((aa * T::splat(f64::EPSILON * f64::EPSILON)).max(T::splat(1e-300)));
    let mut j = [T::zero(); 3];
    if T::any(b_zero) {
        let na = aa.sqrt();
        j = [na * l, na * l * l * T::splat(0.5), na * l * l * l * T::splat(1.0 / 3.0)];
        if T::all(b_zero) {
            return j;
        }
    }
    let mut done = b_zero;
    let inv_c = T::splat(1.0) / c;
    let ab = a.dot(b);
    let s0 = -(ab * inv_c);
    let q2 = a.cross(b).norm2(); // c² h²
    let h2 = q2 * inv_c * inv_c;
    // the branch point s₀ + i h mapped to [-1, 1]: outside a rule's Bernstein ellipse
    // (x²/α² + y²/β² ≥ 1) the rule is exact to rounding
    let x = fma(T::splat(2.0) * s0, inv_l, T::splat(-1.0));
    let y2 = T::splat(4.0) * h2 * inv_l * inv_l;
    for rule in gl_rules() {
        let outside = (x * x).scale(rule.inv_axes2.0) + y2.scale(rule.inv_axes2.1);
        let take = T::and(T::not(done), outside.ge(T::splat(1.0)));
        if !T::any(take) {
            continue;
        }
        // |A + sB|² = |A|² + s (2 A·B + s |B|²): no cancellation out here, where |u_n| stays
        // comparable to |A| + |B| L
        let ab2 = ab + ab;
        let mut g = [zero; 3];
        for (ui, wi) in rule.u.iter().zip(&rule.w) {
            let s = l.scale(*ui);
            let f = fma(s, fma(s, c, ab2), aa).max(zero).sqrt() * l.scale(*wi);
            g[0] += f;
            g[1] = fma(f, s, g[1]);
            g[2] = fma(f * s, s, g[2]);
        }
        for k in 0..3 {
            j[k] = T::select(take, g[k], j[k]);
        }
        done = T::or(done, take);
        if T::all(done) {
            return j;
        }
    }
    // Closed form in t = s - s₀, t ∈ [t₀, t₁] = [-s₀, L - s₀]; |A + sB| = √c r(t), r = √(t² + h²)
    let (t0, t1) = (-s0, l - s0);
    // ∫ r dt = ½ [t r]  + ½ h² (asinh(t₁/h) - asinh(t₀/h)), the asinh difference as one log of
    // a ratio of sums of positive terms (asinh(t/h) = ±ln((|t| + r)/h)); below h² = 1e-300 the
    // log term is under 1e-297 and dropped. The ratio is taken from c t = A·B + s c,
    // c r = √c |A + sB| and c² h² = |A × B|², which wait for no division: the logarithm is the
    // longest chain of the kernel, and it starts as soon as the norms are known.
    let sc = c.sqrt();
    let (na, nal) = (aa.sqrt(), b.scale_add(l, a).norm2().sqrt());
    let ct1 = fma(l, c, ab);
    let right = ab.ge(zero); // the whole cylinder past the point of least speed (t₀ ≥ 0)
    let left = ct1.le(zero); // the whole cylinder before it (t₁ ≤ 0)
    let up = fma(sc, nal, ct1); // c (t₁ + r₁)
    let lo = fma(sc, na, -ab); // c (r₀ - t₀)
    let num = T::select(right, up, T::select(left, lo, up * lo));
    let den = T::select(right, fma(sc, na, ab), T::select(left, fma(sc, nal, -ct1), q2));
    // lanes that take another method, or drop the log, take the log of 1 (a NaN or an
    // infinity there would send the whole vector down the logarithm's slow path)
    let use_log = T::and(T::not(done), h2.ge(T::splat(1e-300)));
    let log_part = T::select(use_log, h2 * T::select(use_log, num / den, T::splat(1.0)).ln(), zero);
    // r at the ends from the same norms: r = |A + sB| / √c
    let inv_sc = sc * inv_c;
    let (r0, r1) = (na * inv_sc, nal * inv_sc);
    let k0 = T::splat(0.5) * (t1 * r1 - t0 * r0 + log_part);
    let (r0c, r1c) = (r0 * r0 * r0, r1 * r1 * r1);
    let k1 = (r1c - r0c) * T::splat(1.0 / 3.0);
    // ∫ t² r dt = t r³/4 - h²/4 ∫ r dt
    let k2 = T::splat(0.25) * (t1 * r1c - t0 * r0c - h2 * k0);
    let closed = [sc * k0, sc * fma(s0, k0, k1), sc * fma(s0, fma(s0, k0, k1 + k1), k2)];
    for k in 0..3 {
        j[k] = T::select(done, j[k], closed[k]);
    }
    j
}

/// Drag coefficient of `cyl` at the root-mean-square normal speed `u_rms`.
fn drag_coefficient(cyl: &Cylinder, u_rms: f64, nu: f64) -> f64 {
    match cyl.cd {
        DragCoefficient::Fixed(cd) => cd,
        DragCoefficient::Dnv => {
            let re = u_rms * cyl.diameter / nu;
            dnv_length_factor(cyl.length / cyl.diameter, re) * dnv_cd_infinite(re)
        }
    }
}

/// Drag wrench the fluid puts on one cylinder, body coordinates, about the body origin.
///
/// `vr` is the body's spatial velocity relative to the fluid, body coordinates. Transverse
/// drag `-½ ρ Cd D |u_n| u_n` per unit length, integrated exactly; axial skin friction
/// `-½ ρ Cf π D |u_a| u_a` per unit length (the axial relative speed `u_a = u·e` is the same
/// all along a rigid cylinder). `nu` is the kinematic viscosity (for `Cd` from `Re`).
pub fn cylinder_drag(cyl: &Cylinder, vr: &Vec6, density: f64, nu: f64) -> Vec6 {
    cylinder_drag_t::<f64>(cyl, &S6::from(vr), density, nu).into()
}

/// A cylinder over lanes: the same one in every lane (a batch of states), or one of a
/// state's cylinders in each ([`DragPack`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CylLanes<T> {
    /// First end point, body frame.
    from: V3<T>,
    /// Unit axis.
    e: V3<T>,
    /// Length and its reciprocal.
    l: T,
    inv_l: T,
    /// `-½ ρ Cd D` (for a fixed `Cd`).
    kd: T,
    /// `-½ ρ Cf π D L`, the axial friction per squared axial speed.
    kf: T,
}

impl<T: Real> CylLanes<T> {
    /// A cylinder of fixed `Cd` per lane, `lane(k)` and the fluid's density there: the
    /// lanes' own geometry and coefficients (a design study's variants of one arm).
    pub(crate) fn from_lanes<'c>(lane: impl Fn(usize) -> (&'c Cylinder, f64)) -> Self {
        let one: Vec<CylLanes<f64>> = (0..T::LANES).map(|k| CylLanes::splat(lane(k).0, lane(k).1)).collect();
        let v3 = |f: fn(&CylLanes<f64>) -> V3<f64>| V3(std::array::from_fn(|c| T::from_fn(|k| f(&one[k]).0[c])));
        CylLanes {
            from: v3(|g| g.from),
            e: v3(|g| g.e),
            l: T::from_fn(|k| one[k].l),
            inv_l: T::from_fn(|k| one[k].inv_l),
            kd: T::from_fn(|k| one[k].kd),
            kf: T::from_fn(|k| one[k].kf),
        }
    }

    /// Two cylinders side by side, as a [`Pair`] of lane vectors.
    #[inline(always)]
    pub(crate) fn pair(a: &Self, b: &Self) -> CylLanes<Pair<T>> {
        CylLanes {
            from: V3::pair(&a.from, &b.from),
            e: V3::pair(&a.e, &b.e),
            l: Pair(a.l, b.l),
            inv_l: Pair(a.inv_l, b.inv_l),
            kd: Pair(a.kd, b.kd),
            kf: Pair(a.kf, b.kf),
        }
    }

    /// `cyl` in every lane.
    #[inline(always)]
    fn splat(cyl: &Cylinder, density: f64) -> Self {
        let cd = match cyl.cd {
            DragCoefficient::Fixed(cd) => cd,
            DragCoefficient::Dnv => 0.0,
        };
        CylLanes {
            from: V3::splat(&cyl.from),
            e: V3::splat(&cyl.axis),
            l: T::splat(cyl.length),
            inv_l: T::splat(1.0 / cyl.length),
            kd: T::splat(-0.5 * density * cd * cyl.diameter),
            kf: T::splat(-0.5 * density * cyl.cf * std::f64::consts::PI * cyl.diameter * cyl.length),
        }
    }
}

/// The velocity relative to the fluid along a cylinder: the axial speed `u_a` and the normal
/// velocity `A + s B`.
#[inline(always)]
fn normal_velocity<T: Real>(g: &CylLanes<T>, vr: &S6<T>) -> (T, V3<T>, V3<T>) {
    let u0 = vr.w.cross_add(&g.from, &vr.v);
    let ua = u0.dot(&g.e);
    (ua, g.e.scale_add(-ua, &u0), vr.w.cross(&g.e))
}

/// The wrench of the drag `kd |u_n| u_n` per unit length (and the axial friction, if `axial`).
#[inline(always)]
fn drag_wrench<T: Real>(g: &CylLanes<T>, ua: T, a: &V3<T>, b: &V3<T>, kd: T, axial: bool) -> S6<T> {
    let j = strip_moments_t(a, b, g.l, g.inv_l);
    let mut f = b.scale_add(j[1], &a.scale(j[0])).scale(kd);
    let first_moment = b.scale_add(j[2], &a.scale(j[1])).scale(kd);
    if axial {
        f = g.e.scale_add(ua.abs() * ua * g.kf, &f);
    }
    S6::new(g.e.cross_add(&first_moment, &g.from.cross(&f)), f)
}

/// [`cylinder_drag`] over any [`Real`]: the same cylinder, a velocity per lane.
#[inline(always)]
pub fn cylinder_drag_t<T: Real>(cyl: &Cylinder, vr: &S6<T>, density: f64, nu: f64) -> S6<T> {
    let g = CylLanes::splat(cyl, density);
    let (ua, a, b) = normal_velocity(&g, vr);
    let kd = match cyl.cd {
        DragCoefficient::Fixed(_) => g.kd,
        DragCoefficient::Dnv => {
            // from the mean of |A + sB|² over the length, lane by lane (table look-ups)
            let l = cyl.length;
            let ms = a.norm2() + a.dot(&b).scale(l) + b.norm2().scale(l * l / 3.0);
            T::from_fn(|i| -0.5 * density * cyl.diameter * drag_coefficient(cyl, ms.lane(i).max(0.0).sqrt(), nu))
        }
    };
    drag_wrench(&g, ua, &a, &b, kd, cyl.cf != 0.0)
}

/// Lanes of one [`DragPack`] group.
type PackLanes = F64x4;

/// A [`DragPack`] group: each lane's body, the number of lanes in use and their geometry
/// (unused lanes repeat the last cylinder), and whether any has axial friction.
type PackGroup = ([usize; 4], usize, CylLanes<PackLanes>, bool);

/// A set of cylinders, each fixed in a body, packed for their drag in SIMD lanes: for one
/// state, the cylinders of fixed `Cd` four at a time (those of different bodies side by
/// side); for a batch whose lanes are states, two at a time. The kernel sees cylinders and
/// relative velocities only, never the tree.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DragPack {
    /// Groups of up to four cylinders: each lane's body, the number of lanes in use and
    /// their geometry (unused lanes repeat the last cylinder).
    groups: Vec<PackGroup>,
    /// `(body, cylinder)` of fixed `Cd`.
    fixed: Vec<(usize, Cylinder)>,
    /// `(body, cylinder)` whose `Cd` follows the Reynolds number.
    single: Vec<(usize, Cylinder)>,
    /// The fluid's density and kinematic viscosity (0 in vacuum: no drag).
    density: f64,
    viscosity: f64,
}

impl DragPack {
    /// The pack of `(body, cylinder)` pairs in `fluid` (`None`: vacuum, an empty pack).
    pub fn new(cylinders: &[(usize, Cylinder)], fluid: Option<&Fluid>) -> DragPack {
        let Some(fluid) = fluid else { return DragPack::default() };
        let density = fluid.density;
        let (fixed, single): (Vec<_>, Vec<_>) =
            cylinders.iter().copied().partition(|(_, c)| matches!(c.cd, DragCoefficient::Fixed(_)));
        let groups = fixed
            .chunks(4)
            .map(|chunk| {
                let lane = |k: usize| &chunk[k.min(chunk.len() - 1)];
                let geom = CylLanes::<PackLanes>::from_lanes(|k| (&lane(k).1, density));
                let axial = chunk.iter().any(|(_, c)| c.cf != 0.0);
                (std::array::from_fn(|k| lane(k).0), chunk.len(), geom, axial)
            })
            .collect();
        DragPack { groups, fixed, single, density, viscosity: fluid.kinematic_viscosity }
    }

    /// Whether the pack has no cylinders (or no fluid).
    pub fn is_empty(&self) -> bool {
        self.fixed.is_empty() && self.single.is_empty()
    }

    /// `out[i] = ` the drag wrench on body `i` of a batch whose lanes are states
    /// (`T::LANES > 1`), given each body's velocity relative to the fluid `vr[i]`: the
    /// cylinders two at a time, as a [`Pair`] of lane vectors, so that the two chains of
    /// square roots and divisions overlap.
    #[inline(always)]
    pub fn drag_lanes<T: Real>(&self, vr: &[S6<T>], out: &mut [S6<T>]) {
        let (rho, nu) = (self.density, self.viscosity);
        for o in out.iter_mut() {
            *o = S6::zero();
        }
        let mut pairs = self.fixed.chunks_exact(2);
        for two in &mut pairs {
            let ((i, ca), (j, cb)) = (&two[0], &two[1]);
            let g = CylLanes::pair(&CylLanes::<T>::splat(ca, rho), &CylLanes::<T>::splat(cb, rho));
            add_pair_drag(&g, ca.cf != 0.0 || cb.cf != 0.0, (*i, *j), vr, out);
        }
        for (i, c) in pairs.remainder().iter().chain(&self.single) {
            out[*i] += cylinder_drag_t(c, &vr[*i], rho, nu);
        }
    }

    /// `out[i] = ` the drag wrench on body `i` of one state, given each body's velocity
    /// relative to the fluid `vr[i]`: the cylinders of all bodies four at a time in SIMD
    /// lanes where the CPU has them, else one by one.
    #[inline(always)]
    pub fn drag<T: Real>(&self, vr: &[S6<T>], out: &mut [S6<T>]) {
        debug_assert_eq!(T::LANES, 1);
        let (rho, nu) = (self.density, self.viscosity);
        for o in out.iter_mut() {
            *o = S6::zero();
        }
        if has_avx2_fma() {
            for group in &self.groups {
                // SAFETY: `has_avx2_fma` checked the CPU features.
                #[cfg(target_arch = "x86_64")]
                unsafe {
                    add_group_avx2(group, vr, out)
                };
                #[cfg(not(target_arch = "x86_64"))]
                add_group(group, vr, out);
            }
        } else {
            for (i, c) in &self.fixed {
                out[*i] += cylinder_drag_t(c, &vr[*i], rho, nu);
            }
        }
        for (i, c) in &self.single {
            out[*i] += cylinder_drag_t(c, &vr[*i], rho, nu);
        }
    }
}

/// The drag wrench of a cylinder of fixed `Cd` per lane (one cylinder's, as
/// [`cylinder_drag_t`], with the axial friction where `axial`): a [`DragPack`] group's, or
/// each lane its own cylinder's.
#[inline(always)]
pub(crate) fn fixed_cd_drag<T: Real>(geom: &CylLanes<T>, axial: bool, vr: &S6<T>) -> S6<T> {
    let (ua, a, b) = normal_velocity(geom, vr);
    drag_wrench(geom, ua, &a, &b, geom.kd, axial)
}

/// `out[i] += ` and `out[j] += ` the drag of two cylinders of fixed `Cd` side by side, on
/// bodies `i` and `j` (a [`Pair`] of lane vectors, so that the two chains of square roots
/// and divisions overlap).
#[inline(always)]
pub(crate) fn add_pair_drag<T: Real>(g: &CylLanes<Pair<T>>, axial: bool, (i, j): (usize, usize), vr: &[S6<T>], out: &mut [S6<T>]) {
    let (da, db) = fixed_cd_drag(g, axial, &S6::pair(&vr[i], &vr[j])).unpair();
    out[i] += da;
    out[j] += db;
}

/// `out[i] += ` the drag of a [`DragPack`] group's cylinders on their bodies `i`, from the
/// bodies' velocities `vr` (one state): the lanes' velocities gathered, the kernel on them,
/// each lane in use added to its body.
#[inline(always)]
fn add_group<T: Real>((bodies, count, geom, axial): &PackGroup, vr: &[S6<T>], out: &mut [S6<T>]) {
    let mut v = [PackLanes::zero(); 6];
    for (c, vc) in v.iter_mut().enumerate() {
        *vc = PackLanes::from_fn(|k| vr[bodies[k]].get(c).lane(0));
    }
    let d = fixed_cd_drag(geom, *axial, &S6::from_array(v)).to_array();
    for (k, &i) in bodies.iter().enumerate().take(*count) {
        let mut o = out[i].to_array();
        for (o, dc) in o.iter_mut().zip(&d) {
            *o += T::splat(dc.lane(k));
        }
        out[i] = S6::from_array(o);
    }
}

/// [`add_group`] compiled with AVX2: the gather, the kernel and the sums in one function, so
/// that the lanes pass between them in registers (a vector built on the stack by one
/// function and loaded by the next waits for the stores).
///
/// # Safety
/// The CPU must run AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn add_group_avx2<T: Real>(group: &PackGroup, vr: &[S6<T>], out: &mut [S6<T>]) {
    add_group(group, vr, out)
}

#[cfg(test)]
mod tests {
    use super::*;


    /// High-resolution reference: split at the point of least normal speed, grade panels
    /// geometrically towards it, 20-point Gauss–Legendre on each.
    fn reference(a: &Vec3, b: &Vec3, l: f64) -> [f64; 3] {
        let (x, w) = gauss_legendre(20);
        let c = b.norm_squared();
        let s0 = if c > 0.0 { (-a.dot(b) / c).clamp(0.0, l) } else { 0.0 };
        let mut breaks = vec![0.0, s0, l];
        // graded towards s0 from both sides
        for k in 1..60 {
            let r = 0.5f64.powi(k);
            breaks.push(s0 - r * s0);
            breaks.push(s0 + r * (l - s0));
        }
        breaks.sort_by(|p, q| p.partial_cmp(q).unwrap());
        breaks.dedup();
        let mut j = [0.0; 3];
        for pair in breaks.windows(2) {
            let (lo, hi) = (pair[0], pair[1]);
            if hi <= lo {
                continue;
            }
            for (xi, wi) in x.iter().zip(&w) {
                let s = lo + 0.5 * (hi - lo) * (xi + 1.0);
                let f = (a + s * b).norm() * wi * 0.5 * (hi - lo);
                j[0] += f;
                j[1] += f * s;
                j[2] += f * s * s;
            }
        }
        j
    }

    /// Largest relative error of the three moments against the reference.
    fn error(a: Vec3, b: Vec3, l: f64) -> f64 {
        let got = strip_moments(&a, &b, l);
        let want = reference(&a, &b, l);
        (0..3).map(|k| (got[k] - want[k]).abs() / want[k].abs().max(1e-300)).fold(0.0, f64::max)
    }

    fn check_to(a: Vec3, b: Vec3, l: f64, tol: f64) {
        let err = error(a, b, l);
        assert!(err < tol, "rel {err:e} for A={a:?} B={b:?} L={l}");
    }

    fn check(a: Vec3, b: Vec3, l: f64) {
        check_to(a, b, l, 1e-12)
    }

    /// A small deterministic generator so the test needs no dependency.
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
        }
        fn vec(&mut self) -> Vec3 {
            Vec3::new(self.next(), self.next(), self.next())
        }
    }

    #[test]
    fn moments_match_reference_on_random_states() {
        let mut rng = Lcg(7);
        for _ in 0..2000 {
            let l = 0.05 + rng.next().abs();
            let b = rng.vec() * (3.0 * rng.next().abs());
            // place the zero of the normal velocity inside the link half the time
            let s_star = l * (1.5 * rng.next() + 0.5);
            let a = -s_star * b + rng.vec() * 0.1f64.powi((4.0 * rng.next().abs()) as i32);
            check(a, b, l);
        }
    }

    #[test]
    fn every_method_near_its_boundaries() {
        // branch points s₀ + i h swept across the rules' ellipses (ρ from 1 to 100), so that
        // each method is tested where it takes over from the next
        let l = 0.4;
        let b = Vec3::new(0.0, 1.7, 0.0);
        let mut worst = 0.0f64;
        for k in 0..=400 {
            let dist = 0.5 * l * 1.02f64.powi(k) - 0.5 * l; // from the nearer end
            for (side, h) in [(1.0, 0.0), (1.0, 0.3), (-1.0, 0.05), (0.0, 1.0)] {
                let s0 = if side > 0.0 { l + dist } else if side < 0.0 { -dist } else { 0.5 * l };
                let h = if side == 0.0 { dist + 1e-3 } else { h * dist };
                // A + s B = B (s - s₀) + h |B| n with n ⟂ B
                let a = -s0 * b + Vec3::new(0.0, 0.0, h * b.norm());
                worst = worst.max(error(a, b, l));
            }
        }
        // the closed form loses about (distance / L)³ ulps to cancellation, up to ρ = 57.95
        // where Gauss–Legendre takes over: 5e-12 at most, against the 1e-9 required
        println!("worst relative error over the sweep: {worst:e}");
        assert!(worst < 5e-12, "worst {worst:e}");
    }

    #[test]
    fn degenerate_and_near_degenerate_cases() {
        let l = 0.3;
        let b = Vec3::new(0.0, 2.0, 0.0);
        // B = 0, A = 0, both zero
        check(Vec3::new(0.0, 0.5, 0.1), Vec3::zeros(), l);
        check(Vec3::zeros(), b, l);
        assert_eq!(strip_moments(&Vec3::zeros(), &Vec3::zeros(), l), [0.0; 3]);
        // A ∥ B with the zero inside, at an end, and outside
        for s_star in [0.1, 0.0, l, -0.2, 0.7] {
            check(-s_star * b, b, l);
            // and a hair off parallel
            for eps in [1e-14, 1e-10, 1e-6, 1e-3] {
                check(-s_star * b + Vec3::new(0.0, 0.0, eps), b, l);
            }
        }
        // B tiny against A: no cancellation
        check(Vec3::new(0.3, 0.0, 0.0), Vec3::new(1e-9, 1e-9, 0.0), l);
        check(Vec3::new(0.3, 0.0, 0.0), Vec3::new(1e-3, 0.0, 0.0), l);
    }

    #[test]
    fn single_link_turning_about_its_end() {
        // the seed paper (docs/seed-paper.md): τ = ½ ρ Cd D ω|ω| L⁴/4 about the pivot, opposing the motion.
        let (rho, cd, d, l) = (1025.0, 1.2, 0.09, 0.24);
        let cyl = Cylinder::new(Vec3::zeros(), Vec3::new(l, 0.0, 0.0), d, DragCoefficient::Fixed(cd), 1.0, 0.0);
        for w in [-2.0, -0.3, 0.7, 3.1] {
            let f = cylinder_drag(&cyl, &Vec6::new(0.0, 0.0, w, 0.0, 0.0, 0.0), rho, 1e-6);
            let expected = -0.5 * rho * cd * d * w * f64::abs(w) * l.powi(4) / 4.0;
            assert!((f[2] - expected).abs() < 1e-13 * expected.abs(), "{} vs {expected}", f[2]);
            // force: -½ρCdD ω|ω| L³/3 along y
            let fy = -0.5 * rho * cd * d * w * f64::abs(w) * l.powi(3) / 3.0;
            assert!((f[4] - fy).abs() < 1e-13 * fy.abs());
        }
    }

    #[test]
    fn link_held_in_a_current() {
        // A still cylinder in a uniform cross current U: F = ½ ρ Cd D L U|U|, at mid-length.
        let (rho, cd, d, l, u) = (998.0, 1.1, 0.05, 0.4, 0.8);
        let from = Vec3::new(0.0, 0.0, 0.1);
        let cyl = Cylinder::new(from, from + Vec3::new(l, 0.0, 0.0), d, DragCoefficient::Fixed(cd), 1.0, 0.0);
        // body still, fluid moving +y: relative velocity of the body is -U y
        let f = cylinder_drag(&cyl, &Vec6::new(0.0, 0.0, 0.0, 0.0, -u, 0.0), rho, 1e-6);
        let fy = 0.5 * rho * cd * d * l * u * u;
        assert!((f[4] - fy).abs() < 1e-12 * fy);
        let centre = cyl.centre();
        let n = centre.cross(&Vec3::new(0.0, fy, 0.0));
        assert!((Vec3::new(f[0], f[1], f[2]) - n).norm() < 1e-12 * fy);
    }

    #[test]
    fn drag_power_is_never_positive() {
        let mut rng = Lcg(11);
        for _ in 0..500 {
            let from = rng.vec() * 0.3;
            let cyl = Cylinder::new(from, from + rng.vec(), 0.1, DragCoefficient::Fixed(1.2), 1.0, 0.01);
            let (w, v) = (rng.vec(), rng.vec());
            let vr = Vec6::new(w[0], w[1], w[2], v[0], v[1], v[2]);
            let f = cylinder_drag(&cyl, &vr, 1025.0, 1e-6);
            assert!(vr.dot(&f) <= 1e-15, "drag power {}", vr.dot(&f));
        }
    }
}
