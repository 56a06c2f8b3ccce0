//! Hydrodynamic kernels: pure functions of local, body-frame quantities.
//!
//! Each kernel takes a link's wet geometry (its [`Cylinder`]s) and the body's spatial
//! velocity *relative to the fluid*, and returns a 6×6 matrix or a spatial force in body
//! coordinates about the body origin. The algorithms (`crate::algo`) apply them; nothing here
//! knows about joints or the tree.
//!
//! See `docs/hydrodynamics.md` for the equations, the frames and the assumptions.

pub mod coefficients;
pub mod drag;
pub mod lumped;

use crate::spatial::{skew, Mat3, Mat6, Vec3};

pub use coefficients::{dnv_cd_infinite, dnv_length_factor};
pub use drag::{cylinder_drag, cylinder_drag_t, strip_moments, DragPack};
pub use lumped::{lumped_damping_t, CrossTerm, Lumped, LumpedDamping};

/// A fluid at rest or in a uniform steady current.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fluid {
    /// Density ρ, kg/m³.
    pub density: f64,
    /// Kinematic viscosity ν, m²/s (used only where `Cd` follows the Reynolds number).
    pub kinematic_viscosity: f64,
    /// Current, m/s, base frame; uniform and steady.
    pub current: Vec3,
}

impl Fluid {
    /// Sea water at 15 °C, salinity 35 g/kg: ρ = 1025 kg/m³, the nominal value of offshore
    /// practice (DNV-RP-C205; the UNESCO EOS-80 equation of state gives 1025.97 there), and
    /// ν = 1.19e-6 m²/s (ITTC 7.5-02-01-03, *Fresh Water and Seawater Properties*).
    pub fn seawater() -> Fluid {
        Fluid { density: 1025.0, kinematic_viscosity: 1.19e-6, current: Vec3::zeros() }
    }
    /// Fresh water at 20 °C: ρ = 998.2 kg/m³, ν = 1.004e-6 m²/s (ITTC 7.5-02-01-03; the same
    /// values follow from the UNESCO pure-water density and the IAPWS viscosity).
    pub fn freshwater() -> Fluid {
        Fluid { density: 998.2, kinematic_viscosity: 1.004e-6, current: Vec3::zeros() }
    }
}

/// How a cylinder's drag coefficient is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DragCoefficient {
    /// A fixed `Cd` (default 1.2: a smooth circular cylinder, subcritical).
    Fixed(f64),
    /// `Cd = κ(L/D, Re) · Cd∞(Re)` from DNV-RP-C205's tables, with `Re` taken at the
    /// cylinder's root-mean-square normal relative speed.
    Dnv,
}

/// A circular cylinder fixed in a link: the wet geometry of strip theory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// First end point, link frame, m.
    pub from: Vec3,
    /// Second end point, link frame, m.
    pub to: Vec3,
    /// Diameter D, m.
    pub diameter: f64,
    /// Transverse drag coefficient.
    pub cd: DragCoefficient,
    /// Transverse added-mass coefficient `Ca` (1 for a circle in potential flow).
    pub ca: f64,
    /// Axial skin-friction coefficient `Cf` on the wetted surface `π D L` (0 to neglect it).
    pub cf: f64,
    /// Unit axis `(to - from) / L`.
    pub axis: Vec3,
    /// Length L, m.
    pub length: f64,
}

impl Cylinder {
    /// Default transverse drag coefficient.
    pub const DEFAULT_CD: f64 = 1.2;
    /// Default transverse added-mass coefficient.
    pub const DEFAULT_CA: f64 = 1.0;

    /// A cylinder from `from` to `to`; the caller guarantees `to != from` and `diameter > 0`.
    pub fn new(from: Vec3, to: Vec3, diameter: f64, cd: DragCoefficient, ca: f64, cf: f64) -> Self {
        let d = to - from;
        let length = d.norm();
        Cylinder { from, to, diameter, cd, ca, cf, axis: d / length, length }
    }

    /// Displaced volume `π D² L / 4`, m³.
    pub fn volume(&self) -> f64 {
        std::f64::consts::PI * self.diameter * self.diameter * self.length / 4.0
    }

    /// Centre of the cylinder (its centre of buoyancy), link frame.
    pub fn centre(&self) -> Vec3 {
        0.5 * (self.from + self.to)
    }
}

/// Added-mass matrix of one cylinder about the body origin, body coordinates.
///
/// Strip theory: a strip `ds` at `x(s) = x₀ + s e` moving at `u = v + ω × x` entrains
/// `m_a ds`, `m_a = ρ Ca π D²/4`, in the plane normal to `e` only (`P = 1 - e eᵀ`), so the
/// fluid's kinetic energy is `½ ∫ m_a uᵀ P u ds = ½ νᵀ M_A ν` with `u = [-[x]×, 1] ν` and
///
/// `M_A = m_a ∫₀ᴸ [[x]×ᵀ P [x]×, [x]× P; -P [x]×, P] ds`,
///
/// integrated exactly (the integrand is quadratic in `s`). Symmetric positive semi-definite.
pub fn cylinder_added_mass(cyl: &Cylinder, density: f64) -> Mat6 {
    let ma = density * cyl.ca * std::f64::consts::PI * cyl.diameter * cyl.diameter / 4.0;
    let l = cyl.length;
    let e = cyl.axis;
    let p = Mat3::identity() - e * e.transpose();
    let x0 = skew(&cyl.from);
    let xe = skew(&e);
    // ∫ Xᵀ P X ds with X = X₀ + s Xₑ
    let cross = x0.transpose() * p * xe;
    let top_left = l * x0.transpose() * p * x0
        + (l * l / 2.0) * (cross + cross.transpose())
        + (l * l * l / 3.0) * xe.transpose() * p * xe;
    // ∫ X P ds
    let top_right = l * x0 * p + (l * l / 2.0) * xe * p;
    let mut m = Mat6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&top_left);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&top_right);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&top_right.transpose());
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&(l * p));
    ma * m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn added_inertia_of_a_cylinder_turning_about_its_end() {
        // the seed paper (docs/seed-paper.md): added inertia (π/4) ρ Ca D² L³/3 about an axis through one end.
        let (rho, d, l, ca) = (1025.0, 0.09, 0.24, 1.0);
        let c = Cylinder::new(Vec3::zeros(), Vec3::new(l, 0.0, 0.0), d, DragCoefficient::Fixed(1.2), ca, 0.0);
        let m = cylinder_added_mass(&c, rho);
        let expected = std::f64::consts::PI / 4.0 * rho * ca * d * d * l.powi(3) / 3.0;
        assert!((m[(2, 2)] - expected).abs() < 1e-15 * expected.max(1.0));
        assert!((m[(1, 1)] - expected).abs() < 1e-15 * expected.max(1.0));
        assert!(m[(0, 0)].abs() < 1e-18, "no added inertia about the cylinder's own axis");
        // transverse added mass ρ Ca π D²/4 L, none along the axis
        let ma = rho * ca * std::f64::consts::PI * d * d / 4.0 * l;
        assert!((m[(4, 4)] - ma).abs() < 1e-12 && (m[(5, 5)] - ma).abs() < 1e-12);
        assert!(m[(3, 3)].abs() < 1e-15);
    }

    #[test]
    fn added_mass_energy_matches_strip_sum() {
        let c = Cylinder::new(
            Vec3::new(0.1, -0.05, 0.02),
            Vec3::new(-0.1, 0.2, 0.3),
            0.07,
            DragCoefficient::Fixed(1.2),
            0.9,
            0.0,
        );
        let m = cylinder_added_mass(&c, 1000.0);
        assert!((m - m.transpose()).norm() < 1e-14);
        let nu = crate::spatial::Vec6::new(0.3, -1.1, 0.4, 0.2, 0.5, -0.7);
        let exact = 0.5 * nu.dot(&(m * nu));
        // midpoint rule converges as h²; Richardson-extrapolate two resolutions
        let strip_energy = |n: usize| {
            let ma = 1000.0 * 0.9 * std::f64::consts::PI * 0.07 * 0.07 / 4.0;
            let ds = c.length / n as f64;
            let p = Mat3::identity() - c.axis * c.axis.transpose();
            (0..n)
                .map(|k| {
                    let x = c.from + ((k as f64 + 0.5) * ds) * c.axis;
                    let u = Vec3::new(nu[3], nu[4], nu[5]) + Vec3::new(nu[0], nu[1], nu[2]).cross(&x);
                    0.5 * ma * u.dot(&(p * u)) * ds
                })
                .sum::<f64>()
        };
        let extrapolated = (4.0 * strip_energy(2000) - strip_energy(1000)) / 3.0;
        assert!((exact - extrapolated).abs() < 1e-12 * exact.abs());
    }
}
