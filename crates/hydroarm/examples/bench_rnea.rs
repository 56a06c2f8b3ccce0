//! Time the engine's recursions on the seed arm, dry and wet, without Python:
//! `cargo run --release --example bench_rnea`. (The peer comparisons are in `benches/`.)
//! `BENCH_ONLY=<label>` runs one, `BENCH_REPS=<n>` sets the count: with
//! `valgrind --tool=callgrind` that gives instructions per call, repeatable under load.

use std::hint::black_box;
use std::time::Instant;

use hydroarm::algo::batch::rnea_batch;
use hydroarm::simd::dispatch::Width;
use hydroarm::{io, Data, Fluid, Model, Terms};

fn time<F: FnMut(usize)>(label: &str, reps: usize, mut f: F) {
    if std::env::var("BENCH_ONLY").is_ok_and(|only| label != only) {
        return;
    }
    for k in 0..reps / 10 {
        f(k);
    }
    let t = Instant::now();
    for k in 0..reps {
        f(k);
    }
    let ns = t.elapsed().as_secs_f64() * 1e9 / reps as f64;
    let per = if label.contains("batch") { 100_000.0 } else { 1.0 };
    println!("{label:<28} {:8.1} ns", ns / per);
}

fn main() {
    let wet = io::load_builtin("lin2010").unwrap();
    let arms: [(&str, Model); 3] = [
        ("dry", wet.with_fluid(None)),
        ("wet", wet.clone()),
        ("wet + current", wet.with_fluid(Some(Fluid { current: [0.3, 0.1, 0.0].into(), ..Fluid::seawater() }))),
    ];
    let states: Vec<[f64; 3]> = (0..1024).map(|k| {
        let x = k as f64 * 0.37;
        [x.sin(), (1.3 * x).cos(), (0.7 * x).sin()]
    }).collect();
    let reps = std::env::var("BENCH_REPS").ok().and_then(|r| r.parse().ok()).unwrap_or(2_000_000);
    for (name, arm) in &arms {
        let mut data = Data::new(arm);
        time(&format!("rnea {name}"), reps, |k| {
            let s = &states[k & 1023];
            black_box(hydroarm::rnea(arm, &mut data, s, s, s, None, Terms::ALL).unwrap());
        });
        time(&format!("crba {name}"), reps / 2, |k| {
            let s = &states[k & 1023];
            black_box(hydroarm::mass_matrix(arm, &mut data, s).unwrap());
        });
        time(&format!("aba {name}"), reps / 2, |k| {
            let s = &states[k & 1023];
            black_box(hydroarm::forward_dynamics(arm, &mut data, s, s, s, None).unwrap());
        });
        // batches of 100,000 states on one thread, per state, at each lane width
        let rows = 100_000;
        let flat: Vec<f64> = (0..rows).flat_map(|k| states[k & 1023]).collect();
        let mut out = vec![0.0; flat.len()];
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        // BENCH_NO_DRAG=1: the batch without the drag (what the rest of the wet terms cost)
        let terms = Terms { drag: std::env::var("BENCH_NO_DRAG").is_err(), ..Terms::ALL };
        for width in Width::supported() {
            let label = format!("rnea batch {name} {width:?}");
            let batches = (reps / rows).max(2);
            one.install(|| {
                time(&label, batches, |_| {
                    rnea_batch(arm, &flat, &flat, &flat, terms, &mut out, Some(width)).unwrap();
                    black_box(&out);
                })
            });
        }
    }
}
