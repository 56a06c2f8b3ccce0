//! The memory of runs' series, kept for the next run.
//!
//! A run's series are large (the seed run's 16 of 10,000 samples: 3.6 MB) and made afresh
//! each run. Freed, that memory goes back to the system (glibc returns the top of its heap),
//! so the next run touches every page of its series for the first time: a page fault each,
//! about 900 for the seed run from Python, 1.3 ms of its 17.5 ms (family 6 model 167). The
//! Python bindings hand a result's vectors back here when Python frees its arrays
//! ([`give`]), and [`Trajectory::recycle`](super::Trajectory::recycle) hands back a run
//! that is done with; the next run's series are taken from them ([`take`]), their pages
//! already mapped. At most [`KEEP_BYTES`] are kept, in vectors of at least [`MIN_BYTES`].

use std::sync::Mutex;

/// The most memory kept for later runs, in bytes.
pub const KEEP_BYTES: usize = 64 << 20;

/// The smallest vector worth keeping, in bytes (smaller ones come from the allocator's own
/// free lists).
pub const MIN_BYTES: usize = 64 << 10;

/// Empty vectors kept for reuse, at most `limit` bytes of them.
struct Kept {
    vectors: Vec<Vec<f64>>,
    bytes: usize,
    limit: usize,
}

impl Kept {
    const fn new(limit: usize) -> Kept {
        Kept { vectors: Vec::new(), bytes: 0, limit }
    }

    /// The smallest kept vector that holds `capacity` numbers and is at most twice the size.
    fn take(&mut self, capacity: usize) -> Option<Vec<f64>> {
        if capacity * 8 < MIN_BYTES {
            return None;
        }
        let v = &self.vectors;
        let k = (0..v.len()).filter(|&k| (capacity..=2 * capacity).contains(&v[k].capacity())).min_by_key(|&k| v[k].capacity())?;
        let v = self.vectors.swap_remove(k);
        self.bytes -= v.capacity() * 8;
        Some(v)
    }

    /// Keep `v` if it is large enough and there is room; else it is freed.
    fn give(&mut self, mut v: Vec<f64>) {
        let bytes = v.capacity() * 8;
        if bytes >= MIN_BYTES && self.bytes + bytes <= self.limit {
            v.clear();
            self.vectors.push(v);
            self.bytes += bytes;
        }
    }
}

/// The process's kept vectors.
static KEPT: Mutex<Kept> = Mutex::new(Kept::new(KEEP_BYTES));

fn kept() -> std::sync::MutexGuard<'static, Kept> {
    // a panic elsewhere while it was held leaves a consistent list
    KEPT.lock().unwrap_or_else(|e| e.into_inner())
}

/// An empty vector with room for `capacity` numbers: a kept one that holds them and is at
/// most twice the size (the smallest such), else a new one.
pub fn take(capacity: usize) -> Vec<f64> {
    kept().take(capacity).unwrap_or_else(|| Vec::with_capacity(capacity))
}

/// Keep `v`'s memory for a later [`take`] (if it is large enough and there is room), else
/// free it.
pub fn give(v: Vec<f64>) {
    kept().give(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kept_memory_is_reused_bounded_and_only_for_large_vectors() {
        let mut kept = Kept::new(1 << 20);
        let n = 20_000;
        assert!(kept.take(n).is_none(), "nothing kept yet");
        let mut v = Vec::with_capacity(n);
        v.extend((0..n).map(|k| k as f64));
        let at = v.as_ptr();
        kept.give(v);
        assert_eq!(kept.bytes, n * 8);
        // not handed out for a request it is more than twice
        assert!(kept.take(n / 3).is_none());
        let w = kept.take(n).expect("the kept vector");
        assert_eq!((w.as_ptr(), w.len(), kept.bytes), (at, 0, 0), "taken again, empty");
        // of two that hold a request, the smaller
        kept.give(w);
        kept.give(Vec::with_capacity(n + 5000));
        assert_eq!(kept.take(n - 100).map(|v| v.as_ptr()), Some(at));
        // small vectors are not kept, nor any beyond the bound
        kept.give(Vec::with_capacity(16));
        kept.give(Vec::with_capacity(200_000));
        assert_eq!(kept.bytes, (n + 5000) * 8);
    }
}
