"""Drive sizing (``ha.size``, ``hydroarm size``): the percentiles across a sweep are numpy's,
the margins and the choice follow the motor table's limits at the joint, the electrical
energy is the integral of the motor model's power (and the estimate without series bounds
it), the motors CSV's errors name the file, the line and the column, and the command's exit
statuses."""

from __future__ import annotations

import json
import logging
import math

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")
pd = pytest.importorskip("pandas")

import hydroarm as ha  # noqa: E402
from hydroarm import sizing  # noqa: E402
from hydroarm import sweeps as sw  # noqa: E402
from cliutil import run_cli  # noqa: E402

SPEC = """\
[sweep]
model = "lin2010"
chunk_size = 3
series = {series}
fluid = "{fluid}"

[run]
duration = 0.3

[sampling]
method = "random"
samples = 6
seed = 3

[[parameter]]
name = "payload.mass"
distribution = "uniform"
low = 0.0
high = 5.0

[[parameter]]
name = "reference.frequency_scale"
distribution = "lognormal"
median = 1.0
sigma = 0.3
low = 0.6
high = 1.6
"""

MOTORS = """\
name,torque_constant,resistance,continuous_torque,peak_torque,max_speed_rpm,gear_ratio,efficiency,friction
small,0.025,1.1,0.045,0.18,9000,50,0.75,0.002
small,0.025,1.1,0.045,0.18,9000,100,0.7,0.002
medium,0.036,0.6,0.1,0.45,6000,100,0.7,0.004
large,0.07,0.3,0.28,1.1,5000,100,0.7,0.008
"""


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    """A sweep with series, its twin without, and the same in air, on one LocalCluster."""
    from distributed import LocalCluster

    root = tmp_path_factory.mktemp("sizing")
    out = {}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0",
                      silence_logs=logging.ERROR, env={"RAYON_NUM_THREADS": "1"}) as cl:
        for name, series, fluid in (("series", "true", "seawater"), ("rows", "false", "seawater"), ("dry", "false", "air")):
            spec = root / f"{name}.toml"
            spec.write_text(SPEC.format(series=series, fluid=fluid))
            ha.sweep(spec, root / name, scheduler=cl.scheduler_address, progress=False)
            out[name] = root / name
    (root / "motors.csv").write_text(MOTORS)
    out["motors"] = root / "motors.csv"
    return out


def test_percentiles_and_requirements_are_numpys(sweeps):
    s = ha.size(sweeps["rows"], sweeps["motors"], percentile=95)
    df = ha.read_sweep(sweeps["rows"])
    levels = sorted({*sizing.PERCENTILES, 95.0})
    assert len(s.percentiles) == 3 * len(sizing.METRICS)
    for row in s.percentiles.to_dict("records"):
        x = df[f"{row['metric']}.{row['joint']}"].to_numpy()
        got = [row[f"p{q:g}"] for q in levels]
        np.testing.assert_array_equal(got, np.percentile(x, levels))
    for j in s.joint_names:
        for metric in sizing.METRICS:
            assert s.requirements[j][metric] == np.percentile(df[f"{metric}.{j}"], 95)
    assert s.requirements["elbow"]["tau_peak"] < df["tau_peak.elbow"].max()


def test_margins_and_the_choice_follow_the_limits_at_the_joint(sweeps):
    motors = sizing.read_motors(sweeps["motors"])
    s = ha.size(sweeps["rows"], motors)
    req = s.requirements["elbow"]
    for m, row in zip(motors, s.candidates[s.candidates["joint"] == "elbow"].to_dict("records")):
        assert (row["motor"], row["gear_ratio"]) == (m.name, m.gear_ratio)
        g, eta = m.gear_ratio, m.efficiency
        assert row["peak_limit"] == pytest.approx((m.peak_torque - m.friction) * g * eta, rel=1e-15)
        assert row["speed_limit"] == pytest.approx(m.max_speed / g, rel=1e-15)
        assert row["margin_peak"] == pytest.approx((m.peak_torque - m.friction) * g * eta / req["tau_peak"] - 1, rel=1e-12)
        assert row["margin_continuous"] == pytest.approx((m.continuous_torque - m.friction) * g * eta / req["tau_rms"] - 1, rel=1e-12)
        assert row["margin_speed"] == pytest.approx(m.max_speed / g / req["speed_peak"] - 1, rel=1e-12)
        assert row["margin"] == min(row["margin_peak"], row["margin_continuous"], row["margin_speed"])
        assert row["fits"] == (row["margin"] >= 0)
    # the smallest motor that fits; for it, the gear with the most margin
    for j in s.joint_names:
        cand = s.candidates[(s.candidates["joint"] == j) & s.candidates["fits"]]
        size_of = {m.name: m.continuous_torque for m in motors}
        smallest = min(cand["motor"], key=size_of.get)
        best = cand[cand["motor"] == smallest].sort_values("margin").iloc[-1]
        assert (s.choice[j]["motor"], s.choice[j]["gear_ratio"]) == (best["motor"], best["gear_ratio"])
    # the elbow with its 5 kg payload is too much for the small motor; a margin asked for
    # moves the choice up or leaves none
    assert s.choice["elbow"]["motor"] != "small"
    tight = ha.size(sweeps["rows"], motors, margin=s.choice["elbow"]["margin"] + 1e-9)
    assert tight.choice["elbow"] is None or tight.choice["elbow"]["margin"] > s.choice["elbow"]["margin"]
    none = ha.size(sweeps["rows"], motors[:1])
    assert none.choice["elbow"] is None


def test_electrical_energy_from_the_series_and_its_estimate_from_the_summaries(sweeps):
    motors = sizing.read_motors(sweeps["motors"])
    s = ha.size(sweeps["series"], motors, percentile=50)
    assert s.electrical == "series"
    series = sw.read_series(sweeps["series"])
    rows = ha.read_sweep(sweeps["series"])
    m = motors[2]
    per_run = []
    for k in range(len(rows)):
        g = series[series["run"] == k]
        t, tau, qd = g["t"].to_numpy(), g["tau.elbow"].to_numpy(), g["qd.elbow"].to_numpy()
        # the motor model written out sample by sample
        p = []
        for tk, wk in zip(tau, qd):
            tm = (tk / (m.gear_ratio * m.efficiency) if tk * wk >= 0 else tk * m.efficiency / m.gear_ratio) + m.friction * np.sign(wk)
            p.append(max(tm * m.gear_ratio * wk + (tm / m.torque_constant) ** 2 * m.resistance, 0.0))
        e = float(np.sum(0.5 * (np.array(p[1:]) + np.array(p[:-1])) * np.diff(t)))
        assert sizing.electrical_energy(t, tau, qd, m) == pytest.approx(e, rel=1e-12)
        per_run.append(e)
    row = s.candidates[(s.candidates["joint"] == "elbow") & (s.candidates["motor"] == m.name)].iloc[0]
    assert row["electrical_energy"] == pytest.approx(np.percentile(per_run, 50), rel=1e-12)
    # without series: an upper estimate from the summaries (to the sampling), of the same order
    est = sizing.electrical_energy_estimate(rows["energy.elbow"], rows["tau_rms.elbow"], rows["speed_peak.elbow"], 0.3, m)
    assert np.all(est >= 0.99 * np.array(per_run)) and np.all(est <= 3 * np.array(per_run))
    assert ha.size(sweeps["rows"], motors).electrical == "summaries"
    # the torque-speed points are every sample (strided), not only the runs' peaks
    assert len(s.points["elbow"][0]) > 10 * len(rows)


def faults():
    """(id, text, line, column, words)"""
    head = MOTORS.splitlines()[0]
    ok = MOTORS.splitlines()[1]
    return [
        ("missing column", head.replace(",efficiency", "") + "\n" + ok.rsplit(",", 2)[0] + ",0.002\n", 1, "efficiency", "missing column"),
        ("no speed", head.replace(",max_speed_rpm", "") + "\n", 1, "max_speed", "missing column"),
        ("both speeds", head + ",max_speed\n", 1, "max_speed_rpm", "not both"),
        ("twice", head + ",name\n", 1, "name", "given twice"),
        ("not a number", head + "\n" + ok + "\n" + ok.replace("0.025", "0.02x").replace(",50,", ",60,") + "\n", 3, "torque_constant", "not a number"),
        ("negative", head + "\n" + ok.replace("1.1", "-1.1") + "\n", 2, "resistance", "must not be negative"),
        ("efficiency", head + "\n" + ok.replace("0.75", "75") + "\n", 2, "efficiency", "at most 1"),
        ("peak below", head + "\n" + ok.replace("0.18", "0.02") + "\n", 2, "peak_torque", "below the continuous"),
        ("empty cell", head + "\n" + ok.replace(",50,", ",,") + "\n", 2, "gear_ratio", "empty"),
        ("empty name", head + "\n" + ok.replace("small", "") + "\n", 2, "name", "empty"),
        ("duplicate", head + "\n" + ok + "\n" + ok + "\n", 3, "name", "already at line 2"),
        ("friction", head + "\n" + ok.replace(",0.002", ",0.05") + "\n", 2, "friction", "takes all"),
        ("infinite", head + "\n" + ok.replace("9000", "inf") + "\n", 2, "max_speed_rpm", "not a finite number"),
    ]


@pytest.mark.parametrize("text, line, column, words", [f[1:] for f in faults()], ids=[f[0] for f in faults()])
def test_motor_table_errors_name_file_line_and_column(tmp_path, text, line, column, words):
    path = tmp_path / "motors.csv"
    path.write_text(text)
    with pytest.raises(sizing.MotorTableError) as e:
        sizing.read_motors(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}:{line}: {column}: "), msg
    assert words in msg and "\n" not in msg, msg


def test_motor_table_reads_rpm_comments_and_extra_columns(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("# a comment\n" + MOTORS.replace("friction", "friction,part").replace("0.002\n", "0.002,A-1\n"))
    motors = sizing.read_motors(path)
    assert len(motors) == 4 and motors[0].max_speed == pytest.approx(9000 * math.pi / 30) and motors[0].line == 3
    path.write_bytes(b"name,\xff\n")
    with pytest.raises(sizing.MotorTableError, match="not UTF-8"):
        sizing.read_motors(path)
    path.write_text(MOTORS.splitlines()[0] + "\n")
    with pytest.raises(sizing.MotorTableError, match="no motors"):
        sizing.read_motors(path)




def test_the_command_answers_per_joint_and_exits_0_or_2(sweeps, tmp_path, capsys):
    out = tmp_path / "sizing"
    rc, stdout, err = run_cli(capsys, "size", str(sweeps["series"]), "--motors", str(sweeps["motors"]), "--out", str(out),
                              "--percentile", "90", "--baseline", str(sweeps["dry"]))
    assert rc == 0, err
    assert "electrical energy from the series" in stdout and "against" in stdout
    for j in ("shoulder", "elbow", "wrist"):
        assert j in stdout
    assert sorted(p.name for p in out.iterdir()) == ["candidates.csv", "percentiles.csv", "sizing.json", "torque_speed.png",
                                                     "torque_speed.svg"]
    d = json.loads((out / "sizing.json").read_text())
    assert d["percentile"] == 90 and set(d["joints"]) == {"shoulder", "elbow", "wrist"}
    assert d["baseline"]["comparison"]["shoulder"]["ratio"]["tau_rms"] > 1, "water adds drag to the shoulder"
    # default out: SWEEP_DIR/sizing; the sweep folder is still a sweep, resumable
    rc, stdout, err = run_cli(capsys, "size", str(sweeps["rows"]), "--motors", str(sweeps["motors"]), "--no-plots")
    assert rc == 0 and (sweeps["rows"] / "sizing" / "sizing.json").exists()
    assert "upper bound" in stdout
    # user errors: one line, status 2, nothing written
    bad = tmp_path / "bad.csv"
    bad.write_text(MOTORS.replace("0.7,", "1.7,", 1))
    for args, words in [
        (("--motors", str(bad)), f"{bad}:3: efficiency: must be at most 1"),
        (("--motors", str(sweeps["motors"]), "--percentile", "120"), "--percentile"),
        (("--motors", str(tmp_path / "none.csv")), "cannot read"),
    ]:
        rc, stdout, err = run_cli(capsys, "size", str(sweeps["series"]), *args, "--out", str(tmp_path / "never"))
        assert rc == 2 and err.count("\n") == 1 and words in err, err
        assert not (tmp_path / "never").exists()
    rc, stdout, err = run_cli(capsys, "size", str(tmp_path), "--motors", str(sweeps["motors"]), "--out", str(tmp_path / "never"))
    assert rc == 2 and "no sweep.json" in err and not (tmp_path / "never").exists()
