"""Benchmark (issue 13): 1,000 runs of lin2010 in sea water, 10 s at 1 kHz, RK4, PD + wet
feedforward, summaries only — ``ha.simulate_batch`` against one ``ha.simulate`` call and
against ``mujoco.rollout`` of 1,000 initial states of the same arm on its own threads.

The runs differ in their initial state (the joints started off the reference by up to
±0.05 rad, as ``mujoco.rollout``'s 1,000 initial states are), so they share the arm and
``simulate_batch`` runs them in SIMD lanes, a run per lane, on every core. Each returns its
summaries (peak and RMS torque, speed, power, work, tracking error per joint).

A second batch is the worked example's study (``docs/sweeps.md``): 1,000 rows, each its own
Cd (0.8–1.5), Ca (0.8–1.2), payload mass (0–5 kg) and current (0–0.5 m/s), so each its own
model of one structure; they too run a row per lane, each lane its own coefficients.

- ``ha.simulate``: one call of the seed experiment as ``hydroarm simulate`` makes it (the
  model file's ``[simulation]``: breakdown recorded), and the same without the breakdown.
- ``mujoco.rollout``: ``benches/lin2010.xml`` (written by ``bench_simulate.py``'s ``mjcf``:
  the same masses, inertias, joints, payload, the cylinders as geoms with MuJoCo's fluid
  model in sea water, RK4, 1 ms), PD through its ``position``/``velocity`` actuators and the
  feedforward as a precomputed ``motor`` control sequence (outside the timing, in MuJoCo's
  favour), 1,000 initial states, one ``MjData`` per thread (two: the machine's cores), in
  chunks of 100 states into one reused output array (1,000 × 10,000 full states would not fit).

Interleaved rounds, the best of each, wall time. Run: ``.venv/bin/python benches/bench_batch.py``
(about two minutes; ``--runs``, ``--repeat``).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

import hydroarm as ha

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_simulate import mjcf  # noqa: E402


def cpu() -> str:
    out = subprocess.run(["bash", "-c", "lscpu | grep 'Model name' | sed 's/.*: *//'"], capture_output=True, text=True).stdout.strip()
    return f"{out} ({platform.machine()}, {os.cpu_count()} CPUs)"


def main() -> None:
    import mujoco
    from mujoco import rollout

    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    N = args.runs
    arm = ha.load("lin2010")
    spec = tomllib.loads(arm.source)["simulation"]
    spec = {**spec, "duration": 10.0, "dt": 1e-3, "integrator": "rk4"}
    run = ha.simulate(arm, spec=spec)
    kp, kd = run.gains["kp"], run.gains["kd"]
    nstep = len(run.t) - 1
    rng = np.random.default_rng(13)
    dq = rng.uniform(-0.05, 0.05, (N, arm.dof))
    variants = [{"initial_q": (run.q_ref[0] + d).tolist(), "initial_qd": run.qd_ref[0].tolist()} for d in dq]

    def batch():
        return ha.simulate_batch(arm, variants, spec={**spec, "record_terms": False})

    # the worked example's rows: their own coefficients, payload and current
    from hydroarm.parameters import with_parameters

    rows = []
    for _ in range(N):
        cd, ca, mass, speed = rng.uniform(0.8, 1.5), rng.uniform(0.8, 1.2), rng.uniform(0.0, 5.0), rng.uniform(0.0, 0.5)
        rows.append({"arm": with_parameters(arm, {"cd": cd, "ca": ca, "payload.mass": max(mass, 1e-3)}, quiet=True),
                     "current": [speed, 0.0, 0.0]})

    def study():
        return ha.simulate_batch(arm, rows, spec={**spec, "record_terms": False})

    def one():
        ha.simulate(arm, spec=spec)

    def one_plain():
        ha.simulate(arm, spec={**spec, "record_terms": False})

    # MuJoCo
    m = mujoco.MjModel.from_xml_string(mjcf(arm, kp, kd, 1e-3))
    ff = arm.inverse_dynamics(run.q_ref[:-1], run.qd_ref[:-1], run.qdd_ref[:-1])
    control = np.concatenate([ff, run.q_ref[:-1], run.qd_ref[:-1]], axis=1)[None]
    spec_state = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d = mujoco.MjData(m)
    states = []
    for k in range(N):
        d.qpos[:] = run.q_ref[0] + dq[k]
        d.qvel[:] = run.qd_ref[0]
        mujoco.mj_forward(m, d)
        s = np.zeros(mujoco.mj_stateSize(m, spec_state))
        mujoco.mj_getState(m, d, s, spec_state)
        states.append(s)
    states = np.array(states)
    threads = os.cpu_count() or 1
    datas = [mujoco.MjData(m) for _ in range(threads)]
    chunk = min(100, N)
    out = np.zeros((chunk, nstep, states.shape[1]))

    def mj():
        for c in range(0, N, chunk):
            rollout.rollout(m, datas, states[c:c + chunk], control, state=out[: len(states[c:c + chunk])], persistent_pool=True)

    # the batch's figures equal single runs' (spot check)
    sums = batch()
    for k in (0, N // 2, N - 1):
        single = ha.simulate(arm, spec={**spec, "record_terms": False}, **{kk: np.asarray(v) for kk, v in variants[k].items()})
        peak = np.abs(single.tau).max(axis=0)
        assert np.allclose(sums["tau_peak"][k], peak, rtol=1e-9, atol=1e-12), (k, sums["tau_peak"][k], peak)

    sums = study()
    for k in (0, N // 2, N - 1):
        a = rows[k]["arm"]
        single = ha.simulate(a.with_fluid(a.fluid.with_current(rows[k]["current"])), spec={**spec, "record_terms": False})
        assert np.allclose(sums["tau_peak"][k], np.abs(single.tau).max(axis=0), rtol=1e-9, atol=1e-12), k

    t_b, t_1, t_p, t_mj, t_s = [], [], [], [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter(); batch(); t_b.append(time.perf_counter() - t0)
        t0 = time.perf_counter(); study(); t_s.append(time.perf_counter() - t0)
        t0 = time.perf_counter(); one(); t_1.append(time.perf_counter() - t0)
        t0 = time.perf_counter(); one_plain(); t_p.append(time.perf_counter() - t0)
        t0 = time.perf_counter(); mj(); t_mj.append(time.perf_counter() - t0)
    t_b, t_1, t_p, t_mj, t_s = min(t_b), min(t_1), min(t_p), min(t_mj), min(t_s)
    print(f"machine: {cpu()}; mujoco {mujoco.__version__}; lanes: {ha._core.lane_kind()}")
    print(f"{N} runs of lin2010, 10 s at 1 kHz ({nstep} steps), RK4, sea water, PD + wet feedforward, summaries")
    print(f"  ha.simulate_batch, {N} runs       {t_b:8.3f} s   {t_b / N * 1e3:7.2f} ms per run")
    print(f"  one ha.simulate (breakdown)     {t_1 * 1e3:8.2f} ms   per batch run: {t_b / N / t_1:.3f} of a call")
    print(f"  one ha.simulate (no breakdown)  {t_p * 1e3:8.2f} ms   per batch run: {t_b / N / t_p:.3f} of a call")
    print(f"  mujoco.rollout, {N} states, {threads} threads {t_mj:8.3f} s   {t_mj / N * 1e3:7.2f} ms per run")
    print(f"  mujoco.rollout / simulate_batch: {t_mj / t_b:.1f}x")
    print(f"  the study's {N} rows (own Cd, Ca, payload, current) {t_s:8.3f} s   {t_s / N * 1e3:7.2f} ms per run"
          f"   {t_s / N / t_1:.3f} of a call")


if __name__ == "__main__":
    main()
