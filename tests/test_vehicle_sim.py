"""The coupled vehicle-arm simulation through the Python API and the command line: the three
modes (held, station keeping, feedforward), what they record, the CSV round trip, the
command line's vehicle outputs and its errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

import hydroarm as ha
from hydroarm import simulation as sim
from cliutil import run_cli


@pytest.fixture(scope="module")
def rov():
    return ha.load("bluerov2_alpha5")


@pytest.fixture(scope="module")
def runs(rov):
    return {mode: ha.simulate(rov, duration=2.0, vehicle=mode) for mode in ("held", "station_keeping", "feedforward")}




def test_every_mode_records_the_vehicle(rov, runs):
    n = len(runs["held"].t)
    m = len(rov.vehicle()["thrusters"])
    for mode, r in runs.items():
        v = r.vehicle
        assert v["mode"] == mode
        assert v["pose"].shape == (n, 7) and v["velocity"].shape == (n, 6) and v["error"].shape == (n, 6)
        assert v["demand"].shape == (n, 6) and v["delivered"].shape == (n, 6)
        # the quaternion stays a unit
        np.testing.assert_allclose(np.linalg.norm(v["pose"][:, 3:], axis=1), 1.0, atol=1e-14)
        if mode != "held":
            assert v["thrust"].shape == (n, m)
            assert r.vehicle_gains["mode"] == mode and len(r.vehicle_gains["kp"]) == 6
    # held: the vehicle does not move, and the joints run as on a fixed base
    held = runs["held"].vehicle
    assert not np.any(held["error"]) and not np.any(held["velocity"])
    fixed = ha.simulate(rov.held_still(), duration=2.0, spec=sim.model_spec(rov))
    np.testing.assert_array_equal(runs["held"].q, fixed.q)


def test_the_thrusters_hold_the_vehicle_and_the_feedforward_holds_it_better(runs):
    sk, ff = runs["station_keeping"].vehicle, runs["feedforward"].vehicle
    # the arm pushes the vehicle, the thrusters bring it back: small errors, bounded
    e_sk, e_ff = np.abs(sk["error"]).max(), np.abs(ff["error"]).max()
    assert 0 < e_sk < 0.01
    assert e_ff < 0.1 * e_sk
    # the thrusters deliver what was asked (no saturation here), within their limits
    np.testing.assert_allclose(sk["delivered"][1:], sk["demand"][1:], atol=0.2)
    assert np.all(np.abs(sk["thrust"]) <= 51.5 + 1e-9)
    # and hold the whole system's net weight (about 5.8 N heavy)
    assert 5.0 < np.linalg.norm(sk["demand"][:, :3], axis=1).mean() < 7.0


def test_the_csv_keeps_the_vehicle(tmp_path, runs):
    r = runs["station_keeping"]
    r.to_csv(tmp_path / "sk.csv")
    back = sim.SimulationResult.from_csv(tmp_path / "sk.csv")
    for field in sim.VEHICLE_COLUMNS:
        np.testing.assert_array_equal(back.vehicle[field], r.vehicle[field])
    np.testing.assert_array_equal(back.vehicle["thrust"], r.vehicle["thrust"])
    assert back.vehicle["thruster_names"] == r.vehicle["thruster_names"]
    np.testing.assert_array_equal(back.q, r.q)


def test_a_fixed_arm_refuses_a_vehicle_controller():
    with pytest.raises(ValueError, match="does not float"):
        ha.simulate(ha.load("lin2010"), duration=0.1, vehicle="station_keeping")


def test_the_command_line_compares_the_three_modes(tmp_path, capsys):
    out = tmp_path / "rov"
    rc, text, err = run_cli(capsys, "simulate", "bluerov2_alpha5", "--duration", "1", "--out", str(out))
    assert rc == 0, err
    for name in ("air.csv", "water.csv", "station_keeping.csv", "feedforward.csv", "vehicle_motion.png", "thrust.svg",
                 "torque_by_mode.png"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    modes = summary["vehicle"]["modes"]
    assert set(modes) == {"held", "station_keeping", "feedforward"}
    assert modes["feedforward"]["position_norm_peak"] < modes["station_keeping"]["position_norm_peak"]
    assert len(modes["station_keeping"]["thrust_peak"]) == 8
    assert "how far the arm pushes it" in text


def test_vehicle_bandwidth_is_checked(tmp_path, capsys):
    rc, _, err = run_cli(capsys, "simulate", "lin2010", "--vehicle-bandwidth", "1", "--out", str(tmp_path / "x"))
    assert rc == 2 and "no vehicle" in err and "Traceback" not in err
    rc, _, err = run_cli(capsys, "simulate", "bluerov2_alpha5", "--vehicle-bandwidth", "-1", "--out", str(tmp_path / "y"))
    assert rc == 2 and "--vehicle-bandwidth: must be a positive number" in err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
