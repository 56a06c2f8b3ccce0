"""Controlled simulation through the Python API and the command line: exact feedforward
tracks, the dry model tracks worse in water, energy is kept in vacuum, limits hold, the
breakdown sums to the torque, CSV round-trips, plots are written, bad inputs exit 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hydroarm as ha
from hydroarm import simulation as sim
from cliutil import run_cli
from hydroarm.cli import main


@pytest.fixture(scope="module")
def arm():
    return ha.load("lin2010")




def energy(arm, q, qd):
    """Kinetic plus potential energy (J) of a dry arm with its payload, per sample."""
    m = arm.mass_matrix(q)
    kinetic = 0.5 * np.einsum("ni,nij,nj->n", qd, m, qd)
    frames = arm.forward_kinematics(q)  # (N, n+1, 4, 4)
    g = np.array(arm.gravity_vector)
    potential = np.zeros(len(q))
    for i, link in enumerate(arm.links()):
        c = frames[:, i, :3, :3] @ np.array(link["com"]) + frames[:, i, :3, 3]
        potential -= link["mass"] * c @ g
    p = arm.payload()
    if p is not None:
        c = frames[:, -1, :3, :3] @ np.array(p["com"]) + frames[:, -1, :3, 3]
        potential -= p["mass"] * c @ g
    return kinetic, kinetic + potential


def test_exact_wet_feedforward_tracks_below_1e5_and_dry_is_worse(arm):
    # the model file's experiment: PD + wet feedforward, controller and RK4 at 1 ms, 10 s
    wet = ha.simulate(arm)
    assert wet.period == pytest.approx(1e-3) and wet.t[1] == pytest.approx(1e-3) and wet.t[-1] == pytest.approx(10.0)
    assert np.allclose(wet.q[0], wet.q_ref[0]) and np.allclose(wet.qd[0], wet.qd_ref[0])
    e_wet = np.abs(wet.error).max()
    assert e_wet < 1e-5
    dry = ha.simulate(arm, controller=sim.PDFeedforward(model="dry"))
    none = ha.simulate(arm, controller=sim.PDFeedforward(model="none"))
    e_dry, e_none = np.abs(dry.error).max(), np.abs(none.error).max()
    # the ablation the seed's argument rests on: the dry model misses buoyancy, added mass, drag
    assert e_dry > 100 * e_wet
    assert e_none > e_dry
    # in air the dry model is the exact one
    air = arm.with_fluid(None)
    assert np.abs(ha.simulate(air, controller=sim.PDFeedforward(model="dry")).error).max() < 1e-5


def test_energy_is_kept_in_vacuum_without_torque(arm):
    dry = arm.with_fluid(None)
    common = dict(duration=10.0, initial_q=[0.3, 0.9, -0.4], initial_qd=[1.0, -0.5, 2.0], record_terms=False)
    free = sim.PDFeedforward(kp=0.0, kd=0.0, model="none")
    rk = ha.simulate(dry, controller=free, dt=1e-3, **common)
    assert not rk.tau.any()
    kinetic, e = energy(dry, rk.q, rk.qd)
    scale = max(abs(e[0]), kinetic.max())  # 12.9 J
    assert np.abs(e - e[0]).max() / scale < 1e-6  # measured 3.9e-11
    # Dormand-Prince bounds each step's local error, not the energy: over the run the drift is
    # a steady multiple of rtol (tolerance proportionality). Measured, atol = rtol, steps ending
    # on 10 Hz ticks, the 1 ms samples from the dense output: drift 7.9e-7 and 9.2e-10 (7.9 and
    # 9.2 rtol) at rtol 1e-7 and 1e-10, in 411 and 1515 steps; largest q error against RK4 at
    # 0.25 ms 2.0e-5 and 1.3e-8 (198 and 128 rtol). Bounds about 3 times those ratios.
    slow = sim.PDFeedforward(kp=0.0, kd=0.0, model="none", rate=10.0)
    q_ref = ha.simulate(dry, controller=slow, dt=2.5e-4, **common).q[::4]
    drift = {}
    for tol in (1e-7, 1e-10):
        dp = ha.simulate(dry, integrator="dopri5", rtol=tol, atol=tol, controller=slow, dt=1e-3, **common)
        assert dp.steps < rk.steps and len(dp.t) == len(rk.t)
        _, e = energy(dry, dp.q, dp.qd)
        drift[tol] = np.abs(e - e[0]).max() / scale
        assert drift[tol] < 30 * tol, (tol, drift[tol])
        assert np.abs(dp.q - q_ref).max() < 600 * tol
    # 1000 times tighter, the drift is more than 100 times smaller (measured 860)
    assert drift[1e-7] > 100 * drift[1e-10]


def test_torque_and_speed_limits_are_respected(arm):
    limits = np.array([2.0, 12.0, 5e-4])
    run = ha.simulate(
        arm, duration=4.0, initial_q=[0.5, 0.2, 0.5],
        actuator=sim.Actuator(torque_limit=limits.tolist(), speed_limit=1.0),
    )
    assert (np.abs(run.tau) <= limits).all()
    assert (np.abs(run.tau) == limits).any(axis=0).all(), "every joint should saturate in this test"
    pushing = (np.abs(run.qd) >= 1.0) & (run.tau * run.qd > 0)
    assert not pushing.any()


def test_breakdown_sums_to_the_torque_with_real_drives(arm):
    run = ha.simulate(
        arm, duration=2.0,
        actuator=sim.Actuator(gear_ratio=100.0, rotor_inertia=1.35e-5, viscous=0.1, coulomb=0.5),
    )
    assert list(run.terms) == list(ha.simulation.BREAKDOWN_NAMES)
    total = sum(run.terms.values())
    assert np.allclose(total, run.tau, rtol=1e-9, atol=1e-9)
    assert np.abs(run.terms["rotor_inertia"]).max() > 0.01 and np.abs(run.terms["friction"]).max() > 0.4
    assert np.abs(run.terms["added_mass"]).max() > 0 and np.abs(run.terms["drag"]).max() > 0
    # with the drives' terms in the feedforward the tracking stays exact
    assert np.abs(run.error).max() < 1e-5


def test_controllers_and_references(arm):
    quintic = sim.Quintic(start=[0.0, 0.5, 0.0], goal=[1.0, 1.2, -0.5], move_time=1.5, t_start=0.25)
    ct = ha.simulate(arm, reference=quintic, controller=sim.ComputedTorque(model="wet"), duration=3.0)
    assert np.abs(ct.error).max() < 1e-4
    assert np.allclose(ct.q_ref[-1], [1.0, 1.2, -0.5]) and np.allclose(ct.qd_ref[-1], 0.0)
    # PID compensating weight and buoyancy holds the goal, from a start off the reference
    pid = ha.simulate(arm, reference=quintic, controller=sim.PID(model="wet"), duration=6.0, initial_q=[0.1, 0.4, 0.1])
    assert np.abs(pid.error[-1]).max() < 1e-3
    sines = sim.Sines(terms=[[(0.3, 0.2, 0.0), (0.1, 1.0, 0.5)], [(0.2, 0.3, 0.0)], []], offset=[0.0, 0.8, 0.0])
    run = ha.simulate(arm, reference=sines, duration=1.0)
    assert np.abs(run.error).max() < 1e-5 and np.allclose(run.q_ref[:, 2], 0.0)
    # a controller at 100 Hz holds its torque for ten 1 ms samples
    slow = ha.simulate(arm, reference=sines, controller=sim.PDFeedforward(rate=100.0), duration=0.1)
    assert np.array_equal(slow.tau[:10], np.repeat(slow.tau[:1], 10, axis=0)) and not np.array_equal(slow.tau[0], slow.tau[10])


def test_results_keep_their_values_while_later_runs_reuse_the_memory(arm):
    # a run's arrays sit on memory the core takes back when Python frees them (for the next
    # run to fill); arrays still alive must never be handed out: keep some of a run (a view
    # too), free the rest, run again, and the kept ones are unchanged
    # (3 s at 1 kHz: series of 72 kB, large enough to be kept)
    first = ha.simulate(arm, duration=3.0, dt=1e-3)
    kept_q, kept_terms, view = first.q, first.terms["drag"], first.tau[::7, 1]
    copies = kept_q.copy(), kept_terms.copy(), view.copy()
    del first
    other = arm.with_fluid(None)
    for _ in range(3):
        later = ha.simulate(other, duration=3.0, dt=1e-3, reference=ha.Sine(amplitude=0.4, frequency=0.7))
        assert later.q.shape == kept_q.shape
        del later
    np.testing.assert_array_equal(kept_q, copies[0])
    np.testing.assert_array_equal(kept_terms, copies[1])
    np.testing.assert_array_equal(view, copies[2])
    # and the arrays are ordinary: writeable, shaped (N, n), the times (N,)
    again = ha.simulate(arm, duration=3.0, dt=1e-3)
    again.q[0, 0] = 1.5
    assert again.q[0, 0] == 1.5 and again.t.shape == (3001,) and again.q.shape == (3001, arm.dof)


def test_bad_inputs_name_the_field(arm):
    with pytest.raises(ValueError, match="^duration: must be positive"):
        ha.simulate(arm, duration=-1.0)
    with pytest.raises(ValueError, match="^dt: must be positive"):
        ha.simulate(arm, dt=0.0)
    with pytest.raises(ValueError, match="reference.amplitude: expected 3 values"):
        ha.simulate(arm, reference=sim.Sine([0.1, 0.2], 0.5))
    with pytest.raises(ValueError, match="controller.kp"):
        ha.simulate(arm, controller=sim.PDFeedforward(kp=[1.0, 2.0]))
    with pytest.raises(ValueError, match="controller.period: must be a whole multiple"):
        ha.simulate(arm, controller=sim.PDFeedforward(rate=1500.0))
    with pytest.raises(ValueError, match="reference.t: times must increase"):
        ha.simulate(arm, reference=sim.Waypoints([0.0, 1.0, 1.0], np.zeros((3, 3))))
    with pytest.raises(ValueError, match="controller.model"):
        ha.simulate(arm, controller=sim.ComputedTorque(model="none"))
    with pytest.raises(ValueError, match="actuator.rotor_inertia: joint 1: must be non-negative and finite"):
        ha.simulate(arm, actuator=sim.Actuator(rotor_inertia=[np.inf, 0.0, 0.0]))
    with pytest.raises(ValueError, match="actuator.torque_limit: joint 2: must be positive"):
        ha.simulate(arm, actuator=sim.Actuator(torque_limit=[1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="initial_q: expected shape"):
        ha.simulate(arm, initial_q=[0.0, 0.0])


def test_divergence_names_time_and_joint(arm):
    with pytest.raises(ha.SimulationError, match=r"t = .* joint \d '\w+'"):
        ha.simulate(arm, controller=sim.PDFeedforward(kp=1e5, kd=0.0, rate=50.0), dt=0.02, duration=5.0, initial_q=[0.5, 0.0, 0.5])


def test_progress_is_reported_and_can_stop_the_run(arm):
    seen = []
    ha.simulate(arm, duration=1.0, progress=seen.append)
    assert seen == sorted(seen) and seen[-1] == pytest.approx(1.0) and 50 <= len(seen) <= 101

    def stop(f):
        if f > 0.5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        ha.simulate(arm, duration=1.0, progress=stop)


def test_ctrl_c_stops_a_run_without_a_callback():
    """Without a progress callback the run still looks for Ctrl-C (at most every 50 ms): a
    SIGINT stops a run of about a minute (stiff drives under Dormand–Prince) at once."""
    import signal
    import subprocess
    import sys
    import time

    code = (
        "import hydroarm as ha\n"
        "arm = ha.load('lin2010')\n"
        "print('started', flush=True)\n"
        "ha.simulate(arm, duration=20.0, dt=0.01, controller={'kind': 'pd_feedforward', 'rate': 100.0},\n"
        "            integrator='dopri5', rtol=1e-6, atol=1e-8, actuator={'viscous': 1e3}, record_terms=False)\n"
        "print('finished', flush=True)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "started"
        time.sleep(1.0)  # well inside the run
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        elapsed = time.monotonic() - t0
    finally:
        proc.kill()
    assert "finished" not in out and "KeyboardInterrupt" in err, err[-500:]
    assert elapsed < 10, f"stopped {elapsed:.1f} s after the signal"


def test_csv_round_trips(arm, tmp_path):
    run = ha.simulate(arm, duration=0.5)
    run.to_csv(tmp_path / "run.csv")
    back = sim.SimulationResult.from_csv(tmp_path / "run.csv")
    assert back.joint_names == run.joint_names
    for field in ("t", "q", "qd", "qdd", "tau", "q_ref", "qd_ref", "qdd_ref"):
        assert np.array_equal(getattr(back, field), getattr(run, field)), field
    assert back.terms.keys() == run.terms.keys()
    assert all(np.array_equal(back.terms[k], run.terms[k]) for k in run.terms)


def test_waypoints_from_csv(arm, tmp_path):
    good = tmp_path / "wp.csv"
    good.write_text("t,shoulder,elbow,wrist\n0,0,0.5,0\n1,0.5,0.8,0.2\n2.5,0.2,0.6,-0.3\n")
    wp = sim.Waypoints.from_csv(good, arm.joint_names)
    run = ha.simulate(arm, reference=wp, duration=3.0)
    assert np.allclose(run.q_ref[1000], [0.5, 0.8, 0.2]) and np.abs(run.error).max() < 1e-5
    missing = tmp_path / "missing.csv"
    missing.write_text("t,shoulder,elbow\n0,0,0\n1,1,1\n")
    with pytest.raises(ValueError, match="missing column 'wrist'"):
        sim.Waypoints.from_csv(missing, arm.joint_names)
    backwards = tmp_path / "backwards.csv"
    backwards.write_text("t,q1,q2,q3\n0,0,0,0\n1,1,1,1\n0.5,0,0,0\n")
    with pytest.raises(ValueError, match=r"backwards.csv:4: time must increase"):
        sim.Waypoints.from_csv(backwards, arm.joint_names)


def test_cli_writes_everything(capsys, tmp_path):
    out = tmp_path / "out"
    rc, stdout, err = run_cli(capsys, "simulate", "lin2010", "--duration", "2", "--out", str(out))
    assert rc == 0, err
    names = ["air.csv", "water.csv", "summary.json"] + [f"{p}.{x}" for p in ("torque", "breakdown", "tracking_error") for x in ("png", "svg")]
    for name in names:
        assert (out / name).stat().st_size > 1000, name
    for p in ("torque", "breakdown", "tracking_error"):
        assert (out / f"{p}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert "<svg" in (out / f"{p}.svg").read_text()[:2000]
    assert not list(out.glob(".*.tmp"))
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["joints"]) == {"shoulder", "elbow", "wrist"}
    elbow = summary["joints"]["elbow"]
    assert elbow["tau_peak_ratio"] == pytest.approx(elbow["tau_peak_water"] / elbow["tau_peak_air"])
    assert elbow["error_peak_water"] < 1e-5
    assert "peak air" in stdout and "shoulder" in stdout and "ratio" in stdout
    air = sim.SimulationResult.from_csv(out / "air.csv")
    assert air.t[-1] == pytest.approx(2.0)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--duration", "-1"], "--duration: must be a positive"),
        (["--dt", "0"], "--dt: must be a positive"),
        (["--dt", "0.0015"], "duration: must be a whole number of steps"),
        (["--dt", "0.002", "--rate", "1500"], "controller.period"),
        (["--trajectory", "MISSING"], "missing column 'wrist'"),
        (["--trajectory", "BACKWARDS"], "time must increase"),
        (["--feedforward", "moist"], "invalid choice"),
    ],
)
def test_cli_bad_inputs_exit_2_with_one_line(capsys, tmp_path, args, message):
    (tmp_path / "missing.csv").write_text("t,shoulder,elbow\n0,0,0\n1,1,1\n")
    (tmp_path / "backwards.csv").write_text("t,q1,q2,q3\n0,0,0,0\n1,1,1,1\n0.5,0,0,0\n")
    args = [str(tmp_path / "missing.csv") if a == "MISSING" else str(tmp_path / "backwards.csv") if a == "BACKWARDS" else a for a in args]
    out = tmp_path / "out"
    rc, stdout, err = run_cli(capsys, "simulate", "lin2010", "--out", str(out), *args)
    assert rc == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1 or "usage:" in err
    assert not out.exists()


def test_a_run_that_fails_midway_leaves_the_output_folder_as_it_was(tmp_path, capsys, monkeypatch):
    # the files are staged and moved in only when all are written: a failure in the plots
    # (after the CSVs and the summary) leaves neither new files nor a staging folder, and
    # keeps what the folder held
    from hydroarm import plots

    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "water.csv").write_text("old")

    def broken(*a, **k):
        raise RuntimeError("plotting failed")

    monkeypatch.setattr(plots, "tracking_error", broken)
    with pytest.raises(RuntimeError, match="plotting failed"):
        main(["simulate", "lin2010", "--duration", "0.2", "--out", str(out)])
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "water.csv"]
    assert (out / "water.csv").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"], "no staging folder left"
    # and a run that succeeds replaces its own files, keeping the others
    monkeypatch.undo()
    rc, _, _ = run_cli(capsys, "simulate", "lin2010", "--duration", "0.2", "--out", str(out), "--no-plots")
    assert rc == 0
    assert (out / "notes.txt").read_text() == "mine" and (out / "water.csv").read_text() != "old"
