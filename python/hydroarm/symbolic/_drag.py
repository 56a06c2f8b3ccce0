"""The strip integrals of the drag, as a SymPy function with a closed form.

Along a cylinder from ``x0`` to ``x0 + d`` (``u`` in [0, 1]), the velocity normal to the axis,
relative to the fluid, is affine: ``u_n(u) = A + u B`` (``hydro/drag.rs``; here ``B = w x d``,
the engine's ``B`` times the length). The drag force and moment need only

    J_k(a, b, c) = int_0^1 u^k sqrt(a + 2 b u + c u^2) du,   k = 0, 1, 2,

with ``a = |A|^2``, ``b = A.B``, ``c = |B|^2``. :class:`StripMoment` is ``J_k``; its fifth
argument ``delta = |A x B|^2`` equals ``a c - b^2`` but is passed on its own so that no
numerical evaluation has to form that difference (it cancels when ``A`` is nearly parallel
to ``B``). The closed form (:meth:`StripMoment.closed_form`), with ``R(u) = sqrt(a + 2bu +
cu^2)``:

    J_0 = [(c u + b) R / (2c)]_0^1 + delta / (2 c^{3/2}) [asinh((c u + b) / sqrt(delta))]_0^1
    J_1 = [R^3 / (3c)]_0^1 - (b / c) J_0
    J_2 = [u R^3 / (4c)]_0^1 - (5b / (4c)) J_1 - (a / (4c)) J_0

(``delta = 0``: the asinh term vanishes; ``c = 0``: ``J_k = sqrt(a) / (k + 1)``). Numbers are
computed the engine's way (:func:`strip_moments`, ``hydro/drag.rs``): the closed form where the
branch points ``u0 +- i h`` of the integrand lie near [0, 1], Gauss–Legendre where they are far
and the closed form cancels. This module switches at Bernstein-ellipse parameter 3.31 with 16
nodes; the engine at 57.95 with 4 (its closed form stays within 1.2e-12 up to there). Both
are exact to rounding on either side of their switch.
"""

from __future__ import annotations

import mpmath
import numpy as np
import sympy as sp

#: 16-point Gauss–Legendre nodes and weights on [-1, 1].
GL_X, GL_W = np.polynomial.legendre.leggauss(16)
#: Bernstein-ellipse parameter above which 16-point quadrature is exact to rounding and is
#: used instead of the closed form (``hydro/drag.rs``: ``GL_RULES``).
RHO_QUADRATURE = 3.31


class StripMoment(sp.Function):
    """``StripMoment(k, a, b, c, delta) = int_0^1 u^k sqrt(a + 2 b u + c u^2) du`` with
    ``delta = a c - b^2`` (given separately; see the module docs). ``k`` is 0, 1 or 2."""

    nargs = 5

    @classmethod
    def eval(cls, k, a, b, c, delta):
        if not (k.is_Integer and 0 <= int(k) <= 2):
            raise ValueError("StripMoment: k must be 0, 1 or 2")
        if c.is_zero and b.is_zero:
            return sp.sqrt(a) / (k + 1)
        return None

    def as_integral(self) -> sp.Integral:
        """The unevaluated ``sympy.Integral`` this function stands for."""
        k, a, b, c, _ = self.args
        u = sp.Dummy("u")
        return sp.Integral(u**k * sp.sqrt(a + 2 * b * u + c * u**2), (u, 0, 1))

    def _eval_rewrite_as_Integral(self, k, a, b, c, delta, **kwargs):
        return self.as_integral()

    def closed_form(self) -> sp.Expr:
        """The antiderivative evaluated on [0, 1], as a ``Piecewise`` over the degenerate
        cases ``c = 0`` (no rotation normal to the axis) and ``delta = 0`` (``A`` parallel
        to ``B``: the normal velocity vanishes somewhere on the line)."""
        k, a, b, c, delta = self.args
        return sp.Piecewise(
            (sp.sqrt(a) / (k + 1), sp.Eq(c, 0)),
            (_closed(int(k), a, b, c, sp.Integer(0)), sp.Eq(delta, 0)),
            (_closed(int(k), a, b, c, delta), True),
        )

    def _eval_evalf(self, prec):
        k, a, b, c, delta = (x.evalf(prec) for x in self.args)
        if not all(x.is_Number for x in (a, b, c, delta)):
            return None
        with mpmath.workprec(prec + 60):
            val = _mp_moment(int(k), mpmath.mpf(a), mpmath.mpf(b), mpmath.mpf(c), mpmath.mpf(delta))
        return sp.Float(val, precision=prec)

    def _latex(self, printer):
        k, a, b, c, _ = self.args
        return r"\mathcal{J}_{%s}\left(%s, %s, %s\right)" % (k, printer._print(a), printer._print(b), printer._print(c))


def _moment(k: int, a, b, c, delta, sqrt, asinh, with_log: bool):
    """``J_k`` on the unit interval in closed form, over SymPy (``sqrt``, ``asinh`` from
    ``sympy``) or mpmath; ``with_log`` says whether ``delta`` is nonzero."""
    r0, r1 = sqrt(a), sqrt(a + 2 * b + c)
    j0 = ((c + b) * r1 - b * r0) / (2 * c)
    if with_log:
        sd = sqrt(delta)
        j0 += delta / (2 * c * sqrt(c)) * (asinh((c + b) / sd) - asinh(b / sd))
    if k == 0:
        return j0
    j1 = (r1**3 - r0**3) / (3 * c) - b / c * j0
    if k == 1:
        return j1
    return r1**3 / (4 * c) - 5 * b / (4 * c) * j1 - a / (4 * c) * j0


def _closed(k: int, a, b, c, delta):
    """The closed form over SymPy expressions."""
    return _moment(k, a, b, c, delta, sp.sqrt, sp.asinh, delta != 0)


def _mp_moment(k, a, b, c, delta):
    """``J_k`` in mpmath at the working precision (the closed form, guarded)."""
    a = max(a, mpmath.mpf(0))
    delta = max(delta, mpmath.mpf(0))
    if c <= 0:
        return mpmath.sqrt(a) / (k + 1)
    return _moment(k, a, b, c, delta, lambda x: mpmath.sqrt(max(x, 0)), mpmath.asinh, delta > 0)


def strip_moments(a, b, c, delta):
    """``(J_0, J_1, J_2)`` in double precision, elementwise over arrays (numpy), by the
    engine's method (``hydro/drag.rs::strip_moments`` with ``L = 1``; see the module docs)."""
    a, b, c, delta = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, b, c, delta)))
    a = np.maximum(a, 0.0)
    delta = np.maximum(delta, 0.0)
    eps = np.finfo(float).eps
    still = c <= np.maximum(1e-300, eps * eps * a)
    with np.errstate(all="ignore"):
        cs = np.where(still, 1.0, c)
        s0 = -b / cs
        h = np.sqrt(delta) / cs
        z = (2.0 * s0 - 1.0) + 2j * h
        root = np.sqrt(z * z - 1.0)
        rho = np.maximum(np.abs(z + root), np.abs(z - root))
        # far branch points: Gauss–Legendre on the smooth integrand
        s = 0.5 * (GL_X + 1.0)
        f = np.sqrt(np.maximum(a[..., None] + 2.0 * b[..., None] * s + c[..., None] * s * s, 0.0)) * (0.5 * GL_W)
        quad = [f.sum(-1), (f * s).sum(-1), (f * s * s).sum(-1)]
        # near branch points: the closed form in t = u - u0, |A + uB| = sqrt(c) sqrt(t^2 + h^2)
        t0, t1 = -s0, 1.0 - s0
        r0, r1 = np.sqrt(t0 * t0 + h * h), np.sqrt(t1 * t1 + h * h)

        def f0(t, r):
            return 0.5 * (t * r + np.where(h > 0, h * h * np.arcsinh(t / np.where(h > 0, h, 1.0)), 0.0))

        k0 = f0(t1, r1) - f0(t0, r0)
        k1 = (r1**3 - r0**3) / 3.0
        k2 = (t1 * r1**3 - t0 * r0**3) / 4.0 - h * h * k0 / 4.0
        sc = np.sqrt(cs)
        closed = [sc * k0, sc * (k1 + s0 * k0), sc * (k2 + 2.0 * s0 * k1 + s0 * s0 * k0)]
        sa = np.sqrt(a)
        out = []
        for k in range(3):
            v = np.where(rho > RHO_QUADRATURE, quad[k], closed[k])
            out.append(np.where(still, sa / (k + 1), v))
    return tuple(out)


def strip_moment(k, a, b, c, delta):
    """``J_k`` alone (see :func:`strip_moments`)."""
    return strip_moments(a, b, c, delta)[int(k)]


#: The same numerics in C99, for the C exporter: no allocation, ``<math.h>`` only.
C_HELPER = r"""
static const double HA_GL_X[16] = {%(x)s};
static const double HA_GL_W[16] = {%(w)s};

/* J_k = int_0^1 u^k sqrt(a + 2 b u + c u^2) du, delta = a c - b^2 given as |A x B|^2:
   the closed form where the branch points are near [0, 1], Gauss-Legendre where far. */
static double ha_strip_moment(int k, double a, double b, double c, double delta)
{
    const double eps = 2.220446049250313e-16;
    if (a < 0.0) a = 0.0;
    if (delta < 0.0) delta = 0.0;
    if (c <= fmax(1e-300, eps * eps * a)) return sqrt(a) / (k + 1);
    const double s0 = -b / c, h = sqrt(delta) / c;
    const double complex z = (2.0 * s0 - 1.0) + 2.0 * h * I;
    const double complex root = csqrt(z * z - 1.0);
    const double rho = fmax(cabs(z + root), cabs(z - root));
    if (rho > %(rho)r) {
        double j = 0.0;
        for (int i = 0; i < 16; ++i) {
            const double s = 0.5 * (HA_GL_X[i] + 1.0);
            const double q = a + 2.0 * b * s + c * s * s;
            const double f = sqrt(q > 0.0 ? q : 0.0) * 0.5 * HA_GL_W[i];
            j += f * (k == 0 ? 1.0 : (k == 1 ? s : s * s));
        }
        return j;
    }
    const double t0 = -s0, t1 = 1.0 - s0;
    const double r0 = sqrt(t0 * t0 + h * h), r1 = sqrt(t1 * t1 + h * h);
    const double f1 = 0.5 * (t1 * r1 + (h > 0.0 ? h * h * asinh(t1 / h) : 0.0));
    const double f0 = 0.5 * (t0 * r0 + (h > 0.0 ? h * h * asinh(t0 / h) : 0.0));
    const double k0 = f1 - f0;
    const double sc = sqrt(c);
    if (k == 0) return sc * k0;
    const double k1 = (r1 * r1 * r1 - r0 * r0 * r0) / 3.0;
    if (k == 1) return sc * (k1 + s0 * k0);
    const double k2 = (t1 * r1 * r1 * r1 - t0 * r0 * r0 * r0) / 4.0 - h * h * k0 / 4.0;
    return sc * (k2 + 2.0 * s0 * k1 + s0 * s0 * k0);
}
""" % {
    "x": ", ".join(repr(float(x)) for x in GL_X),
    "w": ", ".join(repr(float(w)) for w in GL_W),
    "rho": RHO_QUADRATURE,
}
