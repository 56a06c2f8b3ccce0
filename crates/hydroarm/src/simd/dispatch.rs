//! The one CPU-feature dispatch: which lane widths this CPU runs, and which one the batch
//! kernels use.
//!
//! Every kernel compiled with target features (`avx2,fma`, `avx512f`) is called only after
//! one of these checks.

use std::sync::OnceLock;

/// A lane width the batch kernels can run at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Width {
    /// One state at a time (`f64`).
    W1,
    /// Two lanes (SSE2).
    W2,
    /// Four lanes (AVX2 + FMA).
    W4,
    /// Eight lanes (AVX-512F).
    W8,
}

impl Width {
    /// The width the environment variable `HYDROARM_LANES` (1, 2, 4 or 8) names, if this
    /// CPU runs it (to compare widths on one machine).
    pub fn asked() -> Option<Width> {
        let widest = Width::widest();
        let asked = std::env::var("HYDROARM_LANES").ok().and_then(|v| match v.trim() {
            "1" => Some(Width::W1),
            "2" => Some(Width::W2),
            "4" => Some(Width::W4),
            "8" => Some(Width::W8),
            _ => None,
        });
        asked.filter(|w| w.lanes() <= widest.lanes())
    }

    /// The width batches use, chosen once: the one `HYDROARM_LANES` names, else the fastest
    /// that `measure` finds among those this CPU runs (the widest is not always the fastest:
    /// a CPU may lower its clock for 512-bit instructions, or split them in two). `measure`
    /// returns the time of a fixed amount of work at a width.
    pub fn best_by(measure: impl Fn(Width) -> f64) -> Width {
        static BEST: OnceLock<Width> = OnceLock::new();
        *BEST.get_or_init(|| Width::asked().unwrap_or_else(|| Width::fastest(&Width::supported(), measure)))
    }

    /// The fastest of `widths` (more than one lane) by `measure`, best of three each: a
    /// narrower width must be more than 10% faster to be chosen over a wider one.
    pub fn fastest(widths: &[Width], measure: impl Fn(Width) -> f64) -> Width {
        let mut best = (Width::widest(), f64::INFINITY);
        for &w in widths.iter().rev().filter(|w| w.lanes() > 1) {
            let t = (0..3).map(|_| measure(w)).fold(f64::INFINITY, f64::min);
            if best.1.is_infinite() || t < 0.9 * best.1 {
                best = (w, t);
            }
        }
        best.0
    }

    /// The widest this CPU runs.
    pub fn widest() -> Width {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                return Width::W8;
            }
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                return Width::W4;
            }
        }
        Width::W2
    }

    /// Every width this CPU runs, narrowest first.
    pub fn supported() -> Vec<Width> {
        let best = Width::widest();
        [Width::W1, Width::W2, Width::W4, Width::W8].into_iter().filter(|w| w.lanes() <= best.lanes()).collect()
    }

    /// Number of lanes.
    pub fn lanes(self) -> usize {
        match self {
            Width::W1 => 1,
            Width::W2 => 2,
            Width::W4 => 4,
            Width::W8 => 8,
        }
    }
}


/// Whether this CPU runs 4-lane AVX2 code with FMA (the one-state drag pack needs it).
pub fn has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static RUNS: OnceLock<bool> = OnceLock::new();
        *RUNS.get_or_init(|| std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

#[cfg(test)]
mod tests {
    use super::Width;

    #[test]
    fn the_fastest_width_wins_and_ties_go_to_the_wider() {
        let all = [Width::W1, Width::W2, Width::W4, Width::W8];
        // 512-bit instructions at a lowered clock: four lanes run faster than eight
        let slow8 = |w: Width| match w {
            Width::W8 => 1.0,
            Width::W4 => 0.7,
            _ => 2.0,
        };
        assert_eq!(Width::fastest(&all, slow8), Width::W4);
        // within 10%: the wider
        assert_eq!(Width::fastest(&all, |w| if w == Width::W4 { 0.95 } else { 1.0 }), Width::W8);
        assert_eq!(Width::fastest(&all[..2], |_| 1.0), Width::W2);
    }
}
