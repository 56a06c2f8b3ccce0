"""The seed paper's printed closed form (docs/seed-paper.md), term by term, against the derivation.

Run ``python -m hydroarm.symbolic.paper`` to print the Markdown table of
``docs/paper-reproduction.md`` (``--out FILE`` writes it atomically).

Every printed entry is brought to the same canonical form as the derivation (products of
sines and cosines summed into multiple angles, grouped by monomials of the joint rates), then
compared basis function by basis function. A printed coefficient *agrees* when it equals the
derived one to its printed precision (half a unit of its last digit, at least 0.5 %);
otherwise it *differs*, and the reason is found by checks, not asserted:

- **Christoffel**: the print's own ``H`` against the Coriolis terms its own ``D`` implies
  (``H_i = sum_jk (dD_ij/dq_k - dD_jk/dq_i / 2) qd_j qd_k``);
- **payload model**: the print's ``G`` against the one its tip force
  ``f4 = [0, -sin(t2) G, cos(t2) G]`` (frame 4, ``G = 49 N``) gives through ``J_v^T R_04 f4``,
  beside the weight along ``-z0`` that a real payload has;
- **a1 = 0.29 m**: the print's inertia terms against the derivation with the D-H length
  ``a1`` (``L1``) of joint 2 at 0.29 m instead of the table's 0.24 m, the one change found to
  reproduce them.

The derivation is of the dry arm (the paper's §3 closed form has no fluid): ``D`` and ``H``
without the payload (the print's ``D22 = 0.08328`` has none), ``G`` with it.
"""

from __future__ import annotations

import argparse
import sys
from decimal import Decimal

import sympy as sp
from sympy.simplify.fu import TR8

import hydroarm as ha

from . import derive
from ._model import exact_arm

t1, t2, t3 = sp.symbols("t1 t2 t3", real=True)
qd1, qd2, qd3 = sp.symbols("qd1 qd2 qd3", real=True)

#: the seed paper's closed form (docs/seed-paper.md), as printed (t_i = q_i), one string per printed additive term.
PRINTED = {
    "G1": ["7.105*sin(t2+t3)", "7.105*sin(t2-t3)", "-3.5525*cos(2*t2-t3)", "-6.2475*cos(2*t2+t3)", "2.695*sin(2*t2)", "9.8*cos(t3)"],
    "G2": ["19.6*sin(t3)*sin(t2)", "2.843943*sin(t2)"],
    "G3": ["0"],
    "D11": ["0.3526", "0.168*sin(t2)", "-0.0413*cos(2*t2)"],
    "D12": ["0.0319*cos(t2)"],
    "D13": ["-0.0004*cos(t2)"],
    "D22": ["0.08328"],
    "D23": ["0"],
    "D33": ["0.0004"],
    "H1": ["0.08258*sin(2*t2)*qd1*qd2", "0.1682*cos(t2)*qd1*qd2", "0.0004*qd2*qd3*sin(t2)", "-0.0319*qd2**2*sin(t2)"],
    "H2": ["-0.08258*sin(t2)*cos(t2)*qd1**2", "0.0841*cos(t2)*qd1**2", "-0.0004*qd1*qd3*sin(t2)"],
    "H3": ["0.0004*qd1*qd2"],
}
PAYLOAD_N = sp.Integer(49)


def _locals():
    return {"t1": t1, "t2": t2, "t3": t3, "qd1": qd1, "qd2": qd2, "qd3": qd3}


def _parse(term: str) -> sp.Expr:
    return sp.sympify(term, locals=_locals(), rational=True)


def printed(name: str) -> sp.Expr:
    """A printed entry as a SymPy expression (exact decimals)."""
    return sp.Add(*[_parse(t) for t in PRINTED[name]])


def _show(term: str) -> str:
    return term.replace("**", "^").replace("*", " ")


def canonical(expr) -> dict:
    """``{(rate monomial, basis function): coefficient}`` with products of sines and
    cosines summed to multiple angles and ``cos(-x) = cos(x)``, ``sin(-x) = -sin(x)``."""
    expr = sp.expand(TR8(sp.expand(expr)))
    out: dict = {}
    for term in sp.Add.make_args(expr):
        coeff, rest = term.as_coeff_Mul()
        rates, trig = sp.Integer(1), sp.Integer(1)
        for f in sp.Mul.make_args(rest):
            if f.has(qd1, qd2, qd3):
                rates *= f
            elif f != 1:
                trig *= f
        if isinstance(trig, (sp.sin, sp.cos)) and trig.args[0].could_extract_minus_sign():
            if isinstance(trig, sp.sin):
                coeff = -coeff
            trig = trig.func(-trig.args[0])
        key = (rates, trig)
        out[key] = out.get(key, 0) + coeff
    return {k: v for k, v in out.items() if v != 0}


def _tolerance(value) -> float:
    """Half a unit of the last printed digit, at least 0.5 % of the value."""
    d = Decimal(str(float(value))).normalize()
    half_unit = 0.5 * 10.0 ** d.as_tuple().exponent
    return max(half_unit, 0.005 * abs(float(value)))


def _agrees(printed_c, derived_c) -> bool:
    return abs(float(printed_c) - float(derived_c)) <= _tolerance(printed_c) + 1e-12


def _subs_t(expr, dyn):
    return expr.xreplace({q: t for q, t in zip(dyn.q, (t1, t2, t3))}).xreplace(dict(zip(dyn.qd, (qd1, qd2, qd3))))


def _models():
    base = ha.load("lin2010").with_fluid(None)
    no_payload = base.without_payload()
    dyn = derive(no_payload)
    dyn_payload = derive(base)
    alt = derive(no_payload, keep=["link[2].a"])
    a1 = alt.params["link[2].a"]
    alt_d = alt.D.xreplace({a1: sp.Rational("0.29")})
    alt_h = alt.H.xreplace({a1: sp.Rational("0.29")})
    return base, dyn, dyn_payload, alt, alt_d, alt_h


def f4_gravity(arm, dyn_no_payload, a1=None) -> sp.Matrix:
    """``G`` of the paper's payload model: the links' weight plus ``J_v^T R_04 f4`` with
    ``f4 = [0, -sin(t2) G, cos(t2) G]`` in the tool frame (the force the hand exerts on the
    load), ``G = 49 N``."""
    ex = exact_arm(arm, keep=["link[2].a"] if a1 is not None else None)
    q = dyn_no_payload.q
    r, p = sp.eye(3), sp.zeros(3, 1)
    for i, j in enumerate(ex.joints):
        c, s = sp.cos(q[i] + j.offset), sp.sin(q[i] + j.offset)
        rz = sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        p = p + r * (j.pre.p + j.pre.r * rz * j.post.p)
        r = r * j.pre.r * rz * j.post.r
    p = p + r * ex.tool.p
    r = r * ex.tool.r
    f4 = sp.Matrix([0, -sp.sin(q[1]) * PAYLOAD_N, sp.cos(q[1]) * PAYLOAD_N])
    jv = p.jacobian(q)
    g = dyn_no_payload.G + jv.T * (r * f4)
    if a1 is not None:
        g = g.xreplace({s: a1 for s in ex.kept.values()})
    return g.applyfunc(lambda e: sp.expand(TR8(sp.expand(e))))


def christoffel_h(d: sp.Matrix) -> sp.Matrix:
    """``H = C(D) qd`` from a mass matrix in ``t1..t3``."""
    ts, qds = (t1, t2, t3), (qd1, qd2, qd3)
    h = []
    for i in range(3):
        acc = 0
        for j in range(3):
            for k in range(3):
                acc += (d[i, j].diff(ts[k]) - d[j, k].diff(ts[i]) / 2) * qds[j] * qds[k]
        h.append(sp.expand(acc))
    return sp.Matrix(h)


def _fmt(c) -> str:
    x = float(c)
    return "0" if x == 0 else f"{x:.5g}"


def _basis_str(key) -> str:
    rates, trig = key
    parts = [str(p) for p in (trig, rates) if p != 1]
    return " ".join(parts).replace("**", "^").replace("*", " ")


def _term(c, key) -> str:
    basis = _basis_str(key)
    return f"{_fmt(c)} {basis}" if basis else _fmt(c)


def table() -> str:
    """The Markdown table of every printed term (see the module docs)."""
    base, dyn, dyn_payload, alt, alt_d, alt_h = _models()
    printed_d = sp.Matrix(3, 3, lambda i, j: printed(f"D{min(i, j) + 1}{max(i, j) + 1}"))
    chris = christoffel_h(printed_d)
    derived = {}
    alt_terms = {}
    for i in range(3):
        for j in range(i, 3):
            derived[f"D{i + 1}{j + 1}"] = _subs_t(dyn.D[i, j], dyn)
            alt_terms[f"D{i + 1}{j + 1}"] = _subs_t(alt_d[i, j], dyn)
        derived[f"H{i + 1}"] = _subs_t(dyn.H[i], dyn)
        alt_terms[f"H{i + 1}"] = _subs_t(alt_h[i], dyn)
        derived[f"G{i + 1}"] = _subs_t(dyn_payload.G[i], dyn)
    g_f4 = f4_gravity(base, dyn)
    f4_terms = {f"G{i + 1}": _subs_t(g_f4[i], dyn) for i in range(3)}

    g_f4_alt = f4_gravity(base, alt, a1=sp.Rational("0.29"))
    f4_alt_terms = {f"G{i + 1}": _subs_t(g_f4_alt[i], dyn) for i in range(3)}

    rows = ["| entry | printed term | derived (same basis) | verdict | reason |", "|---|---|---|---|---|"]
    for name, terms in PRINTED.items():
        dc = canonical(derived[name])
        ac = canonical(alt_terms.get(name, 0))
        fc = canonical(f4_terms.get(name, 0))
        fac = canonical(f4_alt_terms.get(name, 0))
        hc = canonical(chris[int(name[1]) - 1]) if name.startswith("H") else {}
        covered = set()
        for term in terms:
            pc = canonical(_parse(term))
            covered |= set(pc)
            if not pc:
                ok = not any(k for k in dc if abs(float(dc[k])) >= 5e-5)
                rows.append(f"| {name} | 0 | {'0' if ok else 'see below'} | *{'agrees' if ok else 'differs'}* | |")
                continue
            shown_d = " + ".join(_term(dc.get(k, 0), k) for k in pc).replace("+ -", "- ")
            ok = all(_agrees(pc[k], dc.get(k, 0)) for k in pc)
            reason = ""
            if not ok:
                reasons = []
                if name.startswith("H"):
                    if all(k in hc for k in pc):
                        if not all(_agrees(pc[k], hc[k]) for k in pc):
                            got = " + ".join(_term(hc[k], k) for k in pc)
                            reasons.append(f"Christoffel check fails: the print's own D gives {got} (misprint)")
                    else:
                        reasons.append("Christoffel check fails: the print's own D gives no such term (misprint)")
                if name.startswith("G"):
                    if all(_agrees(pc[k], fc.get(k, 0)) for k in pc):
                        reasons.append("the print's payload model: its tip force f4 gives this (to the printed precision); a weight along -z0 does not")
                    elif all(_agrees(pc[k], fac.get(k, 0)) for k in pc):
                        got = " + ".join(_term(fc.get(k, 0), k) for k in pc)
                        reasons.append(f"the print's tip force f4 with a1 = 0.29 m (with the table's 0.24 m it gives {got})")
                    else:
                        reasons.append("neither a weight along -z0 nor the print's tip force f4 gives it")
                elif all(_agrees(pc[k], ac.get(k, 0)) for k in pc):
                    got = " + ".join(_term(ac.get(k, 0), k) for k in pc)
                    reasons.append(f"reproduced ({got}) with a1 = 0.29 m in place of the table's L1 = 0.24 m")
                reason = "; ".join(reasons) or "no check explains it"
            rows.append(f"| {name} | {_show(term)} | {shown_d} | *{'agrees' if ok else 'differs'}* | {reason} |")
        for k, d in dc.items():
            if k not in covered and abs(float(d)) >= 5e-5:
                why = "missing from the print"
                if name.startswith("H") and k in hc and _agrees(d, hc[k]):
                    why += "; the print's own D implies it (Christoffel), so the print dropped it (misprint)"
                if name.startswith("G") and abs(float(fc.get(k, 0))) < 5e-5:
                    why += "; it is the payload's weight along -z0, which the print's tip force f4 replaces"
                rows.append(f"| {name} | (none) | {_term(d, k)} | *differs* | {why} |")
    return "\n".join(rows) + "\n"


def summary() -> str:
    """The derived D11, H and G (dry; D and H without the payload), rounded for display."""
    from .export import display

    base, dyn, dyn_payload, *_ = _models()
    lines = [
        f"D11(q2) = {display(dyn.D[0, 0], 5)}",
        f"H1 = {display(dyn.H[0], 4)}",
        f"H2 = {display(dyn.H[1], 4)}",
        f"H3 = {display(dyn.H[2], 4)}",
        f"G (5 kg payload as a weight along -z0) = {list(display(dyn_payload.G, 5))}",
        f"G with the print's tip force f4 = {list(display(f4_gravity(base, dyn), 5))}",
    ]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hydroarm.symbolic.paper", description="The seed's printed closed form against the derivation.")
    ap.add_argument("--out", help="write the table to this file (atomically)")
    args = ap.parse_args(argv)
    text = table() + "\n" + "```\n" + summary() + "```\n"
    if args.out:
        from hydroarm._files import atomic_write

        with atomic_write(args.out) as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
