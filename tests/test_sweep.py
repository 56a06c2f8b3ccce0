"""Sweeps (``ha.sweep``, ``hydroarm sweep``): on a Dask LocalCluster of two workers on the
loopback, the rows equal ``simulate_batch`` on the same variants; a resumed sweep equals the
uninterrupted one row for row and computes only the missing chunks; a chunk whose worker
dies is recomputed; a foreign or corrupt folder is refused and left as it is; the spec's
errors name the file, the line and the field; the command's exit statuses."""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
import sys

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")
pd = pytest.importorskip("pandas")

import hydroarm as ha  # noqa: E402
from hydroarm import simulation as sim  # noqa: E402
from hydroarm import sweeps as sw  # noqa: E402
from cliutil import run_cli  # noqa: E402

# 2 currents x 2 drag coefficients x 3 Latin-hypercube draws of payload and amplitude = 12
# runs of 0.2 s, in 3 chunks of 4
SPEC = """\
[sweep]
model = "lin2010"
chunk_size = 4

[run]
duration = 0.2

[sampling]
method = "lhs"
samples = 3
seed = 7

[[parameter]]
name = "current.speed"
values = [0.0, 0.4]

[[parameter]]
name = "cd"
start = 0.8
stop = 1.5
num = 2

[[parameter]]
name = "payload.mass"
distribution = "uniform"
low = 0.0
high = 5.0

[[parameter]]
name = "reference.amplitude_scale"
distribution = "normal"
mean = 1.0
std = 0.2
low = 0.5
high = 1.5
"""


@pytest.fixture(scope="module")
def cluster():
    """Two worker processes on the loopback, shared by the tests that give its address."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0",
                      silence_logs=logging.ERROR, env={"RAYON_NUM_THREADS": "1"}) as c:
        yield c


def write(folder, text=SPEC, name="spec.toml"):
    path = folder / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted sweep, on a LocalCluster of two workers that ``ha.sweep`` starts."""
    folder = tmp_path_factory.mktemp("reference")
    spec = write(folder)
    df = ha.sweep(spec, folder / "out", workers=2, progress=False)
    return spec, folder / "out", df


def snapshot(folder):
    return {str(p.relative_to(folder)): (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_sweep_on_two_local_workers_equals_simulate_batch(reference):
    spec_path, out, df = reference
    spec = sw.load_spec(spec_path)
    assert spec.runs == 12 and spec.chunks == 3
    m = json.loads((out / "sweep.json").read_text())
    assert m["complete"] and m["runs"] == 12 and m["chunk_size"] == 4 and m["hash"] == spec.hash
    assert sorted(p.name for p in out.glob("*.parquet")) == [f"chunk-0000{c}.parquet" for c in range(3)]
    assert list(df["run"]) == list(range(12))
    assert df["error"].isna().all()
    # the runs' parameters: the grid's product, the samples within their bounds, stratified
    assert sorted(set(df["current.speed"])) == [0.0, 0.4] and sorted(set(df["cd"])) == [0.8, 1.5]
    draws = df["payload.mass"].to_numpy()[:3]
    assert np.all((draws >= 0) & (draws <= 5)) and sorted(np.floor(draws / (5 / 3)).astype(int)) == [0, 1, 2]
    np.testing.assert_array_equal(df["payload.mass"].to_numpy().reshape(4, 3), np.tile(draws, (4, 1)))
    # the same variants through simulate_batch, in this process
    want = ha.simulate_batch(spec.arm, spec.variants(), spec=spec.simulation)
    for name in sim.SUMMARY_NAMES:
        for j, joint in enumerate(spec.arm.joint_names):
            np.testing.assert_allclose(df[f"{name}.{joint}"], want[name][:, j], rtol=1e-12, atol=1e-15, err_msg=f"{name}.{joint}")
    # and two runs made by hand, without the sweep's own variants: run 7 is current 0.4 m/s
    # along +x, cd 0.8, the payload and amplitude of the second draw
    arm = ha.load("lin2010")
    r = df.iloc[7]
    assert (r["current.speed"], r["cd"]) == (0.4, 0.8)
    a = ha.with_parameters(arm, {"cd": 0.8, "payload.mass": r["payload.mass"]}, quiet=True)
    a = a.with_fluid(a.fluid.with_current([0.4, 0.0, 0.0]))
    ref = sim.model_spec(arm)["reference"]
    scaled = {**ref, "amplitude": [x * r["reference.amplitude_scale"] for x in ref["amplitude"]]}
    one = ha.simulate(a, reference=scaled, duration=0.2)
    np.testing.assert_allclose([r[f"tau_peak.{j}"] for j in arm.joint_names], np.abs(one.tau).max(0), rtol=1e-12)
    np.testing.assert_allclose([r[f"energy.{j}"] for j in arm.joint_names], sw.summaries_from_series(one)["energy"], rtol=1e-12)
    # read back, the same rows
    pd.testing.assert_frame_equal(ha.read_sweep(out), df)


def test_a_resumed_sweep_computes_only_the_missing_chunks(reference, cluster, tmp_path):
    spec, out, df = reference
    # what a sweep killed during chunk 2 leaves: the manifest not complete, chunks 0 and 2
    # written, chunk 1 missing, a temporary file of chunk 1 half written
    part = tmp_path / "out"
    shutil.copytree(out, part)
    m = json.loads((part / "sweep.json").read_text())
    (part / "sweep.json").write_text(json.dumps({**m, "complete": False}))
    (part / "chunk-00001.parquet").unlink()
    (part / ".chunk-00001.parquet.x1y2.tmp").write_bytes(b"PAR1 half")
    with pytest.raises(ValueError, match="not complete .2 of 3 chunks."):
        ha.read_sweep(part)
    before = {p: (part / p).stat().st_mtime_ns for p in ("chunk-00000.parquet", "chunk-00002.parquet")}
    again = ha.sweep(spec, part, scheduler=cluster.scheduler_address, progress=False)
    pd.testing.assert_frame_equal(again, df)
    assert {p: (part / p).stat().st_mtime_ns for p in before} == before, "the chunks already there are not recomputed"
    assert (part / "chunk-00001.parquet").read_bytes() == (out / "chunk-00001.parquet").read_bytes()
    assert not list(part.glob(".chunk-*.tmp"))
    assert json.loads((part / "sweep.json").read_text())["complete"]
    # a complete sweep started again computes nothing and gives the same rows
    snap = {k: v for k, v in snapshot(part).items() if k != "sweep.json"}
    pd.testing.assert_frame_equal(ha.sweep(spec, part, scheduler="tcp://127.0.0.1:1", progress=False), df)
    assert {k: v for k, v in snapshot(part).items() if k != "sweep.json"} == snap


def test_a_killed_sweep_started_again_equals_an_uninterrupted_one(cluster, tmp_path):
    import signal
    import subprocess
    import time

    # 30 chunks of 4 runs of 2 s on one worker: killed (SIGKILL, the whole process group:
    # the command, its scheduler and its worker) once a few chunks are written
    text = SPEC.replace("chunk_size = 4", "chunk_size = 4").replace("duration = 0.2", "duration = 2.0").replace(
        "samples = 3", "samples = 30")
    spec = write(tmp_path, text)
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "hydroarm.cli", "sweep", str(spec), "--out", str(out), "--workers", "1",
                             "--quiet"], start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not list(out.glob("chunk-*.parquet")) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    written = {p.name: p.stat().st_mtime_ns for p in out.glob("chunk-*.parquet")}
    assert 0 < len(written) < 30, f"killed midway ({len(written)} of 30 chunks written)"
    assert not json.loads((out / "sweep.json").read_text())["complete"]
    with pytest.raises(ValueError, match="not complete"):
        ha.read_sweep(out)
    resumed = ha.sweep(spec, out, scheduler=cluster.scheduler_address, progress=False)
    assert {n: (out / n).stat().st_mtime_ns for n in written} == written, "the chunks written are kept, not recomputed"
    whole = ha.sweep(spec, tmp_path / "whole", scheduler=cluster.scheduler_address, progress=False)
    pd.testing.assert_frame_equal(resumed, whole)


class CrashOnce:
    """A worker plugin: the first chunk any worker starts kills its process (``os._exit``),
    once, as marked by a file."""

    name = "hydroarm-test-crash-once"

    def __init__(self, marker: str):
        self.marker = marker

    def setup(self, worker):
        from hydroarm import simulation

        self.original = original = simulation.simulate_batch
        marker = self.marker

        def crashing(*args, **kwargs):
            try:
                fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                return original(*args, **kwargs)
            os.write(fd, str(os.getpid()).encode())
            os.close(fd)
            os._exit(17)

        simulation.simulate_batch = crashing

    def teardown(self, worker):
        from hydroarm import simulation

        simulation.simulate_batch = self.original


def test_a_chunk_whose_worker_dies_is_recomputed(reference, tmp_path):
    import cloudpickle
    from distributed import Client, LocalCluster
    from distributed.diagnostics.plugin import WorkerPlugin

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    spec, out, df = reference
    marker = tmp_path / "crashed"
    plugin = type("CrashOncePlugin", (CrashOnce, WorkerPlugin), {})(str(marker))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0",
                      silence_logs=logging.CRITICAL, env={"RAYON_NUM_THREADS": "1"}) as cl, Client(cl) as client:
        client.register_plugin(plugin)
        pids = set(client.run(os.getpid).values())
        got = ha.sweep(spec, tmp_path / "out", scheduler=cl.scheduler_address, progress=False)
    assert marker.exists() and int(marker.read_text()) in pids, "a worker died during the sweep"
    pd.testing.assert_frame_equal(got, df)


def test_a_foreign_or_corrupt_folder_is_refused_and_left_as_it_is(reference, tmp_path):
    spec, out, df = reference
    other = write(tmp_path, SPEC.replace("seed = 7", "seed = 8"), "other.toml")

    def refused(folder, words, spec_path=spec):
        before = snapshot(folder) if folder.is_dir() else folder.read_bytes()
        with pytest.raises(ValueError) as e:
            ha.sweep(spec_path, folder, scheduler="tcp://127.0.0.1:1", progress=False)
        msg = str(e.value)
        assert "\n" not in msg and words in msg, msg
        assert msg.startswith(str(folder)), msg
        assert (snapshot(folder) if folder.is_dir() else folder.read_bytes()) == before, "nothing changed"

    # a sweep of another spec
    refused(out, "holds another sweep", other)
    # Parquet files without a manifest
    bare = tmp_path / "bare"
    bare.mkdir()
    shutil.copy(out / "chunk-00000.parquet", bare / "data.parquet")
    refused(bare, "Parquet files but no sweep.json")
    # someone else's folder
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    refused(mine, "not a sweep folder")
    # a manifest that is not one
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / "sweep.json").write_text('{"format": "something else"}')
    refused(fake, "not a hydroarm sweep manifest")
    # a corrupt chunk: truncated; a chunk of another sweep; a stray Parquet file
    for name, damage, words in [
        ("cut", lambda d: (d / "chunk-00001.parquet").write_bytes((out / "chunk-00001.parquet").read_bytes()[:500]),
         "chunk-00001.parquet: unreadable Parquet"),
        ("swapped", lambda d: shutil.copy(tmp_path / "foreign" / "chunk-00001.parquet", d / "chunk-00001.parquet"),
         "chunk-00001.parquet: a chunk of another sweep"),
        ("stray", lambda d: shutil.copy(out / "chunk-00000.parquet", d / "extra.parquet"), "extra.parquet: not a chunk of this sweep"),
    ]:
        if name == "swapped":
            ha.sweep(other, tmp_path / "foreign", scheduler=None, workers=1, progress=False)
        d = tmp_path / name
        shutil.copytree(out, d)
        damage(d)
        refused(d, words)
    # a file where the folder should be
    f = tmp_path / "afile"
    f.write_text("x")
    refused(f, "not a folder")


GOOD = SPEC.replace("samples = 3", "samples = 3  # HERE")


def spec_faults():
    """(id, text, field, words): the line is the one marked ``# HERE``."""
    base = SPEC
    return [
        ("unknown table", base + "[sweeps]  # HERE\n", "sweeps", "unknown table"),
        ("no model", base.replace('model = "lin2010"\n', "").replace("[sweep]", "[sweep]  # HERE"), "sweep", "missing key 'model'"),
        ("unknown model", base.replace('model = "lin2010"', 'model = "nosuch"  # HERE'), "sweep.model", "no built-in model"),
        ("chunk size", base.replace("chunk_size = 4", "chunk_size = 0  # HERE"), "sweep.chunk_size", "must be positive"),
        ("series", base.replace("chunk_size = 4", 'chunk_size = 4\nseries = "yes"  # HERE'), "sweep.series", "true or false"),
        ("fluid", base.replace("chunk_size = 4", 'chunk_size = 4\nfluid = "oil"  # HERE'), "sweep.fluid", "unknown fluid"),
        ("run key", base.replace("duration = 0.2", "duration = 0.2\ncolour = 1  # HERE"), "run.colour", "unknown key"),
        ("run dt", base.replace("duration = 0.2", "duration = 0.2\ndt = -0.001  # HERE"), "run.dt", "must be positive"),
        ("controller kind", base.replace("duration = 0.2", 'duration = 0.2\ncontroller = { kind = "pdx" }  # HERE'),
         "run.controller.kind", "unknown value"),
        ("grid num", base.replace("num = 2", "num = 0  # HERE"), "parameter[2].num", "must be positive"),
        ("grid and samples", base.replace("num = 2", "num = 2\nlow = 1.0  # HERE"), "parameter[2].low", "not with a grid"),
        ("no values", base.replace('[[parameter]]\nname = "cd"\nstart = 0.8\nstop = 1.5\nnum = 2', '[[parameter]]  # HERE\nname = "cd"'),
         "parameter[2]", "give one of"),
        ("unknown parameter", base.replace('name = "cd"', 'name = "colour"  # HERE'), "parameter[2].name", "unknown parameter"),
        ("no such link", base.replace('name = "cd"', 'name = "forearm.cd"  # HERE'), "parameter[2].name", "no such parameter"),
        ("duplicate", base.replace('name = "cd"', 'name = "current.speed"  # HERE'), "parameter[2].name", "already parameter[1]"),
        ("negative cd", base.replace('name = "cd"\nstart = 0.8', 'name = "cd"\nstart = -0.8  # HERE'),
         "parameter[2].start", "must be at least 0"),
        ("distribution", base.replace('distribution = "uniform"', 'distribution = "beta"  # HERE'),
         "parameter[3].distribution", "unknown distribution"),
        ("uniform bounds", base.replace("low = 0.0\nhigh = 5.0", "low = 0.0").replace('[[parameter]]\nname = "payload.mass"', '[[parameter]]  # HERE\nname = "payload.mass"'),
         "parameter[3]", "missing key 'high'"),
        ("normal std", base.replace("std = 0.2", "std = -0.2  # HERE"), "parameter[4].std", "must be positive"),
        ("normal mean", base.replace("mean = 1.0", "median = 1.0  # HERE"), "parameter[4].median", "not a parameter of the normal"),
        ("bounds order", base.replace("low = 0.5\nhigh = 1.5", "low = 1.5\nhigh = 0.5  # HERE"), "parameter[4].high", "must be above low"),
        ("unbounded payload", base.replace('[[parameter]]\nname = "payload.mass"\ndistribution = "uniform"\nlow = 0.0\nhigh = 5.0',
                                           '[[parameter]]  # HERE\nname = "payload.mass"\ndistribution = "normal"\nmean = 0.5\nstd = 2.0'),
         "parameter[3].low", "must be at least 0"),
        ("samples", base.replace("samples = 3\n", "").replace("[sampling]", "[sampling]  # HERE"), "sampling", "missing key 'samples'"),
        ("method", base.replace('method = "lhs"', 'method = "sobol"  # HERE'), "sampling.method", "unknown method"),
        ("seed", base.replace("seed = 7", "seed = 1.5  # HERE"), "sampling.seed", "whole number"),
        ("dry current", base.replace("chunk_size = 4", 'chunk_size = 4\nfluid = "air"').replace('name = "current.speed"', 'name = "current.speed"  # HERE'),
         "parameter[1].name", "the arm is dry"),
    ]


@pytest.mark.parametrize("text, field, words", [f[1:] for f in spec_faults()], ids=[f[0] for f in spec_faults()])
def test_spec_errors_name_file_line_and_field(tmp_path, text, field, words):
    path = write(tmp_path, text)
    line = next(n for n, s in enumerate(text.splitlines(), start=1) if "# HERE" in s)
    with pytest.raises(sw.SpecError) as e:
        sw.load_spec(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}:{line}: {field}: "), msg
    assert words in msg and "\n" not in msg, msg


def by_hand():
    """(parameter, value, the same run made by hand: arm -> SimulationResult)"""
    ref = sim.model_spec(ha.load("lin2010"))["reference"]
    ctl = sim.model_spec(ha.load("lin2010"))["controller"]

    def wp(arm, values):
        return ha.with_parameters(arm, values, quiet=True)

    def current(arm, c):
        return arm.with_fluid(arm.fluid.with_current(c))

    return [
        ("cd", 0.9, lambda a: ha.simulate(wp(a, {"cd": 0.9}), duration=0.1)),
        ("ca", 1.1, lambda a: ha.simulate(wp(a, {"ca": 1.1}), duration=0.1)),
        ("elbow.cd", 1.4, lambda a: ha.simulate(wp(a, {"elbow.cd": 1.4}), duration=0.1)),
        ("shoulder.cylinder2.ca", 0.7, lambda a: ha.simulate(wp(a, {"shoulder.cylinder2.ca": 0.7}), duration=0.1)),
        ("wrist.mass", 0.9, lambda a: ha.simulate(wp(a, {"wrist.mass": 0.9}), duration=0.1)),
        ("payload.mass", 2.0, lambda a: ha.simulate(wp(a, {"payload.mass": 2.0}), duration=0.1)),
        ("payload.mass", 0.0, lambda a: ha.simulate(a.without_payload(), duration=0.1)),
        ("current.speed", 0.3, lambda a: ha.simulate(current(a, [0.3, 0.0, 0.0]), duration=0.1)),
        ("current.direction", 90.0, lambda a: ha.simulate(a, duration=0.1)),  # no speed: still water stays still
        ("current.y", -0.2, lambda a: ha.simulate(current(a, [0.0, -0.2, 0.0]), duration=0.1)),
        ("fluid.density", 998.2, lambda a: ha.simulate(a.with_fluid(ha.Fluid(density=998.2, kinematic_viscosity=1.19e-6)), duration=0.1)),
        ("reference.frequency_scale", 2.0,
         lambda a: ha.simulate(a, reference={**ref, "frequency": [2 * f for f in ref["frequency"]]}, duration=0.1)),
        ("controller.bandwidth", 3.0, lambda a: ha.simulate(a, controller={**ctl, "bandwidth": 3.0}, duration=0.1)),
        ("controller.damping", 0.7, lambda a: ha.simulate(a, controller={**ctl, "damping": 0.7}, duration=0.1)),
        ("elbow.viscous", 0.5, lambda a: ha.simulate(a, actuator={"gear_ratio": 1.0, "viscous": [0.0, 0.5, 0.0]}, duration=0.1)),
    ]


@pytest.mark.parametrize("name, value, make", by_hand(), ids=[f"{c[0]}={c[1]:g}" for c in by_hand()])
def test_each_parameter_reaches_its_run(tmp_path, name, value, make):
    path = write(tmp_path, f'[sweep]\nmodel = "lin2010"\n[run]\nduration = 0.1\n[[parameter]]\nname = "{name}"\nvalues = [{value!r}]\n')
    spec = sw.load_spec(path)
    got = sw.run_chunk(sw._task(spec, 0))
    want = sw.summaries_from_series(make(ha.load("lin2010")))
    for metric in sim.SUMMARY_NAMES:
        np.testing.assert_allclose(got["summary"][metric][0], want[metric], rtol=1e-12, atol=1e-15, err_msg=metric)


@pytest.mark.parametrize("name, runs", [("sweep-lin2010.toml", 500), ("sweep-lin2010-dry.toml", 500),
                                        ("sweep-lin2010-corners.toml", 144)])
def test_the_example_specs_load(name, runs):
    from pathlib import Path

    spec = sw.load_spec(Path(__file__).parent.parent / "examples" / name)
    assert spec.runs == runs and spec.simulation["duration"] == 10.0


def test_bad_toml_is_told_with_its_line(tmp_path):
    path = write(tmp_path, SPEC.replace("chunk_size = 4", "chunk_size = = 4"))
    with pytest.raises(sw.SpecError, match=rf"^{path}:3: not valid TOML"):
        sw.load_spec(path)


def test_series_are_kept_as_a_dataset_and_failed_runs_are_recorded(cluster, tmp_path):
    # run 1 diverges: a 2 kHz loop on the wrist at 1 ms RK4 steps leaves the stable region
    text = """\
[sweep]
model = "lin2010"
chunk_size = 2
series = true

[run]
duration = 0.1

[[parameter]]
name = "controller.bandwidth"
values = [4.0, 2000.0, 6.0]
"""
    path = write(tmp_path, text)
    df = ha.sweep(path, tmp_path / "out", scheduler=cluster.scheduler_address, progress=False)
    assert df["error"].isna().tolist() == [True, False, True]
    assert "no longer finite" in df["error"][1] and math.isnan(df["tau_peak.elbow"][1])
    spec = sw.load_spec(path)
    runs = sim.simulate_batch(spec.arm, spec.variants([0, 2]), summary=False, spec=spec.simulation)
    series = sw.read_series(tmp_path / "out")
    assert sorted(set(series["run"])) == [0, 2]
    assert sorted(p.name for p in (tmp_path / "out" / "series").iterdir()) == ["chunk-00000.parquet", "chunk-00001.parquet"]
    for k, r in zip([0, 2], runs):
        s = series[series["run"] == k]
        np.testing.assert_array_equal(s["t"], r.t)
        for j, joint in enumerate(spec.arm.joint_names):
            np.testing.assert_array_equal(s[f"tau.{joint}"], r.tau[:, j])
            np.testing.assert_array_equal(s[f"qd.{joint}"], r.qd[:, j])
    # the rows of a sweep with series equal the core's own summaries
    want = sim.simulate_batch(spec.arm, spec.variants([0, 2]), spec=spec.simulation)
    for name in sim.SUMMARY_NAMES:
        for j, joint in enumerate(spec.arm.joint_names):
            np.testing.assert_allclose(df[f"{name}.{joint}"][[0, 2]], want[name][:, j], rtol=1e-12, atol=1e-15)




def test_the_command_exits_0_or_2_and_leaves_no_partial_output(reference, cluster, tmp_path, capsys):
    spec, out, df = reference
    good = tmp_path / "good"
    rc, stdout, err = run_cli(capsys, "sweep", str(spec), "--out", str(good), "--scheduler", cluster.scheduler_address)
    assert rc == 0, err
    assert "12 runs of 0.2 s in 3 chunks of 4" in stdout and "elbow" in stdout
    pd.testing.assert_frame_equal(ha.read_sweep(good), df)
    # a bad spec: one line, status 2, no folder
    bad = write(tmp_path, SPEC.replace("num = 2", "num = -2"), "bad.toml")
    rc, stdout, err = run_cli(capsys, "sweep", str(bad), "--out", str(tmp_path / "never"))
    assert rc == 2 and stdout == "" and err.count("\n") == 1
    assert err.startswith(f"hydroarm: error: {bad}:21: parameter[2].num: "), err
    assert not (tmp_path / "never").exists()
    # a foreign folder: status 2, left as it is
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "x.parquet").write_bytes(b"not mine")
    rc, stdout, err = run_cli(capsys, "sweep", str(spec), "--out", str(tmp_path / "foreign"))
    assert rc == 2 and err.count("\n") == 1 and "no sweep.json" in err
    assert sorted(p.name for p in (tmp_path / "foreign").iterdir()) == ["x.parquet"]
    # bad options
    rc, stdout, err = run_cli(capsys, "sweep", str(spec), "--out", str(tmp_path / "w"), "--workers", "0")
    assert rc == 2 and "--workers" in err and not (tmp_path / "w").exists()


def test_without_the_study_extras_a_sweep_says_what_to_install(monkeypatch, tmp_path):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "distributed" else real(name, *a))
    with pytest.raises(ValueError, match=r"hydroarm sweep needs the study extras \(distributed missing\): bash scripts/setup.sh study"):
        sw.sweep({"sweep": {"model": "lin2010"}}, tmp_path / "out")
    assert not (tmp_path / "out").exists()
