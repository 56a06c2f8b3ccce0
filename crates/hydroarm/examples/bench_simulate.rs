//! Time the simulations without Python, with the torque breakdown recorded and without:
//! `cargo run --release --example bench_simulate`.
//!
//! - `seed`: lin2010 in sea water, 10 s at 1 kHz, RK4, PD + wet feedforward, as its model
//!   file's `[simulation]` table says;
//! - `vehicle`: `bluerov2_alpha5` in sea water, 10 s at 1 kHz, RK4, the arm tracking its
//!   built-in sines and the vehicle station keeping (`benches/bench_vehicle.py`'s run).
//!
//! `BENCH_ONLY=seed|vehicle` runs one, `BENCH_RECORD=true|false` only the runs with the
//! breakdown or without, `BENCH_REPS=<n>` sets the count (best of them). Under
//! `valgrind --tool=callgrind` or `perf record` (with `BENCH_REPS=1`) it shows where a step's
//! time goes.

use std::time::Instant;

use hydroarm::io::{self, FileSchema};
use hydroarm::sim::VehicleMode;

fn main() {
    let reps = std::env::var("BENCH_REPS").ok().and_then(|r| r.parse().ok()).unwrap_or(20);
    let only = std::env::var("BENCH_ONLY").ok();
    let record_only: Option<bool> = std::env::var("BENCH_RECORD").ok().and_then(|r| r.parse().ok());
    for (label, source) in [("seed", "lin2010"), ("vehicle", "bluerov2_alpha5")] {
        if only.as_deref().is_some_and(|o| o != label) {
            continue;
        }
        let (text, _) = io::read_source(source).unwrap();
        let model = io::load_str(&text, source).unwrap();
        let mut schema: FileSchema = toml::from_str(&text).unwrap();
        let spec = schema.simulation.as_mut().expect("a built-in [simulation] table");
        spec.duration = Some(10.0);
        spec.dt = Some(1e-3);
        let mut sim = spec.build(&model).unwrap();
        if let Some(v) = sim.vehicle.as_mut() {
            v.mode = VehicleMode::StationKeeping;
        }
        for record in [true, false] {
            if record_only.is_some_and(|r| r != record) {
                continue;
            }
            sim.record_terms = record;
            let best = (0..reps)
                .map(|_| {
                    let t = Instant::now();
                    std::hint::black_box(hydroarm::sim::simulate(&model, &sim, None).unwrap());
                    t.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min);
            println!("{label:<8} {source:<16} breakdown {record:<5} {:8.2} ms", best * 1e3);
        }
    }
}
