"""Exact trigonometric polynomials: the algebra the symbolic recursion runs in.

An element is a finite sum ``sum c * mono(x) * trig(k . phi)`` where ``c`` is a rational,
``mono(x)`` a monomial in the polynomial generators ``x`` (joint rates and accelerations,
prismatic joint positions, kept parameters, irrational constants), and ``trig`` is ``cos`` or
``sin`` of an integer combination ``k . phi`` of the angles ``phi`` (revolute joint angles and
fixed angles whose sine or cosine is not rational).

Products of sines and cosines are turned into sums at once (``cos a cos b = (cos(a-b) +
cos(a+b))/2`` ...), and ``k`` is kept canonical (its first nonzero entry positive), so every
element has exactly one representation: ``sin(q)^2 + cos(q)^2`` *is* ``1``. That is what makes
the recursion's results come out as the multiple-angle forms of hand derivations
(``sin(2 q2)``, ``cos(2 q2 - q3)``) without any call to ``simplify``.

Keys are ``(kind, k, e)``: ``kind`` 0 for cos, 1 for sin; ``k`` the frequency tuple; ``e``
the exponent tuple of the polynomial generators.
"""

from __future__ import annotations

from sympy.external.gmpy import MPQ

COS, SIN = 0, 1
_HALF = MPQ(1, 2)


def _canon(kind: int, k: tuple, c):
    """``(kind, k, c)`` with ``k`` canonical, or ``None`` for ``sin(0)``."""
    for x in k:
        if x > 0:
            return kind, k, c
        if x < 0:
            return kind, tuple(-y for y in k), (-c if kind == SIN else c)
    if kind == SIN:
        return None
    return kind, k, c


class Context:
    """The shape of a :class:`Trig`: ``na`` angles, ``np`` polynomial generators, and
    ``squares``: ``{j: r}`` for the generators that are square roots (``x_j^2 = r``, a
    rational), which products reduce at once, so ``sqrt(2)^2`` *is* ``2``."""

    __slots__ = ("na", "np", "squares")

    def __init__(self, na: int, np_: int, squares: dict):
        self.na = na
        self.np = np_
        self.squares = {j: (r if isinstance(r, MPQ) else MPQ(r)) for j, r in squares.items()}


class Trig:
    """A trigonometric polynomial over the angles and generators of a :class:`Context`."""

    __slots__ = ("t", "ctx")

    def __init__(self, terms: dict, ctx: Context):
        self.t = terms
        self.ctx = ctx

    # -- constructors -------------------------------------------------------------------
    @classmethod
    def const(cls, c, ctx: Context) -> "Trig":
        c = c if isinstance(c, MPQ) else MPQ(c)
        return cls({(COS, (0,) * ctx.na, (0,) * ctx.np): c} if c else {}, ctx)

    @classmethod
    def gen(cls, j: int, ctx: Context) -> "Trig":
        e = [0] * ctx.np
        e[j] = 1
        return cls({(COS, (0,) * ctx.na, tuple(e)): MPQ(1)}, ctx)

    @classmethod
    def trig(cls, kind: int, i: int, ctx: Context) -> "Trig":
        k = [0] * ctx.na
        k[i] = 1
        return cls({(kind, tuple(k), (0,) * ctx.np): MPQ(1)}, ctx)

    def zero(self) -> "Trig":
        return Trig({}, self.ctx)

    # -- arithmetic ---------------------------------------------------------------------
    def __bool__(self) -> bool:
        return bool(self.t)

    def __add__(self, other: "Trig") -> "Trig":
        if not other.t:
            return self
        if not self.t:
            return other
        out = dict(self.t)
        for key, c in other.t.items():
            v = out.get(key)
            if v is None:
                out[key] = c
            else:
                v = v + c
                if v:
                    out[key] = v
                else:
                    del out[key]
        return Trig(out, self.ctx)

    def __neg__(self) -> "Trig":
        return Trig({k: -c for k, c in self.t.items()}, self.ctx)

    def __sub__(self, other: "Trig") -> "Trig":
        return self + (-other)

    def scale(self, c) -> "Trig":
        c = c if isinstance(c, MPQ) else MPQ(c)
        if not c:
            return self.zero()
        return Trig({k: v * c for k, v in self.t.items()}, self.ctx)

    def __mul__(self, other: "Trig") -> "Trig":
        a, b = self.t, other.t
        if not a or not b:
            return self.zero()
        if len(a) < len(b):
            a, b = b, a
        out: dict = {}

        def acc(kind, k, e, c):
            r = _canon(kind, k, c)
            if r is None:
                return
            key = (r[0], r[1], e)
            v = out.get(key)
            if v is None:
                out[key] = r[2]
            else:
                v = v + r[2]
                if v:
                    out[key] = v
                else:
                    del out[key]

        squares = self.ctx.squares
        for (kb, fb, eb), cb in b.items():
            pure_b = kb == COS and not any(fb)
            for (ka, fa, ea), ca in a.items():
                e = tuple(x + y for x, y in zip(ea, eb))
                if squares:
                    for j, r in squares.items():
                        if e[j] > 1:
                            e = e[:j] + (e[j] - 2,) + e[j + 1 :]
                            ca = ca * r
                if pure_b:
                    key = (ka, fa, e)
                    v = out.get(key, 0) + ca * cb
                    if v:
                        out[key] = v
                    else:
                        out.pop(key, None)
                    continue
                if ka == COS and not any(fa):
                    key = (kb, fb, e)
                    v = out.get(key, 0) + ca * cb
                    if v:
                        out[key] = v
                    else:
                        out.pop(key, None)
                    continue
                c = ca * cb * _HALF
                s = tuple(x + y for x, y in zip(fa, fb))
                d = tuple(x - y for x, y in zip(fa, fb))
                if ka == COS and kb == COS:
                    acc(COS, d, e, c)
                    acc(COS, s, e, c)
                elif ka == SIN and kb == SIN:
                    acc(COS, d, e, c)
                    acc(COS, s, e, -c)
                elif ka == SIN:  # sin a cos b
                    acc(SIN, s, e, c)
                    acc(SIN, d, e, c)
                else:  # cos a sin b
                    acc(SIN, s, e, c)
                    acc(SIN, d, e, -c)
        return Trig(out, self.ctx)

    # -- calculus and structure ---------------------------------------------------------
    def diff_angle(self, i: int) -> "Trig":
        """``d/d phi_i``."""
        out = {}
        for (kind, k, e), c in self.t.items():
            if k[i]:
                if kind == COS:
                    out[(SIN, k, e)] = -c * k[i]
                else:
                    out[(COS, k, e)] = c * k[i]
        return Trig(out, self.ctx)

    def diff_gen(self, j: int) -> "Trig":
        """``d/d x_j``."""
        out = {}
        for (kind, k, e), c in self.t.items():
            if e[j]:
                e2 = list(e)
                e2[j] -= 1
                out[(kind, k, tuple(e2))] = c * e[j]
        return Trig(out, self.ctx)

    def split_gen(self, j: int) -> dict:
        """``{power of x_j: the coefficient Trig without x_j}``."""
        out: dict = {}
        for (kind, k, e), c in self.t.items():
            e2 = list(e)
            p = e2[j]
            e2[j] = 0
            out.setdefault(p, {})[(kind, k, tuple(e2))] = c
        return {p: Trig(t, self.ctx) for p, t in out.items()}

    def subs_gen(self, j: int, value) -> "Trig":
        """Set generator ``x_j`` to a rational value."""
        value = MPQ(value)
        out = self.zero()
        for p, part in self.split_gen(j).items():
            out = out + part.scale(value**p)
        return out


def vec_add(a, b):
    return [x + y for x, y in zip(a, b)]


def vec_sub(a, b):
    return [x - y for x, y in zip(a, b)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def matvec(m, v):
    return [m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2] for r in range(3)]


def matTvec(m, v):
    return [m[0][c] * v[0] + m[1][c] * v[1] + m[2][c] * v[2] for c in range(3)]


def matmul(a, b):
    return [[a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c] for c in range(3)] for r in range(3)]
