//! Many runs at once: each a model and a simulation (a design study's variants: coefficients,
//! payloads, currents, references, gains, initial states), spread over the cores, returned
//! whole or as per-run summaries whose memory does not grow with the runs' length.

use rayon::prelude::*;

use super::{lanes, simulate, Simulation, Trajectory};
use crate::error::{Error, Result};
use crate::model::Model;

/// Per-joint figures of one run, each `n` values (joint order): what sizing a drive asks.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Peak `|τ|`, N m (N).
    pub tau_peak: Vec<f64>,
    /// RMS of `τ` over the samples.
    pub tau_rms: Vec<f64>,
    /// Peak `|q̇|`, rad/s (m/s).
    pub speed_peak: Vec<f64>,
    /// Peak mechanical power `|τ q̇|`, W.
    pub power_peak: Vec<f64>,
    /// Positive mechanical work `∫ max(τ q̇, 0) dt`, J (trapezoids over the samples).
    pub energy: Vec<f64>,
    /// Peak tracking error `|q_ref - q|`, rad (m).
    pub error_peak: Vec<f64>,
    /// RMS tracking error.
    pub error_rms: Vec<f64>,
}

/// Names of [`RunSummary`]'s fields, in order.
pub const SUMMARY_NAMES: [&str; 7] = ["tau_peak", "tau_rms", "speed_peak", "power_peak", "energy", "error_peak", "error_rms"];

impl RunSummary {
    /// The summary of a run.
    pub fn of(run: &Trajectory) -> RunSummary {
        let n = run.dof;
        let mut acc = SummaryAcc::new(n);
        for k in 0..run.t.len() {
            let j = k * n;
            acc.push(run.t[k], |i| (run.q[j + i], run.qd[j + i], run.tau[j + i], run.q_ref[j + i]));
        }
        acc.finish()
    }

    /// The fields in the order of [`SUMMARY_NAMES`].
    pub fn fields(&self) -> [&[f64]; 7] {
        [&self.tau_peak, &self.tau_rms, &self.speed_peak, &self.power_peak, &self.energy, &self.error_peak, &self.error_rms]
    }
}

/// A [`RunSummary`] accumulated sample by sample, so that a run need not be kept: the same
/// sums in the same order as [`RunSummary::of`] a whole trajectory.
pub(crate) struct SummaryAcc {
    s: RunSummary,
    samples: usize,
    t_prev: f64,
    /// `max(τ q̇, 0)` at the previous sample, per joint.
    p_prev: Vec<f64>,
}

impl SummaryAcc {
    pub(crate) fn new(n: usize) -> Self {
        let z = || vec![0.0; n];
        SummaryAcc {
            s: RunSummary { tau_peak: z(), tau_rms: z(), speed_peak: z(), power_peak: z(), energy: z(), error_peak: z(), error_rms: z() },
            samples: 0,
            t_prev: 0.0,
            p_prev: z(),
        }
    }

    /// One sample at `t`: `joint(i) = (q, q̇, τ, q_ref)` of joint `i`.
    #[inline(always)]
    pub(crate) fn push(&mut self, t: f64, joint: impl Fn(usize) -> (f64, f64, f64, f64)) {
        let s = &mut self.s;
        for i in 0..self.p_prev.len() {
            let (q, qd, tau, qr) = joint(i);
            let e = qr - q;
            s.tau_peak[i] = s.tau_peak[i].max(tau.abs());
            s.tau_rms[i] += tau * tau;
            s.speed_peak[i] = s.speed_peak[i].max(qd.abs());
            s.power_peak[i] = s.power_peak[i].max((tau * qd).abs());
            s.error_peak[i] = s.error_peak[i].max(e.abs());
            s.error_rms[i] += e * e;
            let p = (tau * qd).max(0.0);
            if self.samples > 0 {
                s.energy[i] += 0.5 * (self.p_prev[i] + p) * (t - self.t_prev);
            }
            self.p_prev[i] = p;
        }
        self.samples += 1;
        self.t_prev = t;
    }

    /// The summary of the samples pushed.
    pub(crate) fn finish(mut self) -> RunSummary {
        let m = self.samples.max(1) as f64;
        for i in 0..self.p_prev.len() {
            self.s.tau_rms[i] = (self.s.tau_rms[i] / m).sqrt();
            self.s.error_rms[i] = (self.s.error_rms[i] / m).sqrt();
        }
        self.s
    }
}

/// Run every `(model, simulation)` pair, in parallel over the cores (one run per task, on the
/// calling thread in a child forked after the pool started); results in order. A run's error
/// names it (`run 3: …`, counted from 0) and the others still run.
pub fn simulate_many(runs: &[(&Model, &Simulation)]) -> Vec<Result<Trajectory>> {
    each(runs, |m, s| simulate(m, s, None))
}

/// [`simulate_many`] keeping each run's [`RunSummary`] only, accumulated as the run goes
/// (memory does not grow with the runs' length). Consecutive runs of one arm's structure —
/// each its own coefficients, payload, fluid, current, reference, gains and initial state,
/// the same loop ([`super::lanes`] says what must match) — run together in SIMD lanes, a
/// run per lane; the others one at a time, without the torque breakdown (a summary does
/// not need it).
pub fn summarise_many(runs: &[(&Model, &Simulation)]) -> Vec<Result<RunSummary>> {
    // groups of consecutive runs that can share lanes, up to the lane width
    let w = lanes::width();
    let mut groups: Vec<std::ops::Range<usize>> = Vec::new();
    let ok: Vec<bool> = runs.iter().map(|(m, s)| s.check(m).is_ok()).collect();
    let mut start = 0;
    for k in 1..=runs.len() {
        let joins = k < runs.len() && k - start < w && ok[start] && ok[k] && lanes::compatible(runs[start], runs[k]);
        if !joins {
            groups.push(start..k);
            start = k;
        }
    }
    let one = |k: usize| -> Result<RunSummary> {
        let (m, s) = runs[k];
        let mut s = s.clone();
        s.record_terms = false;
        simulate(m, &s, None).map(|t| {
            let summary = RunSummary::of(&t);
            // the next run here fills the same series
            t.recycle();
            summary
        })
    };
    let group = |g: &std::ops::Range<usize>| -> Vec<Result<RunSummary>> {
        if g.len() > 1 {
            if let Some(out) = lanes::summarise_group(&runs[g.clone()]) {
                return out.into_iter().map(Ok).collect();
            }
        }
        // (one run, or a lane stopped: the runs alone say what and when)
        g.clone().map(one).collect()
    };
    let out: Vec<Vec<Result<RunSummary>>> = if crate::algo::batch::pool_usable() && groups.len() > 1 {
        groups.par_iter().map(group).collect()
    } else {
        groups.iter().map(group).collect()
    };
    out.into_iter().flatten().enumerate().map(|(k, r)| name_run(k, r)).collect()
}

/// A run's error, named (`run 3: …`, counted from 0).
fn name_run<R>(k: usize, r: Result<R>) -> Result<R> {
    r.map_err(|e| match e {
        Error::Simulation { time, message } => Error::Simulation { time, message: format!("run {k}: {message}") },
        Error::Value { arg, message } => Error::Value { arg: format!("run {k}: {arg}"), message },
        Error::Shape { arg, expected, got } => Error::Shape { arg: format!("run {k}: {arg}"), expected, got },
        other => other,
    })
}

fn each<R: Send>(runs: &[(&Model, &Simulation)], f: impl Fn(&Model, &Simulation) -> Result<R> + Sync) -> Vec<Result<R>> {
    if crate::algo::batch::pool_usable() && runs.len() > 1 {
        runs.par_iter().enumerate().map(|(k, (m, s))| name_run(k, f(m, s))).collect()
    } else {
        runs.iter().enumerate().map(|(k, (m, s))| name_run(k, f(m, s))).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Controller, Law, ModelChoice, Reference};
    use crate::simd::dispatch::Width;

    fn run_of(model: &Model, amplitude: f64) -> Simulation {
        let n = model.dof();
        let reference = Reference::sine(&vec![amplitude; n], &vec![0.5; n], &vec![0.0; n], &vec![0.1; n]);
        // (per joint: the wrist's inertia is a thousandth of the shoulder's)
        let controller = Controller {
            law: Law::PdFeedforward,
            model: ModelChoice::Wet,
            kp: vec![40.0, 4.0, 0.4][..n].to_vec(),
            kd: vec![2.5, 0.25, 0.025][..n].to_vec(),
            ki: vec![0.0; n],
            period: 1e-3,
        };
        Simulation::new(reference, controller, n, 0.5, 1e-3)
    }

    #[test]
    fn a_batch_equals_its_runs_one_at_a_time_and_summaries_their_series() {
        let arm = crate::io::load_builtin("lin2010").unwrap();
        let dry = arm.with_fluid(None);
        let sims: Vec<Simulation> = (0..6).map(|k| run_of(&arm, 0.1 + 0.1 * k as f64)).collect();
        let runs: Vec<(&Model, &Simulation)> = sims.iter().enumerate().map(|(k, s)| (if k % 2 == 0 { &arm } else { &dry }, s)).collect();
        let many = simulate_many(&runs);
        let sums = summarise_many(&runs);
        for (k, (m, s)) in runs.iter().enumerate() {
            let one = simulate(m, s, None).unwrap();
            assert_eq!(many[k].as_ref().unwrap(), &one, "run {k}");
            assert_eq!(sums[k].as_ref().unwrap(), &RunSummary::of(&one));
        }
        // by hand, one figure: joint 2's peak torque
        let one = many[3].as_ref().unwrap();
        let peak = (0..one.t.len()).map(|k| one.tau[k * 3 + 1].abs()).fold(0.0, f64::max);
        assert_eq!(sums[3].as_ref().unwrap().tau_peak[1], peak);
    }

    /// The largest difference between two summaries, field by field relative to the field's
    /// largest figure over the joints (norm-wise, as a vector's relative error is taken), a
    /// tracking error relative to 1 rad where it is smaller. A joint's own figure can be the
    /// small difference of large numbers: an error of 1e-7 rad is the difference of two
    /// angles near 1 rad, whose last bits (1e-16) it cannot resolve, and a wrist that carries
    /// 1e-8 N m of a 0.4 N m arm is the sum of terms many times its size, whose last bits are
    /// its. (A lane reading another lane's coefficients shows at 1e-3 of the largest.)
    fn differ(a: &RunSummary, b: &RunSummary) -> f64 {
        let (fa, fb) = (a.fields(), b.fields());
        let mut worst = 0.0f64;
        for (f, name) in SUMMARY_NAMES.iter().enumerate() {
            let scale = fa[f].iter().chain(fb[f]).fold(0.0f64, |m, x| m.max(x.abs()));
            let floor = if name.starts_with("error") { scale.max(1.0) } else { scale };
            for (p, q) in fa[f].iter().zip(fb[f]) {
                worst = worst.max((p - q).abs() / floor.max(1e-300));
            }
        }
        worst
    }

    /// Run `k` of a group under `law` with `choice` of model: its own reference (and, for
    /// computed torque and PID, the law's gains), no breakdown.
    fn law_run(arm: &Model, k: usize, law: Law, choice: ModelChoice) -> Simulation {
        let mut s = run_of(arm, 0.1 + 0.05 * k as f64);
        s.controller.law = law;
        s.controller.model = choice;
        if law == Law::ComputedTorque {
            s.controller.kp = vec![100.0; 3];
            s.controller.kd = vec![20.0; 3];
        }
        if law == Law::Pid {
            s.controller.ki = vec![10.0, 1.0, 0.1];
        }
        s.record_terms = false;
        s
    }

    /// The largest [`differ`]ence from their runs alone (`singles`) of the runs through
    /// `summarise_many` and in lane groups at every width this CPU runs (groups and a part
    /// group), each below 1e-12.
    fn batch_against(runs: &[(&Model, &Simulation)], singles: &[RunSummary], what: &str) -> f64 {
        let mut worst = 0.0f64;
        let mut check = |k: usize, got: &RunSummary, how: &str| {
            let d = differ(got, &singles[k]);
            assert!(d < 1e-12, "{what} run {k} ({how}): {d:e}\n{got:?}\n{:?}", singles[k]);
            worst = worst.max(d);
        };
        for (k, got) in summarise_many(runs).iter().enumerate() {
            check(k, got.as_ref().unwrap(), "summarise_many");
        }
        for width in Width::supported().into_iter().filter(|w| w.lanes() > 1) {
            for (g, group) in runs.chunks(width.lanes()).enumerate() {
                for (j, sum) in lanes::summarise_group_at(width, group).expect("no lane stops").iter().enumerate() {
                    check(g * width.lanes() + j, sum, &format!("{width:?}"));
                }
            }
        }
        worst
    }

    #[test]
    fn runs_in_lanes_equal_the_runs_one_at_a_time() {
        // eleven runs of one arm (a group and a part group at any width): their own
        // references, gains and initial states; every law; drives with friction and limits.
        // (The lanes' rounding differs from one state's by an ulp here and there; a run whose
        // joint sticks and slips on a Coulomb friction as large as its torque amplifies that
        // to 1e-5 over 0.5 s, as it would any change of the last bit: these runs do not.)
        let arm = crate::io::load_builtin("lin2010").unwrap();
        for (law, choice) in [(Law::PdFeedforward, ModelChoice::Wet), (Law::ComputedTorque, ModelChoice::Dry), (Law::Pid, ModelChoice::Wet)] {
            let sims: Vec<Simulation> = (0..11)
                .map(|k| {
                    let mut s = law_run(&arm, k, law, choice);
                    s.controller.kp[0] *= 1.0 + 0.1 * k as f64;
                    s.initial = Some((vec![0.01 * k as f64, 0.1, -0.02], vec![0.0, 0.05 * k as f64, 0.0]));
                    s.actuators = vec![crate::sim::Actuator { viscous: 0.3, coulomb: 0.02, torque_limit: 60.0, ..crate::sim::Actuator::IDEAL }; 3];
                    s
                })
                .collect();
            let runs: Vec<(&Model, &Simulation)> = sims.iter().map(|s| (&arm, s)).collect();
            let singles: Vec<RunSummary> = sims.iter().map(|s| RunSummary::of(&simulate(&arm, s, None).unwrap())).collect();
            let worst = batch_against(&runs, &singles, &format!("{law:?}"));
            eprintln!("{law:?}: lanes against single runs, largest relative difference {worst:e}");
        }
    }

    /// Variant `k` of an arm in sea water: its own `Cd` and `Ca` on every cylinder, payload
    /// mass, current and density (a design study's parameters).
    fn variant(arm: &Model, k: usize) -> Model {
        let x = k as f64;
        let mut m = arm.clone();
        for link in &mut m.links {
            for c in &mut link.cylinders {
                c.cd = crate::hydro::DragCoefficient::Fixed(0.8 + 0.07 * x);
                c.ca = 0.8 + 0.04 * x;
                c.cf = if k % 3 == 0 { 0.0 } else { 0.004 };
            }
        }
        let mut fluid = crate::hydro::Fluid::seawater();
        fluid.current = crate::spatial::Vec3::new(0.05 * x, -0.02, 0.01 * x);
        fluid.density = 1000.0 + 3.0 * x;
        let c = crate::spatial::Vec3::new(0.0, 0.0, 0.03);
        let payload = crate::model::Payload {
            mass: 0.5 * x,
            com: c,
            inertia: crate::spatial::Mat3::identity() * (1e-3 * x),
            volume: 2e-4 * x,
            cob: c,
        };
        m.with_payload(Some(payload)).with_fluid(Some(fluid))
    }

    #[test]
    fn lanes_of_one_structure_and_their_own_coefficients_equal_their_runs_one_at_a_time() {
        // eleven variants of one arm (Cd, Ca, Cf, payload, current, density), each its own
        // reference and gains; every law, with the wet and the dry model
        let arm = crate::io::load_builtin("lin2010").unwrap();
        let models: Vec<Model> = (0..11).map(|k| variant(&arm, k)).collect();
        assert!(models.windows(2).all(|w| w[0] != w[1] && lanes::compatible((&w[0], &run_of(&arm, 0.1)), (&w[1], &run_of(&arm, 0.1)))));
        for (law, choice) in [(Law::PdFeedforward, ModelChoice::Wet), (Law::ComputedTorque, ModelChoice::Dry), (Law::Pid, ModelChoice::Wet)] {
            let sims: Vec<Simulation> = (0..11).map(|k| law_run(&arm, k, law, choice)).collect();
            let runs: Vec<(&Model, &Simulation)> = models.iter().zip(&sims).collect();
            let singles: Vec<RunSummary> = runs.iter().map(|(m, s)| RunSummary::of(&simulate(m, s, None).unwrap())).collect();
            let worst = batch_against(&runs, &singles, &format!("{law:?}"));
            // (the variants differ: a lane that read another's coefficients would show)
            assert!(differ(&singles[0], &singles[10]) > 1e-3);
            eprintln!("{law:?}: lanes of their own models against single runs, largest relative difference {worst:e}");
        }
    }

    #[test]
    fn lanes_of_lumped_bodies_with_their_own_damping_equal_their_runs_one_at_a_time() {
        // the Alpha 5's lumped bodies (Kolano's per-axis drag): each variant its own
        // quadratic damping, added mass, a linear damping in some and not in others, and a
        // current
        let arm = crate::io::load_builtin("alpha5").unwrap();
        let n = arm.dof();
        let models: Vec<Model> = (0..11)
            .map(|k| {
                let x = k as f64;
                let mut m = arm.clone();
                for link in &mut m.links {
                    for l in &mut link.lumped {
                        l.quadratic = l.quadratic.map(|q| q * (0.5 + 0.15 * x));
                        l.added_mass *= 0.8 + 0.05 * x;
                        if k % 2 == 1 {
                            // (surge, sway and heave: a rotational damping on the wrist's
                            // 1e-5 kg m² would be stiff at this step)
                            let d = 0.2 * x;
                            l.linear = crate::spatial::Mat6::from_diagonal(&crate::spatial::Vec6::new(d, d, d, 0.0, 0.0, 0.0));
                        }
                    }
                }
                let mut fluid = m.fluid.unwrap();
                fluid.current = crate::spatial::Vec3::new(0.05 * x + 0.01, 0.02, 0.0);
                m.with_fluid(Some(fluid))
            })
            .collect();
        // gains of a 2 Hz bandwidth on each joint's inertia (the wrist's is 1e-5 kg m²)
        let mut data = crate::algo::Data::new(&arm);
        let m = crate::algo::mass_matrix(&arm, &mut data, &vec![0.3; n]).unwrap();
        let w = std::f64::consts::TAU * 2.0;
        let kp: Vec<f64> = (0..n).map(|i| m[(i, i)] * w * w).collect();
        let kd: Vec<f64> = (0..n).map(|i| m[(i, i)] * 1.8 * w).collect();
        let sims: Vec<Simulation> = (0..11)
            .map(|k| {
                let reference = Reference::sine(&vec![0.2 + 0.02 * k as f64; n], &vec![0.5; n], &vec![0.0; n], &vec![0.1; n]);
                let controller =
                    Controller { law: Law::PdFeedforward, model: ModelChoice::Wet, kp: kp.clone(), kd: kd.clone(), ki: vec![0.0; n], period: 1e-3 };
                let mut s = Simulation::new(reference, controller, n, 0.5, 1e-3);
                s.record_terms = false;
                s
            })
            .collect();
        let runs: Vec<(&Model, &Simulation)> = models.iter().zip(&sims).collect();
        assert!(runs.windows(2).all(|w| lanes::compatible(w[0], w[1])));
        let singles: Vec<RunSummary> = runs.iter().map(|(m, s)| RunSummary::of(&simulate(m, s, None).unwrap())).collect();
        let worst = batch_against(&runs, &singles, "lumped");
        assert!(differ(&singles[0], &singles[10]) > 1e-3);
        eprintln!("lumped bodies: lanes of their own damping against single runs, largest relative difference {worst:e}");
    }

    #[test]
    fn lanes_share_a_structure_not_a_different_tree_fluid_or_current() {
        let arm = crate::io::load_builtin("lin2010").unwrap();
        let s = run_of(&arm, 0.2);
        let share = |a: &Model, b: &Model| lanes::compatible((a, &s), (b, &s));
        assert!(share(&variant(&arm, 1), &variant(&arm, 2)));
        // in vacuum against in water; still water against a current
        assert!(!share(&arm.with_fluid(None), &arm));
        let still = arm.with_fluid(Some(crate::hydro::Fluid::seawater()));
        assert!(!share(&still, &variant(&arm, 1)));
        // another tree: a joint placed elsewhere, a cylinder more, a Cd from the Reynolds number
        let mut moved = arm.clone();
        moved.joints[1] = crate::io::load_builtin("lin2010").unwrap().joints[2].clone();
        assert!(!share(&moved, &arm));
        let mut more = arm.clone();
        let extra = more.links[1].cylinders[0];
        more.links[1].cylinders.push(extra);
        let more = more.with_fluid(more.fluid);
        assert!(!share(&more, &arm));
        let mut dnv = arm.clone();
        dnv.links[2].cylinders[0].cd = crate::hydro::DragCoefficient::Dnv;
        let dnv = dnv.with_fluid(dnv.fluid);
        assert!(!share(&dnv, &arm));
        assert!(share(&dnv, &dnv.clone()));
        // (its Cd reads the density and viscosity, not the current)
        let flowing = |m: &Model, u: f64| {
            let mut f = m.fluid.unwrap();
            f.current = crate::spatial::Vec3::new(u, 0.0, 0.0);
            m.with_fluid(Some(f))
        };
        assert!(share(&flowing(&dnv, 0.1), &flowing(&dnv, 0.3)));
        let currents: Vec<Model> = (0..5).map(|k| flowing(&dnv, 0.1 * (k + 1) as f64)).collect();
        let sims: Vec<Simulation> = (0..5).map(|k| law_run(&arm, k, Law::PdFeedforward, ModelChoice::Wet)).collect();
        let runs: Vec<(&Model, &Simulation)> = currents.iter().zip(&sims).collect();
        let singles: Vec<RunSummary> = runs.iter().map(|(m, s)| RunSummary::of(&simulate(m, s, None).unwrap())).collect();
        batch_against(&runs, &singles, "Cd from Re");
        let mut denser = flowing(&dnv, 0.1).fluid.unwrap();
        denser.density += 10.0;
        assert!(!share(&flowing(&dnv, 0.1), &dnv.with_fluid(Some(denser))));
        // lumped bodies: their damping may differ, not their cross terms
        let alpha = crate::io::load_builtin("alpha5").unwrap();
        let i = alpha.links.iter().position(|l| !l.lumped.is_empty()).unwrap();
        let mut cross = alpha.clone();
        cross.links[i].lumped[0].cross.push(crate::hydro::CrossTerm { i: 0, j: 1, k: 5, c: 1.0, abs: true });
        let cross = cross.with_fluid(cross.fluid);
        let s4 = Simulation::new(Reference::sine(&[0.1; 4], &[0.5; 4], &[0.0; 4], &[0.0; 4]), Controller { kp: vec![1.0; 4], kd: vec![0.1; 4], ki: vec![0.0; 4], ..s.controller.clone() }, 4, 0.5, 1e-3);
        assert!(!lanes::compatible((&cross, &s4), (&alpha, &s4)));
        let mut more = alpha.clone();
        more.links[i].lumped[0].quadratic[0] *= 3.0;
        let more = more.with_fluid(more.fluid);
        assert!(lanes::compatible((&more, &s4), (&alpha, &s4)));
    }

    #[test]
    fn a_diverging_lane_leaves_its_group_to_the_single_runs() {
        let arm = crate::io::load_builtin("lin2010").unwrap();
        let good = run_of(&arm, 0.2);
        let mut bad = good.clone();
        bad.controller.kp = vec![1e9; 3];
        let runs = [(&arm, &good), (&arm, &bad), (&arm, &good), (&arm, &good)];
        let out = summarise_many(&runs);
        let e = out[1].as_ref().unwrap_err().to_string();
        assert!(e.contains("run 1") && e.contains("diverged"), "{e}");
        let one = RunSummary::of(&simulate(&arm, &good, None).unwrap());
        for k in [0, 2, 3] {
            assert_eq!(out[k].as_ref().unwrap(), &one);
        }
    }

    #[test]
    fn a_failing_run_is_named_and_the_others_run() {
        let arm = crate::io::load_builtin("lin2010").unwrap();
        let good = run_of(&arm, 0.2);
        let mut bad = good.clone();
        bad.dt = -1.0;
        let out = summarise_many(&[(&arm, &good), (&arm, &bad), (&arm, &good)]);
        assert!(out[0].is_ok() && out[2].is_ok());
        let e = out[1].as_ref().unwrap_err().to_string();
        assert!(e.contains("run 1") && e.contains("dt"), "{e}");
    }
}
