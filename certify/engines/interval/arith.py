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
(R1) For finite r let e = fl(|r| 2^-52) if |r| >= 2^-1022 and e = eta otherwise.
     Then fl(r - e) <= pred(r) and fl(r + e) >= succ(r).  Proof: if 2^k <= |r| <
     2^(k+1) with k >= -1022, the gaps r - pred(r) and succ(r) - r are 2^(k-52) or
     2^(k-53); 2^(k-52) is in F, so monotonicity gives e >= fl(2^(k-52)) = 2^(k-52).
     If |r| < 2^-1022 both gaps are eta = e.  So r - e <= pred(r), which is in F, and
     fl(r - e) <= pred(r); the upper side is the mirror image.  (Rump, Zimmermann,
     Boldo, Melquiond, "Computing predecessor and successor in rounding to nearest",
     BIT 2009, pad by fl(fl(2^-53 (1 + 2^-52) |r|) + eta), mostly the exact neighbour;
     the wider 2^-52 keeps the common case to one product.)  For r = +-0 the bounds
     are -eta and eta exactly, and for no other r: the mark of a zero product.
(R2) If r = fl(a + b) has |r| < 2^-1022 (zero or subnormal), then a + b = r exactly:
     a + b is an integer multiple of eta, and |a + b| < 2^-1022 (else |r| >= 2^-1022
     by monotonicity), and every such multiple is in F.  So a sum needs no eta:
     fl(s -+ fl(|s| 2^-52)) bounds a + b.  Better, a float sum that Fast2Sum shows to
     lie on the right side of the exact sum (every exact sum, and about half of the
     others) is not padded at all (see _on_side): 1 - 1/2 - 1/2 stays [0, 0], sums of
     lower bounds >= 0 stay >= 0, and gamma = 1 - cos(t1)/2 - cos(t2 - d2)/2 keeps the
     lower bound 0 on boxes that contain d; this is what lets gamma >= 0 be shown there.
(R3) For 0 <= r finite: fl(fl(r (1 - 2^-52)) - eta) <= pred(r) and
     fl(fl(r (1 + 2^-52)) + eta) >= succ(r) (1 -+ 2^-52 are in F; for r >= 2^-1022,
     r 2^-52 is at least the gap as in R1; below, the eta term is the gap).  Results
     known to be >= 0 (squares, sqrt, powers of |x|) use these two-operation forms.
(R4) If fl(x) = +inf then x > MAX (MAX is in F): an overflowed lower bound is replaced
     by MAX before it is padded, an overflowed upper bound -inf by -MAX.

Every padded bound lies at or a step beyond the neighbour pred(r) or succ(r) of R0,
and none needs np.nextafter (about 20 times slower than a multiplication on numpy
arrays).  Each element's result depends on that element's operands only: the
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
# padding (R1-R4).  Each helper takes a freshly computed float result that it
# OVERWRITES (in place for float arrays, rebinding for scalars) and returns the bound:
# pass np.subtract(...) and the like, never an array that is still needed.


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


def _on_side(s, a, b, minus: bool, lower: bool):
    """Elementwise: s = fl(a + b) (fl(a - b) if minus) is already a lower bound
    (s <= a + b; an upper bound s >= a + b if not lower) of the exact sum.

    Fast2Sum (Dekker): for |a| >= |b|, z = fl(s - a) equals s - a exactly, so z <= b
    decides s <= a + b; for |b| >= |a|, w = fl(s - b) = s - b decides it by w <= a.
    When s <= a + b holds, monotone rounding gives z <= b and w <= a both, so asking
    both is exact: true precisely when s <= a + b.  (For a - b read -b: z <= -b is
    fl(a - s) >= b, and w = fl(s + b) <= a.)  Every exact sum passes both sides, so
    1 - 1/2 - 1/2 stays [0, 0]; inf - inf and NaN fail."""
    if minus:
        z = np.subtract(a, s)
        ok = np.greater_equal(z, b) if lower else np.less_equal(z, b)
        w = np.add(s, b, out=z) if _fresh(z) and z.shape == np.shape(s) else np.add(s, b)
    else:
        z = np.subtract(s, a)
        ok = np.less_equal(z, b) if lower else np.greater_equal(z, b)
        w = np.subtract(s, b, out=z) if _fresh(z) and z.shape == np.shape(s) else np.subtract(s, b)
    ok &= np.less_equal(w, a) if lower else np.greater_equal(w, a)
    return ok


def _sum_bound(s, kept, lower: bool):
    """s -+ fl(|s| 2^-52), except s itself where kept (None: nowhere), and s capped (R4).
    When no |s| is inf or NaN (one array-wide maximum) the cap is void and the mask is
    applied as an exact 0/1 factor; otherwise the same formula goes through np.where."""
    t = np.abs(s)
    k = 0 if kept is None else np.count_nonzero(kept)
    if _fresh(t) and _fresh(s) and _max_reduce(t, axis=None, initial=0.0) < PINF:
        np.multiply(t, ULP1, out=t)
        if k == t.size:
            return s
        if k:
            np.multiply(t, np.logical_not(kept), out=t)
        return np.subtract(s, t, out=s) if lower else np.add(s, t, out=s)
    s = cap_lo(s) if lower else cap_hi(s)
    e = np.abs(s) * ULP1
    if k:
        e = np.where(kept, 0.0, e)
    return s - e if lower else s + e


def lo_sum(s, a=None, b=None, minus: bool = False):
    """A lower bound of a + b (a - b if minus) from s = fl(a +- b), overwriting s: s
    itself where it is no more than the exact sum (given a and b, by _on_side: every
    exact sum, so every subnormal one, R2), else fl(s - fl(|s| 2^-52)) (R1, R2, R4);
    0 stays 0 either way."""
    return _sum_bound(s, None if a is None else _on_side(s, a, b, minus, True), True)


def hi_sum(s, a=None, b=None, minus: bool = False):
    """An upper bound of a + b (a - b if minus) from s = fl(a +- b), as lo_sum."""
    return _sum_bound(s, None if a is None else _on_side(s, a, b, minus, False), False)


def _round_gap(r, cap):
    """(r', e, zero): r' = cap(r) (R4), e >= the gaps from r' to its neighbours (R1),
    with e = fl(|r'| 2^-52) where |r'| >= 2^-1022 (enough there, by R1's proof) and
    e = eta below; zero tells whether some r is +-0.  Two array-wide extrema of |r| pick
    the one-product formula when every |r| is normal and finite (no cap needed then);
    the other path computes the same elementwise formula with masks."""
    t = np.abs(r)
    least = _fmin_reduce(t, axis=None, initial=PINF)
    if least >= TINY and _max_reduce(t, axis=None, initial=0.0) < PINF:
        if _fresh(t):
            return r, np.multiply(t, ULP1, out=t), False
        return r, t * ULP1, False
    r = cap(r)
    t = np.abs(r)
    return r, np.where(t < TINY, ETA, t * ULP1), not (least > 0)


def _lo_round_z(r):
    """lo_round(r) and whether some r was +-0 (the bound is then -eta there, exactly)."""
    r, e, zero = _round_gap(r, cap_lo)
    return _pad_lo(r, e), zero


def _hi_round_z(r):
    r, e, zero = _round_gap(r, cap_hi)
    return _pad_hi(r, e), zero


def lo_round(r):
    """A lower bound of x from r = fl(x), for any correctly rounded operation (R1, R4).
    The result is -eta exactly when r is +-0, and never -eta otherwise."""
    return _lo_round_z(r)[0]


def hi_round(r):
    """An upper bound of x from r = fl(x) (R1, R4); eta exactly when r is +-0."""
    return _hi_round_z(r)[0]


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
    """A + B: the endpoint sums, kept where Fast2Sum shows them on the right side of the
    exact sum (every exact sum), else padded (R2)."""
    return lo_sum(np.add(a[0], b[0]), a[0], b[0]), hi_sum(np.add(a[1], b[1]), a[1], b[1])


def sub(a, b):
    """A - B = [a_lo - b_hi, a_hi - b_lo], exact or padded as in add."""
    return (lo_sum(np.subtract(a[0], b[1]), a[0], b[1], minus=True),
            hi_sum(np.subtract(a[1], b[0]), a[1], b[0], minus=True))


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
    lo, zl = _lo_round_z(pl)
    hi, zh = _hi_round_z(ph)
    return (_scaled_zero(lo, lo_ok, -ETA) if zl else lo), (_scaled_zero(hi, hi_ok, ETA) if zh else hi)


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
    if not np.count_nonzero(z):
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
    lo, zl = _lo_round_z(raw_lo)
    hi, zh = _hi_round_z(raw_hi)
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
        if np.count_nonzero(straddle):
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
