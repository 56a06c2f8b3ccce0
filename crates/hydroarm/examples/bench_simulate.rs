//! Time the seed run without Python: lin2010 in sea water, 10 s at 1 kHz, RK4, PD + wet
//! feedforward, as its model file's `[simulation]` table says, with the torque breakdown
//! recorded and without: `cargo run --release --example bench_simulate`. Under
//! `valgrind --tool=callgrind` (with `BENCH_REPS=1`) it shows where a step's time goes.

use std::time::Instant;

use hydroarm::io::{self, FileSchema};

fn main() {
    let (text, _) = io::read_source("lin2010").unwrap();
    let model = io::load_str(&text, "lin2010").unwrap();
    let schema: FileSchema = toml::from_str(&text).unwrap();
    let mut sim = schema.simulation.expect("lin2010 has a [simulation] table").build(&model).unwrap();
    let reps = std::env::var("BENCH_REPS").ok().and_then(|r| r.parse().ok()).unwrap_or(20);
    for record in [true, false] {
        sim.record_terms = record;
        let best = (0..reps)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(hydroarm::sim::simulate(&model, &sim, None).unwrap());
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min);
        println!("seed run, breakdown {:<5} {:8.2} ms", record, best * 1e3);
    }
}
