//! Many states at once, in parallel over rayon, one [`Data`] per worker.
//!
//! Arrays are row-major `(N, n)` slices; `out` is `(N, m)`. Sizes are checked here, once;
//! values are checked per row by the algorithm's own public function.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::{Data, Model};

/// Rows handed to a worker at a time.
const BLOCK_ROWS: usize = 512;

/// Apply `f(data, row_k_of_each_input, out_row)` to every row, in parallel.
///
/// `inputs` are `(N, n_in)` arrays with the same `N`; `out` is `(N, m)`.
pub fn for_each_row<'a, F>(model: &Model, inputs: &[(&str, &'a [f64], usize)], out: &mut [f64], m: usize, f: F) -> Result<()>
where
    F: Fn(&mut Data, &[&[f64]], &mut [f64]) -> Result<()> + Sync,
{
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
    if m == 0 {
        return Ok(());
    }
    // rows go to the workers in blocks, each block through one workspace
    let threads = rayon::current_num_threads();
    let block = BLOCK_ROWS.min(rows.div_ceil(threads).max(1));
    let run = |data: &mut Data, rows_k: &mut Vec<&'a [f64]>, b: usize, out_block: &mut [f64]| {
        for (r, out_k) in out_block.chunks_mut(m).enumerate() {
            let k = b * block + r;
            rows_k.clear();
            rows_k.extend(inputs.iter().map(|(_, x, w)| &x[k * w..(k + 1) * w]));
            f(data, rows_k, out_k).map_err(|e| match e {
                Error::Value { arg, message } => Error::Value { arg: format!("{arg}[{k}]"), message },
                other => other,
            })?;
        }
        Ok(())
    };
    if threads == 1 || rows <= block {
        // on the calling thread: handing the work to a pool thread that has been idle (and
        // may wake on another core) costs more than it gives
        let (mut data, mut rows_k) = (Data::new(model), Vec::with_capacity(inputs.len()));
        return out.chunks_mut(m * block).enumerate().try_for_each(|(b, o)| run(&mut data, &mut rows_k, b, o));
    }
    out.par_chunks_mut(m * block).enumerate().try_for_each_init(
        || (Data::new(model), Vec::with_capacity(inputs.len())),
        |(data, rows_k), (b, out_block)| run(data, rows_k, b, out_block),
    )
}
