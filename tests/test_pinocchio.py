"""Cross-checks of the dry engine against Pinocchio.

Each random arm (1 to 12 joints, modified and standard D-H rows and general placements with
arbitrary joint axes, revolute and prismatic joints, random valid inertias, random gravity
direction, with and without a payload) is written as a model file for hydroarm and built
*separately* for Pinocchio from the same rows (``arms.pinocchio_model``, which never asks
hydroarm anything), so the conventions, the inertia placement and the payload are checked
along with the recursions. Pinocchio has
no hydrodynamics: the arms here are dry; the wet terms are tested in their own files.

Agreement is to 1e-9 of the largest entry of each quantity.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import hydroarm as ha
from arms import CONVENTIONS, ArmSpec, pinocchio_model, random_arm, random_state

RTOL = 1e-9
STATES = 3
SIZES = range(1, 13)


def assert_close(actual, expected, what: str, floor: float = 0.0) -> None:
    """``|actual - expected| <= RTOL * max(max|expected|, floor)`` entrywise; ``floor`` is
    the scale of a related quantity, for one that can vanish (the bias of a single joint)."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    scale = max(np.abs(expected).max(), floor)
    err = np.abs(actual - expected).max()
    assert err <= RTOL * scale, f"{what}: max error {err:.3e} against scale {scale:.3e}"


@functools.lru_cache(maxsize=None)
def random_case(n: int, convention: str, payload: bool):
    """A random arm for hydroarm and Pinocchio, and a generator for its states."""
    seed = 1000 * n + 10 * CONVENTIONS.index(convention) + payload
    rng = np.random.default_rng(seed)
    spec = random_arm(rng, n, convention, payload=payload)
    return spec, ha.loads(spec.to_toml(), name=spec.name), *pinocchio_model(spec), seed


@functools.lru_cache(maxsize=None)
def lin2010_case():
    """The seed arm in vacuum, rebuilt for Pinocchio from its own model file."""
    arm = ha.load("lin2010").with_fluid(None)
    spec = ArmSpec.from_toml(arm.source)
    return spec, arm, *pinocchio_model(spec), 2010


def cases():
    for n in SIZES:
        for convention in CONVENTIONS:
            for payload in (False, True):
                yield pytest.param((n, convention, payload), id=f"{n}-{convention}-{'payload' if payload else 'bare'}")
    yield pytest.param(None, id="lin2010-dry")


@pytest.fixture(params=list(cases()))
def case(request):
    """``(spec, arm, pin_model, frame_ids, states)`` with ``STATES`` random ``(q, qd, qdd)``."""
    spec, arm, model, frame_ids, seed = random_case(*request.param) if request.param else lin2010_case()
    rng = np.random.default_rng(seed + 7)
    return spec, arm, model, frame_ids, [random_state(rng, spec) for _ in range(STATES)]


def test_model_file_is_read_as_written(case):
    spec, arm, *_ = case
    assert arm.dof == spec.dof
    assert arm.joint_types == spec.kinds()
    np.testing.assert_allclose(arm.gravity_vector, spec.gravity, rtol=0, atol=1e-15)
    assert arm.warnings == []


def test_rnea(case):
    spec, arm, model, _, states = case
    data = model.createData()
    for q, qd, qdd in states:
        assert_close(arm.inverse_dynamics(q, qd, qdd), pin.rnea(model, data, q, qd, qdd), "rnea")


def test_gravity_and_bias(case):
    # G(q) = rnea(q, 0, 0) and H(q, qd) = rnea(q, qd, 0) - G(q)
    spec, arm, model, _, states = case
    data = model.createData()
    for q, qd, qdd in states:
        zero = np.zeros(spec.dof)
        full = np.abs(pin.rnea(model, data, q, qd, qdd)).max()
        g = pin.computeGeneralizedGravity(model, data, q)
        assert_close(arm.gravity(q), g, "gravity", floor=full)
        assert_close(arm.bias(q, qd), pin.rnea(model, data, q, qd, zero) - g, "bias", floor=full)


def test_crba(case):
    spec, arm, model, _, states = case
    data = model.createData()
    for q, _, _ in states:
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        assert_close(arm.mass_matrix(q), m, "crba")


def test_aba(case):
    spec, arm, model, _, states = case
    data = model.createData()
    for q, qd, qdd in states:
        tau = pin.rnea(model, data, q, qd, qdd)
        assert_close(arm.forward_dynamics(q, qd, tau), pin.aba(model, data, q, qd, tau), "aba")


def test_forward_kinematics(case):
    spec, arm, model, frame_ids, states = case
    data = model.createData()
    for q, _, _ in states:
        pin.framesForwardKinematics(model, data, q)
        expected = np.array([data.oMf[f].homogeneous for f in frame_ids])
        frames = arm.forward_kinematics(q)
        assert_close(frames, expected, "frames")
        assert_close(frames, spec.frames(q), "frames against the D-H product")
        assert_close(arm.tool_pose(q), expected[-1], "tool pose")


def test_tool_jacobian(case):
    # hydroarm: base frame, rows [w; v]; Pinocchio LOCAL_WORLD_ALIGNED: rows [v; w]
    spec, arm, model, frame_ids, states = case
    data = model.createData()
    for q, _, _ in states:
        # (eigenpy returns a 6x1 matrix as a flat (6,) array)
        j = pin.computeFrameJacobian(model, data, q, frame_ids[-1], pin.LOCAL_WORLD_ALIGNED).reshape(6, spec.dof)
        assert_close(arm.jacobian(q), np.vstack([j[3:], j[:3]]), "tool jacobian")


def test_base_wrench(case):
    # hydroarm: the wrench the arm applies to its base, base frame, about the base origin,
    # [moment; force]. Pinocchio: data.f[1] is the force the base transmits to body 1 through
    # joint 1, in joint 1's frame; liMi[1] places that frame in the base.
    spec, arm, model, _, states = case
    data = model.createData()
    for q, qd, qdd in states:
        pin.rnea(model, data, q, qd, qdd)
        f = data.liMi[1].act(data.f[1])
        assert_close(arm.base_wrench(q, qd, qdd), -np.concatenate([f.angular, f.linear]), "base wrench")


def test_batch_matches_pinocchio_loop(case):
    # the batched (N, n) path over rayon gives each row's one-state answer
    spec, arm, model, _, states = case
    data = model.createData()
    q, qd, qdd = (np.array(x) for x in zip(*states))
    expected = np.array([pin.rnea(model, data, *s) for s in states])
    assert_close(arm.inverse_dynamics(q, qd, qdd), expected, "batch rnea")
    expected_m = []
    for qk in q:
        m = pin.crba(model, data, qk)
        expected_m.append(np.triu(m) + np.triu(m, 1).T)
    assert_close(arm.mass_matrix(q), np.array(expected_m), "batch crba")
