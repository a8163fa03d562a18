"""Interval enclosures of the bump function's derivatives bump^(n), on numpy arrays.

For x < 1, with u = 1/(1 - x) in (0, inf), bump^(n)(x) = f_n(u) = exp(1 - u) P_n(u)
(certify.expr.functions.bump_poly), and bump^(n)(x) = 0 for x >= 1.  Over an interval
U = [u_lo, u_hi] the range of f_n is the hull of f_n(u_lo), f_n(u_hi) and the values at
the critical points of f_n inside U: f_n' = exp(1 - u) (P_n' - P_n), whose positive roots
are isolated once, exactly, by sympy (rational isolating intervals), and enclosed by a
naive interval evaluation over those tiny intervals.  For u >= U_TAIL = 1000,
|f_n(u)| <= exp(1 - u) sum|c_i| u^deg < 1e-300 (the coefficient sums are tiny for the
orders in use; checked below), so the tail contributes [-1e-300, 1e-300] instead of a
0 * inf.  The enclosure is finite everywhere and tends to 0 as x -> 1.
"""

from __future__ import annotations

import math
from fractions import Fraction
from functools import cache

import numpy as np
import sympy

from certify.engines.interval.arith import add, hi_round, hi_sum, hull, lo_round, lo_sum, mul, point, rational, sub
from certify.engines.interval.elementary import exp
from certify.expr.functions import bump_poly

U_TAIL = 1000.0
TAIL = 1e-300


@cache
def _tail_is_safe(n: int) -> bool:
    """exp(1 - u) * sum|c_i| * u^deg <= TAIL for every u >= U_TAIL (decreasing past u = deg)."""
    coeffs = bump_poly(n)
    deg = len(coeffs) - 1
    total = sum(abs(c) for c in coeffs)
    # log of the bound at U_TAIL, with room to spare for float error in this check
    return deg < U_TAIL and (1 - U_TAIL) + math.log(total) + deg * math.log(U_TAIL) < math.log(TAIL) - 1


@cache
def _critical_intervals(n: int) -> tuple[tuple[float, float], ...]:
    """Float intervals, each holding one positive root of P_n' - P_n (outward rounded)."""
    u = sympy.Symbol("u")
    p = sum(sympy.Integer(c) * u**i for i, c in enumerate(bump_poly(n)))
    q = sympy.Poly(sympy.expand(sympy.diff(p, u) - p), u)
    out = []
    if q.is_zero:
        return ()
    for (a, b), _mult in q.intervals(eps=sympy.Rational(1, 10**12)):
        a, b = sympy.Rational(a), sympy.Rational(b)
        if b <= 0:
            continue
        lo = rational(_frac(max(a, sympy.Integer(0))))[0]
        hi = rational(_frac(b))[1]
        out.append((float(lo), float(hi)))
    return tuple(out)


def _frac(r) -> Fraction:
    r = sympy.Rational(r)
    return Fraction(int(r.p), int(r.q))


def _poly(u, n):
    """Interval Horner evaluation of P_n over U."""
    coeffs = bump_poly(n)
    acc = point(np.float64(coeffs[-1]))
    for c in reversed(coeffs[:-1]):
        acc = add(mul(acc, u), point(np.float64(c)))
    return acc


def _f(u, n):
    """exp(1 - u) P_n(u) over U (naive interval evaluation: valid, maybe wide)."""
    one = point(np.float64(1.0))
    return mul(exp(sub(one, u)), _poly(u, n))


@cache
def _critical_values(n: int):
    vals = []
    for lo, hi in _critical_intervals(n):
        v = _f((np.float64(lo), np.float64(hi)), n)
        vals.append((lo, hi, float(v[0]), float(v[1])))
    return tuple(vals)


def bump_n(a, n: int):
    """bump^(n) over X."""
    if not _tail_is_safe(n):
        raise ValueError(f"bump derivative of order {n} is not supported by the interval backend")
    xl, xh = a
    xl = np.asarray(xl, dtype=float)
    xh = np.asarray(xh, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # u = 1 / (1 - x) is increasing in x on x < 1
        ul = lo_round(np.divide(1.0, hi_sum(np.subtract(1.0, xl))))
        den = lo_sum(np.subtract(1.0, xh))
        # den <= 0 (the box reaches x = 1): u is unbounded; max(den, 0) + 0.0 is +0 there
        # (never -0), and 1 / +0 = +inf
        uh = hi_round(np.divide(1.0, np.maximum(den, 0.0) + 0.0))
    ul = np.maximum(ul, 0.0)
    inside = xl < 1  # some x < 1 in the box
    ul_c = np.minimum(ul, U_TAIL)
    uh_c = np.minimum(uh, U_TAIL)
    lo_v = _f(point(ul_c), n)
    hi_v = _f(point(uh_c), n)
    rlo, rhi = hull(lo_v, hi_v)
    for clo, chi, vlo, vhi in _critical_values(n):
        meets = (ul_c <= chi) & (uh_c >= clo)
        rlo = np.where(meets, np.minimum(rlo, vlo), rlo)
        rhi = np.where(meets, np.maximum(rhi, vhi), rhi)
    tail = uh > U_TAIL
    rlo = np.where(tail, np.minimum(rlo, -TAIL), rlo)
    rhi = np.where(tail, np.maximum(rhi, TAIL), rhi)
    reaches_one = xh >= 1
    rlo = np.where(reaches_one, np.minimum(rlo, 0.0), rlo)
    rhi = np.where(reaches_one, np.maximum(rhi, 0.0), rhi)
    rlo = np.where(inside, rlo, 0.0)
    rhi = np.where(inside, rhi, 0.0)
    nan = np.isnan(xl) | np.isnan(xh)
    return np.where(nan, np.nan, rlo), np.where(nan, np.nan, rhi)
