"""The arm in water, checked through the public API against an independent strip-by-strip
computation: each strip's velocity from finite differences of the forward kinematics (not the
recursion), its force from Morison's formula, mapped to the joints by virtual work."""

import numpy as np
import pytest

import hydroarm as ha

RHO = 1025.0


def point_jacobians(arm, q, h=1e-6):
    """d(R_i)/dq and d(p_i)/dq of every link frame by central differences of the FK."""
    n = arm.dof
    qs = np.array([q + h * e for e in np.eye(n)] + [q - h * e for e in np.eye(n)])
    poses = arm.forward_kinematics(qs)[:, :n]  # (2n, n, 4, 4)
    d = (poses[:n] - poses[n:]) / (2 * h)  # (k, link, 4, 4)
    return d[..., :3, :3], d[..., :3, 3]


def strips(cyl, count):
    """Midpoints (link frame) and length of `count` equal strips of a cylinder."""
    a, b = np.asarray(cyl["from"]), np.asarray(cyl["to"])
    s = (np.arange(count) + 0.5) / count
    return a + s[:, None] * (b - a), np.linalg.norm(b - a) / count, (b - a) / np.linalg.norm(b - a)


def reference(arm, q, qd, count=4000):
    """(added mass matrix, drag torque T, buoyancy torque) by strips and virtual work."""
    fluid = arm.fluid
    rho, current = fluid.density, np.asarray(fluid.current)
    pose = arm.forward_kinematics(q)
    dR, dp = point_jacobians(arm, q)
    n = arm.dof
    g = np.asarray(arm.gravity_vector)
    added = np.zeros((n, n))
    drag = np.zeros(n)
    buoy = np.zeros(n)
    for i, link in enumerate(arm.links()):
        R, p = pose[i, :3, :3], pose[i, :3, 3]
        for cyl in link["cylinders"]:
            x, ds, e = strips(cyl, count)
            # J_point[k] = dR_k x + dp_k, world frame: (strip, 3, n)
            jac = np.einsum("kab,sb->sak", dR[:, i], x) + dp[:, i].T[None]
            u = jac @ qd - current  # velocity relative to the water, world frame
            ew = R @ e
            un = u - (u @ ew)[:, None] * ew
            P = np.eye(3) - np.outer(ew, ew)
            ma = rho * cyl["ca"] * np.pi * cyl["diameter"] ** 2 / 4
            added += ma * ds * np.einsum("sak,ab,sbl->kl", jac, P, jac)
            # the drag force on the strip is -k|u_n|u_n; the motors supply +J^T k|u_n|u_n
            k = 0.5 * rho * cyl["cd"] * cyl["diameter"] * ds
            drag += np.einsum("sak,sa->k", jac, k * np.linalg.norm(un, axis=1)[:, None] * un)
        # buoyancy -rho V g at the centre of buoyancy: the holding torque it saves
        jb = np.einsum("kab,b->ak", dR[:, i], np.asarray(link["cob"])) + dp[:, i].T
        buoy += jb.T @ (rho * link["volume"] * g)
    return added, drag, buoy


@pytest.fixture(scope="module")
def arm():
    return ha.load("lin2010").without_payload()


@pytest.mark.parametrize("current", [(0.0, 0.0, 0.0), (0.4, -0.2, 0.1)])
def test_engine_equals_strip_by_strip_reference(arm, current):
    rng = np.random.default_rng(1)
    wet = arm.with_fluid(ha.Fluid(density=RHO, current=current))
    dry = arm.with_fluid(None)
    for _ in range(3):
        q, qd = rng.normal(size=3), rng.normal(size=3) * 1.5
        added, drag, buoy = reference(wet, q, qd)
        np.testing.assert_allclose(wet.mass_matrix(q) - dry.mass_matrix(q), added, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(wet.drag(q, qd), drag, rtol=1e-5, atol=1e-8)
        np.testing.assert_allclose(wet.gravity(q) - dry.gravity(q), buoy, rtol=1e-6, atol=1e-9)


def test_drag_changes_sign_along_the_link():
    # elbow turning one way, shoulder the other: the forearm's normal velocity crosses zero
    arm = ha.load("lin2010").without_payload().with_fluid(ha.SEAWATER)
    q, qd = np.array([0.0, 0.3, 0.2]), np.array([1.0, -2.0, 0.5])
    _, drag, _ = reference(arm, q, qd, count=20000)
    np.testing.assert_allclose(arm.drag(q, qd), drag, rtol=1e-6, atol=1e-9)


def one_link(cyl_extra="", volume="", mass=1.0, fluid="density = 1025.0"):
    return ha.loads(
        f"""
[model]
name = "one"
gravity = 9.81
[fluid]
{fluid}
[[link]]
mass = {mass}
com = [0.2, 0.0, 0.0]
inertia = [[0.001, 0, 0], [0, 0.02, 0], [0, 0, 0.02]]
cylinders = [{{ from = [0.0, 0.0, 0.0], to = [0.4, 0.0, 0.0], diameter = 0.08 {cyl_extra} }}]
{volume}
"""
    )


def test_single_link_analytic_cases():
    L, D = 0.4, 0.08
    arm = one_link(", cd = 1.1, ca = 0.9")
    dry = arm.with_fluid(None)
    for w in (-2.0, 0.5, 3.0):
        assert arm.drag([0.0], [w])[0] == pytest.approx(0.5 * RHO * 1.1 * D * w * abs(w) * L**4 / 4, rel=1e-12)
    added = arm.mass_matrix([0.0])[0, 0] - dry.mass_matrix([0.0])[0, 0]
    assert added == pytest.approx(np.pi / 4 * RHO * 0.9 * D**2 * L**3 / 3, rel=1e-12)
    # joint axis vertical: buoyancy and weight do not load it
    assert arm.gravity([0.7])[0] == pytest.approx(0.0, abs=1e-12)


def test_defaults_volume_override_and_dnv_coefficient():
    L, D, nu = 0.4, 0.08, 1.19e-6
    plain = one_link()
    cyl = plain.links()[0]["cylinders"][0]
    assert (cyl["cd"], cyl["ca"], cyl["cf"]) == (1.2, 1.0, 0.0)
    assert plain.links()[0]["volume"] == pytest.approx(np.pi * D**2 / 4 * L)
    override = one_link(volume="volume = 0.003\ncob = [0.1, 0.0, 0.0]")
    assert override.links()[0]["volume"] == 0.003 and override.links()[0]["cob"] == [0.1, 0.0, 0.0]
    # cd = "dnv": Cd = kappa(L/D) Cd_inf(Re) at the r.m.s. normal speed; for a link turning
    # at w about its end, u_rms = w L / sqrt(3); Re ~ 2e4 here (subcritical plateau)
    dnv = one_link(', cd = "dnv"', fluid=f"density = 1025.0\nkinematic_viscosity = {nu}")
    w = 1.5
    re = w * L / np.sqrt(3) * D / nu
    assert 1.02e4 < re < 2.44e4
    kappa = np.interp(np.log10(L / D), np.log10([2, 5, 10]), [0.58, 0.62, 0.68])
    expected = 0.5 * RHO * kappa * 1.208 * D * w * w * L**4 / 4
    assert dnv.drag([0.0], [w])[0] == pytest.approx(expected, rel=1e-12)


def test_torque_breakdown_names_the_physics():
    arm = ha.load("lin2010").with_fluid(ha.Fluid(current=(0.2, 0.1, 0.0)))
    q, qd, qdd = np.array([0.2, 0.9, -0.5]), np.array([0.3, -0.6, 0.8]), np.array([1.0, -0.5, 2.0])
    t = arm.torque_terms(q, qd, qdd)
    np.testing.assert_allclose(sum(t.values()), arm.inverse_dynamics(q, qd, qdd), atol=1e-12)
    dry = arm.with_fluid(None)
    np.testing.assert_allclose(t["drag"], arm.drag(q, qd), atol=1e-14)
    np.testing.assert_allclose(t["gravity"] + t["buoyancy"], arm.without_payload().gravity(q), atol=1e-12)
    # buoyancy opposes weight
    assert np.all(t["gravity"] * t["buoyancy"] <= 1e-15)
    # the rigid parts and the payload are the same in air
    td = dry.torque_terms(q, qd, qdd)
    for name in ("rigid_inertia", "rigid_coriolis", "gravity"):
        np.testing.assert_allclose(t[name], td[name], atol=1e-14)
    assert np.all(td["added_mass"] == 0) and np.all(td["drag"] == 0) and np.all(td["buoyancy"] == 0)


def test_fluid_presets():
    assert ha.Fluid.seawater() == ha.Fluid(density=1025.0, kinematic_viscosity=1.19e-6)
    assert ha.Fluid.freshwater() == ha.Fluid(density=998.2, kinematic_viscosity=1.004e-6)
    assert ha.SEAWATER.with_current((0.5, 0.0, 0.0)).current == (0.5, 0.0, 0.0)
