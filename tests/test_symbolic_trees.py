"""The closed form (hydroarm.symbolic) of kinematic trees against the numeric engine: fixed
links merged into their parents (mass, inertia, volume, cylinders), branches, continuous
joints, named frames and a payload on any of them (``docs/model-file.md``, ``docs/symbolic.md``).

Each model is evaluated wet (with a current) and dry; the exact expressions are evaluated at
random states (evalf at 30 digits) and compared with the engine to 1e-12.
"""

from __future__ import annotations

import ctypes
import importlib.util
import shutil
import subprocess

import numpy as np
import pytest
import sympy as sp

import hydroarm as ha
from hydroarm import symbolic

# hand-made masses and shapes can be unusual (dense links, a centre of mass off the cylinders)
pytestmark = pytest.mark.filterwarnings("ignore:.*(density of|outside the link):Warning")

# A two-jaw gripper (modified D-H): a heavy mount fixed on the base (it moves nothing), a
# shoulder on it, a continuous elbow, a fixed wrist housing with two cylinders, two jaws (one
# prismatic, one revolute) hanging from the housing, and a camera arm branching off the
# shoulder after them. The payload is held at a frame on the prismatic jaw.
GRIPPER = """
[model]
name = "gripper"
convention = "mdh"
gravity = [0.3, -0.2, -9.8]

[fluid]
density = 1025.0
current = [0.2, -0.1, 0.05]

[[link]]
name = "mount"
joint = "fixed"
parent = "base"
d = 0.1
theta_deg = 30.0
mass = 2.0
com = [0.0, 0.0, -0.05]
inertia = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.008]]
cylinders = [{ from = [0.0, 0.0, -0.1], to = [0.0, 0.0, 0.0], diameter = 0.12 }]

[[link]]
name = "shoulder"
d = 0.05
mass = 1.2
com = [0.02, 0.0, 0.03]
inertia = [[0.012, 0.001, 0.0], [0.001, 0.014, 0.0], [0.0, 0.0, 0.01]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.0, 0.0, 0.08], diameter = 0.09, cd = 1.1 }]

[[link]]
name = "elbow"
joint = "continuous"
a = 0.05
alpha_deg = 90.0
theta_deg = 90.0
mass = 0.9
com = [0.1, 0.0, 0.01]
inertia = [[0.004, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.021]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.2, 0.0, 0.0], diameter = 0.07, ca = 0.9 }]

[[link]]
name = "wrist"
joint = "fixed"
a = 0.2
alpha_deg = -90.0
d = 0.03
theta_deg = 45.0
mass = 0.6
com = [0.01, 0.0, 0.02]
inertia = [[0.002, 0.0, 0.0001], [0.0, 0.003, 0.0], [0.0001, 0.0, 0.0025]]
cylinders = [
  { from = [0.0, 0.0, 0.0], to = [0.0, 0.0, 0.06], diameter = 0.08, cd = 1.0, ca = 0.8 },
  { from = [-0.04, 0.0, 0.06], to = [0.04, 0.0, 0.06], diameter = 0.03, cf = 0.004 },
]

[[link]]
name = "jaw_left"
joint = "prismatic"
parent = "wrist"
a = 0.04
alpha_deg = 90.0
d = 0.02
mass = 0.15
com = [0.0, 0.0, 0.03]
inertia = [[0.0003, 0.0, 0.0], [0.0, 0.0003, 0.0], [0.0, 0.0, 0.0001]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.0, 0.01, 0.06], diameter = 0.02 }]

[[link]]
name = "jaw_right"
parent = "wrist"
a = -0.04
alpha_deg = 90.0
d = 0.01
theta_deg = 180.0
mass = 0.15
com = [0.03, 0.0, 0.0]
inertia = [[0.0001, 0.0, 0.0], [0.0, 0.0003, 0.0], [0.0, 0.0, 0.0003]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.06, 0.0, 0.0], diameter = 0.02, cd = 1.3 }]
cob = [0.025, 0.0, 0.001]

[[link]]
name = "camera_arm"
parent = "shoulder"
a = 0.1
alpha_deg = -90.0
mass = 0.3
com = [0.05, 0.0, 0.0]
inertia = [[0.0002, 0.0, 0.0], [0.0, 0.001, 0.0], [0.0, 0.0, 0.001]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.1, 0.0, 0.0], diameter = 0.04 }]
volume = 0.0002

[[frame]]
name = "fingertip"
parent = "jaw_left"
a = 0.01
alpha_deg = 90.0
d = 0.06

[tool]
parent = "wrist"
d = 0.08

[payload]
frame = "fingertip"
mass = 0.4
com = [0.0, 0.01, 0.02]
inertia = [[0.0002, 0.0, 0.0], [0.0, 0.0003, 0.0], [0.0, 0.0, 0.0001]]
volume = 0.0001
"""

# Convention "general": a trunk with two branches; on the first a fixed collar, a massless
# fixed flange on the collar (fixed on fixed) and a continuous joint on the flange; on the
# second a revolute joint about a skew axis and a prismatic slider. The payload is held at
# the flange (a fixed link's frame, on the trunk's body); the tool and a [[frame]] are unused.
GENERAL_TREE = """
[model]
name = "general_tree"
convention = "general"
gravity = 9.81

[fluid]
density = 998.0
current = [-0.1, 0.15, 0.0]

[[link]]
name = "trunk"
origin = [0.0, 0.0, 0.1]
mass = 1.5
com = [0.0, 0.0, 0.05]
inertia = [[0.02, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.01]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.0, 0.0, 0.1], diameter = 0.1 }]

[[link]]
name = "collar"
joint = "fixed"
origin = [0.05, 0.0, 0.1]
rpy_deg = [90.0, 0.0, 0.0]
mass = 0.5
com = [0.0, 0.02, 0.0]
inertia = [[0.001, 0.0, 0.0], [0.0, 0.0008, 0.0], [0.0, 0.0, 0.001]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.0, 0.0, 0.05], diameter = 0.06, cf = 0.003 }]
cob = [0.0, 0.0, 0.02]

[[link]]
name = "flange"
joint = "fixed"
parent = "collar"
origin = [0.0, 0.0, 0.05]
rpy_deg = [0.0, 0.0, 45.0]

[[link]]
name = "left"
joint = "continuous"
parent = "flange"
origin = [0.0, 0.1, 0.0]
axis = [1.0, 0.0, 0.0]
mass = 0.7
com = [0.0, 0.1, 0.0]
inertia = [[0.006, 0.0, 0.0], [0.0, 0.001, 0.0], [0.0, 0.0, 0.006]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.0, 0.2, 0.0], diameter = 0.05 }]

[[link]]
name = "right"
parent = "trunk"
origin = [0.1, 0.0, 0.0]
rpy_deg = [0.0, 60.0, 0.0]
axis = [0.0, 1.0, 1.0]
mass = 0.6
com = [0.05, 0.0, 0.0]
inertia = [[0.001, 0.0, 0.0], [0.0, 0.004, 0.0], [0.0, 0.0, 0.004]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.15, 0.0, 0.0], diameter = 0.05 }]

[[link]]
name = "slider"
joint = "prismatic"
origin = [0.15, 0.0, 0.0]
axis = [1.0, 0.0, 0.0]
mass = 0.2
inertia = [[0.0001, 0.0, 0.0], [0.0, 0.0002, 0.0], [0.0, 0.0, 0.0002]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.08, 0.0, 0.0], diameter = 0.03 }]

[[frame]]
name = "sensor"
parent = "collar"
origin = [0.0, 0.03, 0.0]

[tool]
parent = "left"
origin = [0.0, 0.2, 0.0]
rpy_deg = [0.0, 90.0, 0.0]

[payload]
frame = "flange"
mass = 0.8
com = [0.01, 0.0, 0.03]
inertia = [[0.001, 0.0, 0.0], [0.0, 0.001, 0.0], [0.0, 0.0, 0.0005]]
volume = 0.0003
cob = [0.0, 0.0, 0.02]
"""

# Classic D-H: a fork. The last [[link]] is fixed (a tip housing on the second branch), so
# the tool, left without a parent, hangs from it, and so does the payload at the tool.
DH_FORK = """
[model]
name = "dh_fork"
convention = "dh"

[fluid]
density = 1000.0
current = [0.05, 0.0, -0.1]

[[link]]
name = "base_turn"
d = 0.1
alpha_deg = 90.0
mass = 1.0
com = [0.0, -0.03, 0.0]
inertia = [[0.005, 0.0, 0.0], [0.0, 0.004, 0.0], [0.0, 0.0, 0.005]]
cylinders = [{ from = [0.0, -0.1, 0.0], to = [0.0, 0.0, 0.0], diameter = 0.08 }]

[[link]]
name = "upper"
a = 0.2
mass = 0.8
com = [-0.1, 0.0, 0.0]
inertia = [[0.0005, 0.0, 0.0], [0.0, 0.003, 0.0], [0.0, 0.0, 0.003]]
cylinders = [{ from = [-0.2, 0.0, 0.0], to = [0.0, 0.0, 0.0], diameter = 0.05 }]

[[link]]
name = "lower"
parent = "base_turn"
joint = "prismatic"
theta_deg = 90.0
a = 0.05
alpha_deg = -90.0
mass = 0.5
com = [0.0, 0.0, -0.02]
inertia = [[0.001, 0.0, 0.0], [0.0, 0.001, 0.0], [0.0, 0.0, 0.0004]]
cylinders = [{ from = [0.0, 0.0, -0.1], to = [0.0, 0.0, 0.0], diameter = 0.04 }]

[[link]]
name = "tip"
joint = "fixed"
parent = "upper"
a = 0.05
theta_deg = -90.0
mass = 0.1
com = [0.0, 0.0, 0.01]
inertia = [[0.0001, 0.0, 0.0], [0.0, 0.0001, 0.0], [0.0, 0.0, 0.0001]]
cylinders = [{ from = [-0.05, 0.0, 0.0], to = [0.0, 0.0, 0.0], diameter = 0.03, cf = 0.005 }]

[[frame]]
name = "marker"
d = 0.02

[tool]
d = 0.03

[payload]
mass = 0.3
com = [0.0, 0.0, 0.01]
volume = 0.00005
"""

MODELS = {"gripper": GRIPPER, "general_tree": GENERAL_TREE, "dh_fork": DH_FORK}


def _variants(text: str) -> dict:
    arm = ha.loads(text)
    return {"wet, current": arm, "dry": arm.with_fluid(None)}


@pytest.fixture(scope="module")
def derived():
    """``{(model, variant): (arm, dyn)}``, each derived once."""
    out = {}
    for name, text in MODELS.items():
        for variant, arm in _variants(text).items():
            out[name, variant] = (arm, symbolic.derive(arm))
    return out


CASES = [(m, v) for m in MODELS for v in ("wet, current", "dry")]


def states(rng, arm, m):
    span = np.array([0.05 if t == "prismatic" else np.pi for t in arm.joint_types])
    n = arm.dof
    return rng.uniform(-1, 1, (m, n)) * span, rng.standard_normal((m, n)), rng.standard_normal((m, n))


def assert_close(got, want, what, tol=1e-12):
    want = np.asarray(want, float)
    scale = max(1.0, float(np.abs(want).max()))
    err = float(np.abs(np.asarray(got, float) - want).max())
    assert err <= tol * scale, f"{what}: max error {err:.3e} (scale {scale:.3e})"


def evaluate(matrix, dyn, q, qd=None, qdd=None):
    """A SymPy matrix of the closed form at one state, numerically (exact expression, evalf)."""
    sub = dict(zip(dyn.q, q))
    if qd is not None:
        sub.update(zip(dyn.qd, qd))
    if qdd is not None:
        sub.update(zip(dyn.qdd, qdd))
    return np.array(matrix.xreplace({k: sp.Float(float(v), 30) for k, v in sub.items()}).evalf(30), dtype=float)


def test_models_are_trees():
    """The models exercise what they claim: branches, fixed links, continuous joints, frames."""
    grip = ha.loads(GRIPPER)
    assert grip.joint_names == ["shoulder", "elbow", "jaw_left", "jaw_right", "camera_arm"]
    assert grip.parents == [-1, 0, 1, 1, 0]
    assert grip.joint_types == ["revolute", "continuous", "prismatic", "revolute", "revolute"]
    assert {"mount", "wrist", "fingertip", "tool"} <= set(grip.frame_names)
    gen = ha.loads(GENERAL_TREE)
    assert gen.parents == [-1, 0, 0, 2]
    fork = ha.loads(DH_FORK)
    assert fork.parents == [-1, 0, 0]


@pytest.mark.parametrize("model, variant", CASES)
def test_tree_closed_form_equals_engine(derived, model, variant):
    """D, H, G, T and tau of the exact expressions at random states, to 1e-12."""
    arm, dyn = derived[model, variant]
    assert dyn.joint_types == arm.joint_types and dyn.n == arm.dof
    rng = np.random.default_rng(len(model) + len(variant))
    q, qd, qdd = states(rng, arm, 3)
    for k in range(3):
        assert_close(evaluate(dyn.D, dyn, q[k]), arm.mass_matrix(q[k]), "D")
        assert_close(evaluate(dyn.H, dyn, q[k], qd[k]).ravel(), arm.bias(q[k], qd[k]), "H")
        assert_close(evaluate(dyn.G, dyn, q[k]).ravel(), arm.gravity(q[k]), "G")
        assert_close(evaluate(dyn.T, dyn, q[k], qd[k]).ravel(), arm.drag(q[k], qd[k]), "T")
        tau = evaluate(dyn.tau, dyn, q[k], qd[k], qdd[k]).ravel()
        assert_close(tau, arm.inverse_dynamics(q[k], qd[k], qdd[k]), "tau")


@pytest.mark.parametrize("model, variant", CASES)
def test_tree_passivity(derived, model, variant):
    """D = D^T and Ddot - 2C skew-symmetric, exactly; without a current H = C qd."""
    arm, dyn = derived[model, variant]
    n = dyn.n
    assert all(sp.expand(dyn.D[i, j] - dyn.D[j, i]) == 0 for i in range(n) for j in range(i + 1, n))
    ddot = sp.zeros(n, n)
    for k in range(n):
        ddot += dyn.D.diff(dyn.q[k]) * dyn.qd[k]
    skew = ddot - 2 * dyn.C
    assert all(sp.expand(sp.expand_trig(skew[i, j] + skew[j, i])) == 0 for i in range(n) for j in range(i, n))
    if arm.fluid is None:
        assert dyn.H_current == sp.zeros(n, 1)


def test_tree_generated_python_equals_engine(derived, tmp_path):
    """The numpy exporter of a wet tree, over a batch of states."""
    rng = np.random.default_rng(3)
    for k, key in enumerate([("gripper", "wet, current"), ("general_tree", "dry")]):
        arm, dyn = derived[key]
        path = tmp_path / f"tree{k}.py"
        path.write_text(symbolic.to_python(dyn))
        spec = importlib.util.spec_from_file_location(f"tree{k}", path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        q, qd, qdd = states(rng, arm, 20)
        assert_close(mod.mass_matrix(q), arm.mass_matrix(q), "D", 1e-11)
        assert_close(mod.inverse_dynamics(q, qd, qdd), arm.inverse_dynamics(q, qd, qdd), "tau", 1e-11)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
def test_tree_generated_c_compiles_and_matches(derived, tmp_path):
    """The C exporter of the wet gripper (whose shoulder cylinder lies on its joint's axis, so
    that its drag terms vanish: no unused variables) compiles with -Werror and matches."""
    arm, dyn = derived["gripper", "wet, current"]
    src, lib = tmp_path / "gripper.c", tmp_path / "libgripper.so"
    src.write_text(symbolic.to_c(dyn, prefix="gripper"))
    subprocess.run(["gcc", "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", "-o", str(lib), str(src), "-lm"], check=True)
    so = ctypes.CDLL(str(lib))
    n = dyn.n
    vec = ctypes.c_double * n
    q, qd, qdd = states(np.random.default_rng(8), arm, 5)
    for k in range(5):
        out = vec()
        so.gripper_inverse_dynamics(vec(*q[k]), vec(*qd[k]), vec(*qdd[k]), out)
        assert_close(np.array(out), arm.inverse_dynamics(q[k], qd[k], qdd[k]), "C tau", 1e-11)


def test_fixed_link_on_the_base_moves_nothing(derived):
    """The mount, fixed on the base, is in no joint's torque: another mass, inertia or
    cylinder there leaves the closed form as it is."""
    _, dyn = derived["gripper", "wet, current"]
    heavier = GRIPPER.replace("mass = 2.0", "mass = 7.5").replace("diameter = 0.12", "diameter = 0.3")
    other = symbolic.derive(ha.loads(heavier))
    for a, b in [(dyn.D, other.D), (dyn.H, other.H), (dyn.G, other.G), (dyn.T, other.T)]:
        assert (a - b).applyfunc(sp.expand) == sp.zeros(*a.shape)


def test_massless_fixed_frame_composes_into_its_child():
    """A massless fixed link between two joints is the same as placing the child through
    both placements at once: the exact closed forms are equal."""
    chain = """
[model]
name = "c"
convention = "general"
[fluid]
density = 1000.0
current = [0.1, 0.0, 0.0]
[[link]]
origin = [0.0, 0.0, 0.1]
mass = 1.0
inertia = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.1, 0.0, 0.0], diameter = 0.05 }]
%s
[[link]]
name = "second"
origin = %s
axis = [0.0, 1.0, 0.0]
mass = 0.5
com = [0.05, 0.0, 0.0]
inertia = [[0.001, 0.0, 0.0], [0.0, 0.002, 0.0], [0.0, 0.0, 0.002]]
cylinders = [{ from = [0.0, 0.0, 0.0], to = [0.1, 0.0, 0.0], diameter = 0.04 }]
"""
    spacer = '[[link]]\nname = "spacer"\njoint = "fixed"\norigin = [0.1, 0.0, 0.05]\n'
    tree = symbolic.derive(ha.loads(chain % (spacer, "[0.0, 0.02, 0.0]")))
    flat = symbolic.derive(ha.loads(chain % ("", "[0.1, 0.02, 0.05]")))
    for a, b in [(tree.D, flat.D), (tree.H, flat.H), (tree.G, flat.G), (tree.T, flat.T)]:
        assert (a - b).applyfunc(sp.expand) == sp.zeros(*a.shape)
