//! Many states at once: in SIMD lanes (RNEA's parts, a state per lane) and in parallel over
//! rayon, one [`Data`] per worker.
//!
//! Arrays are row-major `(N, n)` slices; `out` is `(N, m)`. Sizes are checked here, once.
//! For the lane kernels, rows are taken `W` at a time and transposed into lane vectors
//! (structure of arrays); the last group of a batch is padded with copies of its last row.
//! The lane width is [`best_width`] unless the caller names one; each width is one function
//! compiled with its target features, into which the whole recursion is inlined.

use rayon::prelude::*;

use super::forces::Terms;
use super::rnea::rnea_tree;
use super::Data;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::simd::dispatch::Width;
use crate::simd::{F64x2, F64x4, F64x8, Real};

/// The process that first used rayon's thread pool here.
static POOL_PID: std::sync::OnceLock<u32> = std::sync::OnceLock::new();

/// Whether rayon's pool may be used: not in a child forked after the pool started (it has
/// the pool's memory but none of its threads, and a job handed to them would wait forever —
/// `multiprocessing`'s default start method on Linux, a web server's workers).
pub(crate) fn pool_usable() -> bool {
    *POOL_PID.get_or_init(std::process::id) == std::process::id()
}

/// Rows handed to a worker at a time.
const BLOCK_ROWS: usize = 512;

/// Run `run(block_index, block_rows, out_block)` over `out` (`rows` rows of `m` values) in
/// blocks of [`BLOCK_ROWS`]: on the calling thread when there is one thread or one block
/// (handing the work to a pool thread that has been idle, and may wake on another core,
/// costs more than it gives), else in parallel.
/// Each worker gets one workspace from `init`.
fn blocks<W, I, F>(rows: usize, m: usize, out: &mut [f64], init: I, run: F) -> Result<()>
where
    I: Fn() -> W + Sync + Send,
    W: Send,
    F: Fn(&mut W, usize, usize, &mut [f64]) -> Result<()> + Sync,
{
    // (after a fork the pool's threads are gone: the child works on its own thread)
    let threads = if pool_usable() { rayon::current_num_threads() } else { 1 };
    if threads == 1 || rows <= BLOCK_ROWS {
        let mut w = init();
        return out.chunks_mut(m * BLOCK_ROWS).enumerate().try_for_each(|(b, o)| run(&mut w, b, BLOCK_ROWS, o));
    }
    let block = BLOCK_ROWS.min(rows.div_ceil(threads).max(1));
    out.par_chunks_mut(m * block).enumerate().try_for_each_init(init, |w, (b, o)| run(w, b, block, o))
}

/// Apply `f(data, row_k_of_each_input, out_row)` to every row, in parallel.
///
/// `inputs` are `(N, n_in)` arrays with the same `N`; `out` is `(N, m)`. Values are checked
/// per row by the algorithm's own public function, and its errors name the row (`q[k]`).
pub fn for_each_row<F>(model: &Model, inputs: &[(&str, &[f64], usize)], out: &mut [f64], m: usize, f: F) -> Result<()>
where
    F: Fn(&mut Data, &[&[f64]], &mut [f64]) -> Result<()> + Sync,
{
    let rows = check_rows(inputs, out, m)?;
    if m == 0 {
        return Ok(());
    }
    // each block through one workspace
    let init = || (Data::new(model), Vec::with_capacity(inputs.len()));
    blocks(rows, m, out, init, |(data, rows_k), b, block, out_block| {
        for (r, out_k) in out_block.chunks_mut(m).enumerate() {
            let k = b * block + r;
            rows_k.clear();
            rows_k.extend(inputs.iter().map(|(_, x, w)| &x[k * w..(k + 1) * w]));
            f(data, rows_k, out_k).map_err(|e| at_row(e, k))?;
        }
        Ok(())
    })
}

/// Check the shapes of `(N, n_in)` inputs and an `(N, m)` output (`N` from the first input);
/// returns `N`.
fn check_rows(inputs: &[(&str, &[f64], usize)], out: &[f64], m: usize) -> Result<usize> {
    let rows = match inputs.first() {
        Some((_, x, w)) if *w > 0 => x.len() / w,
        _ => out.len() / m.max(1),
    };
    for (name, x, w) in inputs {
        if x.len() != rows * w {
            return Err(Error::shape(*name, format!("({rows}, {w})"), format!("{} values", x.len())));
        }
    }
    if out.len() != rows * m {
        return Err(Error::shape("out", format!("({rows}, {m})"), format!("{} values", out.len())));
    }
    Ok(rows)
}

/// A row's error, its argument named with the row (`q[k]`).
fn at_row(e: Error, k: usize) -> Error {
    match e {
        Error::Value { arg, message } => Error::Value { arg: format!("{arg}[{k}]"), message },
        other => other,
    }
}

/// Check a batch's inputs: `(N, n)` each, all finite; returns `N`. Errors name the row as
/// the per-state functions do (`q[k]`).
fn check_batch(model: &Model, inputs: &[(&str, &[f64])], out: &[f64]) -> Result<usize> {
    let n = model.dof();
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

/// RNEA on the rows of one block, `T::LANES` at a time, on a chain (`CHAIN`) or any tree.
/// (One shape per compiled kernel: both in one function would double its code and spill.)
#[inline(always)]
fn rnea_block<T: Real, const CHAIN: bool>(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], terms: Terms, out: &mut [f64]) {
    let n = model.dof();
    let w = T::LANES;
    let rows = out.len() / n;
    let mut data = Data::<T>::for_rnea(model);
    let (mut lq, mut lqd, mut lqdd) = (vec![T::zero(); n], vec![T::zero(); n], vec![T::zero(); n]);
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
        rnea_tree::<T, true, CHAIN, Model>(model, &mut data, &lq, &lqd, &lqdd, |_| None, terms);
        let out = &mut out[r0 * n..(r0 + w).min(rows) * n];
        for (k, row) in out.chunks_exact_mut(n).enumerate() {
            for (o, t) in row.iter_mut().zip(&data.tau) {
                *o = t.lane(k);
            }
        }
    }
}

/// One state at a time: a function of its own, like each wider kernel (inlined side by side
/// with the two-lane kernels into one caller, both ran slower).
#[inline(never)]
fn rnea_block_w1<const CHAIN: bool>(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], terms: Terms, out: &mut [f64]) {
    rnea_block::<f64, CHAIN>(model, q, qd, qdd, terms, out)
}

/// Two lanes (SSE2).
#[inline(never)]
fn rnea_block_w2<const CHAIN: bool>(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], terms: Terms, out: &mut [f64]) {
    rnea_block::<F64x2, CHAIN>(model, q, qd, qdd, terms, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn rnea_block_w8<const CHAIN: bool>(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], terms: Terms, out: &mut [f64]) {
    rnea_block::<F64x8, CHAIN>(model, q, qd, qdd, terms, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn rnea_block_w8_avx2<const CHAIN: bool>(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], terms: Terms, out: &mut [f64]) {
    rnea_block::<F64x8, CHAIN>(model, q, qd, qdd, terms, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn rnea_block_w4<const CHAIN: bool>(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], terms: Terms, out: &mut [f64]) {
    rnea_block::<F64x4, CHAIN>(model, q, qd, qdd, terms, out)
}

/// The lane width batches use when none is named: `HYDROARM_LANES`, else the fastest on this
/// CPU, measured once (about a millisecond) on a wet three-joint arm ([`Width::best_by`]).
/// `hydroarm info` says which it chose.
pub fn best_width() -> Width {
    Width::best_by(|w| {
        static PROBE: std::sync::OnceLock<Model> = std::sync::OnceLock::new();
        let model = PROBE.get_or_init(probe_arm);
        // one block (on the calling thread), four times
        let rows = BLOCK_ROWS;
        let x: Vec<f64> = (0..rows * 3).map(|k| (k as f64 * 0.37).sin()).collect();
        let mut out = vec![0.0; rows * 3];
        let t = std::time::Instant::now();
        for _ in 0..4 {
            rnea_batch(model, &x, &x, &x, Terms::ALL, &mut out, Some(w)).expect("the probe is valid");
        }
        std::hint::black_box(&out);
        t.elapsed().as_secs_f64()
    })
}

/// The arm [`best_width`] times: three revolute D-H joints with a wet cylinder each.
fn probe_arm() -> Model {
    use crate::hydro::{Cylinder, DragCoefficient, Fluid};
    use crate::joint::{Joint, JointKind};
    use crate::model::Link;
    use crate::spatial::{Mat3, Pose, Vec3};
    let (joints, links): (Vec<_>, Vec<_>) = (0..3)
        .map(|i| {
            let j = Joint::mdh(&format!("j{i}"), JointKind::Revolute, 0.2 * i as f64, [0.0, std::f64::consts::FRAC_PI_2, 0.0][i], 0.0, 0.0);
            let c = Cylinder::new(Vec3::zeros(), Vec3::new(0.25, 0.0, 0.0), 0.06, DragCoefficient::Fixed(1.2), 1.0, 0.0);
            let l = Link::dry(&format!("l{i}"), 1.0, Vec3::new(0.12, 0.0, 0.0), Mat3::from_diagonal(&Vec3::new(0.001, 0.006, 0.006)))
                .with_cylinders(vec![c]);
            (j, l)
        })
        .unzip();
    Model::new("probe", joints, links, Pose::identity(), None, Vec3::new(0.0, 0.0, -9.81), Some(Fluid::seawater()))
        .expect("the probe arm is valid")
}

/// RNEA of the parts selected by `terms` (no external wrenches) on `N` states: `q`, `qd`,
/// `qdd` and `out` are `(N, n)` row-major, in parallel over rayon, `width` lanes at a time
/// (`None`: [`best_width`]; a width this CPU does not run is an error).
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
    let width = width.unwrap_or_else(best_width);
    if !width.runs() {
        return Err(Error::value("width", format!("this CPU does not run {width:?} ({} lanes)", width.lanes())));
    }
    let n = model.dof();
    if rows == 0 {
        return Ok(());
    }
    blocks(rows, n, out, || (), |_, b, block, out| {
        let span = b * block * n..b * block * n + out.len();
        let (q, qd, qdd) = (&q[span.clone()], &qd[span.clone()], &qdd[span]);
        match (width, model.chain) {
            (Width::W1, true) => rnea_block_w1::<true>(model, q, qd, qdd, terms, out),
            (Width::W1, false) => rnea_block_w1::<false>(model, q, qd, qdd, terms, out),
            (Width::W2, true) => rnea_block_w2::<true>(model, q, qd, qdd, terms, out),
            (Width::W2, false) => rnea_block_w2::<false>(model, q, qd, qdd, terms, out),
            // SAFETY: this CPU runs `width` (checked above).
            #[cfg(target_arch = "x86_64")]
            (Width::W4, true) => unsafe { rnea_block_w4::<true>(model, q, qd, qdd, terms, out) },
            #[cfg(target_arch = "x86_64")]
            (Width::W4, false) => unsafe { rnea_block_w4::<false>(model, q, qd, qdd, terms, out) },
            #[cfg(target_arch = "x86_64")]
            (Width::W8Avx2, true) => unsafe { rnea_block_w8_avx2::<true>(model, q, qd, qdd, terms, out) },
            #[cfg(target_arch = "x86_64")]
            (Width::W8Avx2, false) => unsafe { rnea_block_w8_avx2::<false>(model, q, qd, qdd, terms, out) },
            #[cfg(target_arch = "x86_64")]
            (Width::W8, true) => unsafe { rnea_block_w8::<true>(model, q, qd, qdd, terms, out) },
            #[cfg(target_arch = "x86_64")]
            (Width::W8, false) => unsafe { rnea_block_w8::<false>(model, q, qd, qdd, terms, out) },
            #[cfg(not(target_arch = "x86_64"))]
            _ => unreachable!("only x86-64 has wider lanes"),
        }
        Ok(())
    })
}

/// The torque breakdown ([`torque_terms`](super::torque_terms)) of `N` states: `q` `(N, nq)`,
/// `qd` and `qdd` `(N, nv)`, row-major, into `out` `(N, 7, nv)` (each row its parts in the
/// order of [`TERM_NAMES`](super::TERM_NAMES)), a state per SIMD lane and in parallel over
/// rayon. Each row is checked as the one-state call checks it; an error names the row
/// (`q[k]`).
pub fn torque_terms_batch(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) -> Result<()> {
    use super::terms::{torque_terms_rows, Given, TermsOut, TermsWork};
    let (nq, nv) = (model.nq(), model.nv());
    let m = super::TERM_NAMES.len() * nv;
    let rows = check_rows(&[("q", q, nq), ("qd", qd, nv), ("qdd", qdd, nv)], out, m)?;
    for k in 0..rows {
        let (sq, sv) = (k * nq..(k + 1) * nq, k * nv..(k + 1) * nv);
        super::rnea::check_state(model, &q[sq], &qd[sv.clone()], &qdd[sv], None).map_err(|e| at_row(e, k))?;
    }
    blocks(rows, m, out, || TermsWork::new(model), |work, b, block, out| {
        let (r0, r1) = (b * block, b * block + out.len() / m);
        torque_terms_rows(model, work, &q[r0 * nq..r1 * nq], &qd[r0 * nv..r1 * nv], &qdd[r0 * nv..r1 * nv], &Given::default(), TermsOut::Rows(out));
        Ok(())
    })
}
