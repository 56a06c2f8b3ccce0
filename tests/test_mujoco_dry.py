"""Cross-checks of the dry engine against MuJoCo, a second, unrelated peer.

The arms are the random arms of ``arms.random_arm`` (1 to 12 joints, both D-H conventions
and general placements with arbitrary axes, revolute and prismatic, random inertias and
gravity, with and without a payload) and the seed arm in vacuum, written for MuJoCo as MJCF
by ``arms.mujoco_xml`` from the rows alone.
MuJoCo's fluid model is not the strip theory of hydroarm (and never applies the added mass's
``M_A dv/dt``), so only the dry dynamics are compared: RNEA (``mj_rne``, ``mj_inverse``), the
mass matrix (``mj_fullM``), forward dynamics (``mj_forward`` with applied joint forces) and
the tool frame, each to 1e-9 of its largest entry.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np
import pytest

import hydroarm as ha
from arms import CONVENTIONS, ArmSpec, mujoco_xml, random_arm, random_state

RTOL = 1e-9
STATES = 3


def assert_close(actual, expected, what: str) -> None:
    """``|actual - expected| <= RTOL * max|expected|`` entrywise."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    scale = np.abs(expected).max()
    err = np.abs(actual - expected).max()
    assert err <= RTOL * scale, f"{what}: max error {err:.3e} against scale {scale:.3e}"


@functools.lru_cache(maxsize=None)
def build(key):
    """``(spec, arm, mj_model, seed)`` for a random arm ``(n, convention, payload)`` or ``None``
    for the seed arm in vacuum."""
    if key is None:
        arm = ha.load("lin2010").with_fluid(None)
        spec, seed = ArmSpec.from_toml(arm.source), 2010
    else:
        n, convention, payload = key
        seed = 5000 + 100 * n + 10 * CONVENTIONS.index(convention) + payload
        spec = random_arm(np.random.default_rng(seed), n, convention, payload=payload)
        arm = ha.loads(spec.to_toml(), name=spec.name)
    return spec, arm, mujoco.MjModel.from_xml_string(mujoco_xml(spec)), seed


KEYS = [(n, c, p) for n in (1, 2, 3, 5, 8, 12) for c in CONVENTIONS for p in (False, True)] + [None]


@pytest.fixture(params=KEYS, ids=lambda k: "lin2010-dry" if k is None else f"{k[0]}-{k[1]}-{'payload' if k[2] else 'bare'}")
def case(request):
    spec, arm, model, seed = build(request.param)
    rng = np.random.default_rng(seed + 1)
    return spec, arm, model, [random_state(rng, spec) for _ in range(STATES)]


def at_state(model, q, qd):
    """MjData with the position and velocity stages computed at ``(q, qd)``."""
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = q, qd
    mujoco.mj_forward(model, data)
    return data


def test_inverse_dynamics(case):
    spec, arm, model, states = case
    for q, qd, qdd in states:
        data = at_state(model, q, qd)
        data.qacc[:] = qdd
        rne = np.zeros(spec.dof)
        mujoco.mj_rne(model, data, 1, rne)
        tau = arm.inverse_dynamics(q, qd, qdd)
        assert_close(tau, rne, "mj_rne")
        mujoco.mj_inverse(model, data)
        assert_close(tau, data.qfrc_inverse, "mj_inverse")


def test_mass_matrix(case):
    spec, arm, model, states = case
    for q, qd, _ in states:
        data = at_state(model, q, qd)
        m = np.zeros((spec.dof, spec.dof))
        mujoco.mj_fullM(model, data, m)
        assert_close(arm.mass_matrix(q), m, "mj_fullM")


def test_forward_dynamics(case):
    spec, arm, model, states = case
    rng = np.random.default_rng(spec.dof)
    for q, qd, _ in states:
        tau = 5.0 * rng.standard_normal(spec.dof)
        data = mujoco.MjData(model)
        data.qpos[:], data.qvel[:], data.qfrc_applied[:] = q, qd, tau
        mujoco.mj_forward(model, data)
        assert_close(arm.forward_dynamics(q, qd, tau), data.qacc, "mj_forward qacc")


def test_tool_frame(case):
    spec, arm, model, states = case
    for q, qd, _ in states:
        data = at_state(model, q, qd)
        pose = arm.tool_pose(q)
        assert_close(pose[:3, 3], data.site("tool").xpos, "tool position")
        assert_close(pose[:3, :3], data.site("tool").xmat.reshape(3, 3), "tool rotation")
