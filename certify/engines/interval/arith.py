"""Outward-rounded interval arithmetic on numpy arrays: the IEEE-exact operations.

An interval is a pair (lo, hi) of float64 arrays (or scalars) that broadcast together;
it stands for every real x with lo <= x <= hi, endpoints possibly infinite.  The claim
of every operation f here: for all x_i in X_i, f(x_1, ...) lies in f(X_1, ...).

Rounding.  + - * / and sqrt are correctly rounded in IEEE 754 (round to nearest), so
the exact result lies within one ulp of the computed float; one `np.nextafter` step
outward after every such operation encloses it.  The rounding mode is never changed.
A sum whose TwoSum error is 0 is exact and is not widened: 1 - 1/2 - 1/2 stays [0, 0],
and sums of squares keep the lower bound 0 that the "gamma >= 0" tags rely on.

NaN means "no information": a domain error (sqrt or log of an interval entirely < 0)
gives [NaN, NaN], and every operation keeps NaN in both endpoints once it appears.
Decisions (`positive`, `negative`, `excludes_zero`, ...) are strict comparisons that are
False on NaN, so an undefined value can never support a claim.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

NINF = -np.inf
PINF = np.inf
MAX_FLOAT = float(np.finfo(float).max)
# products of this size or more with a power of two are exact (no subnormal result)
_MIN_EXACT = 2.0 ** -1020


def down(x):
    """The float just below x (one step): a lower bound for a correctly rounded result x."""
    return np.nextafter(x, NINF)


def up(x):
    """The float just above x (one step): an upper bound for a correctly rounded result x."""
    return np.nextafter(x, PINF)


def _sum_down(a, b):
    """A lower bound of a + b: the float sum when it is exact (TwoSum error 0), else one
    step down.  Exact sums are common (1 - 1/2 - 1/2, integers, sums with 0) and keeping
    them exact is what lets gamma >= 0 be shown on boxes that contain d."""
    s = a + b
    exact = (s - a == b) & (s - b == a)
    return np.where(exact, s, np.nextafter(s, NINF))


def _sum_up(a, b):
    s = a + b
    exact = (s - a == b) & (s - b == a)
    return np.where(exact, s, np.nextafter(s, PINF))


# ---------------------------------------------------------------------------------
# constants


def point(x):
    """The degenerate interval [x, x] of floats x (exact)."""
    x = np.asarray(x, dtype=float)
    return x, x


def rational(q: Fraction):
    """The tightest float interval containing the rational q (exact when q is a float)."""
    q = Fraction(q)
    try:
        f = float(q)  # int / int is correctly rounded in Python
    except OverflowError:
        return (np.float64(MAX_FLOAT), np.float64(PINF)) if q > 0 else (np.float64(NINF), np.float64(-MAX_FLOAT))
    if math.isinf(f):
        return (np.float64(MAX_FLOAT), np.float64(PINF)) if f > 0 else (np.float64(NINF), np.float64(-MAX_FLOAT))
    fq = Fraction(f)
    f = np.float64(f)
    if fq == q:
        return f, f
    if fq < q:
        return f, up(f)
    return down(f), f


# math.pi = 3.141592653589793115997... < pi = 3.141592653589793238462...; next float is above
PI = (np.float64(math.pi), np.nextafter(np.float64(math.pi), PINF))
# math.e = 2.718281828459045090795... < e = 2.718281828459045235360...
E = (np.float64(math.e), np.nextafter(np.float64(math.e), PINF))
HALF_PI = (np.float64(math.pi / 2), np.nextafter(np.float64(math.pi / 2), PINF))
TWO_PI = (np.float64(2 * math.pi), np.nextafter(np.float64(2 * math.pi), PINF))


# ---------------------------------------------------------------------------------
# the field operations


def neg(a):
    return -a[1], -a[0]


def add(a, b):
    return _sum_down(a[0], b[0]), _sum_up(a[1], b[1])


def sub(a, b):
    return _sum_down(a[0], -b[1]), _sum_up(a[1], -b[0])


def add_many(items):
    items = list(items)
    out = items[0]
    for b in items[1:]:
        out = add(out, b)
    return out


def _is_const(a) -> bool:
    return np.ndim(a[0]) == 0 and np.ndim(a[1]) == 0 and a[0] == a[1] and math.isfinite(float(a[0]))


def _scale(c: float, b):
    """c * B for an exact finite float c."""
    bl, bh = b
    if c == 0:
        z = np.zeros(np.broadcast(bl, bh).shape)
        nan = np.isnan(bl) | np.isnan(bh)
        return np.where(nan, np.nan, z), np.where(nan, np.nan, z)
    if c > 0:
        pl, ph = c * bl, c * bh
        lo_zero_ok, hi_zero_ok = bl >= 0, bh <= 0
    else:
        pl, ph = c * bh, c * bl
        lo_zero_ok, hi_zero_ok = bh <= 0, bl >= 0
    lo, hi = down(pl), up(ph)
    if math.frexp(c)[0] in (0.5, -0.5):
        # scaling by a power of two is exact unless the result leaves the normal range
        lo = np.where(np.isfinite(pl) & (np.abs(pl) >= _MIN_EXACT), pl, lo)
        hi = np.where(np.isfinite(ph) & (np.abs(ph) >= _MIN_EXACT), ph, hi)
    # a product that underflowed to 0 keeps the sign of its factors: exact sign, not -tiny
    zl = pl == 0
    if np.any(zl):
        lo = np.where(zl & lo_zero_ok, 0.0, lo)
    zh = ph == 0
    if np.any(zh):
        hi = np.where(zh & hi_zero_ok, 0.0, hi)
    return lo, hi


def mul(a, b):
    """All four endpoint products; rounding is monotone, so one outward step on the
    extreme rounded product bounds the extreme exact product.  fmin/fmax skip the NaN
    of 0 * inf (the product of 0 with any real is 0); when an operand is NaN every
    product is NaN and so are both endpoints."""
    if _is_const(a):
        return _scale(float(a[0]), b)
    if _is_const(b):
        return _scale(float(b[0]), a)
    al, ah = a
    bl, bh = b
    p1, p2, p3, p4 = al * bl, al * bh, ah * bl, ah * bh
    raw_lo = np.fmin(np.fmin(p1, p2), np.fmin(p3, p4))
    raw_hi = np.fmax(np.fmax(p1, p2), np.fmax(p3, p4))
    lo, hi = down(raw_lo), up(raw_hi)
    # the sign of a product of sign-definite factors is exact: where the extreme product
    # is 0 (an exact zero factor, or underflow) do not step past 0 if the sign is known
    zl = raw_lo == 0
    zh = raw_hi == 0
    if np.any(zl) or np.any(zh):
        # a factor that is exactly [0, 0] makes the product exactly 0
        zero = ((al == 0) & (ah == 0)) | ((bl == 0) & (bh == 0))
        nonneg = ((al >= 0) & (bl >= 0)) | ((ah <= 0) & (bh <= 0)) | zero
        nonpos = ((al >= 0) & (bh <= 0)) | ((ah <= 0) & (bl >= 0)) | zero
        lo = np.where(zl & nonneg, 0.0, lo)
        hi = np.where(zh & nonpos, 0.0, hi)
    return lo, hi


def mul_many(items):
    items = list(items)
    out = items[0]
    for b in items[1:]:
        out = mul(out, b)
    return out


def inv(a):
    """1 / X; an X containing 0 gives [-inf, inf] (no information about sign or size)."""
    lo, hi = a
    with np.errstate(divide="ignore", invalid="ignore"):
        rlo = down(1.0 / hi)
        rhi = up(1.0 / lo)
    straddle = (lo <= 0) & (hi >= 0)
    return np.where(straddle, NINF, rlo), np.where(straddle, PINF, rhi)


def div(a, b):
    return mul(a, inv(b))


def abs_(a):
    lo, hi = a
    # max(0, lo, -hi) is lo for X >= 0, -hi for X <= 0, 0 across 0; maximum keeps NaN
    return np.maximum(np.maximum(lo, -hi), 0.0), np.maximum(-lo, hi)


def sign(a):
    return np.sign(a[0]), np.sign(a[1])


def sqr_nonneg_pow(x, n, rounder):
    """x^n for x >= 0 (floats) by binary powering, every product rounded by `rounder`.
    x -> x^n is increasing on x >= 0, so rounding each partial product the same way
    gives a bound of the same side."""
    result = None
    base = x
    while n:
        if n & 1:
            result = base if result is None else rounder(result * base)
        n >>= 1
        if n:
            base = rounder(base * base)
    return result


def ipow(a, n: int):
    """X^n for an integer n >= 1: even powers are >= 0, odd powers increasing."""
    if n < 1:
        raise ValueError("ipow needs n >= 1")
    if n == 1:
        return a
    lo, hi = a
    if n % 2 == 0:
        alo, ahi = abs_(a)
        plo = sqr_nonneg_pow(alo, n, down)
        phi = sqr_nonneg_pow(ahi, n, up)
        return np.maximum(plo, 0.0), phi
    # odd: x^n = sign(x) |x|^n, increasing
    lo_mag = np.abs(lo)
    hi_mag = np.abs(hi)
    plo = np.where(lo >= 0, np.maximum(sqr_nonneg_pow(lo_mag, n, down), 0.0), -sqr_nonneg_pow(lo_mag, n, up))
    phi = np.where(hi >= 0, sqr_nonneg_pow(hi_mag, n, up), np.minimum(-sqr_nonneg_pow(hi_mag, n, down), 0.0))
    return plo, phi


def sqrt(a):
    """sqrt over the part of X in [0, inf) (domain clipped at 0); X entirely < 0 gives NaN."""
    lo, hi = a
    with np.errstate(invalid="ignore"):
        slo = np.maximum(down(np.sqrt(np.maximum(lo, 0.0))), 0.0)
        shi = up(np.sqrt(hi))
    empty = hi < 0
    return np.where(empty, np.nan, slo), np.where(empty, np.nan, shi)


# ---------------------------------------------------------------------------------
# set operations and decisions (all False on NaN)


def hull(a, b):
    return np.minimum(a[0], b[0]), np.maximum(a[1], b[1])


def positive(a):
    return (a[0] > 0) & (a[1] >= a[0])


def negative(a):
    return (a[1] < 0) & (a[1] >= a[0])


def nonnegative(a):
    return (a[0] >= 0) & (a[1] >= a[0])


def excludes_zero(a):
    return positive(a) | negative(a)


def contains(a, x):
    return (a[0] <= x) & (x <= a[1])


def width(a):
    return a[1] - a[0]
