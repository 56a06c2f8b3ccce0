"""Core-engine benchmarks against Pinocchio, in one run on one machine (issues 2 and 3).

What it measures (every hydroarm number beside the peer's, measured in the same process):

1. one state from Python: ``arm.inverse_dynamics(q, qd, qdd)`` on the seed arm ``lin2010``
   (dry, and in sea water) against one ``pin.rnea`` call on the same dry arm;
2. a batch of 100,000 states on one thread (``RAYON_NUM_THREADS=1``) against a Python loop of
   ``pin.rnea``, and the same batch on two threads (a subprocess, since rayon reads the
   variable once); the recursion's floating-point-operation count per state, counted from
   ``crates/hydroarm/src/algo/rnea.rs`` and ``spatial/mod.rs`` (see :func:`rnea_flops`), against
   the measured time;
3. cost against the number of joints (3, 6, 12, 24, 48) for RNEA, CRBA and ABA, hydroarm
   (batch per state and one call) against Pinocchio (one call), plotted log-log;
4. full hydrodynamics (buoyancy, added mass, drag; ``lin2010`` in sea water, still and with a
   current) against the dry recursion, batch throughput on one thread.

Timings are the best of several interleaved rounds, in nanoseconds per state or call, in
the process's CPU time on one thread (on a shared machine a preempted call is not charged
for the wait) and in wall time on two. Usage::

    .venv/bin/python benches/bench_core.py [--quick] [--plot docs/img/rnea_scaling.png] [--json FILE]

Prints a Markdown report on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
import timeit
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SIZES = (3, 6, 12, 24, 48)
CURRENT = (0.5, 0.2, 0.0)  # m/s, base frame: the "with a current" case


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    # the two-thread rows: a subprocess with --only-batch --threads 2
    p.add_argument("--threads", type=int, default=1, help=argparse.SUPPRESS)
    p.add_argument("--states", type=int, default=100_000, help="batch size (default 100000)")
    p.add_argument("--repeat", type=int, default=9, help="rounds; each timing is the best round (default 9)")
    p.add_argument("--quick", action="store_true", help="3 rounds and fewer states, for a smoke run")
    p.add_argument("--only-batch", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--plot", type=Path, help="write the scaling figure here (PNG)")
    p.add_argument("--json", type=Path, help="write every number here")
    return p.parse_args(argv)


# rayon sizes its pool from RAYON_NUM_THREADS when hydroarm first runs a batch: set it before
# the import. OpenBLAS is not used by anything timed here; one thread keeps its idle workers
# off the second core.
ARGS = parse_args() if __name__ == "__main__" else None
if ARGS is not None:
    os.environ["RAYON_NUM_THREADS"] = str(ARGS.threads)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

import hydroarm as ha  # noqa: E402

sys.path.insert(0, str(ROOT / "tests"))
from arms import ArmSpec, pinocchio_model, random_arm  # noqa: E402


def rnea_flops(n: int) -> int:
    """Floating-point operations (adds and multiplies; a fused multiply-add counts two) of one
    dry RNEA state of an arm of ``n`` revolute joints in modified D-H rows, counted from the
    code (``rnea_t`` with ``Terms::ALL``, no fluid, the joints as elementary steps
    ``Rx(α) Tx(a) Rz(θ + q) Tz(d)``; the engine at commit 03278ee). A turn of a 3-vector about
    x or z is 6 flops, a step of a spatial vector 12 (turn) or 4 (shift); a product with the
    compact rigid inertia 42; a force cross product added to a sum 36. The ``sin_cos`` of
    each joint is not counted.

    ==================================================  =====
    block, per joint                                    flops
    ==================================================  =====
    ``q + offset``                                      1
    ``v = X v + S q̇`` (steps, then the add)             32 + 6
    ``a = X a + S q̈ + v ×m S q̇``                       32 + 6 + 4 + 6
    ``g = Rᵀ g``                                         12
    ``I a``, then ``+ v ×* (I v)``                       42, 42 + 36
    weight ``[g × h; -m g]`` added                       12 + 6
    backward: ``τ = f_z``, ``f_parent += Xᵀ f``          0 + 32 + 6
    ==================================================  =====

    Body 0 takes ``v_0 = S q̇`` and ``a_0 = S q̈`` as they are (38 + 48 flops fewer) and has no
    parent to add to (6): total ``275 n - 92``.
    """
    per_joint = 1 + (32 + 6) + (32 + 6 + 4 + 6) + 12 + 42 + (42 + 36) + (12 + 6) + (32 + 6)
    return per_joint * n - 92


def race(contenders: dict, repeat: int) -> dict:
    """Nanoseconds per unit of work of each contender, the best over ``repeat`` rounds.

    ``contenders`` maps a name to ``(fn, calls, units)``: one timing is ``calls`` calls of
    ``fn`` doing ``units`` units of work each (states of a batch). The contenders run in turn
    within each round, so that a load from elsewhere on the machine falls on all of them.
    The clock is ``CLOCK`` (see :func:`clock`).
    """
    for fn, _, _ in contenders.values():
        fn()
    best = {name: np.inf for name in contenders}
    for _ in range(repeat):
        for name, (fn, calls, units) in contenders.items():
            t = timeit.Timer(fn, timer=CLOCK).timeit(number=calls) / (calls * units)
            best[name] = min(best[name], 1e9 * t)
    return best


def clock(threads: int):
    """The process's CPU time for one thread (the time its threads ran: a process that
    another one preempts on a shared machine is not charged for the wait, however long the
    call), the wall clock for more (where the wall time is the point)."""
    return time.process_time if threads == 1 else time.perf_counter


CLOCK = clock(ARGS.threads if ARGS is not None else 1)


def states(rng: np.random.Generator, n: int, count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``count`` random states ``(q, qd, qdd)``, each ``(count, n)``."""
    return rng.uniform(-np.pi, np.pi, (count, n)), rng.standard_normal((count, n)), rng.standard_normal((count, n))


def pin_loop(model, data, fn, *columns):
    """A Python loop of one Pinocchio call per state, over pre-split rows (the loop a user
    writes; splitting the rows is left out of the timing, to the peer's benefit)."""
    rows = [list(c) for c in columns]

    def run():
        for args in zip(*rows):
            fn(model, data, *args)

    return run


def lin2010_arms():
    """``(wet, current, dry, pin_model)`` for the seed arm."""
    wet = ha.load("lin2010")
    f = wet.fluid
    current = wet.with_fluid(ha.Fluid(density=f.density, kinematic_viscosity=f.kinematic_viscosity, current=CURRENT))
    dry = wet.with_fluid(None)
    model, _ = pinocchio_model(ArmSpec.from_toml(dry.source))
    return wet, current, dry, model


def wet_batches(count: int) -> dict:
    """Batch inverse dynamics on lin2010 (dry, wet, wet with a current), as race contenders."""
    wet, current, dry, _ = lin2010_arms()
    q, qd, qdd = states(np.random.default_rng(1), 3, count)
    return {name: (lambda arm=arm: arm.inverse_dynamics(q, qd, qdd), 1, count) for name, arm in (("dry", dry), ("wet", wet), ("current", current))}


def bench_lin2010(count: int, repeat: int) -> dict:
    """Sections 1, 2 and 4: the seed arm."""
    wet, current, dry, model = lin2010_arms()
    data = model.createData()
    q, qd, qdd = (x[0] for x in states(np.random.default_rng(0), 3, 1))
    calls = 20_000 // (5 if ARGS.quick else 1)
    one = race(
        {
            "pin_rnea": (lambda: pin.rnea(model, data, q, qd, qdd), calls, 1),
            "hydroarm_dry": (lambda: dry.inverse_dynamics(q, qd, qdd), calls, 1),
            "hydroarm_wet": (lambda: wet.inverse_dynamics(q, qd, qdd), calls, 1),
        },
        repeat,
    )
    bq, bqd, bqdd = states(np.random.default_rng(1), 3, count)
    contenders = {"pin_loop": (pin_loop(model, data, pin.rnea, bq, bqd, bqdd), 1, count)}
    contenders.update(wet_batches(count))
    # the parts of the wet recursion on their own (each runs the kinematics too)
    contenders["part_gravity_and_buoyancy"] = (lambda: wet.gravity(bq), 1, count)
    contenders["part_added_mass_velocity"] = (lambda: wet.bias(bq, bqd), 1, count)
    contenders["part_drag"] = (lambda: wet.drag(bq, bqd), 1, count)
    batch = race(contenders, repeat)
    # rayon reads RAYON_NUM_THREADS once: the 2-thread batches run in a subprocess
    cmd = [sys.executable, __file__, "--only-batch", "--threads", "2", "--states", str(count), "--repeat", str(repeat)]
    cmd += ["--quick"] if ARGS.quick else []
    two = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    return {"one_state_ns": one, "batch_ns": batch, "batch_two_threads_ns": two}


def bench_scaling(repeat: int) -> dict:
    """Section 3: RNEA, CRBA, ABA against the number of joints."""
    rng = np.random.default_rng(3)
    out = {}
    for n in SIZES:
        spec = random_arm(rng, n, "mdh", prismatic=0.0, payload=False, gravity=np.array([0.0, 0.0, -9.81]))
        arm = ha.loads(spec.to_toml(), name=spec.name)
        model, _ = pinocchio_model(spec)
        data = model.createData()
        count = 20_000 // (5 if ARGS.quick else 1)
        # CRBA returns (N, n, n): keep the output near 40 MB
        count_m = int(min(count, max(500, 5_000_000 // (n * n))))
        q, qd, qdd = states(rng, n, count)
        tau = np.array(arm.inverse_dynamics(q, qd, qdd))
        q1, qd1, qdd1, tau1 = q[0], qd[0], qdd[0], tau[0]
        calls = max(500, 20_000 // n) // (5 if ARGS.quick else 1)
        row = {}
        for algo, batch, one, peer in (
            ("rnea", lambda: arm.inverse_dynamics(q, qd, qdd), lambda: arm.inverse_dynamics(q1, qd1, qdd1),
             lambda: pin.rnea(model, data, q1, qd1, qdd1)),
            ("crba", lambda: arm.mass_matrix(q[:count_m]), lambda: arm.mass_matrix(q1), lambda: pin.crba(model, data, q1)),
            ("aba", lambda: arm.forward_dynamics(q, qd, tau), lambda: arm.forward_dynamics(q1, qd1, tau1),
             lambda: pin.aba(model, data, q1, qd1, tau1)),
        ):
            rows = count_m if algo == "crba" else count
            row[algo] = race(
                {"hydroarm_batch": (batch, 1, rows), "hydroarm_one": (one, calls, 1), "pin_one": (peer, calls, 1)},
                repeat,
            )
        out[n] = row
    return out


def slope(sizes, times) -> float:
    """Least-squares slope of log(time) against log(n)."""
    return float(np.polyfit(np.log(sizes), np.log(times), 1)[0])


def plot(scaling: dict, path: Path) -> None:
    """The scaling figure: one log-log panel per algorithm."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hydroarm._files import atomic_savefig

    sizes = np.array(sorted(scaling))
    fig, axes = plt.subplots(1, 3, figsize=(10.5, 3.6), sharey=True, constrained_layout=True)
    titles = {"rnea": "RNEA (inverse dynamics)", "crba": "CRBA (mass matrix)", "aba": "ABA (forward dynamics)"}
    styles = {
        "hydroarm_batch": ("hydroarm, batch, 1 thread (per state)", "o-", "C0"),
        "hydroarm_one": ("hydroarm, one call from Python", "s--", "C0"),
        "pin_one": ("Pinocchio, one call from Python", "^-", "C3"),
    }
    for ax, algo in zip(axes, ("rnea", "crba", "aba")):
        for key, (label, fmt, colour) in styles.items():
            t = np.array([scaling[n][algo][key] for n in sizes]) / 1e3
            ax.loglog(sizes, t, fmt, color=colour, label=label, markersize=4, linewidth=1.2)
        # reference slopes through hydroarm's batch time at the smallest n
        base = scaling[sizes[0]][algo]["hydroarm_batch"] / 1e3
        ax.loglog(sizes, base * sizes / sizes[0], ":", color="0.35", label=r"$\propto n$")
        if algo == "crba":
            ax.loglog(sizes, base * (sizes / sizes[0]) ** 2, "-.", color="0.6", label=r"$\propto n^2$")
        ax.set_title(titles[algo], fontsize=10)
        ax.set_xlabel("number of joints $n$")
        ax.set_xticks(sizes, [str(s) for s in sizes])
        ax.minorticks_off()
        ax.grid(True, which="major", linewidth=0.4, alpha=0.5)
    axes[0].set_ylabel("time per evaluation (µs)")
    handles, labels = [], []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    atomic_savefig(fig, path, dpi=160)
    plt.close(fig)


def machine() -> dict:
    """The machine and versions, for the report."""
    lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines()
    keep = ("Model name", "CPU(s):", "Thread(s) per core", "L1d", "L2", "L3")
    git = ["git", "-C", str(ROOT)]
    commit = subprocess.run(git + ["rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    timed = ["crates/hydroarm/src/algo", "crates/hydroarm/src/hydro", "crates/hydroarm/src/spatial",
             "crates/hydroarm/src/model.rs", "crates/hydroarm/src/joint.rs", "crates/hydroarm/src/simd", "crates/hydroarm-py/src"]
    dirty = subprocess.run(git + ["status", "--porcelain", *timed], capture_output=True, text=True).stdout.strip()
    return {
        "cpu": [" ".join(line.split()) for line in lscpu if line.strip().startswith(keep)],
        "commit": commit + (" (timed sources modified since)" if dirty else ""),
        "python": platform.python_version(),
        "hydroarm": getattr(ha, "__version__", "?"),
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "load_before": load_average(),
    }


def load_average() -> str:
    """The one-minute load average (other work on the machine while the benchmark ran)."""
    return Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else "?"


def report(res: dict) -> str:
    """The results as Markdown."""
    lin, sc = res["lin2010"], res["scaling"]
    one, b, two = lin["one_state_ns"], lin["batch_ns"], lin["batch_two_threads_ns"]
    flops = rnea_flops(3)
    m = res["machine"]
    lines = [
        "Machine: " + "; ".join(m["cpu"]) + ".",
        f"Python {m['python']}, hydroarm {m['hydroarm']} at {m['commit']}, Pinocchio {m['pinocchio']}, NumPy {m['numpy']}.",
        f"Load average {m['load_before']} before the run, {m['load_after']} after. Times are the best of {res['repeat']} "
        "interleaved rounds, in process CPU time on one thread and in wall time on two.",
        "",
    ]
    lines += [
        "One state from Python, `lin2010`:",
        "",
        "| call | ns per call | vs `pin.rnea` |",
        "| --- | ---: | ---: |",
        f"| `pin.rnea` (dry) | {one['pin_rnea']:.0f} | 1.00 |",
        f"| `arm.inverse_dynamics`, dry | {one['hydroarm_dry']:.0f} | {one['pin_rnea'] / one['hydroarm_dry']:.2f}x |",
        f"| `arm.inverse_dynamics`, sea water | {one['hydroarm_wet']:.0f} | {one['pin_rnea'] / one['hydroarm_wet']:.2f}x |",
        "",
        f"Batch of {res['states']:,} states, `lin2010` (one thread unless said):",
        "",
        "| what | ns per state | throughput vs `pin.rnea` loop |",
        "| --- | ---: | ---: |",
        f"| Python loop of `pin.rnea` (dry) | {b['pin_loop']:.0f} | 1.0 |",
        f"| `inverse_dynamics`, dry | {b['dry']:.0f} | {b['pin_loop'] / b['dry']:.1f}x |",
        f"| `inverse_dynamics`, dry, 2 threads | {two['dry']:.0f} | {b['pin_loop'] / two['dry']:.1f}x |",
        f"| `inverse_dynamics`, sea water | {b['wet']:.0f} | {b['pin_loop'] / b['wet']:.1f}x |",
        f"| `inverse_dynamics`, sea water, current {CURRENT} m/s | {b['current']:.0f} | {b['pin_loop'] / b['current']:.1f}x |",
        f"| `inverse_dynamics`, sea water, 2 threads | {two['wet']:.0f} | {b['pin_loop'] / two['wet']:.1f}x |",
        "",
        f"Wet against dry, batch, one thread: {b['wet'] / b['dry']:.2f}x (still water), {b['current'] / b['dry']:.2f}x (current). "
        f"Parts of the wet recursion alone (each with its kinematics): gravity and buoyancy (`gravity`) {b['part_gravity_and_buoyancy']:.0f} ns, "
        f"velocity terms with added mass (`bias`) {b['part_added_mass_velocity']:.0f} ns, drag (`drag`) {b['part_drag']:.0f} ns per state.",
        "",
        f"Operation count of the dry recursion (`rnea_flops`, counted from the code): {flops} flops per `lin2010` state "
        f"plus 3 `sin_cos`; at {b['dry']:.0f} ns per state that is {flops / b['dry']:.2f} GFLOP/s.",
        "",
        "Cost against the number of joints (random modified D-H arms, revolute joints), ns per evaluation:",
        "",
        "| n | RNEA batch | RNEA one call | `pin.rnea` | CRBA batch | CRBA one call | `pin.crba` | ABA batch | ABA one call | `pin.aba` |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for n in sorted(sc):
        r = sc[n]
        cells = [f"{r[a][k]:.0f}" for a in ("rnea", "crba", "aba") for k in ("hydroarm_batch", "hydroarm_one", "pin_one")]
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    sizes = sorted(sc)
    tail = [n for n in sizes if n >= 12]
    slopes = {
        a: slope(tail, [sc[n][a]["hydroarm_batch"] for n in tail]) for a in ("rnea", "crba", "aba")
    }
    per_joint = [sc[n]["rnea"]["hydroarm_batch"] / n for n in sizes]
    lines += [
        "",
        f"Log-log slopes from n = 12 to 48 (hydroarm batch): RNEA {slopes['rnea']:.2f}, CRBA {slopes['crba']:.2f}, "
        f"ABA {slopes['aba']:.2f}. RNEA per joint: " + ", ".join(f"{t:.0f}" for t in per_joint) + " ns; "
        + ", ".join(f"{rnea_flops(n) / sc[n]['rnea']['hydroarm_batch']:.1f}" for n in sizes)
        + " GFLOP/s (`rnea_flops(n)` per state).",
    ]
    return "\n".join(lines)


def main() -> int:
    repeat = 3 if ARGS.quick else ARGS.repeat
    count = min(ARGS.states, 20_000) if ARGS.quick else ARGS.states
    if ARGS.only_batch:
        print(json.dumps(race(wet_batches(count), repeat)))
        return 0
    res = {
        "machine": machine(),
        "repeat": repeat,
        "states": count,
        "threads": ARGS.threads,
        "lin2010": bench_lin2010(count, repeat),
        "scaling": bench_scaling(repeat),
    }
    res["lin2010"]["rnea_flops"] = rnea_flops(3)
    res["machine"]["load_after"] = load_average()
    print(report(res))
    if ARGS.plot:
        plot(res["scaling"], ARGS.plot)
    if ARGS.json:
        from hydroarm._files import atomic_write

        with atomic_write(ARGS.json) as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
