//! Time the lane functions `hydroarm::simd::math::{sin_cos, ln}` against `std`'s scalar
//! ones: `cargo run --release --example bench_lane_math`. Prints nanoseconds per value for
//! `std`, for the lane code one value at a time (W = 1, no target features), four at a time
//! inside `#[target_feature(enable = "avx2,fma")]` and eight at a time inside
//! `#[target_feature(enable = "avx512f")]` (where the CPU has them), and the largest
//! difference from `std` in ulps. `BENCH_REPS=<n>` sets the passes over the 2^20 values.

use std::hint::black_box;
use std::time::Instant;

use hydroarm::simd::math;

const N: usize = 1 << 20;

/// Deterministic inputs (an LCG): angles in [-4π, 4π], and positive numbers log-uniform in
/// [1e-3, 1e3].
fn inputs() -> (Vec<f64>, Vec<f64>) {
    let mut state = 0x1234_5678_9abc_def0u64;
    let mut unit = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let angles = (0..N)
        .map(|_| (unit() * 2.0 - 1.0) * 4.0 * std::f64::consts::PI)
        .collect();
    let positive = (0..N).map(|_| (1e-3f64.ln() + unit() * (1e6f64.ln())).exp()).collect();
    (angles, positive)
}

fn sin_cos_std(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    for ((x, s), c) in x.iter().zip(s.iter_mut()).zip(c.iter_mut()) {
        (*s, *c) = x.sin_cos();
    }
}

fn ln_std(x: &[f64], y: &mut [f64]) {
    for (x, y) in x.iter().zip(y.iter_mut()) {
        *y = x.ln();
    }
}

/// The lane code `W` at a time, compiled for whatever features the caller was compiled for.
#[inline(always)]
fn sin_cos_lanes<const W: usize>(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    for ((x, s), c) in x.chunks_exact(W).zip(s.chunks_exact_mut(W)).zip(c.chunks_exact_mut(W)) {
        let (sv, cv) = math::sin_cos::<W>(x.try_into().unwrap());
        s.copy_from_slice(&sv);
        c.copy_from_slice(&cv);
    }
}

#[inline(always)]
fn ln_lanes<const W: usize>(x: &[f64], y: &mut [f64]) {
    for (x, y) in x.chunks_exact(W).zip(y.chunks_exact_mut(W)) {
        y.copy_from_slice(&math::ln::<W>(x.try_into().unwrap()));
    }
}

fn sin_cos_w1(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    sin_cos_lanes::<1>(x, s, c)
}

fn ln_w1(x: &[f64], y: &mut [f64]) {
    ln_lanes::<1>(x, y)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn sin_cos_avx2(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    sin_cos_lanes::<4>(x, s, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn ln_avx2(x: &[f64], y: &mut [f64]) {
    ln_lanes::<4>(x, y)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn sin_cos_avx512(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    sin_cos_lanes::<8>(x, s, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn ln_avx512(x: &[f64], y: &mut [f64]) {
    ln_lanes::<8>(x, y)
}

/// Best of `reps` passes, in ns per value.
fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / N as f64);
    }
    best
}

fn ulps(a: f64, b: f64) -> u64 {
    let ord = |x: f64| {
        let b = x.to_bits() as i64;
        if b < 0 {
            i64::MIN as i128 - b as i128
        } else {
            b as i128
        }
    };
    (ord(a) - ord(b)).unsigned_abs() as u64
}

fn max_ulps(a: &[f64], b: &[f64]) -> u64 {
    a.iter().zip(b).map(|(&x, &y)| ulps(x, y)).max().unwrap_or(0)
}

type SinCos = fn(&[f64], &mut [f64], &mut [f64]);
type Ln = fn(&[f64], &mut [f64]);

fn main() {
    let reps = std::env::var("BENCH_REPS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(20);
    let (angles, positive) = inputs();

    let mut sin_cos_runs: Vec<(&str, SinCos)> = vec![("std (scalar)", sin_cos_std), ("lanes W=1", sin_cos_w1)];
    let mut ln_runs: Vec<(&str, Ln)> = vec![("std (scalar)", ln_std), ("lanes W=1", ln_w1)];
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has the features these were compiled for
            sin_cos_runs.push(("lanes W=4 avx2,fma", |x, s, c| unsafe { sin_cos_avx2(x, s, c) }));
            ln_runs.push(("lanes W=4 avx2,fma", |x, y| unsafe { ln_avx2(x, y) }));
        } else {
            println!("(no avx2,fma on this CPU)");
        }
        if is_x86_feature_detected!("avx512f") {
            sin_cos_runs.push(("lanes W=8 avx512f", |x, s, c| unsafe { sin_cos_avx512(x, s, c) }));
            ln_runs.push(("lanes W=8 avx512f", |x, y| unsafe { ln_avx512(x, y) }));
        } else {
            println!("(no avx512f on this CPU)");
        }
    }

    let (mut s0, mut c0) = (vec![0.0; N], vec![0.0; N]);
    sin_cos_std(&angles, &mut s0, &mut c0);
    println!("sin_cos, {N} angles in [-4pi, 4pi]:");
    let mut base = 0.0;
    for (label, f) in &sin_cos_runs {
        let (mut s, mut c) = (vec![0.0; N], vec![0.0; N]);
        let ns = time(reps, || f(black_box(&angles), black_box(&mut s), black_box(&mut c)));
        if base == 0.0 {
            base = ns;
        }
        let err = max_ulps(&s, &s0).max(max_ulps(&c, &c0));
        println!(
            "  {label:<20} {ns:7.2} ns/value  {:5.1}x  max {err} ulp from std",
            base / ns
        );
    }

    let mut y0 = vec![0.0; N];
    ln_std(&positive, &mut y0);
    println!("ln, {N} values log-uniform in [1e-3, 1e3]:");
    let mut base = 0.0;
    for (label, f) in &ln_runs {
        let mut y = vec![0.0; N];
        let ns = time(reps, || f(black_box(&positive), black_box(&mut y)));
        if base == 0.0 {
            base = ns;
        }
        let err = max_ulps(&y, &y0);
        println!(
            "  {label:<20} {ns:7.2} ns/value  {:5.1}x  max {err} ulp from std",
            base / ns
        );
    }
}
