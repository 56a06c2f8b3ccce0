//! The one CPU-feature dispatch: which lane widths this CPU runs, and which one the batch
//! kernels use.
//!
//! Every kernel compiled with target features (`avx2,fma`, `avx512f`) is called only after
//! one of these checks. Inside those kernels LLVM fuses a product and a sum into one FMA
//! (`-fp-contract=fast`, `.cargo/config.toml`); code compiled for the baseline target,
//! which may run without FMA, keeps its two roundings. So results on a CPU with FMA and on
//! one without agree to rounding, not to the bit.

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
    /// Eight lanes in two AVX2 vectors each (AVX2 + FMA): where a CPU has no AVX-512, two
    /// independent chains of 4-lane instructions per operation. The recursions are bound by
    /// latency more than by throughput, so the second chain fills the idle issue slots: on
    /// the lane simulations of `lin2010`, 12% faster than [`Width::W4`] (Xeon family 6
    /// model 167, AVX-512 unused).
    W8Avx2,
    /// Eight lanes (AVX-512F).
    W8,
}

impl Width {
    /// The width the environment variable `HYDROARM_LANES` names, if this CPU runs it (to
    /// compare widths on one machine): `1`, `2`, `4`, `8` (AVX-512 where the CPU has it, else
    /// two AVX2 vectors) or `8avx2` ([`Width::W8Avx2`] on any AVX2 CPU).
    pub fn asked() -> Option<Width> {
        let asked = std::env::var("HYDROARM_LANES").ok().and_then(|v| match v.trim() {
            "1" => Some(Width::W1),
            "2" => Some(Width::W2),
            "4" => Some(Width::W4),
            "8" if Width::W8.runs() => Some(Width::W8),
            "8" | "8avx2" => Some(Width::W8Avx2),
            _ => None,
        });
        asked.filter(|w| w.runs())
    }

    /// The width batches use, chosen once: the one `HYDROARM_LANES` names, else the fastest
    /// that `measure` finds among those this CPU runs (the widest is not always the fastest:
    /// a CPU may lower its clock for 512-bit instructions, or split them in two). `measure`
    /// returns the time of a fixed amount of work at a width.
    pub fn best_by(measure: impl Fn(Width) -> f64) -> Width {
        static BEST: OnceLock<Width> = OnceLock::new();
        *BEST.get_or_init(|| Width::asked().unwrap_or_else(|| Width::fastest(&Width::supported(), measure)))
    }

    /// The fastest of `widths` (more than one lane; listed narrowest first, as
    /// [`Width::supported`] lists them) by `measure`, best of three each: a width listed
    /// earlier must be more than 10% faster to be chosen over one listed later.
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

    /// The widest this CPU runs (of the widest instructions).
    pub fn widest() -> Width {
        *Width::supported().last().expect("one lane runs anywhere")
    }

    /// Whether this CPU runs the width's instructions.
    pub fn runs(self) -> bool {
        match self {
            Width::W1 | Width::W2 => true,
            Width::W4 | Width::W8Avx2 => has_avx2_fma(),
            Width::W8 => has_avx512(),
        }
    }

    /// Every width this CPU runs, narrowest first (by lanes, then by instructions).
    pub fn supported() -> Vec<Width> {
        [Width::W1, Width::W2, Width::W4, Width::W8Avx2, Width::W8].into_iter().filter(|w| w.runs()).collect()
    }

    /// In words: the lanes and the instructions.
    pub fn describe(self) -> &'static str {
        match self {
            Width::W1 => "1 lane (one state at a time)",
            Width::W2 => "2 lanes (SSE2)",
            Width::W4 => "4 lanes (AVX2)",
            Width::W8Avx2 => "8 lanes (two AVX2 vectors each)",
            Width::W8 => "8 lanes (AVX-512)",
        }
    }

    /// Number of lanes.
    pub fn lanes(self) -> usize {
        match self {
            Width::W1 => 1,
            Width::W2 => 2,
            Width::W4 => 4,
            Width::W8Avx2 | Width::W8 => 8,
        }
    }
}


/// The instructions the one-state recursions (the ABA, RNEA, CRBA and torque breakdown of one
/// state; the simulations' plant) are compiled for, chosen once per process.
///
/// [`Avx512`](OneState::Avx512) is the same scalar and 256-bit arithmetic as
/// [`Avx2`](OneState::Avx2), encoded with AVX-512F and VL: 32 vector registers instead of 16,
/// so that the recursion's state stays in registers instead of spilling to the stack (the
/// one-state Alpha 5 ABA spilled about 400 vector registers a call). On AMD Zen 4 it takes
/// the `bluerov2_alpha5` FD 7–10% and its RNEA 16% faster, the seed arm's FD 4% and RNEA
/// 13% (`docs/benchmarks.md`, session 18). The lane kernels stay at AVX2: with AVX-512 on,
/// LLVM merges pairs of their 4-lane operations into 512-bit ones, and the vehicle run's
/// breakdown took 20% longer.
/// The tiers agree to rounding, not to the bit: LLVM contracts products and sums into FMAs
/// where it finds them, and with the other encoding it finds other ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OneState {
    /// The baseline x86-64 (or other) target: no FMA.
    Base,
    /// AVX2 and FMA.
    Avx2,
    /// AVX2 and FMA, with AVX-512F and VL.
    Avx512,
}

impl OneState {
    /// The tier in use: the one `HYDROARM_ONE_STATE` names (`base`, `avx2` or `avx512`, to
    /// compare them on one machine) if this CPU runs it, else the best it runs.
    pub fn chosen() -> OneState {
        static CHOSEN: OnceLock<OneState> = OnceLock::new();
        *CHOSEN.get_or_init(|| {
            let asked = std::env::var("HYDROARM_ONE_STATE").ok().and_then(|v| match v.trim() {
                "base" => Some(OneState::Base),
                "avx2" => Some(OneState::Avx2),
                "avx512" => Some(OneState::Avx512),
                _ => None,
            });
            asked.filter(|t| t.runs()).unwrap_or_else(OneState::best)
        })
    }

    /// The best tier this CPU runs.
    pub fn best() -> OneState {
        [OneState::Avx512, OneState::Avx2].into_iter().find(|t| t.runs()).unwrap_or(OneState::Base)
    }

    /// Whether this CPU runs the tier.
    pub fn runs(self) -> bool {
        match self {
            OneState::Base => true,
            OneState::Avx2 => has_avx2_fma(),
            OneState::Avx512 => has_avx512vl(),
        }
    }
}

/// Whether this CPU runs AVX-512F and VL code with AVX2 and FMA ([`OneState::Avx512`]).
pub fn has_avx512vl() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static RUNS: OnceLock<bool> = OnceLock::new();
        *RUNS.get_or_init(|| has_avx512() && std::is_x86_feature_detected!("avx512vl"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// A one-state kernel at each tier, from one body: `$one` runs it at [`OneState::chosen`],
/// `$plain` is the body for the baseline target, `$avx2` and `$avx512` its compiled copies
/// (`unsafe`: call each only where [`OneState::runs`]; the tests call them side by side).
macro_rules! one_state_tiers {
    ($(#[$doc:meta])* fn $one:ident = $plain:ident | $avx2:ident | $avx512:ident ($($arg:ident: $ty:ty),* $(,)?) $body:block) => {
        $(#[$doc])*
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        pub(crate) fn $one($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            match $crate::simd::dispatch::OneState::chosen() {
                // SAFETY: the CPU runs the tier (`OneState::chosen` asked).
                $crate::simd::dispatch::OneState::Avx512 => return unsafe { $avx512($($arg),*) },
                $crate::simd::dispatch::OneState::Avx2 => return unsafe { $avx2($($arg),*) },
                $crate::simd::dispatch::OneState::Base => {}
            }
            $plain($($arg),*)
        }

        /// The body of the kernel of that name, for any target.
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        pub(crate) fn $plain($($arg: $ty),*) $body

        /// The same compiled with AVX2 and FMA ([`OneState::Avx2`](crate::simd::dispatch::OneState)).
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        #[allow(clippy::too_many_arguments)]
        pub(crate) unsafe fn $avx2($($arg: $ty),*) {
            $plain($($arg),*)
        }

        /// The same compiled with AVX-512F and VL as well ([`OneState::Avx512`](crate::simd::dispatch::OneState)).
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma,avx512f,avx512vl")]
        #[allow(clippy::too_many_arguments)]
        pub(crate) unsafe fn $avx512($($arg: $ty),*) {
            $plain($($arg),*)
        }
    };
}
pub(crate) use one_state_tiers;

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

/// Whether this CPU runs AVX-512F code with AVX2 and FMA (the 8-lane kernels' features).
pub fn has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static RUNS: OnceLock<bool> = OnceLock::new();
        *RUNS.get_or_init(|| std::is_x86_feature_detected!("avx512f") && has_avx2_fma())
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

#[cfg(test)]
mod tests {
    use super::Width;

    #[test]
    fn the_fastest_width_wins_and_ties_go_to_the_wider() {
        let all = [Width::W1, Width::W2, Width::W4, Width::W8Avx2, Width::W8];
        // 512-bit instructions at a lowered clock: four lanes run faster than eight
        let slow8 = |w: Width| match w {
            Width::W8 => 1.0,
            Width::W4 => 0.7,
            _ => 2.0,
        };
        assert_eq!(Width::fastest(&all, slow8), Width::W4);
        // no AVX-512: two AVX2 vectors per lane vector beat one
        let avx2 = [Width::W1, Width::W2, Width::W4, Width::W8Avx2];
        assert_eq!(Width::fastest(&avx2, |w| if w == Width::W8Avx2 { 0.88 } else { 1.0 }), Width::W8Avx2);
        assert_eq!(Width::fastest(&avx2, |w| if w == Width::W8Avx2 { 1.2 } else { 1.0 }), Width::W4);
        // within 10%: the wider
        assert_eq!(Width::fastest(&all, |w| if w == Width::W4 { 0.95 } else { 1.0 }), Width::W8);
        assert_eq!(Width::fastest(&all[..2], |_| 1.0), Width::W2);
    }
}
