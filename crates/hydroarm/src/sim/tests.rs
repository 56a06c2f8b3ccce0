//! The rollout's identities: exact feedforward tracks, energy is kept in vacuum, limits hold,
//! the breakdown sums to the torque, the references are smooth, divergence is reported.

use super::*;
use crate::io::SimulationSpec;
use crate::algo::aba::aba_unchecked;
use crate::algo::crba::crba_unchecked;
use crate::algo::kinematics::kinematics;
use crate::io::load_builtin;

fn lin2010() -> Model {
    load_builtin("lin2010").unwrap()
}

fn seed_reference() -> Reference {
    Reference::sine(&[0.6, 0.4, 0.8], &[0.2, 0.25, 0.4], &[0.0, 0.5, 1.0], &[0.0, 0.6, 0.0])
}

fn pd(model: ModelChoice, kp: f64, kd: f64) -> Controller {
    Controller { law: Law::PdFeedforward, model, kp: vec![kp; 3], kd: vec![kd; 3], ki: vec![0.0; 3], period: 1e-3 }
}

/// PD + feedforward with each joint's loop critically damped at `hz` on its inertia
/// `D'_ii(q_ref(0))` (the wrist's is 4e-4 kg m²: equal gains would be far too stiff for it).
fn pd_tuned(arm: &Model, model: ModelChoice, hz: f64) -> Controller {
    let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    seed_reference().eval(0.0, &mut q, &mut qd, &mut qdd);
    let mut data = Data::new(arm);
    crba_unchecked(arm, &mut data, &q);
    let w = std::f64::consts::TAU * hz;
    let m: Vec<f64> = (0..3).map(|i| data.m[i * 3 + i]).collect();
    Controller {
        law: Law::PdFeedforward,
        model,
        kp: m.iter().map(|m| m * w * w).collect(),
        kd: m.iter().map(|m| 2.0 * w * m).collect(),
        ki: vec![0.0; 3],
        period: 1e-3,
    }
}

fn rows(x: &[f64], n: usize) -> impl Iterator<Item = &[f64]> {
    x.chunks(n)
}

fn max_error(run: &Trajectory) -> f64 {
    run.q.iter().zip(&run.q_ref).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
}

/// `½ q̇ᵀ D(q) q̇ - Σ m g·c` of a dry arm, payload included.
fn energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    let n = model.dof();
    crba_unchecked(model, data, q);
    let v = nalgebra::DVector::from_column_slice(qd);
    let m = nalgebra::DMatrix::from_column_slice(n, n, &data.m);
    let kinetic = 0.5 * (v.transpose() * &m * &v)[(0, 0)];
    kinematics(model, data, q);
    let mut potential = 0.0;
    for i in 0..n {
        let c = data.o[i].point(&model.links[i].com);
        potential -= model.links[i].mass * model.gravity.dot(&c);
    }
    if let Some(p) = &model.payload {
        let c = crate::algo::frame_pose(model, data, model.payload_frame).point(&p.com);
        potential -= p.mass * model.gravity.dot(&c);
    }
    kinetic + potential
}

#[test]
fn exact_wet_feedforward_tracks_below_1e_5() {
    let arm = lin2010();
    let sim = Simulation::new(seed_reference(), pd_tuned(&arm, ModelChoice::Wet, 5.0), 3, 10.0, 1e-3);
    let run = simulate(&arm, &sim, None).unwrap();
    let e = max_error(&run);
    assert!(e < 1e-5, "max tracking error {e}");
}

#[test]
fn dry_feedforward_in_water_tracks_worse() {
    let arm = lin2010();
    let run = |m| simulate(&arm, &Simulation::new(seed_reference(), pd_tuned(&arm, m, 5.0), 3, 5.0, 1e-3), None).unwrap();
    let (wet, dry, none) = (run(ModelChoice::Wet), run(ModelChoice::Dry), run(ModelChoice::None));
    let (ew, ed, en) = (max_error(&wet), max_error(&dry), max_error(&none));
    assert!(ed > 100.0 * ew, "dry {ed} vs wet {ew}");
    assert!(ed > 1e-3, "dry feedforward error {ed} should be visible");
    assert!(en > ed, "no feedforward {en} vs dry {ed}");
}

/// The vacuum, zero-torque case of the energy tests: lin2010 in air (payload held), 10 s from
/// `q = (0.3, 0.9, -0.4)`, `q̇ = (1, -0.5, 2)`, with a controller at `rate` Hz and `dt` samples.
fn free_swing(rate: f64, dt: f64) -> Simulation {
    let mut sim = Simulation::new(seed_reference(), pd(ModelChoice::None, 0.0, 0.0), 3, 10.0, dt);
    sim.initial = Some((vec![0.3, 0.9, -0.4], vec![1.0, -0.5, 2.0]));
    sim.record_terms = false;
    sim.controller.period = 1.0 / rate;
    sim
}

/// `max_t |E(t) - E(0)|` over a run's samples, relative to the energy's scale
/// `max(|E(0)|, max_t T(t))` (12.9 J for `free_swing`).
fn energy_drift(arm: &Model, run: &Trajectory) -> f64 {
    let mut data = Data::new(arm);
    let e: Vec<f64> = rows(&run.q, 3).zip(rows(&run.qd, 3)).map(|(q, qd)| energy(arm, &mut data, q, qd)).collect();
    let kinetic_max = rows(&run.q, 3)
        .zip(rows(&run.qd, 3))
        .map(|(q, qd)| {
            crba_unchecked(arm, &mut data, q);
            let v = nalgebra::DVector::from_column_slice(qd);
            let m = nalgebra::DMatrix::from_column_slice(3, 3, &data.m);
            0.5 * (v.transpose() * &m * &v)[(0, 0)]
        })
        .fold(0.0, f64::max);
    let scale = e[0].abs().max(kinetic_max);
    e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max) / scale
}

#[test]
fn rk4_keeps_energy_in_vacuum() {
    let arm = lin2010().with_fluid(None);
    let run = simulate(&arm, &free_swing(1000.0, 1e-3), None).unwrap();
    assert!(run.tau.iter().all(|t| *t == 0.0));
    // measured 3.9e-11
    let drift = energy_drift(&arm, &run);
    assert!(drift < 1e-6, "relative energy drift {drift}");
}

/// Dormand–Prince controls the local error of each step, not the energy nor the global error:
/// what "within its tolerance" can mean is *tolerance proportionality*, the drift a small,
/// steady multiple of rtol. Measured (atol = rtol, 10 s, steps ending on 10 Hz ticks, the
/// 1 ms samples from the dense output; q error: the largest against `q_ref`, RK4 at 0.25 ms,
/// itself about 1.5e-11 off, 1/256 of its 3.7e-9 gap to RK4 at 1 ms):
///
/// | rtol | steps (rejected) | energy drift | / rtol | q error | / rtol |
/// | --- | --- | --- | --- | --- | --- |
/// | 1e-6 | 282 (37) | 1.03e-5 | 10.3 | 2.2e-4 | 222 |
/// | 1e-8 | 633 (21) | 5.6e-8 | 5.6 | 1.4e-6 | 140 |
/// | 1e-10 | 1515 (0) | 9.2e-10 | 9.2 | 1.3e-8 | 128 |
///
/// The drift at the step ends grows about linearly in time (0.3 rtol per second here); the
/// dense output adds an error of a few rtol between them that does not accumulate. The bounds
/// are about 3 times the largest measured ratios; tightening rtol 100 times must cut the drift
/// at least 10 times (measured 185 and 60), which fixed steps or a controller deaf to the
/// tolerance fail.
#[test]
fn dopri5_keeps_energy_within_its_tolerance_and_matches_rk4() {
    let arm = lin2010().with_fluid(None);
    let fine = free_swing(10.0, 2.5e-4);
    let reference = simulate(&arm, &fine, None).unwrap();
    let q_ref: Vec<f64> = rows(&reference.q, 3).step_by(4).flatten().copied().collect();
    // a slow controller (10 Hz) lets the steps grow across the 1 ms samples (dense output)
    let mut sim = free_swing(10.0, 1e-3);
    let rk = simulate(&arm, &sim, None).unwrap();
    assert_eq!(q_ref.len(), rk.q.len());
    let mut drifts = vec![];
    for rtol in [1e-6, 1e-8, 1e-10] {
        sim.integrator = Integrator::Dopri5 { rtol, atol: rtol };
        let dp = simulate(&arm, &sim, None).unwrap();
        assert_eq!(dp.t.len(), rk.t.len());
        assert!(dp.steps < rk.steps, "adaptive steps {} should be fewer than RK4's {}", dp.steps, rk.steps);
        let drift = energy_drift(&arm, &dp);
        assert!(drift < 30.0 * rtol, "rtol {rtol:e}: relative energy drift {drift:e} ({} steps)", dp.steps);
        let gap = dp.q.iter().zip(&q_ref).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(gap < 600.0 * rtol, "rtol {rtol:e}: Dormand–Prince vs the reference: {gap:e}");
        drifts.push((drift, dp.steps));
    }
    for w in drifts.windows(2) {
        assert!(w[0].0 > 10.0 * w[1].0, "drift {:e} -> {:e} for rtol 100 times tighter", w[0].0, w[1].0);
    }
    // rtol alone holds it (atol far below rtol |y|), in about as many steps (measured 705 vs
    // 633, drift 3.4e-8): a controller that ignored rtol would need thousands
    sim.integrator = Integrator::Dopri5 { rtol: 1e-8, atol: 1e-14 };
    let dp = simulate(&arm, &sim, None).unwrap();
    let drift = energy_drift(&arm, &dp);
    assert!(drift < 30.0 * 1e-8, "atol 1e-14: relative energy drift {drift:e}");
    assert!(dp.steps < 2 * drifts[1].1, "atol 1e-14: {} steps vs {}", dp.steps, drifts[1].1);
}

#[test]
fn torque_and_speed_limits_hold() {
    let arm = lin2010();
    let mut sim = Simulation::new(seed_reference(), pd_tuned(&arm, ModelChoice::Wet, 10.0), 3, 4.0, 1e-3);
    sim.initial = Some((vec![1.0, -0.5, 1.0], vec![0.0; 3]));
    let limits = [8.0, 6.0, 1.5];
    for (a, l) in sim.actuators.iter_mut().zip(limits) {
        a.torque_limit = l;
        a.speed_limit = 1.5;
    }
    let run = simulate(&arm, &sim, None).unwrap();
    for (row, qd) in rows(&run.tau, 3).zip(rows(&run.qd, 3)) {
        for i in 0..3 {
            assert!(row[i].abs() <= limits[i], "joint {i}: |τ| = {} > {}", row[i], limits[i]);
            // above the speed limit no torque pushes further
            assert!(!(qd[i].abs() >= 1.5 && row[i] * qd[i] > 0.0));
        }
    }
    let saturated = rows(&run.tau, 3).filter(|r| r.iter().zip(limits).any(|(t, l)| t.abs() == l)).count();
    assert!(saturated > 0, "the test should reach the torque limit");
}

#[test]
fn breakdown_sums_to_the_drive_torque() {
    let arm = lin2010();
    let mut sim = Simulation::new(seed_reference(), pd_tuned(&arm, ModelChoice::Dry, 5.0), 3, 1.0, 1e-3);
    for a in &mut sim.actuators {
        a.gear_ratio = 100.0;
        a.rotor_inertia = 1.35e-5;
        a.viscous = 0.2;
        a.coulomb = 0.5;
    }
    let run = simulate(&arm, &sim, None).unwrap();
    assert_eq!(run.terms.len(), BREAKDOWN_NAMES.len());
    for (k, tau) in run.tau.iter().enumerate() {
        let sum: f64 = run.terms.iter().map(|p| p[k]).sum();
        assert!((sum - tau).abs() < 1e-9 * (1.0 + tau.abs()), "sample {k}: {sum} vs {tau}");
    }
    assert!(run.terms[7].iter().any(|x| x.abs() > 1e-3), "rotor inertia should show");
}

#[test]
fn armature_adds_to_the_mass_matrix_diagonal() {
    let arm = lin2010();
    let (q, qd, tau) = ([0.3, 0.8, -0.2], [0.4, -0.3, 0.9], [1.0, -2.0, 0.5]);
    let armature = [0.135, 0.135, 0.05];
    let mut data = Data::new(&arm);
    let z = [0.0; 3];
    let h = crate::inverse_dynamics(&arm, &mut data, &q, &qd, &z).unwrap().to_vec();
    crba_unchecked(&arm, &mut data, &q);
    let mut m = nalgebra::DMatrix::from_column_slice(3, 3, &data.m);
    for i in 0..3 {
        m[(i, i)] += armature[i];
    }
    let rhs = nalgebra::DVector::from_iterator(3, (0..3).map(|i| tau[i] - h[i]));
    let want = m.cholesky().unwrap().solve(&rhs);
    aba_unchecked(&arm, &mut data, &q, &qd, &tau, None, Some(&armature));
    for i in 0..3 {
        assert!((data.qdd[i] - want[i]).abs() < 1e-10, "{} vs {}", data.qdd[i], want[i]);
    }
}

#[test]
fn zero_order_hold_at_the_controller_rate() {
    let arm = lin2010();
    let mut sim = Simulation::new(seed_reference(), pd_tuned(&arm, ModelChoice::Wet, 2.0), 3, 0.2, 1e-3);
    sim.controller.period = 0.01;
    let run = simulate(&arm, &sim, None).unwrap();
    for k in 0..run.t.len() {
        let tick = k - k % 10;
        assert_eq!(&run.tau[3 * k..3 * k + 3], &run.tau[3 * tick..3 * tick + 3], "sample {k}");
    }
    assert_ne!(&run.tau[0..3], &run.tau[30..33]);
    sim.controller.period = 0.0015;
    assert!(matches!(simulate(&arm, &sim, None), Err(Error::Value { arg, .. }) if arg == "controller.period"));
}

#[test]
fn references_have_consistent_derivatives() {
    let spline = Reference::waypoints(&[0.0, 0.5, 1.2, 2.0], &[vec![0.0, 1.0], vec![0.4, -0.2], vec![-0.3, 0.5], vec![0.1, 0.1]], 2)
        .unwrap();
    let quintic = Reference::Quintic { start: vec![0.0, 1.0], goal: vec![1.0, -1.0], t_start: 0.2, move_time: 1.5 };
    let sines = Reference::Sines {
        offset: vec![0.1, 0.0],
        terms: vec![
            vec![Sine { amplitude: 0.3, frequency: 0.5, phase: 0.2 }, Sine { amplitude: 0.1, frequency: 2.0, phase: 0.0 }],
            vec![],
        ],
    };
    let h = 1e-5;
    for r in [&spline, &quintic, &sines] {
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        let (mut qp, mut qdp, mut qm, mut qdm) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
        for k in 1..40 {
            let t = 0.0537 * k as f64;
            r.eval(t, &mut q, &mut qd, &mut qdd);
            r.eval(t + h, &mut qp, &mut qdp, &mut [0.0; 2]);
            r.eval(t - h, &mut qm, &mut qdm, &mut [0.0; 2]);
            for i in 0..2 {
                assert!(((qp[i] - qm[i]) / (2.0 * h) - qd[i]).abs() < 1e-6, "{r:?} t={t} q̇");
                assert!(((qdp[i] - qdm[i]) / (2.0 * h) - qdd[i]).abs() < 1e-5, "{r:?} t={t} q̈");
            }
        }
    }
    // the spline passes through its waypoints and starts and ends at rest
    let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    spline.eval(1.2, &mut q, &mut qd, &mut qdd);
    assert!((q[0] + 0.3).abs() < 1e-12 && (q[1] - 0.5).abs() < 1e-12);
    spline.eval(0.0, &mut q, &mut qd, &mut qdd);
    assert_eq!(qd, [0.0; 2]);
    quintic.eval(1.7, &mut q, &mut qd, &mut qdd);
    assert!((q[0] - 1.0).abs() < 1e-12 && qd[0].abs() < 1e-12);
    let bad = Reference::waypoints(&[0.0, 1.0, 1.0], &[vec![0.0], vec![1.0], vec![2.0]], 1);
    assert!(matches!(bad, Err(Error::Value { arg, message }) if arg == "reference.t" && message.contains("increase")));
}

#[test]
fn waypoint_splines_start_and_stop_at_rest_without_an_acceleration_step() {
    // #14: the clamped spline's acceleration jumped at both ends (0.72 → 0 rad/s² on a
    // 4-joint arm): now velocity and acceleration are zero at the first and last waypoint,
    // and the spline passes through every waypoint with continuous acceleration
    let cases: [(&[f64], &[f64]); 4] = [
        (&[0.0, 2.0], &[0.3, -0.4]),
        (&[0.0, 0.5, 1.2, 2.0], &[0.0, 0.4, -0.3, 0.1]),
        (&[0.0, 0.1, 3.0, 3.05, 4.0], &[1.0, 1.2, -2.0, -2.1, 0.5]),
        (&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], &[0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0]),
    ];
    for (t, y) in cases {
        let s = Spline::rest_to_rest(t, y);
        for (tk, yk) in t.iter().zip(y) {
            assert!((s.eval(*tk).0 - yk).abs() < 1e-12, "{t:?}: through ({tk}, {yk})");
        }
        let n = t.len();
        for end in [t[0], t[n - 1]] {
            let (_, v, a) = s.eval(end);
            assert!(v.abs() < 1e-12 && a.abs() < 1e-12, "{t:?} at {end}: v {v}, a {a}");
            // and just inside: no step (the acceleration goes to zero continuously)
            let inside = if end == t[0] { end + 1e-7 } else { end - 1e-7 };
            let peak = s.m.iter().fold(0.0f64, |p, m| p.max(m.abs()));
            assert!(s.eval(inside).2.abs() < 1e-5 * peak, "{t:?}: acceleration step at {end}");
        }
        // C²: the acceleration is continuous at every knot
        for tk in &s.t[1..s.t.len() - 1] {
            let (a0, a1) = (s.eval(tk - 1e-9).2, s.eval(tk + 1e-9).2);
            assert!((a0 - a1).abs() < 1e-5 * (1.0 + a0.abs()), "{t:?}: acceleration jumps at {tk}");
        }
    }
}

#[test]
fn a_diverging_run_names_the_time_and_the_joint() {
    let arm = lin2010();
    // stiff gains at a 20 ms step: explicit integration blows up
    let mut sim = Simulation::new(seed_reference(), pd(ModelChoice::Wet, 1e5, 0.0), 3, 5.0, 0.02);
    sim.controller.period = 0.02;
    sim.initial = Some((vec![0.5, 0.0, 0.5], vec![0.0; 3]));
    match simulate(&arm, &sim, None) {
        Err(Error::Simulation { time, message }) => {
            assert!(time > 0.0 && time < 5.0);
            assert!(message.contains("joint") && message.contains('\''), "{message}");
        }
        other => panic!("expected a simulation error, got {other:?}"),
    }
}

#[test]
fn spec_defaults_and_errors() {
    let arm = lin2010();
    let spec: SimulationSpec = toml::from_str(
        r#"
        duration = 2.0
        [reference]
        kind = "sine"
        amplitude = [0.5, 0.3, 0.5]
        frequency = 0.25
        [controller]
        kind = "pd_feedforward"
        "#,
    )
    .unwrap();
    let sim = spec.build(&arm).unwrap();
    assert_eq!(sim.samples(), 2001);
    assert_eq!(sim.controller.period, 1e-3);
    // default gains: critically damped at 5 Hz on each joint's inertia
    let w = std::f64::consts::TAU * 5.0;
    assert!((sim.controller.kd[0] / sim.controller.kp[0] - 2.0 / w).abs() < 1e-12);
    let mut bad = spec.clone();
    bad.controller.as_mut().unwrap().kp = Some(PerJointAlias::Each(vec![1.0, 2.0]));
    assert!(matches!(bad.build(&arm), Err(Error::Value { arg, .. }) if arg == "controller.kp"));
    let mut bad = spec.clone();
    bad.dt = Some(-1e-3);
    assert!(matches!(bad.build(&arm), Err(Error::Value { arg, .. }) if arg == "dt"));
    let mut bad = spec;
    bad.controller.as_mut().unwrap().model = Some("moist".into());
    assert!(matches!(bad.build(&arm), Err(Error::Value { arg, message }) if arg == "controller.model" && message.contains("\"wet\"")));
    assert!(toml::from_str::<SimulationSpec>("[reference]\nkind = \"sine\"\namplitude = 1.0\nfrequency = 1.0\nphaze = 0.0").is_err());
}

use crate::io::simulation::PerJoint as PerJointAlias;

#[test]
fn the_model_files_simulation_table_is_checked_at_load() {
    let text = crate::io::BUILTIN.iter().find(|(n, _)| *n == "lin2010").unwrap().1;
    assert!(crate::io::load_str(text, "lin2010.toml").is_ok());
    let bad = text.replace("bandwidth = 5.0", "bandwidth = -5.0");
    match crate::io::load_str(&bad, "lin2010.toml") {
        Err(Error::Model { field, line: Some(line), .. }) => {
            assert_eq!(field, "simulation.controller.bandwidth");
            assert!(bad.lines().nth(line - 1).unwrap().contains("bandwidth"), "line {line}");
        }
        other => panic!("expected a model error, got {other:?}"),
    }
    let bad = text.replace("amplitude = [0.8, 0.5, 0.8]", "amplitude = [0.8, 0.5]");
    assert!(matches!(crate::io::load_str(&bad, "x"), Err(Error::Model { field, .. }) if field == "simulation.reference.amplitude"));
}

#[test]
fn impossible_step_counts_and_records_are_errors_naming_the_argument() {
    let arm = lin2010();
    let run = |duration: f64, dt: f64, period: f64| {
        let mut c = pd(ModelChoice::Wet, 40.0, 2.5);
        c.period = period;
        Simulation::new(seed_reference(), c, 3, duration, dt).check(&arm)
    };
    // dt 1e-18 over 10 s: 1e19 steps, which `as usize` saturated; now refused by name
    let e = run(10.0, 1e-18, 1e-18).unwrap_err().to_string();
    assert!(e.starts_with("dt: ") && e.contains("more than a run may take"), "{e}");
    // 1e9 s at 1 ms: 1e12 steps
    let e = run(1e9, 1e-3, 1e-3).unwrap_err().to_string();
    assert!(e.starts_with("dt: "), "{e}");
    // fewer steps but too much to record: says how much it would need
    let e = run(2e5, 1e-3, 1e-3).unwrap_err().to_string();
    assert!(e.starts_with("duration: the run would record 200000001 samples of 49 numbers, 78.4 GB"), "{e}");
    // a controller slower than the run (rate 1e-300 Hz)
    let e = run(1.0, 1e-3, 1e300).unwrap_err().to_string();
    assert!(e.starts_with("controller.period: ") && e.contains("longer than the run"), "{e}");
    assert!(run(1.0, 1e-3, 1e-3).is_ok());
}

#[test]
fn the_feedforward_taken_ahead_is_the_one_state_feedforward_at_each_tick() {
    use control::{Ahead, ControllerState, Feedforward};
    // 3 samples per tick, and a last sample (1000) off the tick grid; drives with rotor
    // inertia and friction, whose terms the feedforward also carries
    let arm = lin2010();
    let (dt, ticks, samples) = (1e-3, 3, 1001);
    let drive = Actuator { gear_ratio: 50.0, rotor_inertia: 2e-5, viscous: 0.3, coulomb: 0.4, ..Actuator::IDEAL };
    let actuators = vec![drive; 3];
    let reference = seed_reference();
    let mut ctl_spec = pd(ModelChoice::Wet, 0.0, 0.0);
    ctl_spec.period = ticks as f64 * dt;
    let mut ctl = ControllerState::new(|_| &ctl_spec, &arm, Data::new(&arm), Kernels::SCALAR);
    let mut ahead = Ahead::new(3, dt, ticks, samples);
    let period = ticks as f64 * dt;
    let (mut qf, mut qdf, mut qddf) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let (mut one, mut taken) = ([0.0; 3], [0.0; 3]);
    let z = [0.0; 3];
    let mut k = 0;
    let mut checked = 0;
    loop {
        reference.eval(k as f64 * dt + 0.5 * period, &mut qf, &mut qdf, &mut qddf);
        ctl.command(&z, &z, (&z, &z, &z), Feedforward::At(&qf, &qdf, &qddf), &actuators, period, &mut one);
        let tick = ahead.at(k, &reference, ctl.feedforward_model(), &actuators);
        assert_eq!((tick.q, tick.qd, tick.qdd), (&qf[..], &qdf[..], &qddf[..]), "the point of the tick at sample {k}");
        let ff = tick.feedforward();
        ctl.command(&z, &z, (&z, &z, &z), ff, &actuators, period, &mut taken);
        for i in 0..3 {
            assert!((one[i] - taken[i]).abs() <= 1e-12 * (1.0 + one[i].abs()), "sample {k}, joint {i}: {} against {}", taken[i], one[i]);
        }
        checked += 1;
        if k + 1 >= samples {
            break;
        }
        k = (k + ticks).min(samples - 1);
    }
    // every tick, over several blocks, and the last sample's
    assert_eq!(checked, 335);
    // without a model-based feedforward the tick gives its point only
    let pid = Controller { law: Law::Pid, ..ctl_spec.clone() };
    let ctl = ControllerState::new(|_| &pid, &arm, Data::new(&arm), Kernels::SCALAR);
    assert!(ctl.feedforward_model().is_none());
    assert!(ahead.at(0, &reference, ctl.feedforward_model(), &actuators).tau.is_none());
}

#[test]
fn a_reference_that_overflows_is_reported_at_its_tick() {
    // q̈_r = -A ω² sin: finite until t ω² A overflows; here from the first tick
    let arm = lin2010();
    let reference = Reference::sine(&[1e300, 0.1, 0.1], &[1e6, 0.2, 0.2], &[0.0; 3], &[0.0; 3]);
    let mut sim = Simulation::new(reference, pd(ModelChoice::Wet, 10.0, 1.0), 3, 0.5, 1e-3);
    sim.initial = Some((vec![0.0; 3], vec![0.0; 3]));
    match simulate(&arm, &sim, None) {
        Err(Error::Simulation { time, message }) => {
            assert!(message.contains("not finite"), "{message}");
            assert!(time < 1e-9, "reported at {time}");
        }
        other => panic!("expected a simulation error, got {:?}", other.map(|r| r.t.len())),
    }
}

#[test]
fn reference_rows_are_each_times_evaluation() {
    // a sample time per SIMD lane gives the bits of one time at a time, for every kind of
    // reference, with a last group of lanes only partly used (37 times)
    let two_terms = Reference::Sines {
        offset: vec![0.1, -0.2],
        terms: vec![
            vec![Sine { amplitude: 0.8, frequency: 0.2, phase: 0.3 }, Sine { amplitude: 0.1, frequency: 1.7, phase: -1.0 }],
            vec![Sine { amplitude: 0.5, frequency: 0.25, phase: 0.0 }],
        ],
    };
    let quintic = Reference::Quintic { start: vec![0.0, 1.0], goal: vec![1.0, -0.5], t_start: 0.5, move_time: 2.0 };
    let waypoints = Reference::waypoints(&[0.0, 1.0, 2.5], &[vec![0.0, 0.0], vec![0.5, -0.3], vec![0.2, 0.4]], 2).unwrap();
    let times: Vec<f64> = (0..37).map(|k| k as f64 * 0.0937 - 0.2).collect();
    for reference in [seed_reference(), two_terms, quintic, waypoints] {
        let n = reference.dof();
        let z = || vec![0.0; times.len() * n];
        let (mut q, mut qd, mut qdd) = (z(), z(), z());
        reference.eval_rows(&times, &mut q, &mut qd, &mut qdd);
        let (mut q1, mut qd1, mut qdd1) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (k, &t) in times.iter().enumerate() {
            reference.eval(t, &mut q1, &mut qd1, &mut qdd1);
            for (rows, one) in [(&q, &q1), (&qd, &qd1), (&qdd, &qdd1)] {
                let row = &rows[k * n..(k + 1) * n];
                assert!(row.iter().zip(one).all(|(a, b)| a.to_bits() == b.to_bits()), "t = {t}: {row:?} against {one:?}");
            }
        }
        // and a run's samples through the blocks of `SampleRefs`, from any sample on
        let mut refs = reference::SampleRefs::new(n, 1e-3);
        for k in [0, 1, 127, 128, 129, 300, 5] {
            reference.eval(k as f64 * 1e-3, &mut q1, &mut qd1, &mut qdd1);
            let (a, b, c) = refs.at(&reference, k);
            assert_eq!((a, b, c), (&q1[..], &qd1[..], &qdd1[..]), "sample {k}");
        }
    }
}
