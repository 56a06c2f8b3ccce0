//! Batches of states in SIMD lanes: the recursion (`rnea_t` in [`super::rnea`](mod@super::rnea)) evaluated on
//! [`LANES`](Real::LANES) states at once.
//!
//! Rows are taken `W` at a time and transposed into lane vectors (structure of arrays); the
//! last group of a batch is padded with copies of its last row. The lane width is chosen at
//! run time from what the CPU has: 8 with AVX-512, 4 with AVX2 and FMA, 2 otherwise (SSE2,
//! the baseline of x86-64, or any other target's scalar code). Each width is one function
//! compiled with its target features, into which the whole recursion is inlined.

use rayon::prelude::*;

use super::rnea::{rnea_t, Nothing, RneaWork, Terms};
use crate::error::{Error, Result};
use crate::lanes::{F64x2, F64x4, F64x8, Real};
use crate::model::Model;

/// Rows handed to a worker at a time.
const BLOCK_ROWS: usize = 512;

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
        static BEST: std::sync::OnceLock<Width> = std::sync::OnceLock::new();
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

/// Check a batch's inputs: `(N, n)` each, all finite; returns `N`. Errors name the row as
/// the per-state functions do (`q[k]`).
fn check_batch(model: &Model, inputs: &[(&str, &[f64])], out: &[f64]) -> Result<usize> {
    let n = model.nv();
    let rows = inputs.first().map_or(0, |(_, x)| x.len() / n);
    for (name, x) in inputs {
        if x.len() != rows * n {
            return Err(Error::shape(*name, format!("({rows}, {n})"), format!("{} values", x.len())));
        }
        if !super::all_finite(x) {
            let at = x.iter().position(|v| !v.is_finite()).unwrap_or(0);
            let (k, j) = (at / n, at % n);
            return Err(Error::value(format!("{name}[{k}]"), format!("entry {j} is not finite ({})", x[at])));
        }
    }
    if out.len() != rows * n {
        return Err(Error::shape("out", format!("({rows}, {n})"), format!("{} values", out.len())));
    }
    Ok(rows)
}

/// RNEA on the rows of one block, `T::LANES` at a time.
#[inline(always)]
fn rnea_block<T: Real>(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], terms: Terms, out: &mut [f64]) {
    let n = model.nv();
    let w = T::LANES;
    let rows = out.len() / n;
    let mut work = RneaWork::<T>::new(n);
    let (mut lq, mut lqd, mut lqdd, mut tau) =
        (vec![T::zero(); n], vec![T::zero(); n], vec![T::zero(); n], vec![T::zero(); n]);
    let mut pad = (vec![0.0; w * n], vec![0.0; w * n], vec![0.0; w * n]);
    for r0 in (0..rows).step_by(w) {
        let full = r0 + w <= rows;
        let span = r0 * n..(r0 + w).min(rows) * n;
        let (gq, gqd, gqdd) = if full {
            (&q[span.clone()], &qd[span.clone()], &qdd[span])
        } else {
            // the last group: its rows, then copies of its last row
            for (src, dst) in [(q, &mut pad.0), (qd, &mut pad.1), (qdd, &mut pad.2)] {
                for k in 0..w {
                    let r = (r0 + k).min(rows - 1);
                    dst[k * n..(k + 1) * n].copy_from_slice(&src[r * n..(r + 1) * n]);
                }
            }
            (&pad.0[..], &pad.1[..], &pad.2[..])
        };
        // lane k holds row r0 + k
        for j in 0..n {
            // SAFETY: each group slice holds w rows of n values, and k < w, j < n.
            unsafe {
                lq[j] = T::from_fn(|k| *gq.get_unchecked(k * n + j));
                lqd[j] = T::from_fn(|k| *gqd.get_unchecked(k * n + j));
                lqdd[j] = T::from_fn(|k| *gqdd.get_unchecked(k * n + j));
            }
        }
        rnea_t(model, &lq, &lqd, &lqdd, |_| None, terms, &mut work, &mut tau, &mut Nothing);
        let out = &mut out[r0 * n..(r0 + w).min(rows) * n];
        for (k, row) in out.chunks_exact_mut(n).enumerate() {
            for (o, t) in row.iter_mut().zip(&tau) {
                *o = t.lane(k);
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn rnea_block_w8(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], terms: Terms, out: &mut [f64]) {
    rnea_block::<F64x8>(model, q, qd, qdd, terms, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn rnea_block_w4(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], terms: Terms, out: &mut [f64]) {
    rnea_block::<F64x4>(model, q, qd, qdd, terms, out)
}

/// RNEA of the parts selected by `terms` (no external wrenches) on `N` states: `q`, `qd`,
/// `qdd` and `out` are `(N, n)` row-major, in parallel over rayon, `width` lanes at a time
/// (`None`: the widest this CPU runs; a width it does not run is an error).
pub fn rnea_batch(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    terms: Terms,
    out: &mut [f64],
    width: Option<Width>,
) -> Result<()> {
    let rows = check_batch(model, &[("q", q), ("qd", qd), ("qdd", qdd)], out)?;
    let width = width.unwrap_or_else(Width::best);
    if width.lanes() > Width::widest().lanes() {
        return Err(Error::value("width", format!("this CPU does not run {} lanes", width.lanes())));
    }
    let n = model.nv();
    if rows == 0 {
        return Ok(());
    }
    let run = |b: usize, block: usize, out: &mut [f64]| {
        let span = b * block * n..b * block * n + out.len();
        let (q, qd, qdd) = (&q[span.clone()], &qd[span.clone()], &qdd[span]);
        match width {
            Width::W1 => rnea_block::<f64>(model, q, qd, qdd, terms, out),
            Width::W2 => rnea_block::<F64x2>(model, q, qd, qdd, terms, out),
            // SAFETY: `width` is at most `Width::widest()`, which checked the CPU features.
            #[cfg(target_arch = "x86_64")]
            Width::W4 => unsafe { rnea_block_w4(model, q, qd, qdd, terms, out) },
            #[cfg(target_arch = "x86_64")]
            Width::W8 => unsafe { rnea_block_w8(model, q, qd, qdd, terms, out) },
            #[cfg(not(target_arch = "x86_64"))]
            _ => unreachable!("only x86-64 has wider lanes"),
        }
    };
    let threads = rayon::current_num_threads();
    if threads == 1 || rows <= BLOCK_ROWS {
        // on the calling thread: handing the work to a pool thread that has been idle (and
        // may wake on another core) costs more than it gives
        for (b, out) in out.chunks_mut(n * BLOCK_ROWS).enumerate() {
            run(b, BLOCK_ROWS, out);
        }
    } else {
        let block = BLOCK_ROWS.min(rows.div_ceil(threads).max(1));
        out.par_chunks_mut(n * block).enumerate().for_each(|(b, out)| run(b, block, out));
    }
    Ok(())
}
