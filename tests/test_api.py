"""The Python API as DESIGN.md's public contract states it: names, shapes, batches, errors."""

import ast
import pathlib

import numpy as np
import pytest

import hydroarm as ha

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def arm():
    return ha.load("lin2010")


@pytest.fixture(scope="module")
def rng():
    return np.random.default_rng(0)


def test_load_by_name_and_from_text(arm):
    assert arm.dof == 3
    assert arm.joint_names == ["shoulder", "elbow", "wrist"]
    assert arm.fluid == ha.Fluid(density=1025.0, kinematic_viscosity=1.19e-6)
    same = ha.loads(arm.source)
    q = np.array([0.1, 0.2, 0.3])
    np.testing.assert_array_equal(same.mass_matrix(q), arm.mass_matrix(q))
    assert "lin2010" in ha.builtin_models()
    assert ha.builtin_source("lin2010") == arm.source


def test_load_from_a_path(tmp_path, arm):
    p = tmp_path / "arm.toml"
    p.write_text(arm.source)
    loaded = ha.load(str(p))
    assert loaded.file == str(p)
    assert loaded.dof == 3


def test_with_fluid_returns_copies(arm):
    dry = arm.with_fluid(None)
    assert dry.fluid is None and arm.fluid is not None
    q = np.array([0.1, 0.5, -0.3])
    assert np.all(np.diag(arm.mass_matrix(q)) >= np.diag(dry.mass_matrix(q)) - 1e-15)
    fresh = arm.with_fluid(ha.Fluid(density=998.2, current=(0.2, 0.0, 0.0)))
    assert fresh.fluid.current == (0.2, 0.0, 0.0)
    assert ha.SEAWATER.density == 1025.0 and ha.FRESHWATER.density == pytest.approx(998.2)


@pytest.mark.parametrize("fluid", [None, ha.Fluid(current=(0.3, -0.1, 0.05))])
def test_batches_equal_loops(arm, rng, fluid):
    a = arm.with_fluid(fluid)
    q, qd, qdd = (rng.normal(size=(50, 3)) for _ in range(3))
    tau = a.inverse_dynamics(q, qd, qdd)
    assert tau.shape == (50, 3)
    # the batch runs several states per instruction with fused multiply-adds: the same
    # recursion, rounded differently
    loop = np.array([a.inverse_dynamics(*s) for s in zip(q, qd, qdd)])
    np.testing.assert_allclose(tau, loop, rtol=0, atol=1e-12 * np.abs(loop).max())
    m = a.mass_matrix(q)
    assert m.shape == (50, 3, 3)
    np.testing.assert_array_equal(m[7], a.mass_matrix(q[7]))
    np.testing.assert_allclose(a.forward_dynamics(q, qd, tau), qdd, rtol=1e-9, atol=1e-9)
    assert a.forward_kinematics(q).shape == (50, 4, 4, 4)
    assert a.jacobian(q).shape == (50, 6, 3)
    assert a.base_wrench(q, qd, qdd).shape == (50, 6)
    terms = a.torque_terms(q, qd, qdd)
    assert list(terms) == ha.TERM_NAMES
    np.testing.assert_allclose(sum(terms.values()), tau, rtol=1e-12, atol=1e-12)


def test_closed_form_parts(arm, rng):
    q, qd, qdd = rng.normal(size=(3, 3))
    lhs = arm.inverse_dynamics(q, qd, qdd)
    rhs = arm.mass_matrix(q) @ qdd + arm.bias(q, qd) + arm.gravity(q) + arm.drag(q, qd)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-12)
    assert np.all(arm.with_fluid(None).drag(q, qd) == 0.0)


def test_lists_and_integers_are_accepted(arm):
    np.testing.assert_array_equal(arm.gravity([0, 1, 0]), arm.gravity(np.array([0.0, 1.0, 0.0])))


def test_non_contiguous_arrays(arm, rng):
    q = rng.normal(size=(3, 8))[:, ::2].T  # (4, 3), strided
    np.testing.assert_array_equal(arm.gravity(q), arm.gravity(np.ascontiguousarray(q)))
    # a batch takes the same path whatever its layout or dtype: read in place when it is
    # C-contiguous float64, converted first otherwise
    qd, qdd = q[::-1], np.asfortranarray(q)
    want = arm.inverse_dynamics(*(np.ascontiguousarray(x) for x in (q, qd, qdd)))
    np.testing.assert_array_equal(arm.inverse_dynamics(q, qd, qdd), want)
    np.testing.assert_array_equal(arm.inverse_dynamics(q.tolist(), qd.tolist(), qdd.tolist()), want)
    q32 = q.astype(np.float32)
    np.testing.assert_array_equal(arm.bias(q32, qd), arm.bias(q32.astype(np.float64), np.ascontiguousarray(qd)))


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda a: a.inverse_dynamics(np.zeros(2), np.zeros(3), np.zeros(3)), r"q: expected shape \(3,\) or \(N, 3\), got \(2,\)"),
        (lambda a: a.inverse_dynamics(np.zeros(3), np.zeros((4, 3)), np.zeros(3)), r"qd: expected shape \(3,\) like q, got \(4, 3\)"),
        (lambda a: a.mass_matrix(np.zeros((2, 2, 3))), r"q: expected shape"),
        (lambda a: a.gravity(["a", "b", "c"]), r"q: expected real numbers, got dtype"),
        (lambda a: a.gravity(np.array([1j, 0, 0])), r"q: expected real numbers"),
        (lambda a: a.forward_dynamics(np.zeros(3), np.zeros(3), [0.0, np.inf, 0.0]), r"tau: entry 1 is not finite"),
        (lambda a: a.gravity(np.array([[0, 0, 0], [0, np.nan, 0]])), r"q\[1\]: entry 1 is not finite"),
        (lambda a: a.inverse_dynamics(np.zeros((5, 3)), np.zeros((5, 3)), np.where(np.eye(5, 3) > 0, np.inf, 0.0)), r"qdd\[0\]: entry 0 is not finite"),
        (lambda a: a.drag(np.zeros((9, 3)), np.full((9, 3), np.inf)), r"qd\[0\]: entry 0 is not finite"),
        (lambda a: a.inverse_dynamics(np.zeros(3), np.zeros(3), np.zeros(3), fext=np.zeros((3, 5))), r"fext: expected shape \(3, 6\)"),
        (lambda a: ha.Fluid(density=-1.0), r"density: must be positive"),
    ],
)
def test_bad_arguments_name_the_argument(arm, call, message):
    with pytest.raises(ValueError, match=message):
        call(arm)


def test_model_error_is_a_value_error():
    assert issubclass(ha.ModelError, ValueError)
    with pytest.raises(ha.ModelError, match="not a built-in model"):
        ha.load("no_such_arm")


def test_external_wrench_shapes(arm, rng):
    q, qd, qdd = rng.normal(size=(3, 3))
    f = rng.normal(size=(3, 6))
    one = arm.inverse_dynamics(q, qd, qdd, fext=f)
    batch = arm.inverse_dynamics(q[None], qd[None], qdd[None], fext=f[None])
    np.testing.assert_array_equal(batch[0], one)
    np.testing.assert_allclose(arm.forward_dynamics(q, qd, one, fext=f), qdd, rtol=1e-9, atol=1e-9)


def _stub_names(cls_name=None):
    tree = ast.parse((ROOT / "python/hydroarm/_core.pyi").read_text())
    body = tree.body
    if cls_name:
        body = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == cls_name).body
    names = set()
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            names.add(node.target.id)
    return {n for n in names if not n.startswith("_")}


def test_type_stubs_match_the_extension():
    from hydroarm import _core

    assert _stub_names() == {n for n in dir(_core) if not n.startswith("_")}
    for cls in ("Arm", "Fluid"):
        runtime = {n for n in dir(getattr(_core, cls)) if not n.startswith("_")}
        assert _stub_names(cls) == runtime, cls
