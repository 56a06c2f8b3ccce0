"""Benchmark: 10 s of the seed experiment at 1 kHz — RK4, full hydrodynamics, PD + wet
feedforward on lin2010 — in hydroarm against ``mujoco.rollout`` of an equivalent MJCF model.

The MJCF (written to ``benches/lin2010.xml``, shown in ``docs/benchmarks.md``) has the same
masses, centres of mass, inertia tensors, joints, payload and gravity, the links' cylinders
as geoms with MuJoCo's ellipsoid fluid model on (sea-water density and viscosity), the RK4
integrator and the same 1 ms step. The controller is PD + feedforward in both: hydroarm
computes it inside its loop; MuJoCo gets the same gains as ``position``/``velocity``
actuators (kp, kv: evaluated every step from its state) and the feedforward torque as a
``motor`` control sequence, precomputed outside the timing (in MuJoCo's favour).
hydroarm's time includes building the run, the feedforward and filling the result arrays.

The physics is not the same — MuJoCo's fluid model has no added-mass inertia in the mass
matrix and no strip drag — so this compares cost per step of comparable work, not results.

Run: ``.venv/bin/python benches/bench_simulate.py`` (about ten seconds; ``--repeat 25`` on a
busy host, where five rounds' best can still be a slow one).
"""

from __future__ import annotations

import argparse
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

import hydroarm as ha

HERE = Path(__file__).resolve().parent


def _mat_to_quat(r: np.ndarray) -> np.ndarray:
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(r, dtype=float).ravel())
    return q


def _fmt(x) -> str:
    return " ".join(f"{v:.10g}" for v in np.ravel(x))


def mjcf(arm: ha.Arm, kp, kd, dt: float) -> str:
    """An MJCF model of ``arm`` (revolute joints, body frames as hydroarm's at q = 0)."""
    fluid = arm.fluid
    rho = fluid.density if fluid else 0.0
    mu = fluid.density * fluid.kinematic_viscosity if fluid else 0.0
    g = arm.gravity_vector
    lines = [
        f'<mujoco model="{arm.name}">',
        f'  <option timestep="{dt}" integrator="RK4" gravity="{_fmt(g)}" density="{rho}" viscosity="{mu:.6g}"/>',
        '  <compiler angle="radian" inertiafromgeom="false"/>',
        "  <worldbody>",
    ]
    depth = 2
    for joint, link in zip(arm.joints(), arm.links()):
        pre, post = np.array(joint["pre"]), np.array(joint["post"])
        axis = np.array(joint["axis"])
        # the body frame at q = 0: pre · J(offset) · post
        c, s = np.cos(joint["offset"]), np.sin(joint["offset"])
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        rj = np.eye(4)
        rj[:3, :3] = np.eye(3) + s * k + (1 - c) * k @ k
        x = pre @ rj @ post
        # the joint axis and a point on it, in the body frame (post⁻¹ of the joint frame)
        rp, pp = post[:3, :3], post[:3, 3]
        jaxis, jpos = rp.T @ axis, -rp.T @ pp
        ind = "  " * depth
        lines.append(f'{ind}<body name="{link["name"]}" pos="{_fmt(x[:3, 3])}" quat="{_fmt(_mat_to_quat(x[:3, :3]))}">')
        lines.append(f'{ind}  <joint name="{joint["name"]}" type="hinge" axis="{_fmt(jaxis)}" pos="{_fmt(jpos)}"/>')
        i = np.array(link["inertia"])
        full = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
        lines.append(f'{ind}  <inertial pos="{_fmt(link["com"])}" mass="{link["mass"]}" fullinertia="{_fmt(full)}"/>')
        for cyl in link["cylinders"]:
            lines.append(
                f'{ind}  <geom type="cylinder" fromto="{_fmt(cyl["from"])} {_fmt(cyl["to"])}" size="{cyl["diameter"] / 2}"'
                ' fluidshape="ellipsoid" contype="0" conaffinity="0"/>'
            )
        depth += 1
    payload = arm.payload()
    ind = "  " * depth
    if payload is not None:
        tool = np.array(arm.tool)
        lines.append(f'{ind}<body name="payload" pos="{_fmt(tool[:3, 3])}" quat="{_fmt(_mat_to_quat(tool[:3, :3]))}">')
        # a point mass: MuJoCo needs a positive inertia, 1e-9 kg m² is negligible here
        lines.append(f'{ind}  <inertial pos="{_fmt(payload["com"])}" mass="{payload["mass"]}" diaginertia="1e-9 1e-9 1e-9"/>')
        lines.append(f"{ind}</body>")
    for d in range(depth - 1, 1, -1):
        lines.append("  " * d + "</body>")
    lines.append("  </worldbody>")
    lines.append("  <actuator>")
    names = arm.joint_names
    for nm in names:
        lines.append(f'    <motor name="ff_{nm}" joint="{nm}" gear="1"/>')
    for nm, k in zip(names, kp):
        lines.append(f'    <position name="p_{nm}" joint="{nm}" kp="{k:.10g}"/>')
    for nm, k in zip(names, kd):
        lines.append(f'    <velocity name="d_{nm}" joint="{nm}" kv="{k:.10g}"/>')
    lines.append("  </actuator>")
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


def best_of(f, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5, help="interleaved rounds (default 5; more on a busy host); the best of each is reported")
    args = ap.parse_args()
    import mujoco
    from mujoco import rollout

    arm = ha.load("lin2010")
    import tomllib

    spec = tomllib.loads(arm.source)["simulation"]
    spec = {**spec, "duration": 10.0, "dt": 1e-3, "integrator": "rk4", "record_terms": False}
    spec["controller"] = {**spec["controller"], "rate": 1000.0}
    run = ha.simulate(arm, spec=spec)
    kp, kd = run.gains["kp"], run.gains["kd"]
    nstep = len(run.t) - 1

    xml = mjcf(arm, kp, kd, 1e-3)
    (HERE / "lin2010.xml").write_text(xml)
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    # controls, one row per step: the wet model's feedforward along the reference, and the
    # reference positions and velocities for the position/velocity actuators
    ff = arm.inverse_dynamics(run.q_ref[:-1], run.qd_ref[:-1], run.qdd_ref[:-1])
    qr0, qdr0 = run.q_ref[:-1], run.qd_ref[:-1]
    control = np.concatenate([ff, qr0, qdr0], axis=1)[None]
    spec_state = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d.qpos[:] = run.q[0]
    d.qvel[:] = run.qd[0]
    mujoco.mj_forward(m, d)
    state0 = np.zeros(mujoco.mj_stateSize(m, spec_state))
    mujoco.mj_getState(m, d, state0, spec_state)
    out = np.zeros((1, nstep, state0.size))
    datas = [mujoco.MjData(m)]

    def mj():
        rollout.rollout(m, datas, state0[None], control, state=out)

    def ours():
        ha.simulate(arm, spec=spec)

    # the command line's run: the same, with the torque breakdown recorded (its default)
    spec_cli = {**spec, "record_terms": True}

    def ours_cli():
        ha.simulate(arm, spec=spec_cli)

    mj()
    ours()
    ours_cli()
    # interleaved rounds, best of each
    t_mj, t_ha, t_cli = [], [], []
    for _ in range(args.repeat):
        t_mj.append(best_of(mj, 2))
        t_ha.append(best_of(ours, 2))
        t_cli.append(best_of(ours_cli, 2))
    t_mj, t_ha, t_cli = min(t_mj), min(t_ha), min(t_cli)
    q_mj = out[0, :, 1 : 1 + arm.dof]
    err_mj = np.abs(q_mj - run.q_ref[1:]).max()
    err_ha = np.abs(run.q - run.q_ref).max()
    cpu = subprocess.run(["bash", "-c", "lscpu | grep 'Model name' | sed 's/.*: *//'"], capture_output=True, text=True).stdout.strip()
    print(f"machine: {cpu} ({platform.machine()}), mujoco {mujoco.__version__}, hydroarm {ha.__version__}")
    print(f"10 s at 1 kHz, RK4, lin2010 in sea water, PD + feedforward ({nstep} steps)")
    print(f"  hydroarm.simulate   {t_ha * 1e3:8.2f} ms   {t_ha / nstep * 1e6:6.2f} us/step")
    print(f"    with breakdown    {t_cli * 1e3:8.2f} ms   {t_cli / nstep * 1e6:6.2f} us/step"
          f"   (+{(t_cli / t_ha - 1) * 100:.0f}%: the command line's run)")
    print(f"  mujoco.rollout      {t_mj * 1e3:8.2f} ms   {t_mj / nstep * 1e6:6.2f} us/step")
    print(f"  ratio (mujoco / hydroarm): {t_mj / t_ha:.2f}x; with the breakdown {t_mj / t_cli:.2f}x")
    print(f"  max tracking error: hydroarm {err_ha:.2e} rad (exact model), mujoco {err_mj:.2e} rad (its own physics)")


if __name__ == "__main__":
    main()
