"""One reader for model files (#14): a file written in TOML 1.1 (a byte-order mark, an
inline table over several lines with a trailing comma, ``\\x41`` escapes) loads with
``ha.load`` and reads the same in every other layer — simulate's defaults, info, derive,
export, view, identification — which read the model loader's own parse."""

from __future__ import annotations

import subprocess
import sys

import pytest

import hydroarm as ha


@pytest.fixture(scope="module")
def toml11(tmp_path_factory):
    text = ha.load("lin2010").source
    text = text.replace('name = "lin2010"', 'name = "lin\\x41rm"', 1)
    # the payload table as an inline table over three lines, with a trailing comma
    head, sep, rest = text.partition("[payload]\n")
    assert sep
    body, _, tail = rest.partition("\n[")
    items = [line.split("#")[0].strip() for line in body.splitlines() if line.split("#")[0].strip()]
    inline = "payload = {\n  " + ",\n  ".join(items) + ",\n}\n"
    # (a top-level key comes before the first table)
    text = inline + head + "\n[" + tail
    path = tmp_path_factory.mktemp("toml11") / "arm11.toml"
    path.write_bytes(b"\xef\xbb\xbf" + text.encode())
    return path


def test_a_toml_1_1_file_reads_the_same_everywhere(toml11, tmp_path):
    arm = ha.load(str(toml11))
    assert arm.name == "linArm"
    assert arm.payload() is not None and arm.payload()["mass"] == 5.0
    # simulate's defaults come from the file's [simulation]
    run = ha.simulate(arm, duration=0.05)
    assert run.q.shape[1] == 3
    assert "lin" in arm.to_toml()
    assert ha.loads(arm.to_toml(), name="again.toml").payload()["mass"] == 5.0
    for args in (["info", str(toml11)], ["derive", str(toml11), "--format", "python", "-o", str(tmp_path / "gen.py")],
                 ["export", str(toml11), "-o", str(tmp_path / "out.urdf")], ["view", str(toml11), "--out", str(tmp_path / "v.html")]):
        r = subprocess.run([sys.executable, "-m", "hydroarm.cli", *args], capture_output=True, text=True)
        assert r.returncode == 0, (args, r.stderr)
        assert "TOMLDecodeError" not in r.stderr and "Traceback" not in r.stderr


def test_the_reader_names_the_file_and_line():
    with pytest.raises(ha.ModelError, match=r"bad\.toml:2: "):
        ha._toml.loads("a = 1\nb = [1,\n", "bad.toml")
    import sympy as sp

    doc = ha._toml.loads("x = 0.1\ny = [2.5e-3, 3]\n", parse_float=sp.Rational)
    assert doc == {"x": sp.Rational(1, 10), "y": [sp.Rational(1, 400), 3]}
