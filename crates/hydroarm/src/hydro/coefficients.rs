//! Drag coefficients of a circular cylinder from DNV-RP-C205's tables
//! (`shared/data/cylinder-coefficients.md`, digitised from the 2025 edition as transcribed in
//! the MSS toolbox's `HYDRO/cylinderDrag.m`).

/// `(Re, Cd)` of a long smooth circular cylinder in steady cross-flow.
const CD_INFINITE: [(f64, f64); 23] = [
    (1.02e4, 1.208),
    (2.44e4, 1.208),
    (6.09e4, 1.211),
    (1.49e5, 1.211),
    (2.15e5, 1.212),
    (2.72e5, 1.169),
    (2.97e5, 1.112),
    (3.25e5, 1.009),
    (3.62e5, 0.894),
    (4.10e5, 0.709),
    (4.75e5, 0.532),
    (5.25e5, 0.408),
    (5.79e5, 0.327),
    (6.38e5, 0.284),
    (7.44e5, 0.297),
    (8.53e5, 0.323),
    (1.07e6, 0.389),
    (1.39e6, 0.470),
    (1.83e6, 0.539),
    (2.26e6, 0.584),
    (2.90e6, 0.629),
    (3.66e6, 0.648),
    (4.94e6, 0.678),
];

/// `L/D` of the finite-length reduction table.
const KAPPA_LD: [f64; 7] = [2.0, 5.0, 10.0, 20.0, 40.0, 50.0, 100.0];
/// Reduction factor κ for subcritical flow (Re < 2e5).
const KAPPA_SUB: [f64; 7] = [0.58, 0.62, 0.68, 0.74, 0.82, 0.87, 0.98];
/// Reduction factor κ for supercritical flow.
const KAPPA_SUPER: [f64; 7] = [0.80, 0.80, 0.82, 0.90, 0.98, 0.99, 1.00];

/// Linear interpolation in `log10(x)`, held constant outside the table.
fn interp_log(x: f64, xs: &[f64], ys: &[f64]) -> f64 {
    if x <= xs[0] {
        return ys[0];
    }
    let last = xs.len() - 1;
    if x >= xs[last] {
        return ys[last];
    }
    let k = xs.partition_point(|&v| v <= x) - 1;
    let (l0, l1) = (xs[k].log10(), xs[k + 1].log10());
    let w = (x.log10() - l0) / (l1 - l0);
    ys[k] + w * (ys[k + 1] - ys[k])
}

/// `Cd∞(Re)` of a long smooth cylinder, interpolated in `log Re`. Below the table
/// (`Re < 1.02e4`) the subcritical plateau 1.208 is held; above it, the last value.
pub fn dnv_cd_infinite(re: f64) -> f64 {
    let re_tab: Vec<f64> = CD_INFINITE.iter().map(|p| p.0).collect();
    let cd_tab: Vec<f64> = CD_INFINITE.iter().map(|p| p.1).collect();
    interp_log(re, &re_tab, &cd_tab)
}

/// Finite-length reduction factor κ(L/D, Re), interpolated in `log(L/D)`; the subcritical row
/// applies below `Re = 2e5`, the supercritical row above `5e5`, blended linearly in `log Re`
/// across the drag crisis between them.
pub fn dnv_length_factor(l_over_d: f64, re: f64) -> f64 {
    let sub = interp_log(l_over_d, &KAPPA_LD, &KAPPA_SUB);
    let sup = interp_log(l_over_d, &KAPPA_LD, &KAPPA_SUPER);
    let w = interp_log(re, &[2e5, 5e5], &[0.0, 1.0]);
    sub + w * (sup - sub)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_values_are_reproduced() {
        assert_eq!(dnv_cd_infinite(1.0e3), 1.208);
        assert!((dnv_cd_infinite(6.38e5) - 0.284).abs() < 1e-12);
        assert!((dnv_cd_infinite(1e7) - 0.678).abs() < 1e-12);
        let mid = dnv_cd_infinite((3.25e5f64 * 3.62e5).sqrt());
        assert!((mid - 0.5 * (1.009 + 0.894)).abs() < 1e-12);
        assert!((dnv_length_factor(10.0, 1e4) - 0.68).abs() < 1e-12);
        assert!((dnv_length_factor(10.0, 1e6) - 0.82).abs() < 1e-12);
        assert!((dnv_length_factor(1.0, 1e4) - 0.58).abs() < 1e-12);
    }
}
