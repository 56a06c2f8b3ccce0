"""Exact trigonometric polynomials: the algebra the symbolic recursion runs in.

An element is a finite sum ``sum c * mono(x) * trig(k . phi)`` where ``c`` is a rational,
``mono(x)`` a monomial in the polynomial generators ``x`` (joint rates and accelerations,
prismatic joint positions, kept parameters, irrational constants), and ``trig`` is ``cos`` or
``sin`` of an integer combination ``k . phi`` of the angles ``phi`` (revolute joint angles and
fixed angles whose sine or cosine is not a square root).

Products of sines and cosines are turned into sums at once (``cos a cos b = (cos(a-b) +
cos(a+b))/2`` ...), ``k`` is kept canonical (its first nonzero entry positive), and square
roots are squared away (``sqrt(2)^2 = 2``), so every element has exactly one representation:
``sin(q)^2 + cos(q)^2`` *is* ``1``. That is what makes the recursion's results come out in the
multiple-angle forms of hand derivations (``sin(2 q2)``, ``cos(2 q2 - q3)``) without a call to
``simplify``.

Representation: a dict from an integer key to a rational. The key packs ``(e, k, kind)``:
``kind`` (0 cos, 1 sin) in bit 0, the frequencies ``k`` in 16-bit slots biased by 2^15
above it, the exponents ``e`` in 16-bit slots above those, so that multiplying monomials and
adding or subtracting frequencies are single integer additions.
"""

from __future__ import annotations

from sympy.external.gmpy import MPQ

COS, SIN = 0, 1
_HALF = MPQ(1, 2)
_BITS = 16
_BIAS = 1 << (_BITS - 1)
_SLOT = (1 << _BITS) - 1


class Context:
    """The shape of a :class:`Trig`: ``na`` angles, ``np`` polynomial generators, and
    ``squares``: ``{j: r}`` for the generators that are square roots (``x_j^2 = r``, a
    rational), which products reduce at once."""

    def __init__(self, na: int, np_: int, squares: dict):
        self.na = na
        self.np = np_
        self.squares = {j: (r if isinstance(r, MPQ) else MPQ(r)) for j, r in squares.items()}
        self.kzero = sum(_BIAS << (_BITS * i) for i in range(na))
        self.kshift = 1 + _BITS * na
        self.kmask = (1 << (_BITS * na)) - 1
        self._canon: dict = {}
        self._reduce: dict = {}

    # -- packing ------------------------------------------------------------------------
    def pack_k(self, k) -> int:
        return sum((x + _BIAS) << (_BITS * i) for i, x in enumerate(k))

    def unpack_k(self, kp: int) -> tuple:
        return tuple(((kp >> (_BITS * i)) & _SLOT) - _BIAS for i in range(self.na))

    def pack_e(self, e) -> int:
        return sum(x << (_BITS * j) for j, x in enumerate(e))

    def unpack_e(self, ep: int) -> tuple:
        return tuple((ep >> (_BITS * j)) & _SLOT for j in range(self.np))

    def key(self, kind: int, k, e) -> int:
        return (self.pack_e(e) << self.kshift) | (self.pack_k(k) << 1) | kind

    def split_key(self, key: int) -> tuple:
        """``(kind, k, e)`` as tuples."""
        return key & 1, self.unpack_k((key >> 1) & self.kmask), self.unpack_e(key >> self.kshift)

    def canon(self, kp: int) -> tuple:
        """``(canonical packed k, sign)``: ``sign = -1`` where ``k`` was negated, ``0`` for
        ``k = 0``."""
        r = self._canon.get(kp)
        if r is None:
            k = self.unpack_k(kp)
            r = (kp, 0)
            for x in k:
                if x > 0:
                    r = (kp, 1)
                    break
                if x < 0:
                    r = (self.pack_k(tuple(-y for y in k)), -1)
                    break
            self._canon[kp] = r
        return r

    def reduce(self, ep: int) -> tuple:
        """``(packed e, factor)`` with every square root's exponent brought below 2."""
        r = self._reduce.get(ep)
        if r is None:
            e = list(self.unpack_e(ep))
            f = MPQ(1)
            for j, val in self.squares.items():
                while e[j] > 1:
                    e[j] -= 2
                    f = f * val
            r = (self.pack_e(e), f)
            self._reduce[ep] = r
        return r


def _acc(out: dict, key: int, c) -> None:
    v = out.get(key)
    if v is None:
        out[key] = c
    else:
        v = v + c
        if v:
            out[key] = v
        else:
            del out[key]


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
        return cls({ctx.kzero << 1: c} if c else {}, ctx)

    @classmethod
    def gen(cls, j: int, ctx: Context) -> "Trig":
        e = [0] * ctx.np
        e[j] = 1
        return cls({ctx.key(COS, (0,) * ctx.na, e): MPQ(1)}, ctx)

    @classmethod
    def trig(cls, kind: int, i: int, ctx: Context) -> "Trig":
        k = [0] * ctx.na
        k[i] = 1
        return cls({ctx.key(kind, k, (0,) * ctx.np): MPQ(1)}, ctx)

    def zero(self) -> "Trig":
        return Trig({}, self.ctx)

    def terms(self):
        """``(kind, k, e, c)`` for every term, ``k`` and ``e`` as tuples."""
        for key, c in self.t.items():
            kind, k, e = self.ctx.split_key(key)
            yield kind, k, e, c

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
            _acc(out, key, c)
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
        ctx = self.ctx
        ks, km, z = ctx.kshift, ctx.kmask, ctx.kzero
        canon, reduce = ctx.canon, ctx.reduce
        cget = ctx._canon.get
        squares = bool(ctx.squares)
        out: dict = {}
        oget = out.get
        a_items = [(key & 1, (key >> 1) & km, key >> ks, c) for key, c in a.items()]
        # (the accumulation out[key] += c, dropping zeros, is written out in place: this loop
        # is where the derivation spends its time)
        for keyb, cb in b.items():
            kindb, kb, eb = keyb & 1, (keyb >> 1) & km, keyb >> ks
            pure_b = kindb == COS and kb == z
            for kinda, ka, ea, ca in a_items:
                e, c = ea + eb, ca * cb
                if squares:
                    e, f = reduce(e)
                    c = c * f
                if pure_b or (kinda == COS and ka == z):
                    # one factor is a plain monomial: shift the exponents, keep the other's trig part
                    key = (e << ks) | ((ka << 1) | kinda if pure_b else (kb << 1) | kindb)
                    v = oget(key)
                    if v is None:
                        out[key] = c
                    else:
                        v = v + c
                        if v:
                            out[key] = v
                        else:
                            del out[key]
                    continue
                c = c * _HALF
                es = e << ks
                x = ka + kb - z
                r = cget(x)
                s_, ss = r if r is not None else canon(x)
                x = ka - kb + z
                r = cget(x)
                d_, sd = r if r is not None else canon(x)
                if kinda == kindb:
                    # cos a cos b = (cos(a - b) + cos(a + b)) / 2 ; sin a sin b = (cos(a - b) - cos(a + b)) / 2
                    terms = ((es | (d_ << 1), c), (es | (s_ << 1), c if kinda == COS else -c))
                elif kinda == SIN:
                    # sin a cos b = (sin(a + b) + sin(a - b)) / 2
                    terms = ((es | (s_ << 1) | 1, c * ss), (es | (d_ << 1) | 1, c * sd))
                else:
                    # cos a sin b = (sin(a + b) - sin(a - b)) / 2
                    terms = ((es | (s_ << 1) | 1, c * ss), (es | (d_ << 1) | 1, -c * sd))
                for key, cc in terms:
                    if not cc:
                        continue
                    v = oget(key)
                    if v is None:
                        out[key] = cc
                    else:
                        v = v + cc
                        if v:
                            out[key] = v
                        else:
                            del out[key]
        return Trig(out, ctx)

    # -- calculus and structure ---------------------------------------------------------
    def diff_angle(self, i: int) -> "Trig":
        """``d/d phi_i``."""
        ctx = self.ctx
        out = {}
        for key, c in self.t.items():
            ki = (((key >> 1) >> (_BITS * i)) & _SLOT) - _BIAS
            if ki:
                # d cos(x)/dx = -sin(x), d sin(x)/dx = cos(x): flip the kind bit
                out[key ^ 1] = -c * ki if key & 1 == COS else c * ki
        return Trig(out, ctx)

    def diff_gen(self, j: int) -> "Trig":
        """``d/d x_j``."""
        ctx = self.ctx
        shift = ctx.kshift + _BITS * j
        out = {}
        for key, c in self.t.items():
            p = (key >> shift) & _SLOT
            if p:
                out[key - (1 << shift)] = c * p
        return Trig(out, ctx)

    def split_gen(self, j: int) -> dict:
        """``{power of x_j: the coefficient Trig without x_j}``."""
        ctx = self.ctx
        shift = ctx.kshift + _BITS * j
        out: dict = {}
        for key, c in self.t.items():
            p = (key >> shift) & _SLOT
            out.setdefault(p, {})[key - (p << shift)] = c
        return {p: Trig(t, ctx) for p, t in out.items()}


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
