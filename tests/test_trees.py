"""Kinematic trees with fixed joints and named frames (issue #10), against Pinocchio and
against the identities of the wet dynamics.

Each random tree (``trees.random_tree``: 1 to 24 links, up to 3 children each, revolute,
continuous, prismatic and fixed joints, fixed links with children and on the base, massless
fixed frames, cylinders, ``[[frame]]``s on moving and fixed links and on the base, a
``[tool]`` on any link, a payload at any named frame, D-H rows of both conventions and
general placements with arbitrary axes) is written as a model file for hydroarm and built
*separately* for Pinocchio (``trees.pinocchio_tree``: one joint per moving link, fixed links
merged with ``appendBodyToJoint``, frames as operational frames), which never asks hydroarm
anything.

- In vacuum: RNEA (also with external wrenches), gravity, bias, CRBA, ABA, the body poses,
  every named frame's pose and Jacobian, the base wrench, the arm without its payload and the
  metadata agree with Pinocchio to 1e-9 of the largest entry; batches equal the one-state
  answers to 1e-12; energy is kept.
- In water (still and in a current): CRBA columns are RNEA with unit accelerations (added mass
  included), ABA inverts RNEA, the torque terms sum to the torque, drag never gives the arm
  power, buoyancy equals Pinocchio's gravity of point masses ``rho V`` at the centres of
  buoyancy (and the base wrench at rest is weight minus buoyancy); with ``Cd = 0`` and no
  gravity the kinetic energy ``1/2 qd' D'(q) qd`` is kept by the simulation, with drag the
  energy never rises; the exact wet feedforward tracks.
- A fixed link equals its mass, inertia and cylinders folded by hand into its parent; a fixed
  link on the base leaves the joints alone and loads the base with its weight and buoyancy.

The first tests check the Pinocchio side alone (a chain equals ``arms.pinocchio_model``, the
merging equals locked joints, frames equal the products of the rows).
"""

from __future__ import annotations

import copy
import functools
import warnings

import numpy as np
import pinocchio as pin
import pytest

import hydroarm as ha
from arms import CONVENTIONS, Placement, Row, pinocchio_model, random_arm, random_inertia, random_state
from trees import (
    TreeLink,
    TreeSpec,
    fold_fixed_leaf,
    pinocchio_tree,
    random_cylinders,
    random_tree,
    random_tree_state,
)

RTOL = 1e-9
BATCH_RTOL = 1e-12
STATES = 3
SEEDS = (0, 1, 2)
SIZES = (1, 2, 3, 4, 5, 8, 11, 13, 17, 24)
WET_SIZES = (3, 8, 24)
RHO = 1025.0
FLUID = {"density": RHO}
CURRENT = (0.4, -0.25, 0.15)


def assert_close(actual, expected, what: str, floor: float = 0.0, rtol: float = RTOL) -> None:
    """``|actual - expected| <= rtol * max(max|expected|, floor)`` entrywise; ``floor`` is the
    scale of a related quantity, for one that can vanish."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
    scale = max(np.abs(expected).max(initial=0.0), floor)
    err = np.abs(actual - expected).max(initial=0.0)
    assert err <= rtol * scale, f"{what}: max error {err:.3e} against scale {scale:.3e}"


def load(spec: TreeSpec):
    """The model file through ``ha.loads`` (plausibility warnings are not the subject here)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ha.ModelWarning)
        return ha.loads(spec.to_toml(), name=spec.name)


def case_seed(seed: int, n: int, convention: str) -> int:
    return 100_000 + 1000 * n + 10 * CONVENTIONS.index(convention) + seed


@functools.lru_cache(maxsize=None)
def tree_spec(seed: int, n: int, convention: str) -> TreeSpec:
    return random_tree(np.random.default_rng(case_seed(seed, n, convention)), n, convention, fluid=FLUID)


@functools.lru_cache(maxsize=None)
def states(seed: int, n: int, convention: str):
    rng = np.random.default_rng(case_seed(seed, n, convention) + 7)
    spec = tree_spec(seed, n, convention)
    return [random_tree_state(rng, spec) for _ in range(STATES)]


def all_cases():
    return [(s, n, c) for n in SIZES for c in CONVENTIONS for s in SEEDS]


def params(cases):
    return [pytest.param(k, id=f"{k[1]}-{k[2]}-s{k[0]}") for k in cases]


# --- the Pinocchio side alone -------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 5, 12])
@pytest.mark.parametrize("convention", CONVENTIONS)
def test_pinocchio_tree_of_a_chain_is_pinocchio_model(n, convention):
    rng = np.random.default_rng(77 + n)
    arm = random_arm(rng, n, convention, payload=True)
    model, frame_ids = pinocchio_model(arm)
    data = model.createData()
    tree = TreeSpec.from_arm(arm)
    pt = pinocchio_tree(tree)
    assert pt.order.tolist() == list(range(n))
    for _ in range(STATES):
        q, qd, qdd = random_state(rng, arm)
        assert_close(pt.rnea(q, qd, qdd), pin.rnea(model, data, q, qd, qdd), "rnea")
        m = pin.crba(model, data, q)
        assert_close(pt.crba(q), np.triu(m) + np.triu(m, 1).T, "crba")
        pin.framesForwardKinematics(model, data, q)
        pt.kinematics(q)
        assert_close(pt.body_poses(), arm.frames(q)[:-1], "body poses")
        assert_close(pt.frame_pose("tool"), data.oMf[frame_ids[-1]].homogeneous, "tool")
    assert "<tool>" not in tree.to_toml()


@pytest.mark.parametrize("case", params(all_cases()))
def test_pinocchio_merging_equals_locked_joints_and_frames_equal_row_products(case):
    # the merged model (fixed links appended to their joints) against the same tree with each
    # fixed link a joint of its own held at 0; every frame against the products of the rows
    spec = tree_spec(*case)
    pt, locked = pinocchio_tree(spec), pinocchio_tree(spec, fixed_as_joints=True)
    assert pt.model.nv == spec.dof and locked.model.nv == len(spec.links)
    for q, qd, qdd in states(*case):
        tau = pt.rnea(q, qd, qdd)
        assert_close(locked.rnea(q, qd, qdd), tau, "rnea, locked joints")
        assert_close(locked.crba(q), pt.crba(q), "crba, locked joints")
        assert_close(pt.aba(q, qd, tau), qdd, "aba of rnea", floor=1.0)
        poses = spec.poses(q)
        pt.kinematics(q)
        for name in pt.frame_ids:
            assert_close(pt.frame_pose(name), poses[name], f"frame {name}")
        bodies = pt.body_poses()
        for name, (b, x) in spec.anchors().items():
            assert_close((bodies[b] if b >= 0 else np.eye(4)) @ x, poses[name], f"anchor {name}")


@pytest.mark.parametrize("case", params([(0, n, c) for n in (5, 13) for c in CONVENTIONS]))
def test_pinocchio_jacobians_are_derivatives_of_the_row_products(case):
    spec = tree_spec(*case)
    pt = pinocchio_tree(spec)
    q, qd, _ = states(*case)[0]
    h = 1e-6
    plus, minus = spec.poses(q + h * qd), spec.poses(q - h * qd)
    now = spec.poses(q)
    for name in pt.frame_ids:
        dt = (plus[name] - minus[name]) / (2 * h)
        w = dt[:3, :3] @ now[name][:3, :3].T
        twist = np.concatenate([[w[2, 1], w[0, 2], w[1, 0]], dt[:3, 3]])
        assert_close(pt.jacobian(q, name) @ qd, twist, f"jacobian {name}", floor=1.0, rtol=1e-6)


def test_pinocchio_base_reaction_at_rest_is_the_total_weight():
    for case in [(0, 13, "mdh"), (1, 24, "general"), (1, 8, "dh")]:
        spec = tree_spec(*case)
        pt = pinocchio_tree(spec)
        q = states(*case)[0][0]
        g = spec.gravity
        zero = np.zeros(spec.dof)
        poses = spec.poses(q)
        expected = np.zeros(6)
        bodies = list(spec.links) + ([spec.payload] if spec.payload is not None else [])
        names = [link.name for link in spec.links] + ([spec.payload.frame] if spec.payload is not None else [])
        for body, name in zip(bodies, names):
            if body.mass:
                c = poses[name][:3, :3] @ body.com + poses[name][:3, 3]
                expected += np.concatenate([np.cross(c, body.mass * g), body.mass * g])
        assert_close(pt.base_wrench(q, zero, zero, g), expected, "base wrench at rest")


def test_generator_draws_every_feature():
    specs = [tree_spec(*k) for k in all_cases()]
    big = [s for s in specs if len(s.links) >= 3]

    def has(pred):
        return sum(bool(pred(s)) for s in specs)

    assert all(any(link.joint == "fixed" and any(c.parent == link.name for c in s.links) for link in s.links) for s in big)
    assert has(lambda s: any(link.joint == "fixed" and link.parent == "base" for link in s.links)) >= 10
    assert has(lambda s: any(link.joint == "fixed" and link.mass is None for link in s.links)) >= 5
    assert has(lambda s: any(link.joint == "fixed" and link.mass == 0.0 for link in s.links)) >= 5
    assert has(lambda s: any(link.joint == "fixed" and link.cylinders for link in s.links)) >= 5
    assert has(lambda s: any(link.joint == "fixed" and not link.mass and link.cylinders for link in s.links)) >= 3
    assert has(lambda s: any(f.parent == "base" for f in s.frames)) >= 3
    assert has(lambda s: any(f.parent != "base" and s.link(f.parent).joint == "fixed" for f in s.frames)) >= 10
    assert has(lambda s: s.payload is not None and s.payload.frame != "tool") >= 5
    assert has(lambda s: s.payload is not None and s.anchors()[s.payload.frame][0] == -1) >= 1
    assert has(lambda s: s.tool.parent != s.links[-1].name) >= 5
    assert has(lambda s: max([sum(c.parent == p for c in s.links) for p in ["base"] + [x.name for x in s.links]]) == 3) >= 5
    assert has(lambda s: {"revolute", "continuous", "prismatic", "fixed"} <= {x.joint for x in s.links}) >= 10
    # file order that is not depth-first (the order Pinocchio's CRBA needs): hydroarm must cope
    assert has(lambda s: pinocchio_tree(s).order.tolist() != list(range(s.dof))) >= 10
    assert max(len(s.links) for s in specs) == 24


# --- hydroarm against Pinocchio, in vacuum ------------------------------------------------


@functools.lru_cache(maxsize=None)
def dry(case):
    spec = tree_spec(*case)
    return spec, load(spec).with_fluid(None), pinocchio_tree(spec), states(*case)


@pytest.fixture(params=params(all_cases()))
def case(request):
    return dry(request.param)


def test_metadata(case):
    spec, arm, pt, _ = case
    n = spec.dof
    assert (arm.dof, arm.nq, arm.nv) == (n, n, n)
    assert list(arm.joint_names) == spec.joint_names()
    assert list(arm.link_names) == spec.joint_names()
    assert list(arm.joint_types) == spec.joint_types()
    assert list(arm.parents) == spec.parents()
    assert all(p < i for i, p in enumerate(arm.parents))
    assert list(arm.frame_names) == spec.frame_names()
    anchors = spec.anchors()
    frames = arm.frames()
    assert [f["name"] for f in frames] == spec.frame_names()
    for f in frames:
        body, x = anchors[f["name"]]
        assert f["body"] == body, f["name"]
        assert_close(f["placement"], x, f"placement of {f['name']}", floor=1.0)
    # the tool in the frame of the body it is fixed on
    assert_close(np.array(arm.tool), anchors["tool"][1], "arm.tool", floor=1.0)
    np.testing.assert_allclose(arm.gravity_vector, spec.gravity, rtol=0, atol=1e-15)


def test_rnea(case):
    spec, arm, pt, sts = case
    for q, qd, qdd in sts:
        assert_close(arm.inverse_dynamics(q, qd, qdd), pt.rnea(q, qd, qdd), "rnea")


def test_gravity_and_bias(case):
    spec, arm, pt, sts = case
    for q, qd, qdd in sts:
        zero = np.zeros(spec.dof)
        full = np.abs(pt.rnea(q, qd, qdd)).max()
        g = pt.gravity(q)
        assert_close(arm.gravity(q), g, "gravity", floor=full)
        assert_close(arm.bias(q, qd), pt.rnea(q, qd, zero) - g, "bias", floor=full)


def test_crba(case):
    spec, arm, pt, sts = case
    for q, _, _ in sts:
        assert_close(arm.mass_matrix(q), pt.crba(q), "crba")


def test_aba(case):
    spec, arm, pt, sts = case
    for q, qd, qdd in sts:
        tau = pt.rnea(q, qd, qdd)
        assert_close(arm.forward_dynamics(q, qd, tau), pt.aba(q, qd, tau), "aba")


def test_forward_kinematics(case):
    spec, arm, pt, sts = case
    n = spec.dof
    for q, _, _ in sts:
        pt.kinematics(q)
        fk = arm.forward_kinematics(q)
        assert fk.shape == (n + 1, 4, 4)
        assert_close(fk[:n], pt.body_poses(), "body poses")
        assert_close(fk[n], pt.frame_pose("tool"), "tool in forward_kinematics")
        assert_close(arm.tool_pose(q), pt.frame_pose("tool"), "tool pose")


def test_every_frame_pose(case):
    spec, arm, pt, sts = case
    for q, _, _ in sts:
        pt.kinematics(q)
        for name in arm.frame_names:
            assert_close(arm.frame_pose(q, name), pt.frame_pose(name), f"frame_pose {name}", floor=1.0)


def supporting_bodies(spec: TreeSpec, name: str) -> set[int]:
    """The bodies whose joints move the named frame: its body and that body's ancestors."""
    parents, out = spec.parents(), set()
    b = spec.anchors()[name][0]
    while b >= 0:
        out.add(b)
        b = parents[b]
    return out


def test_every_frame_jacobian(case):
    spec, arm, pt, sts = case
    for q, _, _ in sts:
        for name in arm.frame_names:
            j = arm.jacobian(q, frame=name)
            assert_close(j, pt.jacobian(q, name), f"jacobian {name}", floor=1.0)
            others = sorted(set(range(spec.dof)) - supporting_bodies(spec, name))
            assert not j[:, others].any(), f"jacobian {name}: joints {others} do not move it"
        assert_close(arm.jacobian(q), pt.jacobian(q, "tool"), "jacobian default frame", floor=1.0)


def test_base_wrench(case):
    spec, arm, pt, sts = case
    for q, qd, qdd in sts:
        assert_close(arm.base_wrench(q, qd, qdd), pt.base_wrench(q, qd, qdd, spec.gravity), "base wrench")


def test_external_wrenches(case):
    # fext: [moment; force] on each body, its link frame, about its origin
    spec, arm, pt, sts = case
    rng = np.random.default_rng(spec.dof)
    for q, qd, qdd in sts:
        f = rng.standard_normal((spec.dof, 6))
        tau = pt.rnea_fext(q, qd, qdd, f)
        assert_close(arm.inverse_dynamics(q, qd, qdd, f), tau, "rnea with fext")
        assert_close(arm.forward_dynamics(q, qd, tau, f), qdd, "aba with fext", floor=1.0)


def test_without_payload(case):
    spec, arm, pt, sts = case
    if spec.payload is None:
        assert arm.payload() is None
        return
    bare = copy.deepcopy(spec)
    bare.payload = None
    pb = pinocchio_tree(bare)
    free = arm.without_payload()
    assert free.payload() is None and arm.payload()["mass"] == spec.payload.mass
    for q, qd, qdd in sts:
        assert_close(free.inverse_dynamics(q, qd, qdd), pb.rnea(q, qd, qdd), "rnea without payload")
        assert_close(free.base_wrench(q, qd, qdd), pb.base_wrench(q, qd, qdd, spec.gravity), "base wrench without payload")


def test_batches_equal_single_states(case):
    spec, arm, pt, sts = case
    q, qd, qdd = (np.array(x) for x in zip(*sts))
    one = np.array([arm.inverse_dynamics(*s) for s in sts])
    assert_close(arm.inverse_dynamics(q, qd, qdd), one, "batch rnea", rtol=BATCH_RTOL)
    assert_close(arm.mass_matrix(q), np.array([arm.mass_matrix(x) for x in q]), "batch crba", rtol=BATCH_RTOL)
    assert_close(arm.forward_kinematics(q), np.array([arm.forward_kinematics(x) for x in q]), "batch fk", rtol=BATCH_RTOL)
    names = arm.frame_names
    for name in (names[0], names[-1], "tool"):
        assert_close(arm.frame_pose(q, name), np.array([arm.frame_pose(x, name) for x in q]), f"batch frame_pose {name}", floor=1.0, rtol=BATCH_RTOL)
        assert_close(arm.jacobian(q, frame=name), np.array([arm.jacobian(x, frame=name) for x in q]), f"batch jacobian {name}", floor=1.0, rtol=BATCH_RTOL)


def test_unknown_frame_is_refused_by_name():
    spec, arm, _, sts = dry((0, 8, "mdh"))
    q = sts[0][0]
    near = spec.frames[0].name + "x"
    with pytest.raises(ValueError, match=near):
        arm.frame_pose(q, near)
    with pytest.raises(ValueError, match=near):
        arm.jacobian(q, frame=near)
    # a frame is named by a string; anything else is a ValueError too, not a TypeError
    with pytest.raises(ValueError, match="frame: expected a frame's name"):
        arm.jacobian(q, frame=3)
    with pytest.raises(ValueError, match="frame: expected a frame's name"):
        arm.frame_pose(q, None)
    assert np.array_equal(arm.jacobian(q, frame=None), arm.jacobian(q, frame="tool"))


def test_energy_is_kept_in_vacuum_on_a_tree():
    # no torque: 1/2 qd' M qd + the potential of the weights (Pinocchio's) stays put
    spec = tree_spec(0, 8, "dh")
    arm, pt = load(spec).with_fluid(None), pinocchio_tree(spec)
    rng = np.random.default_rng(5)
    q0, qd0, _ = random_tree_state(rng, spec)
    run = simulate_free(arm, q0, qd0, duration=1.0, dt=2.5e-4)
    kinetic = 0.5 * np.einsum("ni,nij,nj->n", run.qd, arm.mass_matrix(run.q), run.qd)
    e = kinetic + np.array([pt.potential(q) for q in run.q])
    scale = max(abs(e[0]), kinetic.max())
    assert np.abs(e - e[0]).max() / scale < 1e-7


# --- in water -----------------------------------------------------------------------------


def simulate_free(arm, q0, qd0, duration, dt):
    """The arm under zero torque (PD gains zero, no feedforward), RK4 at ``dt``."""
    n = arm.dof
    return ha.simulate(
        arm,
        reference=ha.Sine(amplitude=[0.0] * n, frequency=[1.0] * n),
        controller=ha.PDFeedforward(kp=0.0, kd=0.0, model="none"),
        duration=duration, dt=dt, initial_q=list(q0), initial_qd=list(qd0), record_terms=False,
    )


@functools.lru_cache(maxsize=None)
def wet(case, current: bool):
    spec = tree_spec(*case)
    arm = load(spec)
    assert arm.fluid is not None and arm.fluid.density == RHO
    if current:
        arm = arm.with_fluid(arm.fluid.with_current(CURRENT))
    return spec, arm, states(*case)


WET_CASES = [(0, n, c) for n in WET_SIZES for c in CONVENTIONS]


@pytest.fixture(params=[pytest.param((k, cur), id=f"{k[1]}-{k[2]}-{'current' if cur else 'still'}") for k in WET_CASES for cur in (False, True)])
def wet_case(request):
    return wet(*request.param)


def test_wet_mass_matrix_columns_are_rnea_with_unit_accelerations(wet_case):
    spec, arm, sts = wet_case
    n = spec.dof
    dry_arm = arm.with_fluid(None)
    for q, qd, _ in sts:
        m = arm.mass_matrix(q)
        zero = np.zeros(n)
        base = arm.inverse_dynamics(q, zero, zero)
        cols = np.array([arm.inverse_dynamics(q, zero, e) - base for e in np.eye(n)]).T
        assert_close(cols, m, "mass matrix columns")
        assert_close(m, m.T, "symmetry", rtol=1e-12)
        assert np.linalg.eigvalsh(m).min() > 0
        # the added mass only adds: D' - M is positive semidefinite
        added = m - dry_arm.mass_matrix(q)
        assert np.linalg.eigvalsh(added).min() >= -1e-12 * np.abs(m).max()
        # with velocity too, the acceleration enters through D' alone
        qdd = np.random.default_rng(n).standard_normal(n)
        assert_close(arm.inverse_dynamics(q, qd, qdd) - arm.inverse_dynamics(q, qd, zero), m @ qdd, "D' qdd")


def test_wet_forward_dynamics_inverts_inverse_dynamics(wet_case):
    spec, arm, sts = wet_case
    for q, qd, qdd in sts:
        tau = arm.inverse_dynamics(q, qd, qdd)
        assert_close(arm.forward_dynamics(q, qd, tau), qdd, "aba of rnea", floor=1.0)


def test_wet_batches_equal_single_states(wet_case):
    spec, arm, sts = wet_case
    q, qd, qdd = (np.array(x) for x in zip(*sts))
    assert_close(arm.inverse_dynamics(q, qd, qdd), np.array([arm.inverse_dynamics(*s) for s in sts]), "batch rnea", rtol=BATCH_RTOL)
    assert_close(arm.drag(q, qd), np.array([arm.drag(a, b) for a, b in zip(q, qd)]), "batch drag", rtol=BATCH_RTOL, floor=1e-300)


def test_wet_torque_terms_sum_to_the_torque(wet_case):
    spec, arm, sts = wet_case
    for q, qd, qdd in sts:
        terms = arm.torque_terms(q, qd, qdd)
        tau = arm.inverse_dynamics(q, qd, qdd)
        assert_close(sum(terms.values()), tau, "sum of the terms")
        assert_close(terms["drag"], arm.drag(q, qd), "drag term", floor=np.abs(tau).max())
        free = arm.without_payload()
        assert_close(terms["payload"], tau - free.inverse_dynamics(q, qd, qdd), "payload term", floor=np.abs(tau).max())


@pytest.mark.parametrize("case", params(WET_CASES))
def test_wet_base_wrench_at_rest_is_weight_minus_buoyancy(case):
    # still water, at rest: no drag, no added mass at work; every body (moving or held by the
    # base, payload included) pulls with its weight and pushes with its buoyancy
    spec, arm, sts = wet(case, False)
    weight, water = pinocchio_tree(spec), pinocchio_tree(spec, buoyancy=RHO)
    zero = np.zeros(spec.dof)
    for q, _, _ in sts:
        expected = weight.base_wrench(q, zero, zero, spec.gravity) - water.base_wrench(q, zero, zero, spec.gravity)
        assert_close(arm.base_wrench(q, zero, zero), expected, "wet base wrench at rest")


def arm_moves(spec: TreeSpec, link: TreeLink) -> bool:
    """Whether the link is carried by a moving body (not merged into the base)."""
    return spec.anchors()[link.name][0] >= 0


@pytest.mark.parametrize("case", params(WET_CASES))
def test_drag_never_gives_the_arm_power_in_still_water(case):
    # T is the torque that overcomes drag: the motors supply qd . T >= 0, the drag does -qd . T
    spec, arm, _ = wet(case, False)
    rng = np.random.default_rng(case_seed(*case) + 11)
    q = rng.uniform(-1, 1, (200, spec.dof)) * spec.spans()
    qd = 3.0 * rng.standard_normal((200, spec.dof))
    t = arm.drag(q, qd)
    power = np.einsum("ni,ni->n", qd, t)
    assert power.min() >= -1e-12 * max(np.abs(power).max(), 1.0)
    if any(link.cylinders for link in spec.links if arm_moves(spec, link)):
        assert power.max() > 0
    assert np.all(arm.drag(q, 0.0 * qd) == 0.0)


@pytest.mark.parametrize("case", params(WET_CASES))
def test_buoyancy_is_the_gravity_of_the_displaced_water(case):
    # G_wet - G_dry is the torque that holds the arm against buoyancy: -(Pinocchio's gravity
    # of point masses rho V at every centre of buoyancy, fixed links' cylinders included)
    spec, arm, sts = wet(case, False)
    dry_arm = arm.with_fluid(None)
    water = pinocchio_tree(spec, buoyancy=RHO)
    for q, _, _ in sts:
        g_dry = dry_arm.gravity(q)
        assert_close(arm.gravity(q) - g_dry, -water.gravity(q), "buoyancy torque", floor=np.abs(g_dry).max())


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_energy_is_kept_in_inviscid_water_on_a_tree(convention):
    # Cd = cf = 0 on every cylinder, no current, no gravity: only the rigid and added inertia
    # act, and the added-mass velocity terms do no work: 1/2 qd' D'(q) qd is constant
    rng = np.random.default_rng(300 + CONVENTIONS.index(convention))
    spec = random_tree(rng, 9, convention, inviscid=True, density=(500.0, 1500.0), fluid=FLUID, gravity=np.zeros(3))
    assert sum(bool(link.cylinders) for link in spec.links) >= 3
    arm = load(spec)
    q0, qd0, _ = random_tree_state(rng, spec)
    run = simulate_free(arm, q0, qd0, duration=1.0, dt=2.5e-4)
    assert not run.tau.any()
    m = arm.mass_matrix(run.q)
    kinetic = 0.5 * np.einsum("ni,nij,nj->n", run.qd, m, run.qd)
    added = 0.5 * np.einsum("ni,nij,nj->n", run.qd, m - arm.with_fluid(None).mass_matrix(run.q), run.qd)
    assert added.max() > 0.05 * kinetic.max(), "the added mass should matter"
    assert np.abs(kinetic - kinetic[0]).max() / kinetic[0] < 1e-10  # measured ~1e-14


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_energy_never_rises_in_still_water_on_a_tree(convention):
    # drag only takes energy: kinetic (rigid + added) plus the potential of weight minus
    # buoyancy (Pinocchio's potentials of the masses and of the displaced water) never rises
    rng = np.random.default_rng(400 + CONVENTIONS.index(convention))
    spec = random_tree(rng, 9, convention, fluid=FLUID, density=(500.0, 3000.0))
    arm = load(spec)
    weight, water = pinocchio_tree(spec), pinocchio_tree(spec, buoyancy=RHO)
    q0, qd0, _ = random_tree_state(rng, spec)
    run = simulate_free(arm, q0, 2.0 * qd0, duration=1.0, dt=2.5e-4)
    kinetic = 0.5 * np.einsum("ni,nij,nj->n", run.qd, arm.mass_matrix(run.q), run.qd)
    e = kinetic + np.array([weight.potential(q) - water.potential(q) for q in run.q])
    scale = max(abs(e[0]), kinetic.max())
    assert np.diff(e).max() <= 1e-10 * scale
    assert e[-1] < e[0] - 1e-3 * scale, "drag should take energy"


def test_exact_wet_feedforward_tracks_a_tree():
    # PD + the wet model's own feedforward, in a current: the tree follows its reference
    spec = tree_spec(0, 8, "general")
    arm = load(spec)
    arm = arm.with_fluid(arm.fluid.with_current(CURRENT))
    n = arm.dof
    run = ha.simulate(arm, reference=ha.Sine(amplitude=[0.3] * n, frequency=[0.5] * n), duration=2.0, dt=1e-3)
    assert np.abs(run.error).max() < 1e-5


# --- fixed joints merge exactly -----------------------------------------------------------


def with_fixed_leaf(seed: int, convention: str, on_base: bool):
    """A random tree, every default made explicit, plus a massive wet fixed leaf on a random
    moving link (or on the base) at the end of the file."""
    rng = np.random.default_rng(500 + 10 * seed + CONVENTIONS.index(convention))
    spec = random_tree(rng, 8, convention, fluid=FLUID, payload=True)
    spec.tool = spec.tool_frame()
    spec.tool.write_parent = True
    for f in spec.frames:
        f.write_parent = True
    moving = [link.name for link in spec.moving() if link.volume is None]
    parent = "base" if on_base else str(rng.choice(moving))
    row = (
        Placement(rng.uniform(-0.3, 0.3, 3), rng.uniform(-np.pi, np.pi, 3))
        if convention == "general"
        else Row(rng.uniform(-0.3, 0.3), rng.uniform(-np.pi, np.pi), rng.uniform(-0.2, 0.2), rng.uniform(-np.pi, np.pi))
    )
    mass = float(rng.uniform(0.5, 2.0))
    com = rng.uniform(-0.1, 0.1, 3)
    leaf = TreeLink(
        name="leaf", parent=parent, joint="fixed", row=row, mass=mass, com=com,
        inertia=random_inertia(rng, mass, 0.2), cylinders=random_cylinders(rng, mass, com),
    )
    spec.links.append(leaf)
    return spec, rng


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("convention", CONVENTIONS)
def test_fixed_link_equals_its_parent_with_the_link_folded_in(seed, convention):
    spec, rng = with_fixed_leaf(seed, convention, on_base=False)
    folded = fold_fixed_leaf(spec, "leaf")
    a, b = load(spec), load(folded)
    assert a.dof == b.dof and list(a.parents) == list(b.parents)
    fluids = [None, a.fluid, a.fluid.with_current(CURRENT)]
    for _ in range(STATES):
        q, qd, qdd = random_tree_state(rng, spec)
        for fluid in fluids:
            fa, fb = a.with_fluid(fluid), b.with_fluid(fluid)
            what = "vacuum" if fluid is None else f"water {fluid.current}"
            assert_close(fa.inverse_dynamics(q, qd, qdd), fb.inverse_dynamics(q, qd, qdd), f"rnea, {what}", rtol=1e-12)
            assert_close(fa.mass_matrix(q), fb.mass_matrix(q), f"crba, {what}", rtol=1e-12)
            full = np.abs(fb.inverse_dynamics(q, qd, qdd)).max()
            assert_close(fa.gravity(q), fb.gravity(q), f"gravity, {what}", rtol=1e-12, floor=full)
            assert_close(fa.drag(q, qd), fb.drag(q, qd), f"drag, {what}", rtol=1e-12, floor=full)
            assert_close(fa.base_wrench(q, qd, qdd), fb.base_wrench(q, qd, qdd), f"base wrench, {what}", rtol=1e-12)
        assert_close(a.forward_kinematics(q), b.forward_kinematics(q), "fk", rtol=1e-12)
        for name in ("leaf", "tool"):
            assert_close(a.frame_pose(q, name), b.frame_pose(q, name), f"frame_pose {name}", floor=1.0, rtol=1e-12)
            assert_close(a.jacobian(q, frame=name), b.jacobian(q, frame=name), f"jacobian {name}", floor=1.0, rtol=1e-12)


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_fixed_link_on_the_base_loads_only_the_base(convention):
    spec, rng = with_fixed_leaf(0, convention, on_base=True)
    bare = copy.deepcopy(spec)
    del bare.links[-1]
    a, b = load(spec), load(bare)
    leaf = spec.links[-1]
    x = spec.link_transform(leaf)
    com = x[:3, :3] @ leaf.com + x[:3, 3]
    volume, cob = leaf.buoyancy()
    cob = x[:3, :3] @ cob + x[:3, 3]
    g = spec.gravity
    assert a.frame_names[-len(spec.frames) - 2] == "leaf"
    for _ in range(STATES):
        q, qd, qdd = random_tree_state(rng, spec)
        assert_close(a.frame_pose(q, "leaf"), x, "leaf pose", floor=1.0)
        assert not a.jacobian(q, frame="leaf").any()
        for fluid, rho in [(None, 0.0), (a.fluid, RHO), (a.fluid.with_current(CURRENT), None)]:
            fa, fb = a.with_fluid(fluid), b.with_fluid(fluid)
            assert_close(fa.inverse_dynamics(q, qd, qdd), fb.inverse_dynamics(q, qd, qdd), "rnea", rtol=1e-12)
            assert_close(fa.mass_matrix(q), fb.mass_matrix(q), "crba", rtol=1e-12)
            if rho is None:
                continue  # in a current the drag on the base's own cylinders is not specified
            # weight at the com, buoyancy at the cob: a static load on the base
            load_w = np.concatenate([np.cross(com, leaf.mass * g) - np.cross(cob, rho * volume * g), leaf.mass * g - rho * volume * g])
            wa, wb = fa.base_wrench(q, qd, qdd), fb.base_wrench(q, qd, qdd)
            assert_close(wa - wb, load_w, "static base load", floor=np.abs(wb).max())
