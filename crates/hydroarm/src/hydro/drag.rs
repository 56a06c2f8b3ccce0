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
//! is of the order of `L`. When the branch points are far, the closed forms suffer
//! cancellation, and the integrand is so smooth that `n`-point Gauss–Legendre quadrature is
//! exact to rounding: its error is bounded by `(64/15) M ρ⁻²ⁿ / (ρ² - 1)` where `ρ` is the
//! Bernstein-ellipse parameter of the branch points (Trefethen, *Approximation Theory and
//! Approximation Practice*, Thm 19.3). `n` is the smallest of 4, 6, 8, 12, 16 for which that
//! bound is below 1e-17 (in units of `M`, the integrand's size on the ellipse); below
//! `ρ = 3.31`, where 16 points would no longer do, the closed form is used.

use std::sync::OnceLock;

use super::{dnv_cd_infinite, dnv_length_factor, Cylinder, DragCoefficient};
use crate::spatial::{ang, join, lin, Vec3, Vec6};

/// `(ρ_min, n)`: `n` Gauss–Legendre nodes integrate to 1e-17 (`(64/15) ρ⁻²ⁿ/(ρ²-1)`) when the
/// Bernstein parameter of the branch points is at least `ρ_min`; the first row that applies
/// is used, and below the last the closed form.
const GL_RULES: [(f64, usize); 5] = [(57.95, 4), (18.18, 6), (9.55, 8), (4.78, 12), (3.31, 16)];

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
    let c = b.norm_squared();
    let aa = a.norm_squared();
    if c * l * l <= (1e-300f64).max(f64::EPSILON * f64::EPSILON * aa) {
        // B = 0 to rounding: |u_n| = |A| all along
        let na = aa.sqrt();
        return [na * l, na * l * l / 2.0, na * l * l * l / 3.0];
    }
    let inv_c = 1.0 / c;
    let s0 = -a.dot(b) * inv_c;
    let h2 = a.cross(b).norm_squared() * inv_c * inv_c;
    // the branch point s₀ + i h mapped to [-1, 1]: outside the rule's Bernstein ellipse
    // (x²/α² + y²/β² ≥ 1) the rule is exact to rounding
    let inv_l = 1.0 / l;
    let (x, y2) = (2.0 * s0 * inv_l - 1.0, 4.0 * h2 * inv_l * inv_l);
    if let Some(rule) = gl_rules().iter().find(|r| x * x * r.inv_axes2.0 + y2 * r.inv_axes2.1 >= 1.0) {
        // |A + sB|² = |A|² + s (2 A·B + s |B|²): no cancellation out here, where |u_n| stays
        // comparable to |A| + |B| L
        let ab2 = 2.0 * a.dot(b);
        let mut j = [0.0; 3];
        for (ui, wi) in rule.u.iter().zip(&rule.w) {
            let s = l * ui;
            let f = (aa + s * (ab2 + s * c)).max(0.0).sqrt() * wi * l;
            j[0] += f;
            j[1] += f * s;
            j[2] += f * s * s;
        }
        return j;
    }
    // Closed form in t = s - s₀, t ∈ [t₀, t₁] = [-s₀, L - s₀]; |A + sB| = √c r(t), r = √(t² + h²)
    let (t0, t1) = (-s0, l - s0);
    let (r0, r1) = ((t0 * t0 + h2).sqrt(), (t1 * t1 + h2).sqrt());
    // ∫ r dt = ½ [t r]  + ½ h² (asinh(t₁/h) - asinh(t₀/h)), the asinh difference as one log of
    // sums of positive terms (asinh(t/h) = ±ln((|t| + r)/h))
    let log_part = if h2 > 0.0 {
        let d = if t0 >= 0.0 {
            ((t1 + r1) / (t0 + r0)).ln()
        } else if t1 <= 0.0 {
            ((r0 - t0) / (r1 - t1)).ln()
        } else {
            ((t1 + r1) * (r0 - t0) / h2).ln()
        };
        h2 * d
    } else {
        0.0
    };
    let k0 = 0.5 * (t1 * r1 - t0 * r0 + log_part);
    let (r0c, r1c) = (r0 * r0 * r0, r1 * r1 * r1);
    let k1 = (r1c - r0c) * (1.0 / 3.0);
    // ∫ t² r dt = t r³/4 - h²/4 ∫ r dt
    let k2 = 0.25 * (t1 * r1c - t0 * r0c - h2 * k0);
    let sc = c.sqrt();
    [sc * k0, sc * (k1 + s0 * k0), sc * (k2 + 2.0 * s0 * k1 + s0 * s0 * k0)]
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
    let (w, v) = (ang(vr), lin(vr));
    let e = cyl.axis;
    let l = cyl.length;
    let u0 = v + w.cross(&cyl.from);
    let ua = u0.dot(&e);
    let a = u0 - ua * e;
    let b = w.cross(&e);
    let cd = match cyl.cd {
        DragCoefficient::Fixed(cd) => cd,
        DragCoefficient::Dnv => {
            // mean of |A + sB|² over the length
            let ms = a.norm_squared() + a.dot(&b) * l + b.norm_squared() * l * l / 3.0;
            drag_coefficient(cyl, ms.max(0.0).sqrt(), nu)
        }
    };
    let k = 0.5 * density * cd * cyl.diameter;
    let j = strip_moments(&a, &b, l);
    let f_normal = -k * (a * j[0] + b * j[1]);
    let first_moment = -k * (a * j[1] + b * j[2]);
    let f_axial =
        -0.5 * density * cyl.cf * std::f64::consts::PI * cyl.diameter * ua.abs() * ua * l * e;
    let f = f_normal + f_axial;
    join(&(cyl.from.cross(&f) + e.cross(&first_moment)), &f)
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

    fn check(a: Vec3, b: Vec3, l: f64) {
        let got = strip_moments(&a, &b, l);
        let want = reference(&a, &b, l);
        for k in 0..3 {
            let err = (got[k] - want[k]).abs() / want[k].abs().max(1e-300);
            assert!(err < 1e-12, "J{k}: {} vs {} (rel {err:e}) for A={a:?} B={b:?} L={l}", got[k], want[k]);
        }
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
        // SPEC §5: τ = ½ ρ Cd D ω|ω| L⁴/4 about the pivot, opposing the motion.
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
        assert!((ang(&f) - n).norm() < 1e-12 * fy);
    }

    #[test]
    fn drag_power_is_never_positive() {
        let mut rng = Lcg(11);
        for _ in 0..500 {
            let from = rng.vec() * 0.3;
            let cyl = Cylinder::new(from, from + rng.vec(), 0.1, DragCoefficient::Fixed(1.2), 1.0, 0.01);
            let vr = join(&rng.vec(), &rng.vec());
            let f = cylinder_drag(&cyl, &vr, 1025.0, 1e-6);
            assert!(vr.dot(&f) <= 1e-15, "drag power {}", vr.dot(&f));
        }
    }
}
