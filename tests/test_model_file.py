"""The model file as a user meets it, from Python: each fault of a hand-written file is a
``hydroarm.ModelError`` (a ``ValueError``) whose one line names the file, the line, the field
and the fault; suspicious values are ``hydroarm.ModelWarning``s, issued once per load; and no
file, however mangled, makes the loader raise anything else or crash the interpreter."""

from __future__ import annotations

import pathlib
import re
import tomllib
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hydroarm as ha

ROOT = pathlib.Path(__file__).resolve().parents[1]
LIN2010 = ha.builtin_source("lin2010")
INERTIA_1 = "[[0.008, -0.003, 0.0], [-0.003, 0.017, 0.0], [0.0, 0.0, 0.022]]"


def edit(old: str, new: str, text: str = LIN2010) -> str:
    """``text`` with the first ``old`` replaced by ``new`` (``old`` must be there)."""
    assert old in text, old
    return text.replace(old, new, 1)


def line_of(text: str, needle: str, nth: int = 1) -> int:
    """1-based line of the ``nth`` line containing ``needle``."""
    hits = [i + 1 for i, line in enumerate(text.splitlines()) if needle in line]
    return hits[nth - 1]


# (id, file text, field, words of the message, (needle, nth) of the line it must point at
# or None where the file has no line for it)
FAULTS = [
    ("malformed-toml", edit('name = "lin2010"', 'name = "lin2010'), "model.name", "invalid basic string", ('name = "lin2010', 1)),
    ("unknown-key", edit("mass = 2.74", "mas = 2.74"), "link[1].mas", "unknown key (did you mean `mass`?)", ("mas = 2.74", 1)),
    ("unknown-key-inline", edit("diameter = 0.06", "diamter = 0.06"), "link[2].cylinders[1].diamter",
     "did you mean `diameter`?", ("diamter", 1)),
    ("unknown-table", edit("[fluid]", "[fluids]"), "fluids", "did you mean `fluid`?", ("[fluids]", 1)),
    ("missing-key", edit("mass = 0.66\n", ""), "link[2].mass", "required, but missing", ("[[link]]", 2)),
    ("missing-name", edit('name = "lin2010"\n', ""), "model.name", "required, but missing", ("[model]", 1)),
    ("wrong-type", edit("mass = 2.74", 'mass = "heavy"'), "link[1].mass", 'expected a number, got the string "heavy"', ("heavy", 1)),
    ("wrong-length", edit("com = [0.24, 0.0, 0.0]", "com = [0.24, 0.0]"), "link[1].com",
     "expected an array of length 3, got 2 elements", ("com = [0.24, 0.0]", 1)),
    ("wrong-inertia-shape", edit(INERTIA_1, "[[0.008, 0.0], [0.0, 0.017], [0.0, 0.0]]"), "link[1].inertia[1]",
     "length 3", ("[[0.008, 0.0]", 1)),
    ("non-finite-nan", edit("mass = 2.74", "mass = nan"), "link[1].mass", "must be finite, got NaN", ("mass = nan", 1)),
    ("non-finite-inf", edit("d = 0.21 ", "d = inf "), "tool.d", "must be finite", ("d = inf", 1)),
    ("zero-mass", edit("mass = 0.7", "mass = 0.0"), "link[3].mass", "must be positive, got 0", ("mass = 0.0", 1)),
    ("negative-mass", edit("mass = 5.0", "mass = -5.0"), "payload.mass", "must be positive, got -5", ("mass = -5.0", 1)),
    ("negative-diameter", edit("diameter = 0.05", "diameter = -0.05"), "link[3].cylinders[1].diameter",
     "must be positive", ("diameter = -0.05", 1)),
    ("zero-length-cylinder", edit("to = [0.0, 0.0, 0.21]", "to = [0.0, 0.0, 0.0]"), "link[3].cylinders[1].to",
     "zero length", ("to = [0.0, 0.0, 0.0]", 1)),
    ("inertia-asymmetric", edit(INERTIA_1, "[[0.008, -0.003, 0.0], [-0.002, 0.017, 0.0], [0.0, 0.0, 0.022]]"),
     "link[1].inertia", "must be symmetric", ("[-0.002", 1)),
    ("inertia-not-positive-definite", edit(INERTIA_1, "[[0.008, -0.003, 0.0], [-0.003, -0.017, 0.0], [0.0, 0.0, 0.022]]"),
     "link[1].inertia", "must be positive definite", ("-0.017", 1)),
    ("inertia-triangle-inequality", edit(INERTIA_1, "[[0.008, 0.0, 0.0], [0.0, 0.017, 0.0], [0.0, 0.0, 0.03]]"),
     "link[1].inertia", "break the triangle inequality", ("0.03]]", 1)),
    ("row-of-the-other-convention", edit("d = 0.11", "d = 0.11\norigin = [0.0, 0.0, 0.0]"), "link[2].origin",
     'mixes the two conventions; the key belongs to the convention "general"', ("origin", 1)),
    ("dh-keys-in-general-model", edit('convention = "mdh"', 'convention = "general"'), "link[1].a",
     'belongs to the D-H conventions "mdh" and "dh"', ("a = 0.0", 1)),
    ("unknown-convention", edit('convention = "mdh"', 'convention = "craig"'), "model.convention",
     'unknown convention "craig"', ("convention", 1)),
    ("unknown-joint-type", edit('joint = "revolute"', 'joint = "ball"'), "link[1].joint", 'unknown joint type "ball"', ("ball", 1)),
    ("no-links", LIN2010.split("[[link]]")[0], "link", "the model has no links", None),
    ("fluid-density-negative", edit("density = 1025.0", "density = -1025.0"), "fluid.density", "must be positive",
     ("density = -1025.0", 1)),
    ("fluid-density-zero", edit("density = 1025.0", "density = 0"), "fluid.density", "must be positive, got 0", ("density = 0", 1)),
    ("conflicting-units", edit("alpha_deg = 90.0", "alpha_deg = 90.0\nalpha = 1.5708"), "link[2].alpha",
     "conflicting units: `alpha_deg` is given too", ("alpha = 1.5708", 1)),
    ("duplicate-key", edit("mass = 2.74", "mass = 2.74\nmass = 2.8"), "link[1].mass", "duplicate key", ("mass = 2.8", 1)),
    ("duplicate-link-name", edit('name = "elbow"', 'name = "shoulder"'), "link[2].name",
     '"shoulder" is already the name of link[1]', ('name = "shoulder"', 2)),
    ("negative-cd", edit("cd = 1.2", "cd = -1.2"), "link[1].cylinders[1].cd", "must not be negative", ("cd = -1.2", 1)),
    ("simulation-table", edit("amplitude = [0.8, 0.5, 0.8]", "amplitude = [0.8, 0.5]"), "simulation.reference.amplitude",
     "expected 3 values", ("amplitude = [0.8, 0.5]", 1)),
    ("simulation-unknown-kind", edit('kind = "sine"', 'kind = "square"'), "simulation.reference.kind",
     'unknown value "square" (expected "sine", "sines", "quintic", "waypoints")', ('kind = "square"', 1)),
    ("overflow", edit("mass = 2.74\ncom = [0.24, 0.0, 0.0]", "mass = 1e308\ncom = [1e300, 0.0, 0.0]"), "link[1].mass",
     "1e308 kg is beyond 1e9 kg", ("mass = 1e308", 1)),
    ("huge-length", edit("a = 0.24", "a = 1e300"), "link[2].a", "1e300 m is beyond 1e4 m", ("a = 1e300", 1)),
    ("huge-gravity", edit("gravity = 9.8", "gravity = 1e308"), "model.gravity", "m/s² is beyond", ("gravity = 1e308", 1)),
]


def expected_prefix(file: str, text: str, field: str, at) -> str:
    line = "" if at is None else f"{line_of(text, *at)}:"
    return f"{file}:{line} {field}: "


@pytest.mark.parametrize("text, field, words, at", [f[1:] for f in FAULTS], ids=[f[0] for f in FAULTS])
def test_each_fault_is_one_line_naming_file_line_field(text, field, words, at):
    with pytest.raises(ha.ModelError) as e:
        ha.loads(text, "bad.toml")
    message = str(e.value)
    assert isinstance(e.value, ValueError)
    assert "\n" not in message
    assert message.startswith(expected_prefix("bad.toml", text, field, at)), message
    fault = message[len(expected_prefix("bad.toml", text, field, at)):]
    assert words in fault, message
    if "." in field or "[" in field:
        assert field not in fault, f"the message repeats the field: {message}"


def test_a_file_on_disk_is_named_by_its_path(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text(edit("mass = 2.74", "mass = -1.0"))
    with pytest.raises(ha.ModelError, match=re.escape(f"{path}:{line_of(path.read_text(), 'mass = -1.0')}: link[1].mass: ")):
        ha.load(str(path))
    with pytest.raises(ha.ModelError, match=re.escape(f"{tmp_path / 'none.toml'}: cannot read")):
        ha.load(str(tmp_path / "none.toml"))
    with pytest.raises(ha.ModelError, match="not a built-in model .built-in: lin2010"):
        ha.load("lin2011")
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe[model]\n")
    with pytest.raises(ha.ModelError, match="cannot read"):
        ha.load(str(binary))


def test_lin2010_loads_clean():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        arm = ha.load("lin2010")
    assert arm.warnings == []
    assert arm.dof == 3


# (id, file text, field, words): values a real arm would not have, which still load
WARNINGS = [
    ("com-far-outside", edit("com = [0.24, 0.0, 0.0]", "com = [2.4, 0.0, 0.0]"), "link[1].com", "outside the link's cylinders"),
    ("cob-far-outside", edit("mass = 0.66", "mass = 0.66\ncob = [0.0, 3.0, 0.0]"), "link[2].cob", "outside the link's cylinders"),
    ("cd-out-of-range", edit("cd = 1.2", "cd = 7.0"), "link[1].cylinders[1].cd", "7 is outside the range 0.2..3"),
    ("ca-out-of-range", edit("ca = 1.0", "ca = 4.0"), "link[1].cylinders[1].ca", "4 is outside the range 0..2"),
    ("cf-large", edit("ca = 1.0 }", "ca = 1.0, cf = 0.5 }"), "link[1].cylinders[1].cf", "large for a skin-friction"),
    ("density-in-g-per-cm3", edit("density = 1025.0", "density = 1.025"), "fluid.density", "check the units"),
    ("mass-in-grams", edit("mass = 0.66", "mass = 660.0"), "link[2].mass", "check the units"),
]


@pytest.mark.parametrize("text, field, words", [w[1:] for w in WARNINGS], ids=[w[0] for w in WARNINGS])
def test_suspicious_values_warn_once_naming_file_line_field(text, field, words):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        arm = ha.loads(text, "odd.toml")
    ours = [w for w in caught if issubclass(w.category, ha.ModelWarning)]
    assert len(ours) == 1, [str(w.message) for w in caught]
    message = str(ours[0].message)
    assert message == arm.warnings[0] and len(arm.warnings) == 1
    assert re.match(rf"odd\.toml:\d+: {re.escape(field)}: ", message), message
    assert words in message
    # the warning points at the line of the field in the file
    line = int(message.split(":")[1])
    assert field.split(".")[-1].split("[")[0] in text.splitlines()[line - 1] or "[[link]]" in text.splitlines()[line - 1]
    # and at the caller's line in Python, not inside hydroarm
    assert ours[0].filename == __file__
    # later use of the arm warns no more
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        arm.inverse_dynamics(np.zeros(3), np.zeros(3), np.zeros(3))


def test_warnings_can_be_made_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error", ha.ModelWarning)
        with pytest.raises(ha.ModelWarning, match="fluid.density"):
            ha.loads(edit("density = 1025.0", "density = 1.025"))


def test_a_loaded_model_matches_its_file():
    # the loader's values are the file's (units: alpha_deg in degrees, masses in kg)
    arm = ha.load("lin2010")
    source = tomllib.loads(LIN2010)
    for link, row in zip(arm.links(), source["link"]):
        assert link["mass"] == row["mass"]
        np.testing.assert_array_equal(link["inertia"], row["inertia"])
    assert arm.fluid.density == source["fluid"]["density"]


def test_panics_cannot_abort_the_interpreter():
    # PyO3 turns a Rust panic into pyo3_runtime.PanicException at the boundary, unless the
    # build aborts on panic: no profile may set `panic = "abort"`
    cargo = tomllib.loads((ROOT / "Cargo.toml").read_text())
    for name, profile in cargo.get("profile", {}).items():
        assert profile.get("panic", "unwind") == "unwind", f"profile.{name}"
    for crate in ("hydroarm", "hydroarm-py"):
        manifest = tomllib.loads((ROOT / "crates" / crate / "Cargo.toml").read_text())
        assert "panic" not in str(manifest.get("profile", {})), crate


# --- property test: mangled model files either load or raise ModelError ---------------

TOKEN = re.compile(r'\s+|[=\[\]{},]|"[^"\n]*"|[^\s=\[\]{},"]+')
TOKENS = TOKEN.findall(LIN2010)
LINES = LIN2010.splitlines()
NASTY = ["nan", "inf", "-inf", "0", "-0.0", "-1", "1e308", "1e-320", "1e400", "99999999999999999999", '"x"', "true",
         "[]", "[1, 2]", "[1, 2, 3]", "{}", "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]", '"dnv"', '"general"', '"prismatic"',
         "[link]", "[[link]]", "[tool]", "\n", "=", "'", '"', "#", "é", "\x00", "\\"]
KEYS = ["name", "convention", "gravity", "density", "kinematic_viscosity", "current", "preset", "joint", "a", "alpha",
        "alpha_deg", "d", "theta", "theta_deg", "origin", "rpy", "rpy_deg", "axis", "mass", "com", "inertia", "cylinders",
        "volume", "cob", "from", "to", "diameter", "cd", "ca", "cf", "duration", "dt"]

token_index = st.integers(0, len(TOKENS) - 1)
line_index = st.integers(0, len(LINES) - 1)
replacement = st.one_of(st.sampled_from(NASTY + KEYS), st.text(max_size=8), st.floats().map(repr))
token_edit = st.one_of(
    st.tuples(st.just("replace"), token_index, replacement),
    st.tuples(st.just("delete"), token_index, st.just("")),
    st.tuples(st.just("insert"), token_index, replacement),
)
line_edit = st.one_of(
    st.tuples(st.just("drop-line"), line_index, line_index),
    st.tuples(st.just("copy-line"), line_index, line_index),
    st.tuples(st.just("swap-lines"), line_index, line_index),
)


def apply(edits) -> str:
    tokens, lines = list(TOKENS), list(LINES)
    for kind, i, x in edits:
        if kind in ("drop-line", "copy-line", "swap-lines"):
            i, j = min(i, len(lines) - 1), min(x, len(lines) - 1)
            if not lines:
                continue
            if kind == "drop-line":
                del lines[i]
            elif kind == "copy-line":
                lines.insert(j, lines[i])
            else:
                lines[i], lines[j] = lines[j], lines[i]
            tokens = TOKEN.findall("\n".join(lines) + "\n")
        else:
            if not tokens:
                continue
            i = min(i, len(tokens) - 1)
            if kind == "replace":
                tokens[i] = x
            elif kind == "delete":
                del tokens[i]
            else:
                tokens.insert(i, x)
            lines = "".join(tokens).splitlines()
    return "".join(tokens)


def loads_or_model_error(text: str) -> None:
    """The property: a valid, usable model, or ModelError; never another exception."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ha.ModelWarning)
        try:
            arm = ha.loads(text, "fuzz.toml")
        except ha.ModelError as e:
            assert str(e).startswith("fuzz.toml") and "\n" not in str(e), str(e)
            return
    assert arm.dof >= 1
    q = np.zeros(arm.dof)
    assert arm.inverse_dynamics(q, q, q).shape == (arm.dof,)
    assert arm.mass_matrix(q).shape == (arm.dof, arm.dof)
    for w in arm.warnings:
        assert w.startswith("fuzz.toml") and "\n" not in w


@settings(max_examples=400, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.one_of(token_edit, line_edit), min_size=1, max_size=4))
def test_mutated_model_files_load_or_raise_model_error(edits):
    loads_or_model_error(apply(edits))


@settings(max_examples=200, derandomize=True, deadline=None)
@given(st.text(max_size=200))
def test_random_text_loads_or_raises_model_error(text):
    loads_or_model_error(text)
