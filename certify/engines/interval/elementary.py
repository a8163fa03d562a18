"""Interval enclosures of exp, log, sin, cos, tan, atan2 and real powers on numpy arrays.

numpy's transcendental functions are not correctly rounded: their documented accuracy
is a few ulps and depends on the CPU's code path (libm or SIMD kernels).  Every value
they return is therefore widened by `MARGIN_REL` (2^-46, 64 ulps, sixteen times the
largest error documented for these kernels) relative plus a tiny absolute term
(`MARGIN_ABS_TINY`, covering the absolute error of subnormal results; `MARGIN_ABS_TRIG`
for the trigonometric functions, whose results near a root are small and whose range
reduction we do not want to trust to the last ulp).  The shape of each function
(monotone pieces, extrema at k*pi/2, the branch cut of atan2) is handled with exact
float comparisons plus a safety band, so an extremum that might lie in the box is
always included.  Arguments beyond 2^20 in magnitude get the trivial enclosure
(sin, cos in [-1, 1]; tan unbounded): no claim ever rests on a huge range reduction.
"""

from __future__ import annotations

import math

import numpy as np

from certify.engines.interval.arith import NINF, PI, PINF, cap_hi, cap_lo, hi_round, ipow, lo_round, mul, rational

MARGIN_REL = 2.0 ** -46
MARGIN_ABS_TINY = 2.0 ** -1064
MARGIN_ABS_TRIG = 2.0 ** -60
MARGIN_ABS_LOG = 2.0 ** -70
TRIG_LIMIT = 2.0 ** 20
# safety band on the float computation of (x - x0) / period: its error is below
# 2^-52 * (|x| / period + 1) * a few, far less than this for |x| <= TRIG_LIMIT
_BAND = 1e-9
# below this argument size cos uses its Taylor bounds (x^4/24 < 1e-8 here)
_TAYLOR = 2.0 ** -6


def widen(lo, hi, abs_margin=MARGIN_ABS_TINY):
    """[lo, hi] widened by MARGIN_REL relative plus abs_margin; finite bounds stay finite."""
    # an exact value is finite: an overflowed lower bound (+inf) is first replaced by
    # MAX (and an upper bound -inf by -MAX), so the widening never meets inf - inf
    lo = cap_lo(lo)
    hi = cap_hi(hi)
    with np.errstate(invalid="ignore", over="ignore"):
        wlo = lo - (np.abs(lo) * MARGIN_REL + abs_margin)
        whi = hi + (np.abs(hi) * MARGIN_REL + abs_margin)
    return wlo, whi


def exp(a):
    lo, hi = a
    with np.errstate(over="ignore"):
        wlo, whi = widen(np.exp(lo), np.exp(hi))
    return np.maximum(wlo, 0.0), whi


def log(a):
    """log over the part of X in (0, inf); X entirely <= 0 gives NaN."""
    lo, hi = a
    with np.errstate(divide="ignore", invalid="ignore"):
        # log(max(lo, 0)) is -inf for lo <= 0: the part of X near 0 is unbounded below
        vlo = np.log(np.maximum(lo, 0.0))
        vhi = np.log(hi)
    wlo, whi = widen(vlo, vhi, MARGIN_ABS_LOG)
    # the elementwise test runs only when some hi is <= 0 or NaN (min propagates NaN)
    if np.minimum.reduce(hi, axis=None, initial=PINF) > 0:
        return wlo, whi
    empty = ~(hi > 0)
    return np.where(empty, np.nan, wlo), np.where(empty, np.nan, whi)


def _has_point(lo, hi, x0, period):
    """True where [lo, hi] might contain x0 + j*period for an integer j (with a band)."""
    tl = (lo - x0) / period
    th = (hi - x0) / period
    return np.floor(th + _BAND) >= np.ceil(tl - _BAND)


def _trig(a, fn, max_at, min_at):
    lo, hi = a
    with np.errstate(invalid="ignore"):
        vlo, vhi = fn(lo), fn(hi)
        wlo, whi = widen(np.minimum(vlo, vhi), np.maximum(vlo, vhi), MARGIN_ABS_TRIG)
        two_pi = 2 * math.pi
        has_max = _has_point(lo, hi, max_at, two_pi)
        has_min = _has_point(lo, hi, min_at, two_pi)
    big = (np.abs(lo) > TRIG_LIMIT) | (np.abs(hi) > TRIG_LIMIT) | (hi - lo >= 6.0)
    whi = np.where(has_max | big, 1.0, np.minimum(whi, 1.0))
    wlo = np.where(has_min | big, -1.0, np.maximum(wlo, -1.0))
    nan = np.isnan(lo) | np.isnan(hi)
    return np.where(nan, np.nan, wlo), np.where(nan, np.nan, whi)


def sin(a):
    """sin: maxima at pi/2 + 2 pi j, minima at -pi/2 + 2 pi j, monotone between."""
    return _trig(a, np.sin, math.pi / 2, -math.pi / 2)


def cos(a):
    """cos: maxima at 2 pi j, minima at pi + 2 pi j, monotone between.

    Near 0 the widened numpy value (about 1e-14 from 1) would hide 1 - cos x itself, on
    which DIST and gamma >= 0 near d depend; there the Taylor bounds, valid for every
    real x, 1 - x^2/2 <= cos x <= 1 - x^2/2 + x^4/24, computed with outward rounding,
    are far tighter and are intersected in."""
    lo, hi = _trig(a, np.cos, 0.0, math.pi)
    xl, xh = a
    small = (np.abs(xl) <= _TAYLOR) & (np.abs(xh) <= _TAYLOR)
    if np.any(small):
        m2, M2 = ipow(a, 2)
        t_lo = lo_round(np.subtract(1.0, M2 * 0.5))
        t_hi = hi_round(hi_round(np.subtract(1.0, m2 * 0.5)) + hi_round(np.divide(hi_round(m2 * m2), 24.0)))
        lo = np.where(small, np.maximum(lo, t_lo), lo)
        hi = np.where(small, np.minimum(hi, t_hi), hi)
    return lo, hi


def tan(a):
    """tan: increasing between its poles pi/2 + pi j; a box that may hold a pole is unbounded."""
    lo, hi = a
    with np.errstate(invalid="ignore"):
        wlo, whi = widen(np.tan(lo), np.tan(hi), MARGIN_ABS_TRIG)
        pole = _has_point(lo, hi, math.pi / 2, math.pi)
    pole = pole | (np.abs(lo) > TRIG_LIMIT) | (np.abs(hi) > TRIG_LIMIT) | (hi - lo >= 3.0)
    nan = np.isnan(lo) | np.isnan(hi)
    return (np.where(nan, np.nan, np.where(pole, NINF, wlo)),
            np.where(nan, np.nan, np.where(pole, PINF, whi)))


def atan2(y, x):
    """atan2(Y, X) in [-pi, pi] (principal value, +pi on the negative x-axis).

    On a box that neither meets the origin nor reaches the cut {x < 0, y = 0} from below
    (points with y < 0 and y >= 0 both present while x < 0 occurs), atan2 is continuous,
    and the extreme angles of a convex set not containing the origin are taken at its
    vertices.  Every other box gets [-pi, pi].
    """
    yl, yh = y
    xl, xh = x
    # -0.0 + 0.0 = +0.0: a vertex on the negative x-axis must give +pi, its principal value
    yl0, yh0, xl0, xh0 = yl + 0.0, yh + 0.0, xl + 0.0, xh + 0.0
    with np.errstate(invalid="ignore"):
        v = [np.arctan2(yy, xx) for yy in (yl0, yh0) for xx in (xl0, xh0)]
        vlo = np.minimum(np.minimum(v[0], v[1]), np.minimum(v[2], v[3]))
        vhi = np.maximum(np.maximum(v[0], v[1]), np.maximum(v[2], v[3]))
        wlo, whi = widen(vlo, vhi, MARGIN_ABS_TRIG)
    full = ((xl < 0) & (yl < 0) & (yh >= 0)) | ((xl <= 0) & (xh >= 0) & (yl <= 0) & (yh >= 0))
    pi_lo, pi_hi = PI
    wlo = np.where(full, -pi_hi, np.maximum(wlo, -pi_hi))
    whi = np.where(full, pi_hi, np.minimum(whi, pi_hi))
    nan = np.isnan(yl) | np.isnan(yh) | np.isnan(xl) | np.isnan(xh)
    return np.where(nan, np.nan, wlo), np.where(nan, np.nan, whi)


def qpow(a, q):
    """X^q for a non-integer rational q, as exp(q log X) over the part of X in [0, inf):
    0^q = 0 for q > 0 (exp(-inf)) and +inf for q < 0.  X entirely < 0 gives NaN."""
    lo, hi = a
    rlo, rhi = exp(mul(rational(q), log((np.maximum(lo, 0.0), hi))))
    # X = [0, 0] (after clipping): log gives NaN, but 0^q = 0 is defined for q > 0
    zero = (hi == 0) & (lo <= 0)
    if q > 0:
        rlo, rhi = np.where(zero, 0.0, rlo), np.where(zero, 0.0, rhi)
    return rlo, rhi


def pow_(a, b):
    """A^B = exp(B log A) over the part of A in (0, inf) (the only real definition for
    a non-rational exponent); A entirely <= 0 gives NaN."""
    return exp(mul(b, log(a)))
