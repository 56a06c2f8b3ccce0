"""``hydroarm derive`` says what it is doing and can be cut short (issue 14): the ``progress``
callback of ``ha.symbolic.derive`` and the exporters, the command's progress on stderr, and
SIGINT / SIGTERM stopping it with exit status 130, one line and no output file."""

from __future__ import annotations

import io
import os
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import hydroarm as ha
from hydroarm import symbolic
from hydroarm.commands.derive import Progress

from arms import random_arm

ROOT = Path(__file__).resolve().parents[1]
STAGES = ["kinematics", "joint terms", "simplification", "drag"]


class Recorder:
    def __init__(self):
        self.calls = []

    def __call__(self, stage, done, total):
        self.calls.append((stage, done, total))

    def stages(self):
        return [s for k, (s, _, _) in enumerate(self.calls) if k == 0 or self.calls[k - 1][0] != s]

    def check_counts(self):
        """Each stage reports done = 0, 1, ..., total, in that order."""
        for stage in self.stages():
            counts = [(d, t) for s, d, t in self.calls if s == stage]
            total = counts[0][1]
            assert counts == [(d, total) for d in range(total + 1)], (stage, counts)


def test_progress_reports_the_stages_in_order_for_lin2010():
    arm = ha.load("lin2010")
    rec = Recorder()
    dyn = symbolic.derive(arm, progress=rec)
    assert rec.stages() == STAGES
    rec.check_counts()
    assert all(t == 3 for _, _, t in rec.calls)
    # the same closed form as without a callback (quiet by default)
    quiet = symbolic.derive(arm)
    assert dyn.D == quiet.D and dyn.H == quiet.H and dyn.G == quiet.G and dyn.T_compact == quiet.T_compact

    dry = Recorder()
    symbolic.derive(arm.with_fluid(None), progress=dry)
    assert dry.stages() == STAGES[:3]  # no drag in air
    dry.check_counts()


@pytest.mark.parametrize("exporter", ["to_latex", "to_python", "to_c", "to_octave"])
def test_exporters_report_progress(exporter):
    dyn = symbolic.derive(ha.load("lin2010"))
    rec = Recorder()
    text = getattr(symbolic, exporter)(dyn, progress=rec)
    assert rec.stages() == ["export"]
    rec.check_counts()
    assert text == getattr(symbolic, exporter)(dyn)


def test_an_exception_from_the_callback_stops_the_derivation():
    def stop(stage, done, total):
        if stage == "joint terms":
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        symbolic.derive(ha.load("lin2010"), progress=stop)


class FakeTerminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_on_a_terminal_is_one_line_redrawn_then_erased():
    term = FakeTerminal()
    p = Progress(term)
    p("kinematics", 0, 6)
    p("simplification", 6, 6)
    p("drag", 1, 6)
    p.close()
    out = term.getvalue()
    assert "\n" not in out and out.count("\r") == 5 and "derive: drag 1/6, 0:00" in out
    assert out.endswith("\r") and out.rsplit("\r", 2)[1].strip() == ""  # erased at the end
    term = FakeTerminal()
    p = Progress(term)
    p("kinematics", 2, 6)
    p.close(keep=True)  # interrupted: the line stays, and the next message starts on its own
    assert term.getvalue() == "\rderive: kinematics 2/6, 0:00\n"
    # not a terminal: a line per stage; disabled: nothing
    log = io.StringIO()
    p = Progress(log)
    for stage in STAGES:
        for k in range(4):
            p(stage, k, 3)
    p.close()
    assert log.getvalue().splitlines() == [
        "derive: kinematics (3 bodies) at 0:00", "derive: joint terms (3 joints) at 0:00",
        "derive: simplification (3 joints) at 0:00", "derive: drag (3 bodies) at 0:00",
    ]
    log = io.StringIO()
    p = Progress(log, enabled=False)
    p("kinematics", 0, 3)
    p.close()
    assert log.getvalue() == ""


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "hydroarm.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


def test_cli_prints_a_line_per_stage_when_stderr_is_not_a_terminal(tmp_path):
    out = tmp_path / "lin.tex"
    r = _cli("derive", "lin2010", "-o", str(out))
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert [re.sub(r" \(.*", "", x) for x in lines] == [f"derive: {s}" for s in STAGES + ["export"]] + [f"wrote {out}"]
    assert all(re.fullmatch(r"derive: [a-z ]+ \(\d+ [a-z]+\) at \d+:\d\d", x) for x in lines[:-1]), lines
    assert r.stdout == ""
    r = _cli("derive", "lin2010", "--dry", "--quiet")
    assert r.returncode == 0 and r.stderr == "" and r"\begin{align*}" in r.stdout


def test_sigterm_handler_is_restored_after_the_command(tmp_path):
    from hydroarm import cli

    before = signal.getsignal(signal.SIGTERM)
    assert cli.main(["derive", "lin2010", "--quiet", "-o", str(tmp_path / "x.tex")]) == 0
    assert signal.getsignal(signal.SIGTERM) is before


def _slow_arm(folder: Path) -> Path:
    """A 6-joint wet arm with angles in radians (exact transcendental constants): its
    derivation takes minutes, so it is still running when the signal comes."""
    spec = random_arm(np.random.default_rng(1), 6, convention="mdh", prismatic=0.0, cylinders=True,
                      fluid={"density": 1025.0})
    path = folder / "arm.toml"
    path.write_text(spec.to_toml())
    return path


def _read_until(proc, prefix: bytes, timeout: float) -> bytes:
    """Read ``proc``'s stderr until a line starting with ``prefix`` has come; what was read."""
    fd, buf, deadline = proc.stderr.fileno(), b"", time.monotonic() + timeout
    while not any(line.startswith(prefix) for line in buf.split(b"\n")[:-1]):
        left = deadline - time.monotonic()
        assert left > 0, f"no {prefix!r} line within {timeout} s: {buf!r}"
        if select.select([fd], [], [], left)[0]:
            chunk = os.read(fd, 65536)
            assert chunk, f"stderr closed before a {prefix!r} line: {buf!r} (exit {proc.wait()})"
            buf += chunk
    return buf


def _interrupt(cmd, cwd, sig, after: bytes):
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, bufsize=0)
    try:
        head = _read_until(proc, after, timeout=60)
        proc.send_signal(sig)
        out, rest = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, out.decode(), (head + rest).decode()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_derive_with_130_one_line_and_no_file(tmp_path, sig):
    path = _slow_arm(tmp_path)
    cmd = [sys.executable, "-m", "hydroarm.cli", "derive", str(path), "--format", "python", "-o", "gen.py"]
    rc, out, err = _interrupt(cmd, tmp_path, sig, after=b"derive: ")
    assert rc == 130, err
    lines = err.splitlines()
    assert lines[-1] == "hydroarm: interrupted" and "Traceback" not in err, err
    assert all(x.startswith("derive: ") for x in lines[:-1]), err  # progress lines, then the one line
    assert out == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.toml"], "no output file, no temporary file"


def test_an_interrupted_export_leaves_the_old_output_file(tmp_path):
    target = tmp_path / "puma.c"
    target.write_text("old\n")
    cmd = [sys.executable, "-m", "hydroarm.cli", "derive", str(ROOT / "benches" / "puma6_wet.toml"), "--format", "c",
           "-o", str(target)]
    rc, _, err = _interrupt(cmd, tmp_path, signal.SIGINT, after=b"derive: export")
    assert rc == 130 and err.splitlines()[-1] == "hydroarm: interrupted" and "Traceback" not in err, err
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["puma.c"]
