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
    /// The width batches use: the widest this CPU runs (8 lanes with AVX-512, 4 with AVX2 and
    /// FMA, else 2), or the one the environment variable `HYDROARM_LANES` (1, 2, 4 or 8)
    /// names, if this CPU runs it (to compare widths on one machine).
    pub fn best() -> Width {
        static BEST: OnceLock<Width> = OnceLock::new();
        *BEST.get_or_init(|| {
            let widest = Width::widest();
            let asked = std::env::var("HYDROARM_LANES").ok().and_then(|v| match v.trim() {
                "1" => Some(Width::W1),
                "2" => Some(Width::W2),
                "4" => Some(Width::W4),
                "8" => Some(Width::W8),
                _ => None,
            });
            asked.filter(|w| w.lanes() <= widest.lanes()).unwrap_or(widest)
        })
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
