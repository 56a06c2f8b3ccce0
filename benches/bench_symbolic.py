"""Benchmark: the closed-form derivation (``hydroarm.symbolic.derive``) against the plain
SymPy approach, the same recursion over ordinary SymPy matrices of ``sin(q_i)``, ``cos(q_i)``
followed by ``sympy.simplify`` of every entry.

Cases: ``lin2010`` dry (with its 5 kg payload) and in sea water; ``benches/puma6_wet.toml``
(a PUMA-560-like 6-joint arm, in Craig's modified D-H, with a cylinder per link and a payload)
dry and wet; a dense random 6-joint arm (full inertia tensors, centres of mass off the axes,
joint offsets, in a current). "hydroarm" is ``derive`` plus the Coriolis matrix ``C``
(Christoffel symbols), i.e. D, H, G, T and C in full. The plain approach runs in a child
process with a time limit (``--limit``, default 120 s) so it cannot hang the bench; it
derives D, H, G only (no drag: SymPy has no closed form for the strip integrals of
``|u_n| u_n`` without the case analysis hydroarm does).

The dense and mixed arms are not given to the plain approach (it does not finish puma6 within
the limit). ``--hard`` adds a 6-joint arm whose rows are 30/45/60 deg (their sines are square
roots, which multiply the terms) with two cylinders on odd links.

Run: ``.venv/bin/python benches/bench_symbolic.py [--limit 120] [--hard]`` (a few minutes).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import platform
import subprocess
import time
from pathlib import Path

import numpy as np
import sympy as sp

import hydroarm as ha
from hydroarm import symbolic
from hydroarm.symbolic._model import exact_arm
from hydroarm.symbolic._recursion import body_terms

HERE = Path(__file__).resolve().parent


def dense_random_arm(n: int = 6, seed: int = 0, angles=(0, 90, -90), offsets=(0, 90, 180), cylinders: int = 1) -> str:
    """A dense random ``n``-joint revolute arm in a current, as model-file text: D-H angles
    (degrees) drawn from ``angles`` and ``offsets``, ``cylinders`` per odd link (one per even
    link)."""
    rng = np.random.default_rng(seed)

    def d(lo, hi):
        return round(float(rng.uniform(lo, hi)), 3)

    lines = ["[model]", f'name = "dense{n}"', 'convention = "mdh"', "gravity = 9.81", "",
             "[fluid]", "density = 1025.0", "current = [0.2, -0.1, 0.05]", ""]
    for i in range(n):
        m = [d(0.03, 0.05) for _ in range(3)]
        o = [d(-0.003, 0.003) for _ in range(3)]
        lines += [
            "[[link]]", f"a = {d(-0.3, 0.3)}", f"d = {d(-0.2, 0.2)}",
            f"alpha_deg = {float(rng.choice(angles))}", f"theta_deg = {float(rng.choice(offsets))}",
            f"mass = {d(0.5, 3.0)}", f"com = [{d(-0.03, 0.03)}, {d(-0.03, 0.03)}, {d(-0.03, 0.03)}]",
            f"inertia = [[{m[0]}, {o[0]}, {o[1]}], [{o[0]}, {m[1]}, {o[2]}], [{o[1]}, {o[2]}, {m[2]}]]",
            "cylinders = [" + ", ".join(
                f"{{ from = [0.0, 0.0, {0.05 * k}], to = [{d(0.05, 0.2)}, {d(-0.1, 0.1)}, {0.05 * k}], diameter = 0.06 }}"
                for k in range(cylinders if i % 2 else 1)
            ) + "]",
            "",
        ]
    lines += ["[tool]", "d = 0.1", "", "[payload]", "mass = 1.0"]
    return "\n".join(lines)


def hydroarm_time(arm) -> tuple[float, float, int]:
    """Seconds for ``derive`` and for ``derive`` + ``C``; total number of terms of D, H, G, T."""
    t0 = time.perf_counter()
    dyn = symbolic.derive(arm)
    t1 = time.perf_counter()
    dyn.C  # noqa: B018 (the Christoffel matrix, computed on first use)
    t2 = time.perf_counter()
    terms = sum(len(sp.Add.make_args(sp.expand(e))) for m in (dyn.D, dyn.H, dyn.G) for e in m)
    return t1 - t0, t2 - t0, terms


# --- the plain approach -----------------------------------------------------------------
def _plain_rnea(source: str, wet: bool):
    """The engine's recursion over plain SymPy expressions (no trigonometric algebra)."""
    arm = ha.loads(source)
    if not wet:
        arm = arm.with_fluid(None)
    ex = exact_arm(arm)
    bodies = body_terms(ex)
    n = len(ex.joints)
    q = sp.symbols(f"q1:{n + 1}")
    qd = sp.symbols(f"qd1:{n + 1}")
    qdd = sp.symbols(f"qdd1:{n + 1}")

    def crm(v, m):
        w, vl, mw, ml = v[:3, 0], v[3:, 0], m[:3, 0], m[3:, 0]
        return sp.Matrix.vstack(w.cross(mw), w.cross(ml) + vl.cross(mw))

    def crf(v, f):
        w, vl, nn, fl = v[:3, 0], v[3:, 0], f[:3, 0], f[3:, 0]
        return sp.Matrix.vstack(w.cross(nn) + vl.cross(fl), w.cross(fl))

    def to_child(r, p, m):
        w = m[:3, 0]
        return sp.Matrix.vstack(r.T * w, r.T * (m[3:, 0] + w.cross(p)))

    def to_parent(r, p, f):
        fl = r * f[3:, 0]
        return sp.Matrix.vstack(r * f[:3, 0] + p.cross(fl), fl)

    v = sp.zeros(6, 1)
    a = sp.zeros(6, 1)
    g = ex.gravity
    c = sp.Matrix.vstack(sp.zeros(3, 1), ex.current)
    xs, fs, ss = [], [], []
    for i, j in enumerate(ex.joints):
        ang = q[i] + j.offset
        cq, sq = sp.cos(ang), sp.sin(ang)
        k = sp.Matrix([[0, -j.axis[2], j.axis[1]], [j.axis[2], 0, -j.axis[0]], [-j.axis[1], j.axis[0], 0]])
        if j.kind == "revolute":
            rj, pj = sp.eye(3) + sq * k + (1 - cq) * k * k, sp.zeros(3, 1)
        else:
            rj, pj = sp.eye(3), (j.offset + q[i]) * j.axis
        r = j.pre.r * rj * j.post.r
        p = j.pre.p + j.pre.r * (pj + rj * j.post.p)
        sj = sp.Matrix.vstack(j.axis, sp.zeros(3, 1)) if j.kind == "revolute" else sp.Matrix.vstack(sp.zeros(3, 1), j.axis)
        s = to_child(j.post.r, j.post.p, sj)
        v = to_child(r, p, v) + s * qd[i]
        a = to_child(r, p, a) + s * qdd[i] + crm(v, s * qd[i])
        g = r.T * g
        c = to_child(r, p, c)
        b = bodies[i]
        f = b["inertia"] * a + crf(v, b["rigid_total"] * v)
        if wet:
            vr = v - c
            f += b["added"] * crm(v, c) + crf(vr, b["added"] * vr)
        f -= sp.Matrix.vstack(b["net_h"].cross(g), b["net_m"] * g)
        xs.append((r, p))
        fs.append(f)
        ss.append(s)
    tau = [None] * n
    for i in range(n - 1, -1, -1):
        tau[i] = (ss[i].T * fs[i])[0]
        if i > 0:
            fs[i - 1] = fs[i - 1] + to_parent(xs[i][0], xs[i][1], fs[i])
    zero = {x: 0 for x in (*qd, *qdd)}
    D = sp.Matrix(n, n, lambda i, j: sp.simplify(sp.expand(tau[i]).coeff(qdd[j])))
    G = sp.Matrix(n, 1, lambda i, _: sp.simplify(tau[i].subs(zero)))
    H = sp.Matrix(n, 1, lambda i, _: sp.simplify(tau[i].subs({x: 0 for x in qdd}) - G[i]))
    return D, H, G


def _plain_child(source, wet, queue):
    t0 = time.perf_counter()
    _plain_rnea(source, wet)
    queue.put(time.perf_counter() - t0)


def plain_time(source: str, wet: bool, limit: float) -> float | None:
    """Seconds of the plain approach, or ``None`` past ``limit`` (the child is ended)."""
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_plain_child, args=(source, wet, queue))
    proc.start()
    proc.join(limit)
    if proc.is_alive():
        proc.terminate()
        proc.join()
        return None
    return queue.get() if not queue.empty() else None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit", type=float, default=120.0, help="time limit of each plain-SymPy run, s")
    ap.add_argument("--hard", action="store_true", help="add a 6-joint arm with 30/45/60 deg rows and two cylinders on odd links (minutes)")
    args = ap.parse_args()
    lin = ha.load("lin2010")
    puma = (HERE / "puma6_wet.toml").read_text()
    dense = dense_random_arm()
    cases = [
        ("lin2010, dry (payload)", lin.source, False),
        ("lin2010, sea water", lin.source, True),
        ("puma6, dry", puma, False),
        ("puma6, sea water", puma, True),
        ("dense6, current", dense, True),
    ]
    if args.hard:
        hard = dense_random_arm(angles=(0, 90, -90, 30, 45, 60, 135), offsets=(0, 90, 180, 45, -30), cylinders=2)
        cases += [("mixed6, dry", hard, False), ("mixed6, current", hard, True)]
    print(platform.processor() or platform.machine(), "|", subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip(), "cores")
    print("| case | hydroarm derive (s) | + C (s) | terms in D, H, G | plain SymPy + simplify (s) | ratio |")
    print("|---|---|---|---|---|---|")
    for label, source, wet in cases:
        arm = ha.loads(source)
        if not wet:
            arm = arm.with_fluid(None)
        t_derive, t_full, terms = hydroarm_time(arm)
        skip_plain = label.startswith(("dense", "mixed"))
        plain = None if skip_plain else plain_time(source, wet, args.limit)
        if skip_plain:
            plain_s, ratio = "not run", "—"
        elif plain is None:
            plain_s, ratio = f"> {args.limit:.0f} (stopped)", f"> {args.limit / t_full:.0f}x"
        else:
            plain_s, ratio = f"{plain:.1f}", f"{plain / t_full:.0f}x"
        print(f"| {label} | {t_derive:.2f} | {t_full:.2f} | {terms} | {plain_s} | {ratio} |", flush=True)


if __name__ == "__main__":
    main()
