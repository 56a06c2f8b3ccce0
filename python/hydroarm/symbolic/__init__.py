"""Closed-form dynamics of an arm: ``tau = D'(q) qdd + H(q, qd) + G(q) + T(q, qd)``.

::

    import hydroarm as ha
    dyn = ha.symbolic.derive(ha.load("lin2010"))      # in sea water, with the payload
    dyn.D[0, 0]                                       # D'11(q): rigid + payload + added mass
    dyn.C                                             # Coriolis matrix, Christoffel symbols of D
    ha.symbolic.to_latex(dyn); ha.symbolic.to_c(dyn)  # exporters

:func:`derive` runs the engine's own Newton–Euler recursion (``algo/rnea.rs``: weight and
buoyancy as body forces, added mass inside the inertia, Kirchhoff's velocity terms in the
velocity relative to the fluid) over exact trigonometric polynomials, so the results are
exact (rationals and ``pi`` from the model file) and come out summed over multiple angles
(``sin(2 q2)``, ``cos(2 q2 - q3)``) without a call to ``simplify``. Units are SI: torques in
N m (revolute) or N (prismatic), ``q`` in rad or m. ``docs/symbolic.md`` has the details.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import sympy as sp
from sympy.external.gmpy import MPQ

from ._drag import StripMoment, strip_moment, strip_moments
from ._model import exact_arm
from ._recursion import Algebra, body_terms, constants_of, convert_bodies, rnea
from ._trig import cross, dot, vec_add, vec_sub
from .export import to_c, to_latex, to_octave, to_python

__all__ = [
    "Dynamics",
    "StripMoment",
    "derive",
    "strip_moment",
    "strip_moments",
    "to_c",
    "to_latex",
    "to_octave",
    "to_python",
]


@dataclass
class Dynamics:
    """The closed form of one arm in one fluid (or dry).

    ``q``, ``qd``, ``qdd``: joint positions (rad or m), rates, accelerations (SymPy symbols
    ``q1 ...``, ``qd1 ...``, ``qdd1 ...``). ``D`` (n x n): the mass matrix, added mass
    included when wet. ``H`` (n x 1): Coriolis and centrifugal torques, rigid and added mass
    (with a current, in the velocity relative to the fluid, so nonzero at ``qd = 0``).
    ``G`` (n x 1): weight minus buoyancy, payload included. ``T`` (n x 1): strip-theory drag,
    in closed form through :class:`StripMoment`; ``T_compact`` is the same over the per-
    cylinder symbols of ``drag_defs`` (``A``: normal relative velocity at the cylinder's
    first end, ``B``: its rate along the cylinder, body coordinates, m/s). ``C``: the Coriolis
    matrix from the Christoffel symbols of ``D``; ``H = C qd + H_current``, where
    ``H_current`` is zero without a current. ``params``: the kept symbols by model-file path.
    """

    name: str
    q: list
    qd: list
    qdd: list
    D: sp.Matrix
    H: sp.Matrix
    G: sp.Matrix
    T_compact: sp.Matrix
    drag_defs: dict
    params: dict
    wet: bool
    joint_types: list
    notes: list = field(default_factory=list)
    _trig: tuple = field(default=None, repr=False, compare=False)

    @property
    def n(self) -> int:
        return len(self.q)

    @cached_property
    def _christoffel(self):
        """``(C, H - C qd)`` over the exact algebra, computed on first use."""
        alg, d_t, h_t = self._trig
        n = self.n
        # C_ij = sum_k 1/2 (dD_ij/dq_k + dD_ik/dq_j - dD_jk/dq_i) qd_k
        dd = [[[alg.diff_q(d_t[i][j], k) for k in range(n)] for j in range(n)] for i in range(n)]
        half = alg.const(MPQ(1, 2))
        c_t = [[alg.const(0)] * n for _ in range(n)]
        for i in range(n):
            for j in range(n):
                acc = alg.const(0)
                for k in range(n):
                    acc = acc + (dd[i][j][k] + dd[i][k][j] - dd[j][k][i]) * half * alg.gen(alg.qd_gen[k])
                c_t[i][j] = acc
        hc_t = []
        for i in range(n):
            cq = alg.const(0)
            for j in range(n):
                cq = cq + c_t[i][j] * alg.gen(alg.qd_gen[j])
            hc_t.append(h_t[i] - cq)
        group = tuple(alg.qd_gen)
        C = sp.Matrix(n, n, lambda i, j: alg.to_expr(c_t[i][j], group))
        Hc = sp.Matrix(n, 1, lambda i, _: alg.to_expr(hc_t[i], group))
        return C, Hc

    @property
    def C(self) -> sp.Matrix:
        """The Coriolis matrix from the Christoffel symbols of ``D`` (``Ddot - 2C`` is
        skew-symmetric); computed on first use."""
        return self._christoffel[0]

    @property
    def H_current(self) -> sp.Matrix:
        """``H - C qd``: what the current adds (zero without one)."""
        return self._christoffel[1]

    @property
    def T(self) -> sp.Matrix:
        """Drag torques with the per-cylinder symbols substituted."""
        return self.T_compact.xreplace(self.drag_defs)

    @property
    def tau(self) -> sp.Matrix:
        """``D qdd + H + G + T``."""
        return self.D * sp.Matrix(self.qdd) + self.H + self.G + self.T

    def T_closed(self) -> sp.Matrix:
        """``T`` with every :class:`StripMoment` written as its closed form (sqrt, asinh)."""
        return self.T.replace(lambda e: isinstance(e, StripMoment), lambda e: e.closed_form())

    def T_integrals(self) -> sp.Matrix:
        """``T`` with every :class:`StripMoment` as an unevaluated ``sympy.Integral``."""
        return self.T.replace(lambda e: isinstance(e, StripMoment), lambda e: e.as_integral())


def derive(arm, keep=None, *, progress=None) -> Dynamics:
    """The closed-form dynamics of ``arm`` (a :class:`hydroarm.Arm`).

    The model is read exactly from ``arm.source`` (decimals become rationals, ``alpha_deg``
    exact multiples of ``pi``); the fluid is ``arm.fluid`` (``None``: dry) and the payload
    ``arm.payload()``, so ``arm.with_fluid(...)`` and ``arm.without_payload()`` are honoured.

    ``keep``: model-file fields to keep as symbols, e.g. ``["link[2].mass", "link[1].a",
    "link[2].cylinders[1].cd", "fluid.density"]``, a dict ``{path: symbol_name}``, or
    ``"cd"``/``"ca"``/``"cf"`` for the coefficient of every cylinder at once. Each path keeps
    exactly that number (``link[2].a``, ``a1`` of a modified D-H table, places joint 2 and
    does not move link 1's cylinders or centre of mass). Angles and cylinder ends cannot be kept (they enter through sines and square
    roots). Raises ``ValueError`` for a path that is not a number of this model.

    ``progress``: ``None`` (quiet, the default) or a callable ``progress(stage, done, total)``,
    called as the derivation goes, once the model has been read and checked. ``stage`` is, in
    this order: ``"kinematics"`` (the outward pass: each body's velocity, acceleration and
    force; ``total`` bodies), ``"joint terms"`` (the inward pass: each joint's torque;
    ``total`` joints), ``"simplification"`` (each joint's torque split into its rows of
    ``D``, ``H`` and ``G`` and written as SymPy sums over multiple angles, grouped by the
    rates; ``total`` joints), and, for a wet arm only, ``"drag"`` (``T``; ``total`` bodies).
    Each stage is reported with ``done = 0`` when it starts, then ``done = 1 .. total``. The
    call costs nothing measurable; an exception it raises (``KeyboardInterrupt``) stops the
    derivation there. The exporters take the same callable, with the stage ``"export"``.
    """
    if getattr(arm, "floating", False):
        raise ValueError(
            f"derive: {arm.name!r} floats on a vehicle: the closed form is derived for a fixed base "
            f"(a floating base is not derived symbolically yet)"
        )
    ex = exact_arm(arm, keep)
    n = len(ex.joints)
    q = list(sp.symbols(f"q1:{n + 1}", real=True))
    qd = list(sp.symbols(f"qd1:{n + 1}", real=True))
    qdd = list(sp.symbols(f"qdd1:{n + 1}", real=True))
    bodies = body_terms(ex)
    cyl_consts = []
    for body in ex.bodies:
        for c in body.cylinders:
            cyl_consts += list(c.start) + list(c.d) + [1 / c.length2]
    alg = Algebra(ex, q, qd, qdd, constants_of(ex, bodies) + cyl_consts)
    convert_bodies(alg, bodies)
    report = progress if progress is not None else _quiet
    rec = rnea(ex, alg, bodies, report)

    # split tau = D qdd + H + gamma G by the powers of qdd_j and gamma, joint by joint
    group = tuple(alg.qd_gen)
    d_t = [[None] * n for _ in range(n)]
    h_t, g_t = [], []
    d_rows, h_rows, g_rows = [], [], []
    report("simplification", 0, n)
    for i in range(n):
        by_gamma = rec.tau[i].split_gen(alg.gamma_gen)
        g_t.append(by_gamma.get(1, alg.const(0)))
        rest = by_gamma.get(0, alg.const(0))
        for j in range(n):
            parts = rest.split_gen(alg.qdd_gen[j])
            d_t[i][j] = parts.get(1, alg.const(0))
            rest = parts.get(0, alg.const(0))
        h_t.append(rest)
        d_rows.append([alg.to_expr(d_t[i][j]) for j in range(n)])
        h_rows.append([alg.to_expr(h_t[i], group)])
        g_rows.append([alg.to_expr(g_t[i])])
        report("simplification", i + 1, n)

    D = sp.Matrix(n, n, lambda i, j: d_rows[i][j])
    H = sp.Matrix(n, 1, lambda i, _: h_rows[i][0])
    G = sp.Matrix(n, 1, lambda i, _: g_rows[i][0])
    T, defs = _drag(ex, alg, rec, group, report)
    return Dynamics(
        name=ex.name,
        q=q,
        qd=qd,
        qdd=qdd,
        D=D,
        H=H,
        G=G,
        T_compact=T,
        drag_defs=defs,
        params=dict(ex.kept),
        wet=ex.density is not None,
        joint_types=[j.kind for j in ex.joints],
        notes=list(ex.notes),
        _trig=(alg, d_t, h_t),
    )


def _quiet(stage: str, done: int, total: int) -> None:
    """The default ``progress``: says nothing."""


def _drag(ex, alg: Algebra, rec, group, report=_quiet):
    """``T`` over per-cylinder symbols (``hydro/drag.rs``, with ``u = s / L``):

    ``u0 = v_r + w x x0``, ``A = u0 - (u0.d) d / L^2``, ``B = w x d``; with ``P_j = v_j + w_j
    x x0`` and ``Q_j = w_j x d`` the columns of body i's Jacobian at the cylinder,
    ``T_j = k L [J0 A.P_j + J1 (B.P_j + A.Q_j) + J2 B.Q_j] + (rho Cf pi D / 2) |u0.d| (u0.d)
    (d.P_j) / L^2``, ``k = rho Cd D / 2``, for the joints ``j`` that move body i (its support)."""
    n = len(ex.joints)
    T = [sp.Integer(0)] * n
    defs: dict = {}
    if ex.density is None:
        return sp.Matrix(T), defs
    rho = ex.density
    report("drag", 0, len(ex.bodies))
    for i, body in enumerate(ex.bodies):
        v = rec.v[i]
        cur = rec.current[i][3:]
        support = ex.support(i)
        cols = {j: [x.split_gen(alg.qd_gen[j]).get(1, alg.const(0)) for x in v] for j in support}
        w, vl = v[:3], v[3:]
        for k, cyl in enumerate(body.cylinders, start=1):
            x0, d = alg.vec(cyl.start), alg.vec(cyl.d)
            inv_l2 = alg.to_trig(1 / cyl.length2)
            u0 = vec_add(vec_sub(vl, cur), cross(w, x0))
            wax = dot(u0, d)
            a_vec = vec_sub(u0, [x * wax * inv_l2 for x in d])
            b_vec = cross(w, d)
            tag = f"{i + 1}{k}"
            a_sym = sp.symbols(f"A{tag}_x A{tag}_y A{tag}_z", real=True)
            b_sym = sp.symbols(f"B{tag}_x B{tag}_y B{tag}_z", real=True)
            for s_, t_ in zip(a_sym + b_sym, a_vec + b_vec):
                defs[s_] = alg.to_expr(t_, group)
            aa = sum(x * x for x in a_sym)
            ab = sum(x * y for x, y in zip(a_sym, b_sym))
            bb = sum(x * x for x in b_sym)
            axb = (
                (a_sym[1] * b_sym[2] - a_sym[2] * b_sym[1]) ** 2
                + (a_sym[2] * b_sym[0] - a_sym[0] * b_sym[2]) ** 2
                + (a_sym[0] * b_sym[1] - a_sym[1] * b_sym[0]) ** 2
            )
            j0, j1, j2 = (StripMoment(kk, aa, ab, bb, axb) for kk in range(3))
            kl = rho * cyl.cd * cyl.diameter * cyl.length / 2
            has_cf = cyl.cf != 0
            if has_cf:
                wsym = sp.Symbol(f"W{tag}", real=True)
                defs[wsym] = alg.to_expr(wax, group)
                kax = rho * cyl.cf * sp.pi * cyl.diameter / (2 * cyl.length2)
            for j in support:
                wj, vj = cols[j][:3], cols[j][3:]
                p_j = vec_add(vj, cross(wj, x0))
                q_j = cross(wj, d)
                pe = [alg.to_expr(x) for x in p_j]
                qe = [alg.to_expr(x) for x in q_j]
                ap = sum(x * y for x, y in zip(a_sym, pe))
                bp = sum(x * y for x, y in zip(b_sym, pe))
                aq = sum(x * y for x, y in zip(a_sym, qe))
                bq = sum(x * y for x, y in zip(b_sym, qe))
                T[j] += kl * (j0 * ap + j1 * (bp + aq) + j2 * bq)
                if has_cf:
                    T[j] += kax * sp.Abs(wsym) * wsym * alg.to_expr(dot(d, p_j))
        report("drag", i + 1, len(ex.bodies))
    return sp.Matrix(T), defs
