"""Hostile input (issue 14), the security items: names never become code in derive's exports,
and a model's name never sends output outside the working folder."""

from __future__ import annotations

import ast
import os
import subprocess
import sys

import numpy as np
import pytest

import hydroarm as ha
from hydroarm import simulation as sim
from hydroarm._files import safe_component
from hydroarm.symbolic.export import _text
from hydroarm.urdf._convert import toml_value

EVIL = [
    'x"""\nimport os; os.system(\'touch PWNED\')\n"""',
    "x */\n#error INJECTED\n/* ",
    "x\n\\immediate\\write18{touch PWNED}",
    "x\nsystem('touch PWNED')",
    "a\\N{x}\\",
    "^^J\\input{/etc/passwd}",
    "*/ #include </etc/passwd> /*",
    "??/ trigraph",
    "é✓肩😀",
]


@pytest.mark.parametrize("name", EVIL)
def test_names_in_comments_and_docstrings_stay_text(name):
    for lang in ("python", "c", "octave", "latex"):
        t = _text(name, lang)
        assert "\n" not in t and "\r" not in t and t.isascii()
    assert "*/" not in _text(name, "c") and "??" not in _text(name, "c")
    assert "^^" not in _text(name, "latex")
    # a docstring with it parses to one string and nothing else
    tree = ast.parse(f'"""{_text(name, "python")}"""\nX = 1\n')
    assert [type(n).__name__ for n in tree.body] == ["Expr", "Assign"]


def _evil_model(name: str) -> str:
    # a model file cannot carry a control character in a name (refused at load: the other
    # tests), so the printable part of each attack is what reaches the exporters
    printable = "".join(c if c.isprintable() else " " for c in name)
    text = ha.builtin_source("lin2010")
    return text.replace('name = "lin2010"', f"name = {toml_value(printable)}", 1)


@pytest.mark.parametrize("name", EVIL)
def test_derive_exports_of_an_evil_name_contain_only_the_model(tmp_path, name):
    from hydroarm import symbolic

    arm = ha.loads(_evil_model(name), "evil.toml").with_fluid(None).without_payload()
    dyn = symbolic.derive(arm)
    py = symbolic.export.to_python(dyn)
    tree = ast.parse(py)
    # the module: its docstring, an import, constants and functions; no other statement
    kinds = {type(n).__name__ for n in tree.body}
    assert kinds <= {"Expr", "Import", "Assign", "FunctionDef"}, kinds
    assert isinstance(tree.body[0], ast.Expr) and sum(isinstance(n, ast.Expr) for n in tree.body) == 1
    (tmp_path / "gen.py").write_text(py)
    subprocess.run([sys.executable, "-c", "import gen"], cwd=tmp_path, check=True)
    assert not (tmp_path / "PWNED").exists()
    c = symbolic.export.to_c(dyn)
    # the name stays inside the header comment: no directive of its own, and a C compiler
    # reads the file as hydroarm wrote it
    assert not any(line.lstrip().startswith(("#error", "#include </etc")) for line in c.splitlines())
    if _have("gcc"):
        gcc = subprocess.run(["gcc", "-std=c99", "-fsyntax-only", "-x", "c", "-"], input=c, capture_output=True, text=True)
        assert gcc.returncode == 0, gcc.stderr[:500]
    for text, comment in ((symbolic.export.to_octave(dyn), "%"), (symbolic.export.to_latex(dyn), "%")):
        for line in text.splitlines():
            assert "system(" not in line or line.lstrip().startswith(comment)
            assert "\\immediate" not in line or line.lstrip().startswith(comment)


def _have(cmd: str) -> bool:
    from shutil import which

    return which(cmd) is not None


@pytest.mark.parametrize("name, expected", [
    ("../../../elsewhere", "_.._.._elsewhere"), ("/etc/passwd", "_etc_passwd"), ("..", "model"), ("", "model"),
    (".", "model"), ("lin2010", "lin2010"), ("a b/c", "a_b_c"), ("é✓", "_"),
])
def test_a_name_is_one_safe_path_component(name, expected):
    s = safe_component(name)
    assert s == expected and "/" not in s and s not in (".", "..", "") and not os.path.isabs(s)


@pytest.mark.parametrize("name", ["../../../elsewhere", "/tmp/hydroarm-absolute", "..", ""])
def test_simulate_writes_inside_out_whatever_the_name(tmp_path, name):
    (tmp_path / "work").mkdir()
    path = tmp_path / "work" / "evil.toml"
    path.write_text(_evil_model(name) if name else ha.builtin_source("lin2010").replace('name = "lin2010"', 'name = ""', 1))
    r = subprocess.run([sys.executable, "-m", "hydroarm.cli", "simulate", str(path), "--duration", "0.05", "--no-plots"],
                       capture_output=True, text=True, cwd=tmp_path / "work", timeout=300)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "work" / "out"
    (folder,) = list(out.iterdir())
    assert (folder / "summary.json").exists() and folder.name not in (".", "..")
    # nothing beside the working folder, nothing at the absolute path
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"]
    assert not os.path.exists("/tmp/hydroarm-absolute")


@pytest.mark.parametrize("command, args", [
    ("derive", ["--format", "python", "-o"]), ("export", ["--format", "urdf", "-o"]), ("view", ["--out"]),
])
def test_a_destination_that_is_a_folder_is_refused_before_the_work(tmp_path, command, args):
    r = subprocess.run([sys.executable, "-m", "hydroarm.cli", command, "lin2010", *args, str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "is a folder" in r.stderr and "Traceback" not in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_folder_named_like_a_builtin_does_not_hide_it(tmp_path):
    (tmp_path / "lin2010").mkdir()
    r = subprocess.run([sys.executable, "-m", "hydroarm.cli", "info", "lin2010"], capture_output=True, text=True,
                       cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, "-m", "hydroarm.cli", "info", "lin2010/"], capture_output=True, text=True,
                       cwd=tmp_path, timeout=120)
    assert r.returncode == 2 and "is a folder, not a model file" in r.stderr


@pytest.mark.parametrize("special", ["/dev/zero", "fifo"])
def test_a_fifo_or_device_is_refused_not_read(tmp_path, special):
    if special == "fifo":
        special = str(tmp_path / "arm.toml")
        os.mkfifo(special)
    r = subprocess.run([sys.executable, "-m", "hydroarm.cli", "info", special], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "not a regular file" in r.stderr, r.stderr


@pytest.mark.parametrize("tail, where, message", [
    # the reproducer, cut to the file cap: one huge array under an unknown key
    ("[junk]\nx = [" + ",".join(["1.5"] * 150_000) + "]\n", "junk.x", "an array of more than 100000 values"),
    # many arrays, each within the cap
    ("[junk]\n" + "".join(f"k{i} = [{','.join(['1'] * 50)}]\n" for i in range(25_000)), "junk.k", "holds more than 1000000 values"),
    # many keys
    ("[junk]\n" + "".join(f"k{i} = 1\n" for i in range(100_001)), "junk.k", "sets more than 100000 keys"),
])
def test_a_file_holding_too_much_is_refused_before_it_is_parsed(tmp_path, capsys, tail, where, message):
    from cliutil import run_cli

    path = tmp_path / "big.toml"
    path.write_text(ha.builtin_source("lin2010") + "\n" + tail)
    rc, out, err = run_cli(capsys, "info", str(path))
    assert rc == 2 and out == "" and err.count("\n") == 1, err[:300]
    assert "big.toml:" in err and where in err and message in err, err
    # the same from the API, and through the reader the other layers use
    with pytest.raises(ha.ModelError, match=message):
        ha.load(path)
    with pytest.raises(ha.ModelError, match=message):
        ha._core.parse_toml(path.read_text(), str(path))


def test_impossible_runs_are_errors_not_aborts():
    arm = ha.load("lin2010")
    with pytest.raises(ValueError, match=r"dt: .* more than a run may take"):
        ha.simulate(arm, duration=1e9)
    with pytest.raises(ValueError, match=r"duration: the run would record .* GB"):
        ha.simulate(arm, duration=2e5)
    with pytest.raises(ValueError, match=r"controller.period: .* longer than the run"):
        ha.simulate(arm, duration=1.0, controller=ha.PDFeedforward(rate=1e-300))


@pytest.mark.parametrize("dt", ["1e-18", "1e-19"])
def test_tiny_steps_on_the_command_line(tmp_path, dt):
    r = subprocess.run([sys.executable, "-m", "hydroarm.cli", "simulate", "lin2010", "--dt", dt, "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "dt" in r.stderr and not (tmp_path / "o").exists()


def _torques(arm):
    return arm.inverse_dynamics([0.1] * arm.dof, [0.2] * arm.dof, [0.3] * arm.dof)


@pytest.mark.parametrize("name", ["lin2010", "alpha5", "oberon7"])
def test_an_arm_pickles_and_copies_to_an_equal_arm(name):
    import copy
    import pickle

    import numpy as np

    for arm in (ha.load(name), ha.load(name).with_fluid(None), ha.load(name).without_payload()):
        for other in (pickle.loads(pickle.dumps(arm)), copy.deepcopy(arm), copy.copy(arm)):
            np.testing.assert_allclose(_torques(other), _torques(arm), rtol=0, atol=1e-12)
            assert other.joint_names == arm.joint_names and other.file == arm.file
            assert (other.fluid is None) == (arm.fluid is None)


def test_an_arm_goes_to_a_spawned_process():
    import multiprocessing

    import numpy as np

    arm = ha.load("lin2010").with_fluid(None)
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        (tau,) = pool.map(_torques, [arm])
    np.testing.assert_allclose(tau, _torques(arm), rtol=0, atol=1e-12)


def test_fluid_takes_any_sequence_and_names_its_faults():
    import numpy as np

    for current in ([0.1, 0.0, 0.0], (0.1, 0.0, 0.0), np.array([0.1, 0.0, 0.0])):
        assert ha.Fluid(current=current).current == (0.1, 0.0, 0.0)
        assert ha.SEAWATER.with_current(current).current == (0.1, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"current: expected 3 numbers \[x, y, z\] in m/s, got 2"):
        ha.Fluid(current=[0.1, 0.2])
    with pytest.raises(ValueError, match=r"current: expected \[x, y, z\] in m/s, got 'east'"):
        ha.Fluid(current="east")
    with pytest.warns(ha.ModelWarning, match=r"Fluid\(density=1.025\): 1.025 kg/m³ is not a liquid's density"):
        ha.Fluid(density=1.025)


def test_version():
    r = subprocess.run([sys.executable, "-m", "hydroarm.cli", "--version"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == f"hydroarm {ha.__version__}"


def test_ctrl_c_stops_a_long_simulation(tmp_path):
    # the run checks for a pending KeyboardInterrupt about a hundred times: Ctrl-C stops it
    # at once with the usual exception, not after the run
    import subprocess
    import sys

    script = tmp_path / "sig.py"
    script.write_text(
        "import os, signal, threading, time\n"
        "import hydroarm as ha\n"
        "arm = ha.load('lin2010')\n"
        "threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()\n"
        "t0 = time.time()\n"
        "try:\n"
        "    ha.simulate(arm, duration=5000.0, record_terms=False)\n"
        "    print('finished')\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', time.time() - t0)\n"
    )
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert out.stdout.startswith("interrupted"), out.stdout + out.stderr


@pytest.mark.parametrize(
    "table, message",
    [
        ('[simulation.reference]\nkind = "sine"\namplitude = "x"\nfrequency = 1\n',
         "simulation.reference: expected a number (every joint) or an array of numbers (one per joint)"),
        ('[simulation.reference]\nkind = "sine"\namplitude = 1\nfrequency = 1\n[simulation.controller]\nkp = {a = 1}\n',
         "simulation.controller.kp: expected a number (every joint) or an array of numbers (one per joint)"),
    ],
)
def test_a_value_of_the_wrong_shape_is_named_in_words_not_serdes(table, message):
    # serde's "data did not match any variant of untagged enum PerJoint" is the schema's
    # inside: the message says what the value may be
    text = '[model]\nname = "b"\n[[link]]\nmass = 1\ninertia = [[1,0,0],[0,1,0],[0,0,1]]\n' + table
    with pytest.raises(ha.ModelError) as e:
        ha.loads(text, "b.toml")
    assert message in str(e.value) and "untagged" not in str(e.value)
    with pytest.raises(ValueError) as e:
        spec = {"reference": {"kind": "sine", "amplitude": "x", "frequency": 1}}
        ha.simulate(ha.load("lin2010"), duration=0.1, spec=spec)
    assert "expected a number (every joint)" in str(e.value) and "untagged" not in str(e.value)


def test_csv_round_trips_joint_names_with_commas_dots_and_quotes(tmp_path):
    from hydroarm import simulation as sim

    text = (
        '[model]\nname = "odd"\n'
        '[[link]]\nname = "a,b"\nmass = 1\ninertia = [[0.1,0,0],[0,0.1,0],[0,0,0.1]]\n'
        '[[link]]\nname = "c.d"\nalpha = 1.0\na = 0.3\nmass = 1\ninertia = [[0.1,0,0],[0,0.1,0],[0,0,0.1]]\n'
        '[[link]]\nname = \'say "hi"\'\na = 0.2\nmass = 1\ninertia = [[0.1,0,0],[0,0.1,0],[0,0,0.1]]\n'
    )
    arm = ha.loads(text, "odd.toml")
    run = ha.simulate(arm, reference=sim.Sine([0.2, 0.1, 0.1], [0.5, 0.5, 0.5]), duration=0.05)
    run.to_csv(tmp_path / "odd.csv")
    back = sim.SimulationResult.from_csv(tmp_path / "odd.csv")
    assert back.joint_names == ["a,b", "c.d", 'say "hi"']
    np.testing.assert_array_equal(back.tau, run.tau)
    for name, part in run.terms.items():
        np.testing.assert_array_equal(back.terms[name], part)


def test_a_waypoint_csv_with_a_byte_order_mark_reads_and_a_foreign_encoding_is_named(tmp_path):
    from hydroarm import simulation as sim

    good = tmp_path / "bom.csv"
    good.write_bytes("\ufefft,q1,q2,q3\n0,0,0,0\n1,0.1,0.2,0.3\n".encode("utf-8"))
    wp = sim.Waypoints.from_csv(good, ["j1", "j2", "j3"])
    np.testing.assert_array_equal(wp.t, [0.0, 1.0])
    bad = tmp_path / "latin1.csv"
    bad.write_bytes("t,q1,q2,q3\n0,0,0,0\n# caf\xe9\n".encode("latin-1"))
    with pytest.raises(ValueError, match="not UTF-8 text"):
        sim.Waypoints.from_csv(bad, ["j1", "j2", "j3"])


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_child_computes_batches_without_hanging(tmp_path):
    # a child forked after the thread pool started has its memory but not its threads: it
    # must work on its own thread (multiprocessing's fork start method), not wait forever
    script = tmp_path / "fork.py"
    script.write_text(
        "import os\n"
        "import numpy as np\n"
        "import hydroarm as ha\n"
        "arm = ha.load('lin2010')\n"
        "q = np.random.default_rng(0).random((20000, 3))\n"
        "want = arm.inverse_dynamics(q, q, q)\n"
        "pid = os.fork()\n"
        "if pid == 0:\n"
        "    ok = np.array_equal(arm.inverse_dynamics(q, q, q), want) and arm.mass_matrix(q).shape == (20000, 3, 3)\n"
        "    os._exit(0 if ok else 3)\n"
        "_, status = os.waitpid(pid, 0)\n"
        "print('child', os.waitstatus_to_exitcode(status))\n"
    )
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "child 0", out.stdout + out.stderr


def test_a_waypoint_reference_starts_and_stops_without_an_acceleration_step():
    # the reproducer: the clamped spline's acceleration went 0.72 -> 0 rad/s² at the last sample
    arm = ha.load("alpha5")
    n = arm.dof
    wp = sim.Waypoints(t=[0.0, 0.4, 1.0, 1.5], q=[[0.0] * n, [0.3] * n, [-0.2] * n, [0.1] * n])
    run = ha.simulate(arm, reference=wp, duration=1.5, dt=0.001, record_terms=False)
    for k in (0, -1):
        np.testing.assert_allclose(run.qd_ref[k], 0.0, atol=1e-12)
        np.testing.assert_allclose(run.qdd_ref[k], 0.0, atol=1e-12)
    # next to the ends the acceleration is small (it ramps from zero), not a step
    peak = np.abs(run.qdd_ref).max()
    assert np.abs(run.qdd_ref[1]).max() < 0.02 * peak and np.abs(run.qdd_ref[-2]).max() < 0.02 * peak


def test_an_exported_urdf_and_its_sidecar_are_written_as_one_set(tmp_path, monkeypatch):
    # a failure while the second file is written leaves both old files and no temporary file
    from hydroarm import _files
    from hydroarm.cli import main

    out = tmp_path / "alpha5.urdf"
    assert main(["export", "alpha5", "-o", str(out)]) == 0
    side = sorted(p for p in tmp_path.iterdir() if p != out)
    assert len(side) == 1  # the hydro sidecar
    before = {p: p.read_bytes() for p in (out, side[0])}
    real = os.fsync
    calls = []

    def failing(fd):
        calls.append(fd)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        return real(fd)

    monkeypatch.setattr(_files.os, "fsync", failing)
    assert main(["export", "alpha5", "-o", str(out)]) == 2
    assert {p: p.read_bytes() for p in (out, side[0])} == before
    assert sorted(tmp_path.iterdir()) == sorted(before)


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_during_simulate_leaves_the_old_output_set_whole(tmp_path, sig):
    # #14: SIGINT at 6 s left four files replaced and the rest old; SIGTERM left a 5 MB
    # temporary file. Sent at several points of a long run, the folder keeps the old set,
    # whole, and nothing else is left beside it
    import signal
    import time

    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "hydroarm.cli", "simulate", "lin2010", "--out", str(out)]
    r = subprocess.run(cmd + ["--duration", "0.2"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    old = {p.name: p.read_bytes() for p in out.iterdir()}
    for delay in (0.3, 2.5, 4.0):
        p = subprocess.Popen(cmd + ["--duration", "2000"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        time.sleep(delay)
        p.send_signal(getattr(signal, sig))
        _, err = p.communicate(timeout=120)
        assert p.returncode != 0
        if delay > 2:
            # well inside the run: stopped as Ctrl-C stops it
            assert p.returncode == 130 and err.decode().strip().splitlines()[-1] == "hydroarm: interrupted", err.decode()
        assert {q.name: q.read_bytes() for q in out.iterdir()} == old, f"{sig} at {delay} s"
        assert sorted(q.name for q in tmp_path.iterdir()) == ["run"], f"{sig} at {delay} s left {sorted(tmp_path.iterdir())}"


def test_a_signal_during_the_swap_waits_until_the_new_set_is_whole(tmp_path, monkeypatch):
    # the renames that move a staged set in are one step: SIGINT arriving at the first of
    # them stops the command only after the last, so the folder holds the new set whole
    import signal

    from hydroarm import _files

    out = tmp_path / "run"
    out.mkdir()
    for name in ("a.csv", "b.csv", "c.csv"):
        (out / name).write_text("old")
    real, calls = os.replace, []

    def interrupted(src, dst):
        calls.append(dst)
        if len(calls) == 1:
            os.kill(os.getpid(), signal.SIGINT)
        real(src, dst)

    monkeypatch.setattr(_files.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        with _files.staged_output(out) as stage:
            for name in ("a.csv", "b.csv", "c.csv"):
                (stage / name).write_text("new")
    assert len(calls) == 3
    assert {p.name: p.read_text() for p in out.iterdir()} == {"a.csv": "new", "b.csv": "new", "c.csv": "new"}
    assert sorted(q.name for q in tmp_path.iterdir()) == ["run"]
    # a URDF and its sidecar the same way
    calls.clear()
    files = {tmp_path / "arm.urdf": "new urdf", tmp_path / "arm.hydro.toml": "new sidecar"}
    with pytest.raises(KeyboardInterrupt):
        _files.atomic_write_set(files)
    assert len(calls) == 2 and all(p.read_text() == t for p, t in files.items())
