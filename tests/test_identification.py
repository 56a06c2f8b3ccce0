"""Identification (#15): the inertial regressor against Pinocchio's, the exactness of the
linear model, fits of synthetic logs (within three standard errors of the truth, standard
errors shrinking as 1/√N, unidentifiable combinations reported), fit → model file →
simulate, the excitation designer, and the command line."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pinocchio as pin
import pytest

import hydroarm as ha
from arms import random_arm, random_state, pinocchio_model
from hydroarm.identification import Log, LinearModel, design_excitation, identify, _fourier
from hydroarm.parameters import ParameterError, get_parameter, with_parameters

GROUPS = ["inertial", "cd", "ca", "friction"]


def fourier_log(arm, duration, rng, q_noise=0.0, tau_noise=0.0, dt=0.002, harmonics=4, derivatives=False):
    """A log along a random Fourier trajectory, torques from the arm's own inverse dynamics
    (no simulation), with white noise on positions and torques."""
    n = arm.dof
    a, b = rng.normal(0, 0.25, (n, harmonics)), rng.normal(0, 0.25, (n, harmonics))
    t = np.arange(0, duration, dt)
    q, qd, qdd = _fourier(np.array([0.0, 0.8, 0.0][:n] + [0.0] * max(0, n - 3)), a, b, 0.1, t)
    tau = arm.inverse_dynamics(q, qd, qdd)
    log = Log(t=t, q=q + rng.normal(0, q_noise, q.shape), tau=tau + rng.normal(0, tau_noise, tau.shape))
    if derivatives:
        log.qd, log.qdd = qd, qdd
    return log


# ----------------------------------------------------------------------------- the regressor


@pytest.mark.parametrize("n", [1, 3, 6])
def test_regressor_columns_equal_pinocchios(n):
    # Y Δπ is the torque of an inertia change Δπ: the same in Pinocchio once Δπ, given in
    # hydroarm's link frame, is moved to Pinocchio's joint frame (the link sits at post_i)
    rng = np.random.default_rng(40 + n)
    spec = random_arm(rng, n, "mdh", payload=False)
    arm = ha.loads(spec.to_toml(), name=spec.name)
    model, frames = pinocchio_model(spec)
    data = model.createData()
    for _ in range(3):
        q, qd, qdd = random_state(rng, spec)
        Y = arm.regressor(q, qd, qdd)
        Yp = np.asarray(pin.computeJointTorqueRegressor(model, data, q, qd, qdd)).reshape(n, 10 * n)
        assert Y.shape == Yp.shape == (n, 10 * n)
        for i in range(n):
            for k in range(10):
                # (moving an inertia is linear in its parameters: difference two with mass)
                base = np.array([1.0, 0, 0, 0, 1, 0, 1, 0, 0, 1])
                dpi = base.copy()
                dpi[k] += 1.0
                post = model.frames[frames[i]].placement
                moved = [pin.Inertia.FromDynamicParameters(p).se3Action(post).toDynamicParameters() for p in (dpi, base)]
                dpin = moved[0] - moved[1]
                np.testing.assert_allclose(Y[:, 10 * i + k], Yp[:, 10 * i:10 * i + 10] @ dpin, rtol=1e-9, atol=1e-9)


def test_regressor_times_parameters_is_the_torque_in_vacuum():
    for name in ("lin2010", "alpha5", "oberon7"):
        arm = ha.load(name)
        rng = np.random.default_rng(7)
        q, qd, qdd = (rng.normal(size=(20, arm.dof)) for _ in range(3))
        Y = arm.regressor(q, qd, qdd)
        assert Y.shape == (20, arm.dof, 10 * arm.dof)
        tau = Y @ arm.inertial_parameters().ravel()
        np.testing.assert_allclose(tau, arm.with_fluid(None).inverse_dynamics(q, qd, qdd), rtol=1e-11, atol=1e-11)
    assert list(ha.INERTIAL_PARAMETER_NAMES) == ["mass", "mx", "my", "mz", "ixx", "ixy", "iyy", "ixz", "iyz", "izz"]
    with pytest.raises(ha.ModelError, match="fixed base"):
        v = ha.load("bluerov2_alpha5")
        v.regressor(np.r_[np.zeros(3), 0, 0, 0, 1, np.zeros(v.dof)], np.zeros(v.nv), np.zeros(v.nv))


# ----------------------------------------------------------------------------- parameters


def test_with_parameters_sets_coefficients_and_refuses_unknown_names():
    arm = ha.load("lin2010")
    assert get_parameter(arm, "cd") == 1.2 and get_parameter(arm, "ca") == 1.0
    wet = with_parameters(arm, {"cd": 1.5, "elbow.cylinder1.ca": 0.5, "wrist.viscous": 0.2})
    assert get_parameter(wet, "cd") == 1.5
    assert get_parameter(wet, "elbow.cd") == 1.5 and get_parameter(wet, "elbow.cylinder1.ca") == 0.5
    assert get_parameter(wet, "wrist.viscous") == 0.2
    # the torque is affine in Cd: half the step, half the change
    q, qd = np.array([0.3, 0.9, -0.4]), np.array([0.8, -0.6, 0.7])
    t0, t1, t2 = (with_parameters(arm, {"cd": c}).drag(q, qd) for c in (1.0, 1.5, 2.0))
    np.testing.assert_allclose(t1 - t0, 0.5 * (t2 - t0), rtol=1e-12, atol=1e-14)
    with pytest.raises(ParameterError, match="link 'elbow' has no parameter 'colour'"):
        with_parameters(arm, {"elbow.colour": 1.0})
    with pytest.raises(ParameterError, match="no such parameter"):
        with_parameters(arm, {"colour": 1.0})
    with pytest.raises(ParameterError, match="counted from 1"):
        with_parameters(arm, {"elbow.cylinder9.cd": 1.0})
    with pytest.raises(ha.ModelError, match="ca"):
        with_parameters(arm, {"ca": -1.0})
    with pytest.raises(ParameterError, match="not finite"):
        with_parameters(arm, {"cd": float("nan")})


def test_cd_varies_per_cylinder_then_shared_is_none():
    arm = with_parameters(ha.load("lin2010"), {"shoulder.cd": 0.9})
    assert get_parameter(arm, "cd") is None
    assert ha.with_parameters is with_parameters


@pytest.mark.parametrize("name, groups", [
    ("lin2010", ["inertial", "buoyancy", "added_mass", "drag", "friction", "rotor"]),
    ("alpha5", ["inertial", "buoyancy", "added_mass", "drag", "friction"]),
])
def test_the_linear_model_is_exact(name, groups):
    # τ₀ + A θ_prior is the arm's torque with its drives, for every group (lumped bodies too)
    arm = ha.load(name)
    arm = with_parameters(arm, {f"{arm.joint_names[0]}.viscous": 0.3, f"{arm.joint_names[-1]}.coulomb": 0.1}, quiet=True)
    m = LinearModel(arm, groups)
    m.fill_drive_priors()
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.normal(size=(15, arm.dof)) for _ in range(3))
    A, tau0 = m.columns(q, qd, qdd)
    theta = np.array([p.prior for p in m.params])
    want = arm.inverse_dynamics(q, qd, qdd) + m.viscous * qd + m.coulomb * np.tanh(qd / m.vc) + m.gear**2 * m.rotor * qdd
    np.testing.assert_allclose(tau0 + A @ theta, want, rtol=1e-10, atol=1e-10)
    assert any(p.name.endswith(".quadratic_damping.u") for p in m.params) or name == "lin2010"


# ----------------------------------------------------------------------------- fits


def _z(fit):
    return np.array([(b.value - b.prior) / b.std_error for b in fit.base])


def test_fit_lies_within_three_standard_errors_of_the_truth():
    # noise on position (filtered, differentiated) and on torque: every identifiable
    # combination within 3 σ of the true model's
    arm = ha.load("lin2010")
    rng = np.random.default_rng(11)
    fit = identify(arm, fourier_log(arm, 40.0, rng, q_noise=2e-5, tau_noise=0.05), GROUPS)
    z = _z(fit)
    assert len(z) >= 15 and np.all(np.abs(z) < 3), z
    np.testing.assert_allclose(fit.sigma, 0.05, rtol=0.1)
    assert abs(fit.value("cd") - 1.2) < 3 * next(b.std_error for b in fit.base if b.expression == "cd")


def test_standard_errors_shrink_as_one_over_root_n():
    arm = ha.load("lin2010")
    se = []
    for duration in (10.0, 40.0):
        fit = identify(arm, fourier_log(arm, duration, np.random.default_rng(5), tau_noise=0.05, derivatives=True), GROUPS)
        se.append({b.expression: b.std_error for b in fit.base})
    ratios = [se[0][k] / se[1][k] for k in se[0] if k in se[1]]
    assert len(ratios) >= 15
    np.testing.assert_allclose(np.median(ratios), 2.0, rtol=0.15)


def test_unidentifiable_parameters_are_reported_not_invented():
    # lin2010's shoulder turns about the vertical: its mass and first moments, and all but its
    # inertia about the axis, never enter the torques
    arm = ha.load("lin2010")
    fit = identify(arm, fourier_log(arm, 10.0, np.random.default_rng(2), tau_noise=0.01, derivatives=True), ["inertial"])
    assert {"shoulder.mass", "shoulder.mx", "shoulder.my", "shoulder.ixx"} <= set(fit.unidentifiable)
    prior = {p.name: p.prior for p in fit.parameters}
    for name in fit.unidentifiable:
        assert fit.value(name) == prior[name]
    # the rest regroup: combinations, fewer than the parameters
    assert len(fit.base) < len(fit.parameters) - len(fit.unidentifiable)
    assert any(" + " in b.expression or " - " in b.expression for b in fit.base)


def test_fit_then_model_file_then_simulate_reproduces_the_log():
    arm = ha.load("lin2010")
    ref = ha.Sines(terms=[[(0.6, 0.1, 0.0), (0.2, 0.3, 1.0)], [(0.5, 0.15, 0.5), (0.15, 0.35, 0.0)],
                          [(0.8, 0.12, 0.2), (0.2, 0.4, 2.0)]], offset=[0.0, 0.8, 0.0])
    run = ha.simulate(arm, reference=ref, duration=12.0, dt=0.001, record_terms=False)
    rng = np.random.default_rng(8)
    noise = 0.05
    log = Log(t=run.t, q=run.q, qd=run.qd, qdd=run.qdd, tau=run.tau + rng.normal(0, noise, run.tau.shape))
    # start from a wrong model: masses 20% off, Cd 1.0 instead of 1.2
    start = with_parameters(arm, {"elbow.mass": 1.2 * get_parameter(arm, "elbow.mass"), "cd": 1.0}, quiet=True)
    fit = identify(start, log, ["inertial", "cd", "ca"], physical=True)
    assert fit.arm is not None
    again = ha.loads(fit.to_toml(), name="identified.toml")
    rerun = ha.simulate(again, reference=ref, duration=12.0, dt=0.001, record_terms=False)
    rms = np.sqrt(np.mean((rerun.tau - run.tau) ** 2, axis=0))
    assert np.all(rms < noise), rms
    wrong = ha.simulate(start, reference=ref, duration=12.0, dt=0.001, record_terms=False)
    assert np.sqrt(np.mean((wrong.tau - run.tau) ** 2, axis=0)).max() > 5 * rms.max()


def test_currents_with_torque_constants(tmp_path):
    arm = ha.load("lin2010")
    log = fourier_log(arm, 6.0, np.random.default_rng(1), derivatives=True)
    kt = np.array([2.0, 4.0, 1.0])
    path = tmp_path / "log.csv"
    cols = ["t"] + [f"{f}.{j}" for f in ("q", "qd", "qdd", "current") for j in arm.joint_names]
    table = np.column_stack([log.t, log.q, log.qd, log.qdd, log.tau / kt])
    np.savetxt(path, table, delimiter=",", header=",".join(cols), comments="")
    fit = identify(arm, path, ["cd"], torque_constants=kt)
    assert abs(fit.value("cd") - 1.2) < 1e-9
    with pytest.raises(ValueError, match="torque constants"):
        identify(arm, path, ["cd"])


def test_a_designed_excitation_conditions_better_than_the_seed_sines():
    arm = ha.load("lin2010")
    ex = design_excitation(arm, ["inertial", "cd"], harmonics=3, iterations=25, starts=2, seed=1)
    assert ex.seed_condition is not None and ex.condition < ex.seed_condition / 10
    # within the limits it was given (defaults: ±π/2 about the offset, 1 rad/s, 3 rad/s²)
    q, qd, qdd = ex.states(np.linspace(0, 10, 500))
    assert np.all(np.abs(qd) <= 1 + 1e-6) and np.all(np.abs(qdd) <= 3 + 1e-6)
    # the reference it gives ha.simulate is the same trajectory
    run = ha.simulate(arm, reference=ex.reference(), duration=2.0, dt=0.001, record_terms=False)
    np.testing.assert_allclose(run.q_ref, ex.states(run.t)[0], atol=1e-9)


def test_log_errors_name_file_line_and_column(tmp_path):
    arm = ha.load("lin2010")
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q.shoulder,q.elbow,q.wrist,tau.shoulder,tau.elbow,tau.wrist\n" + "0,0,0,0,0,0,0\n" * 5 + "0.1,x,0,0,0,0,0\n")
    with pytest.raises(ValueError, match=r"bad.csv:7: column 'q.shoulder': 'x' is not a number"):
        identify(arm, bad, ["cd"])
    bad.write_text("t,q.shoulder\n0,1\n")
    with pytest.raises(ValueError, match="bad.csv:1: no column 'q.elbow'"):
        identify(arm, bad, ["cd"])
    with pytest.raises(ValueError, match="not a parameter identify fits|no such parameter"):
        identify(arm, fourier_log(arm, 2.0, np.random.default_rng(0), derivatives=True), ["colour"])


# ----------------------------------------------------------------------------- command line


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "hydroarm.cli", *args], cwd=cwd, capture_output=True, text=True)


def test_cli_identify_writes_the_fitted_model_and_refuses_bad_input(tmp_path):
    arm = ha.load("lin2010")
    run = ha.simulate(arm, duration=6.0, dt=0.001, record_terms=False)
    run.tau = run.tau + np.random.default_rng(4).normal(0, 0.02, run.tau.shape)
    run.to_csv(tmp_path / "log.csv")
    r = _cli("identify", "lin2010", "log.csv", "--fit", "inertial,cd", "--physical", "--out", "fit", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    files = sorted(p.name for p in (tmp_path / "fit").iterdir())
    assert files == ["lin2010-identified.toml", "parameters.csv", "residuals.png", "residuals.svg", "summary.md",
                     "torque_fit.png", "torque_fit.svg"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fitted = ha.load(str(tmp_path / "fit" / "lin2010-identified.toml"))
    assert fitted.dof == 3
    header = (tmp_path / "fit" / "parameters.csv").read_text().splitlines()[0]
    assert header == "parameter,unit,prior,estimate,std_error,ci95_low,ci95_high"
    # faults: one line, exit 2, nothing written
    (tmp_path / "short.csv").write_text("t,q.shoulder\n0,0\n")
    for args in (["short.csv", "--fit", "cd"], ["log.csv", "--fit", "nonsense"], ["log.csv", "--fit", "cd", "--cutoff", "-1",
                                                                                  "--derivatives", "filter"]):
        r = _cli("identify", "lin2010", *args, "--out", "bad", cwd=tmp_path)
        assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not (tmp_path / "bad").exists()


def test_cli_design_writes_a_reference_the_model_file_takes(tmp_path):
    r = _cli("identify", "lin2010", "--design", "--fit", "cd,ca", "--harmonics", "2", "--out", "ex", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    snippet = (tmp_path / "ex" / "excitation.toml").read_text()
    source = ha.load("lin2010").source
    head, _, rest = source.partition("[simulation.reference]")
    tail = rest[rest.index("\n["):]  # the tables after the reference
    arm = ha.loads(head + snippet + tail, name="excited.toml")
    run = ha.simulate(arm, duration=0.1, dt=0.001, record_terms=False)
    assert run.q.shape == (101, 3)
