"""Many runs at once (``ha.simulate_batch``): equal to the runs one at a time, summaries equal
to the figures of the full series, variants of the arm (fluid, current, payload) and of the
run, errors that name the run, and a fork after the pool started."""

from __future__ import annotations

import numpy as np
import pytest

import hydroarm as ha
from hydroarm import simulation as sim


@pytest.fixture(scope="module")
def arm():
    return ha.load("lin2010")


def variants():
    return [
        {"reference": sim.Sine([0.3, 0.2, 0.4], [0.5, 0.5, 1.0])},
        {"fluid": None},
        {"current": [0.3, 0.0, -0.1]},
        {"payload": None, "duration": 0.3},
        {"controller": "computed_torque"},
        {"fluid": ha.FRESHWATER, "initial_q": [0.1, 0.2, 0.3], "initial_qd": [0.0, 0.0, 0.0]},
    ]


def one(arm, variant, **common):
    v = dict(variant)
    a = arm
    if "fluid" in v:
        a = a.with_fluid(v.pop("fluid"))
    if "current" in v:
        a = a.with_fluid(a.fluid.with_current(v.pop("current")))
    if "payload" in v:
        v.pop("payload")
        a = a.without_payload()
    return ha.simulate(a, **{**common, **v})


def test_a_batch_equals_its_runs_one_at_a_time(arm):
    common = {"duration": 0.5}
    runs = ha.simulate_batch(arm, variants(), summary=False, **common)
    assert len(runs) == len(variants())
    for v, r in zip(variants(), runs):
        single = one(arm, v, **common)
        # the same code on the same numbers: equal to the last bit (the issue asks 1e-12)
        for field in ("t", "q", "qd", "qdd", "tau"):
            np.testing.assert_array_equal(getattr(r, field), getattr(single, field))
        for name in single.terms:
            np.testing.assert_array_equal(r.terms[name], single.terms[name])


def test_summaries_are_the_figures_of_the_full_series(arm):
    common = {"duration": 0.5}
    s = ha.simulate_batch(arm, variants(), **common)
    assert s["joint_names"] == arm.joint_names
    for k, v in enumerate(variants()):
        r = one(arm, v, **common)
        p = r.tau * r.qd
        want = {
            "tau_peak": np.abs(r.tau).max(0),
            "tau_rms": np.sqrt((r.tau**2).mean(0)),
            "speed_peak": np.abs(r.qd).max(0),
            "power_peak": np.abs(p).max(0),
            "energy": np.trapezoid(np.clip(p, 0, None), r.t, axis=0),
            "error_peak": np.abs(r.error).max(0),
            "error_rms": np.sqrt((r.error**2).mean(0)),
        }
        for name in ha.simulation.SUMMARY_NAMES:
            np.testing.assert_allclose(s[name][k], want[name], rtol=1e-12, atol=1e-15, err_msg=f"run {k} {name}")


def summary_of(r):
    p = r.tau * r.qd
    return {
        "tau_peak": np.abs(r.tau).max(0), "tau_rms": np.sqrt((r.tau**2).mean(0)), "speed_peak": np.abs(r.qd).max(0),
        "power_peak": np.abs(p).max(0), "energy": np.trapezoid(np.clip(p, 0, None), r.t, axis=0),
        "error_peak": np.abs(r.error).max(0), "error_rms": np.sqrt((r.error**2).mean(0)),
    }


@pytest.mark.parametrize("controller", ["pd_feedforward", "computed_torque", "pid"])
def test_runs_of_one_arm_in_lanes_equal_the_runs_alone(arm, controller):
    # initial states, references and gains differ: the runs share SIMD lanes (13 of them: a
    # full group and a part one at 4 or 8 lanes), and each summary is the run's alone
    rng = np.random.default_rng(4)
    runs = [{"initial_q": (rng.uniform(-0.05, 0.05, 3) + [0.0, 0.8, 0.0]).tolist(), "initial_qd": [0.0, 0.0, 0.0],
             "reference": sim.Sine([0.3 + 0.02 * k, 0.2, 0.4], [0.2, 0.25, 0.15], offset=[0.0, 0.8, 0.0]),
             "controller": {"kind": controller, "bandwidth": 4.0 + 0.2 * k}} for k in range(13)]
    s = ha.simulate_batch(arm, runs, duration=0.5)
    for k, v in enumerate(runs):
        want = summary_of(ha.simulate(arm, duration=0.5, **v))
        for name in ha.simulation.SUMMARY_NAMES:
            np.testing.assert_allclose(s[name][k], want[name], rtol=1e-12, atol=1e-15, err_msg=f"run {k} {name}")


@pytest.mark.parametrize("controller", ["pd_feedforward", "computed_torque"])
def test_variants_of_one_arm_in_lanes_equal_the_runs_alone(arm, controller):
    # a design study's rows: each its own Cd, Ca, payload mass, current and density, so each
    # its own model; they share the arm's structure and so SIMD lanes (13: a full group and a
    # part one at 4 or 8 lanes), and each summary is the run's alone
    from hydroarm.parameters import with_parameters

    rng = np.random.default_rng(7)
    runs, arms = [], []
    for k in range(13):
        a = with_parameters(arm, {"cd": rng.uniform(0.8, 1.5), "ca": rng.uniform(0.8, 1.2),
                                  "payload.mass": rng.uniform(0.5, 5.0)}, quiet=True)
        fluid = ha.Fluid(density=rng.uniform(1000.0, 1030.0), kinematic_viscosity=1.19e-6,
                         current=[rng.uniform(0.0, 0.5), rng.uniform(-0.1, 0.1), 0.0])
        runs.append({"arm": a, "fluid": fluid, "controller": controller})
        arms.append(a.with_fluid(fluid))
    s = ha.simulate_batch(arm, runs, duration=0.5)
    wants = [summary_of(ha.simulate(a, duration=0.5, controller=controller)) for a in arms]
    for k, want in enumerate(wants):
        for name in ha.simulation.SUMMARY_NAMES:
            np.testing.assert_allclose(s[name][k], want[name], rtol=1e-12, atol=1e-15, err_msg=f"run {k} {name}")
    # (the rows differ: a lane that read another's coefficients would show)
    assert not np.allclose(wants[0]["tau_peak"], wants[12]["tau_peak"], rtol=1e-3)


def test_variants_of_lumped_bodies_in_lanes_equal_the_runs_alone():
    # the Alpha 5's lumped bodies (Kolano's per-axis drag), each row its own quadratic
    # damping and added mass, as a sweep writes them: its rows share lanes
    from hydroarm.parameters import with_parameters

    alpha = ha.load("alpha5")
    rng = np.random.default_rng(11)
    arms = [with_parameters(alpha, {"r5m_upper_arm_link.lumped1.quadratic_damping.v": rng.uniform(0.8, 2.4),
                                    "r5m_forearm_link.lumped1.quadratic_damping.u": rng.uniform(0.1, 0.5),
                                    "r5m_upper_arm_link.lumped1.added_mass.w": rng.uniform(0.1, 0.3)}, quiet=True)
            for _ in range(9)]
    s = ha.simulate_batch(alpha, [{"arm": a} for a in arms], duration=0.5)
    wants = [summary_of(ha.simulate(a, duration=0.5)) for a in arms]
    for k, want in enumerate(wants):
        for name in ha.simulation.SUMMARY_NAMES:
            # (each field to its largest figure over the joints: the jaw's are the sums of far
            # larger terms)
            scale = max(np.abs(want[name]).max(), 1.0 if name.startswith("error") else 0.0)
            np.testing.assert_allclose(s[name][k], want[name], rtol=0, atol=1e-12 * scale, err_msg=f"run {k} {name}")
    assert not np.allclose(wants[0]["tau_peak"], wants[8]["tau_peak"], rtol=1e-4)


def test_a_bad_variant_or_a_failed_run_is_named(arm):
    with pytest.raises(ValueError, match=r"run 1: .*dt"):
        ha.simulate_batch(arm, [{}, {"dt": -1.0}], duration=0.1)
    with pytest.raises(ValueError, match=r"run 0: unknown key 'colour'"):
        ha.simulate_batch(arm, [{"colour": 1}], duration=0.1)
    with pytest.raises(ValueError, match=r"run 0: current: the arm is dry"):
        ha.simulate_batch(arm.with_fluid(None), [{"current": [0.1, 0, 0]}], duration=0.1)
    with pytest.raises(ha.SimulationError, match=r"run 1: "):
        ha.simulate_batch(arm, [{}, {"controller": {"kp": 1e9, "kd": 0.0}}], duration=0.5)


def test_a_vehicle_study_runs_in_a_batch():
    rov = ha.load("bluerov2_alpha5")
    s = ha.simulate_batch(rov, [{"vehicle": "station_keeping"}, {"vehicle": "feedforward"}, {"vehicle": "held"}], duration=0.5)
    assert s["tau_peak"].shape == (3, rov.dof)
