"""Outward-rounded interval arithmetic on numpy arrays: the IEEE-exact operations.

An interval is a pair (lo, hi) of float64 arrays (or scalars) that broadcast together;
it stands for every real x with lo <= x <= hi, endpoints possibly infinite.  The claim
of every operation f here: for all x_i in X_i, f(x_1, ...) lies in f(X_1, ...).

Rounding.  + - * / and sqrt are correctly rounded in IEEE 754 binary64 (round to
nearest, ties to even; the mode is never changed).  Write F for the floats, fl for
rounding to nearest, eta = 2^-1074 for the smallest subnormal and pred(r), succ(r) for
the neighbours of r in F.  fl is monotone and fixes F, which gives:

(R0) If r = fl(x) is finite, then pred(r) <= x <= succ(r).  (x < pred(r) would give
     fl(x) <= fl(pred(r)) = pred(r) < r.)
(R1) For finite r let e = fl(fl(|r| 2^-52) + eta).  Then fl(r - e) <= pred(r) and
     fl(r + e) >= succ(r).  Proof: if 2^k <= |r| < 2^(k+1) with k >= -1022, the gaps
     r - pred(r) and succ(r) - r are 2^(k-52) or 2^(k-53); 2^(k-52) is in F, so
     monotonicity gives fl(|r| 2^-52) >= 2^(k-52) and e >= 2^(k-52).  If |r| < 2^-1022
     the gaps are eta <= fl(0 + eta) <= e.  So r - e <= pred(r), which is in F, and
     fl(r - e) <= pred(r); the upper side is the mirror image.  (Rump, Zimmermann,
     Boldo, Melquiond, "Computing predecessor and successor in rounding to nearest",
     BIT 2009, use 2^-53 (1 + 2^-52) where this uses the simpler, wider 2^-52.)
(R2) If r = fl(a + b) has |r| < 2^-1022 (zero or subnormal), then a + b = r exactly:
     a + b is an integer multiple of eta, and |a + b| < 2^-1022 (else |r| >= 2^-1022
     by monotonicity), and every such multiple is in F.  So a sum needs no eta:
     fl(s -+ fl(|s| 2^-52)) bounds a + b, and a sum that rounds to 0 stays exactly 0
     (1 - 1 = [0, 0]; a sum of lower bounds >= 0 is >= 0).  This is what lets
     gamma >= 0 be shown on boxes that contain d.
(R3) For 0 <= r finite: fl(fl(r (1 - 2^-52)) - eta) <= pred(r) and
     fl(fl(r (1 + 2^-52)) + eta) >= succ(r) (1 -+ 2^-52 are in F; for r >= 2^-1022,
     r 2^-52 is at least the gap as in R1; below, the eta term is the gap).  Results
     known to be >= 0 (squares, sqrt, powers of |x|) use these two-operation forms.
(R4) If fl(x) = +inf then x > MAX (MAX is in F): an overflowed lower bound is replaced
     by MAX before it is padded, an overflowed upper bound -inf by -MAX.

Every padded result is therefore at most one step beyond the nearest-rounding result
from R0, and never needs np.nextafter (about 20 times slower than a multiplication on
numpy arrays).  Each element's result depends on that element's operands only: the
array-wide tests below (maxima, "any zero?") only choose between two computations of
the same elementwise formula, so enclosures do not depend on how boxes are batched.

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
ETA = 2.0 ** -1074
TINY = 2.0 ** -1022
ULP1 = 2.0 ** -52
_SHRINK = 1.0 - ULP1
_GROW = 1.0 + ULP1
# products of this size or more with a power of two are exact (no subnormal result):
# |fl(c b)| >= 2^-1020 > 2^-1022 forces |c b| >= 2^-1022, and c b has b's significand
_MIN_EXACT = 2.0 ** -1020

_max_reduce = np.maximum.reduce
_min_reduce = np.minimum.reduce
_fmin_reduce = np.fmin.reduce


def down(x):
    """The float just below x (one step): a lower bound for a correctly rounded result x."""
    return np.nextafter(x, NINF)


def up(x):
    """The float just above x (one step): an upper bound for a correctly rounded result x."""
    return np.nextafter(x, PINF)


# ---------------------------------------------------------------------------------
# padding (R1-R4).  Each helper takes a freshly computed float result that it may
# overwrite (in place for float arrays, rebinding for scalars) and returns the bound.


def _fresh(x) -> bool:
    return type(x) is np.ndarray and x.dtype.char == "d"


def cap_lo(r):
    """min(r, MAX) (R4); NaN stays NaN.  The array-wide maximum skips the elementwise
    pass in the usual case of no +inf (and sends NaN to the elementwise pass)."""
    if _max_reduce(r, axis=None, initial=NINF) < PINF:
        return r
    return np.minimum(r, MAX_FLOAT)


def cap_hi(r):
    """max(r, -MAX) (R4); NaN stays NaN."""
    if _min_reduce(r, axis=None, initial=PINF) > NINF:
        return r
    return np.maximum(r, -MAX_FLOAT)


def _pad_lo(r, t):
    """r - t, overwriting r when it is a float array."""
    if _fresh(r):
        return np.subtract(r, t, out=r)
    return r - t


def _pad_hi(r, t):
    if _fresh(r):
        return np.add(r, t, out=r)
    return r + t


def _gap(r, with_eta: bool):
    """fl(|r| 2^-52) (+ eta): at least the gap from r to its neighbours (R1)."""
    t = np.abs(r)
    if _fresh(t):
        np.multiply(t, ULP1, out=t)
        if with_eta:
            np.add(t, ETA, out=t)
        return t
    t = t * ULP1
    return t + ETA if with_eta else t


def lo_sum(s):
    """A lower bound of a + b from s = fl(a + b) (R2, R4): exact when s is 0 or subnormal."""
    s = cap_lo(s)
    return _pad_lo(s, _gap(s, False))


def hi_sum(s):
    """An upper bound of a + b from s = fl(a + b) (R2, R4)."""
    s = cap_hi(s)
    return _pad_hi(s, _gap(s, False))


def lo_round(r):
    """A lower bound of x from r = fl(x), for any correctly rounded operation (R1, R4).
    The result is -eta exactly when r is +-0, and never -eta otherwise."""
    r = cap_lo(r)
    return _pad_lo(r, _gap(r, True))


def hi_round(r):
    """An upper bound of x from r = fl(x) (R1, R4); eta exactly when r is +-0."""
    r = cap_hi(r)
    return _pad_hi(r, _gap(r, True))


def lo_nonneg(r):
    """A lower bound >= 0 of x >= 0 from r = fl(x) (R3, R4)."""
    r = cap_lo(r)
    if _fresh(r):
        np.multiply(r, _SHRINK, out=r)
        np.subtract(r, ETA, out=r)
        return np.maximum(r, 0.0, out=r)
    return np.maximum(r * _SHRINK - ETA, 0.0)


def hi_nonneg(r):
    """An upper bound of x >= 0 from r = fl(x) (R3; +inf stays +inf)."""
    if _fresh(r):
        np.multiply(r, _GROW, out=r)
        return np.add(r, ETA, out=r)
    return r * _GROW + ETA


def _has_zero(x) -> bool:
    """Some element of x is +-0 (NaN elements are skipped: they carry no bound to fix)."""
    return not (_fmin_reduce(np.abs(x), axis=None, initial=PINF) > 0)


def _put(x, mask, value):
    """x with value where mask (x is a fresh result, overwritten when it is an array)."""
    if _fresh(x) and x.shape == np.shape(mask):
        np.copyto(x, value, where=mask)
        return x
    return np.where(mask, value, x)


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
    """A + B: the endpoint sums, padded by R2 (exact zeros stay exact)."""
    return lo_sum(np.add(a[0], b[0])), hi_sum(np.add(a[1], b[1]))


def sub(a, b):
    """A - B = [a_lo - b_hi, a_hi - b_lo], padded by R2."""
    return lo_sum(np.subtract(a[0], b[1])), hi_sum(np.subtract(a[1], b[0]))


def add_many(items):
    items = list(items)
    out = items[0]
    for b in items[1:]:
        out = add(out, b)
    return out


def _is_const(a) -> bool:
    return np.ndim(a[0]) == 0 and np.ndim(a[1]) == 0 and a[0] == a[1] and math.isfinite(float(a[0]))


def _scale(c: float, b):
    """c * B for an exact finite float c: [c b_lo, c b_hi] (swapped for c < 0), padded by
    R1, except that a power of two c gives exact products of size >= 2^-1020; a product
    that is 0 keeps the sign its factors fix (0 exactly when b's endpoint is 0)."""
    bl, bh = b
    if c == 0:
        z = np.zeros(np.broadcast(bl, bh).shape)
        nan = np.isnan(bl) | np.isnan(bh)
        return np.where(nan, np.nan, z), np.where(nan, np.nan, z)
    if c > 0:
        pl, ph = np.multiply(c, bl), np.multiply(c, bh)
        lo_ok, hi_ok = (lambda: bl >= 0), (lambda: bh <= 0)
    else:
        pl, ph = np.multiply(c, bh), np.multiply(c, bl)
        lo_ok, hi_ok = (lambda: bh <= 0), (lambda: bl >= 0)
    if math.frexp(c)[0] in (0.5, -0.5):
        return _scaled_exact(pl, lo_ok, -1.0), _scaled_exact(ph, hi_ok, 1.0)
    return _scaled_zero(lo_round(pl), lo_ok, -ETA), _scaled_zero(hi_round(ph), hi_ok, ETA)


def _scaled_exact(p, zero_ok, side: float):
    """The bound on side -1 (lower) or +1 (upper) of c * src from p = fl(c * src), c a
    power of two: p itself where |p| is in [2^-1020, MAX], else padded."""
    t = np.abs(p)
    if _fmin_reduce(t, axis=None, initial=PINF) >= _MIN_EXACT and _max_reduce(t, axis=None, initial=0.0) <= MAX_FLOAT:
        return p
    exact = (t >= _MIN_EXACT) & (t <= MAX_FLOAT)
    if side < 0:
        padded = _scaled_zero(lo_round(p + 0.0), zero_ok, -ETA)
    else:
        padded = _scaled_zero(hi_round(p + 0.0), zero_ok, ETA)
    return np.where(exact, p, padded)


def _scaled_zero(bound, zero_ok, signature: float):
    """Where the product rounded to 0 (the padded bound is then +-eta exactly, R1) and
    the factors fix its sign on this side, the bound is 0."""
    z = bound == signature
    if not np.any(z):
        return bound
    return _put(bound, z & zero_ok(), 0.0)


def mul(a, b):
    """All four endpoint products; rounding is monotone, so the extreme rounded product
    is the rounding of the extreme exact product and one pad (R1) bounds it.  fmin/fmax
    skip the NaN of 0 * inf (the product of 0 with any real is 0); when an operand is
    NaN every product is NaN and so are both endpoints."""
    if _is_const(a):
        return _scale(float(a[0]), b)
    if _is_const(b):
        return _scale(float(b[0]), a)
    al, ah = a
    bl, bh = b
    p1, p2, p3, p4 = np.multiply(al, bl), np.multiply(al, bh), np.multiply(ah, bl), np.multiply(ah, bh)
    raw_lo = np.fmin(np.fmin(p1, p2), np.fmin(p3, p4))
    raw_hi = np.fmax(np.fmax(p1, p2), np.fmax(p3, p4))
    zl = _has_zero(raw_lo)
    zh = _has_zero(raw_hi)
    lo, hi = lo_round(raw_lo), hi_round(raw_hi)
    # the sign of a product of sign-definite factors is exact: where the extreme product
    # is 0 (an exact zero factor, or underflow; the pad is then -eta / +eta exactly) do
    # not step past 0 if the sign is known
    if zl or zh:
        # a factor that is exactly [0, 0] makes the product exactly 0
        zero = ((al == 0) & (ah == 0)) | ((bl == 0) & (bh == 0))
        if zl:
            nonneg = ((al >= 0) & (bl >= 0)) | ((ah <= 0) & (bh <= 0)) | zero
            lo = _put(lo, (lo == -ETA) & nonneg, 0.0)
        if zh:
            nonpos = ((al >= 0) & (bh <= 0)) | ((ah <= 0) & (bl >= 0)) | zero
            hi = _put(hi, (hi == ETA) & nonpos, 0.0)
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
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        rlo = lo_round(np.divide(1.0, hi))
        rhi = hi_round(np.divide(1.0, lo))
    # an X with lo > 0 throughout (or hi < 0 throughout) cannot straddle: skip the mask
    if not (_fmin_reduce(lo, axis=None, initial=PINF) > 0) and not (np.fmax.reduce(hi, axis=None, initial=NINF) < 0):
        straddle = (lo <= 0) & (hi >= 0)
        if np.any(straddle):
            rlo = _put(rlo, straddle, NINF)
            rhi = _put(rhi, straddle, PINF)
    return rlo, rhi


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


def sqr(a):
    """X^2 = [m^2, M^2] with m = max(lo, -hi, 0) the least and M = max(-lo, hi) the
    largest |x| on X; both products are >= 0 and padded by R3 (a box across 0 keeps
    the exact lower bound 0)."""
    lo, hi = a
    nhi = -hi
    m = np.maximum(np.maximum(lo, nhi), 0.0)
    big = np.maximum(-lo, hi)
    return lo_nonneg(m * m), hi_nonneg(big * big)


def ipow(a, n: int):
    """X^n for an integer n >= 1: even powers are >= 0, odd powers increasing."""
    if n < 1:
        raise ValueError("ipow needs n >= 1")
    if n == 1:
        return a
    if n == 2:
        return sqr(a)
    lo, hi = a
    if n % 2 == 0:
        alo, ahi = abs_(a)
        plo = sqr_nonneg_pow(alo, n, lo_nonneg)
        phi = sqr_nonneg_pow(ahi, n, hi_nonneg)
        return plo, phi
    # odd: x^n = sign(x) |x|^n is increasing; with P-, P+ the lower and upper bounds of
    # |x|^n, x^n >= P- for x >= 0 and x^n >= -P+ for x < 0: the smaller of the two
    # signed copies in either case (and the larger one bounds from above)
    lo_mag = np.abs(lo)
    hi_mag = np.abs(hi)
    plo = np.minimum(np.copysign(sqr_nonneg_pow(lo_mag, n, lo_nonneg), lo),
                     np.copysign(sqr_nonneg_pow(lo_mag, n, hi_nonneg), lo))
    phi = np.maximum(np.copysign(sqr_nonneg_pow(hi_mag, n, lo_nonneg), hi),
                     np.copysign(sqr_nonneg_pow(hi_mag, n, hi_nonneg), hi))
    return plo, phi


def sqrt(a):
    """sqrt over the part of X in [0, inf) (domain clipped at 0); X entirely < 0 gives NaN."""
    lo, hi = a
    with np.errstate(invalid="ignore"):
        # min(max(lo, 0), hi) is max(lo, 0) unless hi < 0, where it is hi: sqrt gives
        # NaN there for both endpoints (empty domain) without a mask
        slo = lo_nonneg(np.sqrt(np.minimum(np.maximum(lo, 0.0), hi)))
        shi = hi_nonneg(np.sqrt(hi))
    return slo, shi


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
