"""The engine's Newton–Euler recursion (``crates/hydroarm/src/algo/rnea.rs``), run over exact
trigonometric polynomials (:mod:`._trig`), over the tree: velocities from each body's parent
outwards, forces back into each body's parent.

Generators of the polynomial part, in this order: the kept parameters, irrational constants
(``pi``, square roots of cylinder lengths), prismatic joint positions, joint rates, joint
accelerations, and ``gamma``, a tag on gravity (``tau = D qdd + H + gamma G``) that splits the
torque into its parts in one pass. Angles: each revolute joint's ``phi_i = q_i + offset_i``,
then the fixed angles whose sine or cosine is not rational.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ._model import ExactArm, cylinder_added_mass, rigid_inertia
from sympy.external.gmpy import MPQ

from ._trig import COS, SIN, Context, Trig, cross, dot, matTvec, matvec, vec_add, vec_sub


class Algebra:
    """The generators of one derivation and the conversions SymPy <-> :class:`Trig`."""

    def __init__(self, arm: ExactArm, q, qd, qdd, constants_from):
        self.q, self.qd, self.qdd = q, qd, qdd
        n = len(arm.joints)
        self.revolute = [j.revolute for j in arm.joints]
        # angles
        self.angle_values: list = []  # SymPy value of each angle
        self.angle_of_joint: dict[int, int] = {}
        for i, j in enumerate(arm.joints):
            if self.revolute[i]:
                self.angle_of_joint[i] = len(self.angle_values)
                self.angle_values.append(q[i] + j.offset)
        self.fixed_angles: dict = {}
        # generators: kept symbols, then constants, then motion
        self.kept = list(dict.fromkeys(arm.kept.values()))
        consts: dict = {}
        for expr in constants_from:
            self._scan(expr, consts)
        self.constants = list(consts)
        self.gen_values: list = list(self.kept) + self.constants
        self.gen_index = {v: k for k, v in enumerate(self.gen_values)}
        self.prismatic_gen: dict[int, int] = {}
        for i in range(n):
            if not self.revolute[i]:
                self.prismatic_gen[i] = len(self.gen_values)
                self.gen_values.append(q[i])
        self.qd_gen = list(range(len(self.gen_values), len(self.gen_values) + n))
        self.gen_values += list(qd)
        self.qdd_gen = list(range(len(self.gen_values), len(self.gen_values) + n))
        self.gen_values += list(qdd)
        self.gamma_gen = len(self.gen_values)
        self.gen_values.append(sp.Symbol("gamma"))
        squares = {
            self.gen_index[c]: MPQ(int(c.base.p), int(c.base.q))
            for c in self.constants
            if c.is_Pow and c.base.is_Rational and c.exp == sp.Rational(1, 2)
        }
        self._trig_cache: dict = {}
        self.ctx = Context(len(self.angle_values), len(self.gen_values), squares)

    # -- scanning SymPy constants for atoms ---------------------------------------------
    def _scan(self, expr, consts) -> None:
        expr = sp.sympify(expr)
        if expr.is_Rational or expr in self.kept:
            return
        if expr.is_Add or expr.is_Mul:
            for a in expr.args:
                self._scan(a, consts)
            return
        if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
            self._scan(expr.base, consts)
            return
        if isinstance(expr, (sp.cos, sp.sin)) and not expr.free_symbols:
            arg = expr.args[0]
            if arg not in self.fixed_angles:
                self.fixed_angles[arg] = len(self.angle_values)
                self.angle_values.append(arg)
            return
        if expr.free_symbols:
            raise ValueError(f"keep: {sorted(map(str, expr.free_symbols))} enter the model non-polynomially ({expr})")
        consts[expr] = None

    # -- SymPy constant -> Trig ----------------------------------------------------------
    def const(self, c) -> Trig:
        return Trig.const(c, self.ctx)

    def gen(self, j: int) -> Trig:
        return Trig.gen(j, self.ctx)

    def angle_trig(self, kind: int, a: int) -> Trig:
        return Trig.trig(kind, a, self.ctx)

    def to_trig(self, expr) -> Trig:
        expr = sp.sympify(expr)
        if expr.is_Rational:
            return self.const(MPQ(int(expr.p), int(expr.q)))
        if expr in self.gen_index:
            return self.gen(self.gen_index[expr])
        if expr.is_Add:
            out = self.const(0)
            for a in expr.args:
                out = out + self.to_trig(a)
            return out
        if expr.is_Mul:
            out = self.const(1)
            for a in expr.args:
                out = out * self.to_trig(a)
            return out
        if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
            base = self.to_trig(expr.base)
            out = self.const(1)
            for _ in range(int(expr.exp)):
                out = out * base
            return out
        if isinstance(expr, (sp.cos, sp.sin)) and expr.args[0] in self.fixed_angles:
            return self.angle_trig(COS if isinstance(expr, sp.cos) else SIN, self.fixed_angles[expr.args[0]])
        raise ValueError(f"internal: no generator for {expr}")

    def vec(self, m) -> list:
        return [self.to_trig(x) for x in m]

    def mat(self, m) -> list:
        return [[self.to_trig(m[r, c]) for c in range(m.cols)] for r in range(m.rows)]

    # -- Trig -> SymPy -------------------------------------------------------------------
    def _trig_expr(self, kind: int, k: tuple):
        key = (kind, k)
        out = self._trig_cache.get(key)
        if out is None:
            if not any(k):
                out = sp.Integer(1)
            else:
                arg = sp.Add(*[ki * self.angle_values[a] for a, ki in enumerate(k) if ki])
                out = sp.cos(arg) if kind == COS else sp.sin(arg)
            self._trig_cache[key] = out
        return out

    def to_expr(self, t: Trig, group: tuple = ()) -> sp.Expr:
        """``t`` as a SymPy expression, summed over multiple angles, with the monomials of the
        generators in ``group`` (e.g. the joint rates) factored out first."""
        grouped: dict = {}
        gset = set(group)
        for kind, k, e, c in t.terms():
            outer = tuple(e[j] for j in group)
            inner_e = tuple(0 if j in gset else x for j, x in enumerate(e))
            grouped.setdefault(outer, {}).setdefault((kind, k), []).append((inner_e, c))
        terms = []
        for outer, trig_terms in grouped.items():
            inner = []
            for (kind, k), coeffs in trig_terms.items():
                coef = sp.Add(*[sp.Mul(sp.Rational(int(c.numerator), int(c.denominator)), *self._powers(e)) for e, c in coeffs])
                trig = self._trig_expr(kind, k)
                inner.append(coef if trig == 1 else sp.Mul(coef, trig))
            powers = [self.gen_values[j] ** p for j, p in zip(group, outer) if p]
            terms.append(sp.Mul(*powers, sp.Add(*inner)))
        return sp.Add(*terms)

    def _powers(self, e):
        return [self.gen_values[j] ** p if p > 1 else self.gen_values[j] for j, p in enumerate(e) if p]

    def diff_q(self, t: Trig, i: int) -> Trig:
        """``d t / d q_i``."""
        if self.revolute[i]:
            return t.diff_angle(self.angle_of_joint[i])
        return t.diff_gen(self.prismatic_gen[i])


# --- spatial algebra over Trig (the engine's spatial/mod.rs, line for line) ------------------------------
def cross_motion(v, m):
    w, vl, mw, ml = v[:3], v[3:], m[:3], m[3:]
    return cross(w, mw) + vec_add(cross(w, ml), cross(vl, mw))


def cross_force(v, f):
    w, vl, n, fl = v[:3], v[3:], f[:3], f[3:]
    return vec_add(cross(w, n), cross(vl, fl)) + cross(w, fl)


def motion_to_child(r, p, m):
    w = m[:3]
    return matTvec(r, w) + matTvec(r, vec_add(m[3:], cross(w, p)))


def force_to_parent(r, p, f):
    fl = matvec(r, f[3:])
    return vec_add(matvec(r, f[:3]), cross(p, fl)) + fl


def mat6vec(m, v):
    out = []
    for r in range(6):
        acc = None
        for c in range(6):
            if m[r][c] and v[c]:
                term = m[r][c] * v[c]
                acc = term if acc is None else acc + term
        out.append(acc if acc is not None else v[0].zero())
    return out


@dataclass
class Recursion:
    """Results of one pass: ``tau`` (Trig per joint) and what the drag terms need."""

    alg: Algebra
    tau: list
    v: list  # spatial velocity of each body, body coordinates
    current: list  # the current [0; u_c] of each body, body coordinates


def constants_of(arm: ExactArm, bodies) -> list:
    """Every constant SymPy number the recursion will convert (to find the generators)."""
    out = []
    for j in arm.joints:
        out += list(j.pre.r) + list(j.pre.p) + list(j.axis) + [j.offset] + list(j.post.r) + list(j.post.p)
    for b in bodies:
        out += list(b["inertia"]) + list(b["rigid_total"]) + list(b["added"]) + [b["net_m"]] + list(b["net_h"])
    out += list(arm.gravity) + list(arm.current)
    return out


def body_terms(arm: ExactArm) -> list:
    """Per body, SymPy: ``rigid_total`` (its link, the fixed links merged into it, the payload
    where its frame is on this body), ``added``, ``inertia`` (their sum), net mass and first
    moment (weight minus displaced fluid), as ``BodyDynamics``."""
    rho = arm.density if arm.density is not None else sp.Integer(0)
    held, at = arm.frames[arm.payload_frame] if arm.payload is not None else (-1, None)
    out = []
    for i, body in enumerate(arm.bodies):
        parts = body.parts + ([(at, arm.payload)] if i == held else [])
        # each part (mass m, centre c, inertia Ic, volume V, first moment V b) placed by x = (R, p):
        # I += I(m, R c + p, R Ic R^T) ;  net = (m - rho V, m (R c + p) - rho (R V b + V p))
        rigid = sp.zeros(6, 6)
        net_m, net_h = sp.Integer(0), sp.zeros(3, 1)
        for x, part in parts:
            c_body = x.apply(part.com)
            rigid += rigid_inertia(part.mass, c_body, x.r * part.inertia * x.r.T)
            net_m += part.mass - rho * part.volume
            net_h += part.mass * c_body - rho * (x.r * part.first_moment_volume + part.volume * x.p)
        added = sp.zeros(6, 6)
        if arm.density is not None:
            for c in body.cylinders:
                added += cylinder_added_mass(c, rho)
        rigid = rigid.applyfunc(sp.expand)
        added = added.applyfunc(sp.expand)
        out.append(
            {
                "rigid_total": rigid,
                "added": added,
                "inertia": (rigid + added).applyfunc(sp.expand),
                "net_m": sp.expand(net_m),
                "net_h": net_h.applyfunc(sp.expand),
            }
        )
    return out


def joint_rotation(alg: Algebra, joint, i: int):
    """The joint's own motion as ``(R, p)`` over Trig: a turn by ``phi_i`` about the axis, or a
    slide by ``offset + q_i`` along it."""
    axis = alg.vec(joint.axis)
    zero, one = alg.const(0), alg.const(1)
    if alg.revolute[i]:
        a = alg.angle_of_joint[i]
        c, s = alg.angle_trig(COS, a), alg.angle_trig(SIN, a)
        # Rodrigues: R = 1 + s K + (1 - c) K^2
        k = [[zero, -axis[2], axis[1]], [axis[2], zero, -axis[0]], [-axis[1], axis[0], zero]]
        k2 = [[sum((k[r][m] * k[m][col] for m in range(3)), zero) for col in range(3)] for r in range(3)]
        r = [[(one if rr == cc else zero) + s * k[rr][cc] + (one - c) * k2[rr][cc] for cc in range(3)] for rr in range(3)]
        return r, [zero, zero, zero]
    x = alg.to_trig(joint.offset) + alg.gen(alg.prismatic_gen[i])
    eye = [[one if rr == cc else zero for cc in range(3)] for rr in range(3)]
    return eye, [x * a for a in axis]


def compose(a, b):
    """``(Ra, pa) . (Rb, pb) = (Ra Rb, pa + Ra pb)``."""
    ra, pa = a
    rb, pb = b
    r = [[ra[i][0] * rb[0][j] + ra[i][1] * rb[1][j] + ra[i][2] * rb[2][j] for j in range(3)] for i in range(3)]
    return r, vec_add(pa, matvec(ra, pb))


def _quiet(stage: str, done: int, total: int) -> None:
    """No progress report."""


def rnea(arm: ExactArm, alg: Algebra, bodies, progress=_quiet) -> Recursion:
    """``tau = D qdd + H + gamma G`` (no drag) for every joint, over Trig. ``progress(stage,
    done, total)`` hears ``"kinematics"`` after each body of the outward pass and ``"joint
    terms"`` after each joint of the inward pass (``done = 0`` as each pass starts)."""
    n = len(arm.joints)
    zero = alg.const(0)
    # the base: at rest (v, a = 0), gravity and the current in its frame
    g0 = [alg.to_trig(x) * alg.gen(alg.gamma_gen) for x in arm.gravity]
    base = ([zero] * 6, [zero] * 6, g0, [zero] * 3 + alg.vec(arm.current))
    wet = arm.density is not None
    xs, fs, vs, acs, gs, cs, ss = [], [], [], [], [], [], []
    progress("kinematics", 0, n)
    for i, joint in enumerate(arm.joints):
        par = arm.parents[i]
        v, a, g, c = base if par < 0 else (vs[par], acs[par], gs[par], cs[par])
        # X_i = pre . J(q_i) . post ;  S_i = post.motion_to_child([u; 0] or [0; u])
        pre = (alg.mat(joint.pre.r), alg.vec(joint.pre.p))
        post = (alg.mat(joint.post.r), alg.vec(joint.post.p))
        r, p = compose(compose(pre, joint_rotation(alg, joint, i)), post)
        axis = alg.vec(joint.axis)
        sj = axis + [zero] * 3 if alg.revolute[i] else [zero] * 3 + axis
        s = motion_to_child(post[0], post[1], sj)
        # v_i = X_i v_parent(i) + S_i qd_i ;  a_i = X_i a_parent(i) + S_i qdd_i + v_i xm S_i qd_i
        qd_i, qdd_i = alg.gen(alg.qd_gen[i]), alg.gen(alg.qdd_gen[i])
        vj = [x * qd_i for x in s]
        v = vec_add(motion_to_child(r, p, v), vj)
        a = vec_add(vec_add(motion_to_child(r, p, a), [x * qdd_i for x in s]), cross_motion(v, vj))
        # g_i = R^T g_parent(i) ;  c_i = X_i c_parent(i)
        g = matTvec(r, g)
        c = motion_to_child(r, p, c)
        body = bodies[i]
        # f_i = I a + v x* (I_rb v) + M_A (v xm c) + v_r x* (M_A v_r) - [h x g; m g]
        f = vec_add(mat6vec(body["inertia_t"], a), cross_force(v, mat6vec(body["rigid_t"], v)))
        if wet:
            vr = vec_sub(v, c)
            f = vec_add(f, vec_add(mat6vec(body["added_t"], cross_motion(v, c)), cross_force(vr, mat6vec(body["added_t"], vr))))
        h, m = body["net_h_t"], body["net_m_t"]
        f = vec_sub(f, cross(h, g) + [m * x for x in g])
        xs.append((r, p))
        fs.append(f)
        vs.append(v)
        acs.append(a)
        gs.append(g)
        cs.append(c)
        ss.append(s)
        progress("kinematics", i + 1, n)
    tau = [zero] * n
    progress("joint terms", 0, n)
    for i in range(n - 1, -1, -1):
        # tau_i = S_i . f_i ;  f_parent(i) += X_i^T f_i
        tau[i] = sum((ss[i][k] * fs[i][k] for k in range(6)), zero)
        par = arm.parents[i]
        if par >= 0:
            fs[par] = vec_add(fs[par], force_to_parent(xs[i][0], xs[i][1], fs[i]))
        progress("joint terms", n - i, n)
    return Recursion(alg, tau, vs, cs)


def convert_bodies(alg: Algebra, bodies) -> None:
    for b in bodies:
        b["inertia_t"] = alg.mat(b["inertia"])
        b["rigid_t"] = alg.mat(b["rigid_total"])
        b["added_t"] = alg.mat(b["added"])
        b["net_m_t"] = alg.to_trig(b["net_m"])
        b["net_h_t"] = alg.vec(b["net_h"])
