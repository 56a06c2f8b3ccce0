//! Time the coupled vehicle run without Python: `bluerov2_alpha5` in sea water, 10 s at 1 kHz,
//! RK4, the arm tracking its built-in sines and the vehicle station keeping, with the torque
//! breakdown recorded and without: `cargo run --release --example bench_vehicle`. Under
//! `perf record` or `valgrind --tool=callgrind` (with `BENCH_REPS=1`) it shows where a step's
//! time goes.

use std::time::Instant;

use hydroarm::io::{self, FileSchema};

fn main() {
    let (text, _) = io::read_source("bluerov2_alpha5").unwrap();
    let model = io::load_str(&text, "bluerov2_alpha5").unwrap();
    let mut schema: FileSchema = toml::from_str(&text).unwrap();
    let spec = schema.simulation.as_mut().expect("bluerov2_alpha5 has a [simulation] table");
    spec.duration = Some(10.0);
    spec.dt = Some(1e-3);
    let mut sim = spec.build(&model).unwrap();
    sim.vehicle.as_mut().expect("a vehicle controller").mode = hydroarm::sim::VehicleMode::StationKeeping;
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
        println!("bluerov2_alpha5 station keeping, breakdown {:<5} {:8.2} ms", record, best * 1e3);
    }
}
