//! Time one state's forward and inverse dynamics (ABA and RNEA through the public calls; then
//! the mass matrix and the torque breakdown, whose results are allocated) on the
//! built-in vehicle and the seed arm, in water: 1,000 random states, best of 15 rounds of 50
//! passes. The best round is steady to about 1% on a busy machine, where whole simulations
//! vary by 10% and more, so this is the one to compare two builds of the engine with:
//! `cargo run --release --example bench_one_state`. On a host whose hypervisor takes a share
//! of the time (`st` in `vmstat`: 50% on some), shorter rounds find the quiet stretches:
//! `BENCH_PASSES=1 BENCH_ROUNDS=3000` (a millisecond a round).

use std::hint::black_box;
use std::time::Instant;

use hydroarm::{forward_dynamics, inverse_dynamics, io, mass_matrix, torque_terms, Data};

type State = (Vec<f64>, Vec<f64>, Vec<f64>);

fn main() {
    let env = |k: &str, d: usize| std::env::var(k).ok().and_then(|x| x.parse().ok()).unwrap_or(d);
    let (passes, rounds) = (env("BENCH_PASSES", 50), env("BENCH_ROUNDS", 15));
    for name in ["bluerov2_alpha5", "lin2010"] {
        let m = io::load_builtin(name).unwrap();
        let mut data = Data::new(&m);
        let mut seed = 1u64;
        // uniform in [-1, 1)
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let states: Vec<State> = (0..1000)
            .map(|_| {
                let mut q: Vec<f64> = (0..m.nq()).map(|_| rnd()).collect();
                if m.floating() {
                    let n = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
                    q[3..7].iter_mut().for_each(|x| *x /= n);
                }
                (q, (0..m.nv()).map(|_| rnd()).collect(), (0..m.nv()).map(|_| rnd()).collect())
            })
            .collect();
        let mut best = [f64::INFINITY; 4];
        let per_call = (passes * states.len()) as f64;
        for _ in 0..rounds {
            let mut s = 0.0;
            let t = Instant::now();
            for _ in 0..passes {
                for (q, v, tau) in &states {
                    s += forward_dynamics(&m, &mut data, q, v, tau, None).unwrap()[0];
                }
            }
            best[0] = best[0].min(t.elapsed().as_secs_f64() / per_call);
            let t = Instant::now();
            for _ in 0..passes {
                for (q, v, a) in &states {
                    s += inverse_dynamics(&m, &mut data, q, v, a).unwrap()[0];
                }
            }
            best[1] = best[1].min(t.elapsed().as_secs_f64() / per_call);
            // (these two allocate their results: a matrix, seven vectors)
            let t = Instant::now();
            for _ in 0..passes {
                for (q, _, _) in &states {
                    s += mass_matrix(&m, &mut data, q).unwrap()[(0, 0)];
                }
            }
            best[2] = best[2].min(t.elapsed().as_secs_f64() / per_call);
            let t = Instant::now();
            for _ in 0..passes {
                for (q, v, a) in &states {
                    s += torque_terms(&m, &mut data, q, v, a).unwrap().parts[0][0];
                }
            }
            best[3] = best[3].min(t.elapsed().as_secs_f64() / per_call);
            black_box(s);
        }
        println!("{name:<16} forward_dynamics {:6.0} ns   inverse_dynamics {:6.0} ns", best[0] * 1e9, best[1] * 1e9);
        println!("{:<16} mass_matrix      {:6.0} ns   torque_terms     {:6.0} ns", "", best[2] * 1e9, best[3] * 1e9);
    }
}
