"""Property tests of the interval primitives against python-flint arb at 200 bits.

Each hypothesis example draws a seed; a numpy generator then builds a large batch of
boxes from several families (ordinary, huge and tiny magnitudes, boxes straddling 0,
boxes at multiples of pi/2, the bump's x = 1, degenerate boxes) and three points per box
(both endpoints and an interior point).  The claim checked: arb's value at every point
lies in the box's enclosure (arb comparisons are rigorous: `v < lo` is True only when
certain).  Every pair is counted; the module asserts more than 10^6 pairs overall.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from flint import arb, ctx, fmpq
from hypothesis import given, settings
from hypothesis import strategies as st

from certify.engines.interval import arith as A
from certify.engines.interval import elementary as T
from certify.engines.interval.bump import bump_n
from certify.expr.functions import bump_poly

BATCH = 6000
EXAMPLES = 4
PAIRS = {"count": 0}
RAN: set[str] = set()  # the tests of this module that ran in this process


@pytest.fixture(autouse=True)
def _record_ran(request):
    yield
    RAN.add(request.node.originalname)

SETTINGS = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None)
SEEDS = st.integers(min_value=0, max_value=2**32 - 1)


# ---------------------------------------------------------------------------------
# box families


def _mag(rng, n, lo_exp, hi_exp):
    return 10.0 ** rng.uniform(lo_exp, hi_exp, n)


def _sign(rng, n):
    return np.where(rng.random(n) < 0.5, -1.0, 1.0)


def family(rng, n, kind):
    """(lo, hi) float arrays of n boxes of one family."""
    if kind == "unit":
        c = rng.uniform(-4, 4, n)
        w = _mag(rng, n, -14, 0.5)
    elif kind == "huge":
        c = _sign(rng, n) * _mag(rng, n, 15, 307)
        w = np.abs(c) * _mag(rng, n, -15, -1)
    elif kind == "tiny":
        c = _sign(rng, n) * _mag(rng, n, -322, -290)
        w = np.abs(c) * _mag(rng, n, -3, 0)
    elif kind == "straddle":
        lo = -_mag(rng, n, -12, 2)
        hi = _mag(rng, n, -12, 2)
        return lo, hi
    elif kind == "halfpi":
        j = rng.integers(-40, 41, n)
        c = j * (math.pi / 2) + _sign(rng, n) * _mag(rng, n, -17, -4)
        w = _mag(rng, n, -16, -3)
    elif kind == "near_one":
        c = 1.0 + _sign(rng, n) * _mag(rng, n, -16, -0.5)
        w = _mag(rng, n, -17, -1)
    elif kind == "point":
        c = _sign(rng, n) * _mag(rng, n, -5, 3)
        return c, c.copy()
    elif kind == "wide":
        return -_mag(rng, n, 0, 4), _mag(rng, n, 0, 4)
    elif kind == "positive":
        c = _mag(rng, n, -300, 300)
        w = c * _mag(rng, n, -16, 0)
        return c, c + w
    elif kind == "zero_end":
        hi = _mag(rng, n, -8, 2)
        lo = np.zeros(n)
        flip = rng.random(n) < 0.5
        return np.where(flip, -hi, lo), np.where(flip, 0.0, hi)
    else:
        raise ValueError(kind)
    lo, hi = c - w / 2, c + w / 2
    return np.minimum(lo, hi), np.maximum(lo, hi)


def boxes(rng, n, kinds):
    per = n // len(kinds)
    parts = [family(rng, per, k) for k in kinds]
    lo = np.concatenate([p[0] for p in parts])
    hi = np.concatenate([p[1] for p in parts])
    perm = rng.permutation(lo.size)
    return lo[perm], hi[perm]


def points(rng, lo, hi):
    """Three points per box: lo, hi, and an interior point (clipped into the box)."""
    t = rng.random(lo.size)
    with np.errstate(all="ignore"):
        mid = np.clip(lo + t * (hi - lo), lo, hi)
    mid = np.where(np.isfinite(mid), mid, lo)
    return [lo, hi, mid]


# ---------------------------------------------------------------------------------
# the checker


def check(enclosure, reference, arg_boxes, arg_points, least=0.5):
    """Count (box, point) pairs; return the violations (arb value certainly outside).

    Every call must check at least `least` of its pairs (the rest fall outside the
    function's domain), so the count each test contributes does not depend on which
    process ran the module's other tests."""
    ctx.prec = 200
    lo, hi = enclosure
    lo = np.broadcast_to(lo, arg_boxes[0][0].shape)
    hi = np.broadcast_to(hi, arg_boxes[0][0].shape)
    bad = []
    checked = 0
    n_points = len(arg_points[0])
    for j in range(n_points):
        cols = [p[j].tolist() for p in arg_points]
        for i, (L, H) in enumerate(zip(lo.tolist(), hi.tolist())):
            xs = [c[i] for c in cols]
            v = reference(*[arb(x) for x in xs])
            if v is None or not v.is_finite():
                continue  # outside the function's domain at this point
            PAIRS["count"] += 1
            if math.isnan(L) or math.isnan(H):
                bad.append((xs, L, H, v))
                continue
            if (L != -math.inf and v < L) or (H != math.inf and v > H):
                bad.append((xs, L, H, v))
            checked += 1
    assert checked >= least * n_points * lo.size, (checked, n_points * lo.size)
    return bad


def run_unary(seed, kinds, op, reference):
    rng = np.random.default_rng(seed)
    lo, hi = boxes(rng, BATCH, kinds)
    enc = op((lo, hi))
    bad = check(enc, reference, [(lo, hi)], [points(rng, lo, hi)])
    assert not bad, bad[:5]


def run_binary(seed, kinds_a, kinds_b, op, reference):
    rng = np.random.default_rng(seed)
    alo, ahi = boxes(rng, BATCH, kinds_a)
    blo, bhi = boxes(rng, BATCH, kinds_b)
    enc = op((alo, ahi), (blo, bhi))
    bad = check(enc, reference, [(alo, ahi), (blo, bhi)], [points(rng, alo, ahi), points(rng, blo, bhi)])
    assert not bad, bad[:5]


ALL = ["unit", "huge", "tiny", "straddle", "halfpi", "near_one", "point", "wide", "zero_end"]


def _safe(fn):
    def ref(*xs):
        try:
            return fn(*xs)
        except (ZeroDivisionError, ValueError):
            return None
    return ref


# ---------------------------------------------------------------------------------
# the field operations, powers, abs, sign


@SETTINGS
@given(SEEDS)
def test_add_sub_neg(seed):
    run_binary(seed, ALL, ALL, A.add, lambda x, y: x + y)
    run_binary(seed + 1, ALL, ALL, A.sub, lambda x, y: x - y)
    run_unary(seed, ALL, A.neg, lambda x: -x)


@SETTINGS
@given(SEEDS)
def test_mul(seed):
    run_binary(seed, ALL, ALL, A.mul, lambda x, y: x * y)


@SETTINGS
@given(SEEDS)
def test_mul_by_constant(seed):
    rng = np.random.default_rng(seed)
    for c in (0.0, 0.5, -0.5, 3.0, -1e-300, 1e300):
        lo, hi = boxes(rng, BATCH // 6, ALL)
        enc = A.mul(A.point(np.float64(c)), (lo, hi))
        bad = check(enc, lambda x, c=c: arb(c) * x, [(lo, hi)], [points(rng, lo, hi)])
        assert not bad, bad[:5]


@SETTINGS
@given(SEEDS)
def test_inv_div(seed):
    run_unary(seed, ALL, A.inv, _safe(lambda x: None if x.is_zero() else 1 / x))
    run_binary(seed + 7, ALL, ALL, A.div, _safe(lambda x, y: None if y.is_zero() else x / y))


@SETTINGS
@given(SEEDS, st.integers(min_value=2, max_value=9))
def test_ipow(seed, n):
    run_unary(seed, ALL, lambda a: A.ipow(a, n), lambda x: x**n)


@SETTINGS
@given(SEEDS)
def test_sqrt_abs_sign(seed):
    run_unary(seed, ALL + ["positive"], A.sqrt, lambda x: None if x < 0 else x.sqrt())
    run_unary(seed + 1, ALL, A.abs_, lambda x: abs(x))
    run_unary(seed + 2, ALL, A.sign, lambda x: arb(0) if x.is_zero() else (arb(1) if x > 0 else arb(-1)))


# ---------------------------------------------------------------------------------
# transcendental functions


@SETTINGS
@given(SEEDS)
def test_exp_log(seed):
    run_unary(seed, ALL, T.exp, lambda x: x.exp())
    run_unary(seed + 1, ALL + ["positive"], T.log, lambda x: x.log() if x > 0 else None)


@SETTINGS
@given(SEEDS)
def test_sin_cos(seed):
    kinds = ["unit", "halfpi", "halfpi", "straddle", "wide", "point", "tiny", "huge"]
    run_unary(seed, kinds, T.sin, lambda x: x.sin())
    run_unary(seed + 1, kinds, T.cos, lambda x: x.cos())


@SETTINGS
@given(SEEDS)
def test_tan(seed):
    kinds = ["unit", "halfpi", "halfpi", "straddle", "point", "tiny"]
    run_unary(seed, kinds, T.tan, lambda x: x.tan())


@SETTINGS
@given(SEEDS)
def test_atan2(seed):
    kinds = ["unit", "straddle", "zero_end", "point", "tiny", "huge", "halfpi"]
    run_binary(seed, kinds, kinds, T.atan2,
               lambda y, x: None if (y.is_zero() and x.is_zero()) else arb.atan2(y, x))


@SETTINGS
@given(SEEDS, st.sampled_from([Fraction(1, 3), Fraction(-2, 3), Fraction(5, 2), Fraction(-1, 2)]))
def test_qpow(seed, q):
    ref_q = arb(fmpq(q.numerator, q.denominator))
    run_unary(seed, ["unit", "positive", "zero_end", "point", "straddle"], lambda a: T.qpow(a, q),
              lambda x: None if x < 0 or (x.is_zero() and q < 0) else (arb(0) if x.is_zero() else x**ref_q))


@SETTINGS
@given(SEEDS)
def test_pow(seed):
    run_binary(seed, ["positive", "unit"], ["unit", "point", "straddle"], T.pow_,
               lambda x, y: (x.log() * y).exp() if x > 0 else None)


def _arb_bump(n):
    coeffs = bump_poly(n)

    def ref(x):
        if x >= 1:
            return arb(0)
        if not x < 1:
            return None
        u = 1 / (1 - x)
        poly = arb(0)
        for c in reversed(coeffs):
            poly = poly * u + c
        return (1 - u).exp() * poly
    return ref


@SETTINGS
@given(SEEDS, st.integers(min_value=0, max_value=3))
def test_bump(seed, n):
    run_unary(seed, ["near_one", "near_one", "unit", "straddle", "point", "wide", "huge"],
              lambda a: bump_n(a, n), _arb_bump(n))


# ---------------------------------------------------------------------------------
# constants, NaN discipline, tightness that the engines rely on


def test_constants_enclose():
    ctx.prec = 200
    for (lo, hi), ref in ((A.PI, arb.pi()), (A.E, arb(1).exp())):
        assert lo < ref < hi
        assert np.nextafter(lo, np.inf) == hi  # one ulp wide
    for q in (Fraction(1, 3), Fraction(-7, 10), Fraction(10**400, 3), Fraction(1, 10**400), Fraction(5)):
        lo, hi = A.rational(q)
        exact = arb(fmpq(q.numerator, q.denominator))
        assert not (exact < float(lo)) and not (exact > float(hi))
    assert A.rational(Fraction(5)) == (5.0, 5.0)


def test_nan_propagates_to_both_endpoints():
    nan = (np.array([np.nan]), np.array([np.nan]))
    one = (np.array([1.0]), np.array([2.0]))
    zero = (np.array([0.0]), np.array([0.0]))
    results = [A.add(nan, one), A.mul(nan, one), A.mul(one, nan), A.mul(nan, zero), A.inv(nan), A.abs_(nan),
               A.ipow(nan, 2), A.ipow(nan, 3), A.sqrt(nan), T.exp(nan), T.log(nan), T.sin(nan), T.cos(nan),
               T.tan(nan), T.atan2(nan, one), T.atan2(one, nan), bump_n(nan, 1), T.qpow(nan, Fraction(1, 3))]
    for lo, hi in results:
        assert np.isnan(lo).all() and np.isnan(hi).all()
    # domain errors
    neg = (np.array([-2.0]), np.array([-1.0]))
    for lo, hi in (A.sqrt(neg), T.log(neg), T.log(zero)):
        assert np.isnan(lo).all() and np.isnan(hi).all()
    assert not A.positive(nan).any() and not A.negative(nan).any() and not A.nonnegative(nan).any()


def test_inv_of_interval_with_zero_is_unbounded():
    lo, hi = A.inv((np.array([-1.0, 0.0, 2.0]), np.array([1.0, 3.0, 4.0])))
    assert lo[0] == -np.inf and hi[0] == np.inf and lo[1] == -np.inf and hi[1] == np.inf
    assert lo[2] <= 0.25 and 0.5 <= hi[2] and (hi[2] - 0.5) + (0.25 - lo[2]) < 1e-15


def test_exact_zeros_are_kept():
    # sums that are exactly 0 and products with an exact 0 factor stay >= 0 (gamma >= 0 tags)
    one = (np.array([1.0]), np.array([1.0]))
    lo, _ = A.sub(one, one)
    assert lo[0] == 0.0
    sq = A.ipow((np.array([-1.0]), np.array([2.0])), 2)
    assert sq[0][0] == 0.0
    prod = A.mul(sq, (np.array([0.5]), np.array([3.0])))
    assert prod[0][0] == 0.0
    half = A.mul(A.point(np.float64(0.5)), A.sub(one, T.cos((np.array([-0.1]), np.array([0.1])))))
    assert half[0][0] == 0.0
    # an underflowed product of opposite signs must not be rounded to 0 from below
    tiny = (np.array([-1e-200]), np.array([-1e-200]))
    pos = (np.array([1e-200]), np.array([1e-200]))
    lo, hi = A.mul(tiny, pos)
    assert lo[0] < 0 and hi[0] >= 0


def test_trig_extrema_and_tightness():
    lo, hi = T.sin((np.array([1.0]), np.array([2.0])))
    assert hi[0] == 1.0 and abs(lo[0] - math.sin(1.0)) < 1e-13
    lo, hi = T.cos((np.array([3.0]), np.array([3.3])))
    assert lo[0] == -1.0
    lo, hi = T.cos((np.array([0.1]), np.array([0.2])))
    assert hi[0] < 1.0 and hi[0] - lo[0] < 0.02
    lo, hi = T.tan((np.array([1.5]), np.array([1.6])))
    assert lo[0] == -np.inf and hi[0] == np.inf
    lo, hi = T.atan2((np.array([-1e-9]), np.array([1e-9])), (np.array([-2.0]), np.array([-1.0])))
    assert lo[0] <= -3.14 and hi[0] >= 3.14
    lo, hi = T.atan2((np.array([0.0]), np.array([1.0])), (np.array([-2.0]), np.array([-1.0])))
    assert lo[0] > 1.5 and hi[0] >= math.pi


def test_bump_is_finite_and_tight_near_one():
    x = np.array([1 - 1e-3, 1 - 1e-9, 1 - 2**-53, 1.0, 1.5])
    for n in range(4):
        lo, hi = bump_n((x, x), n)
        assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))
        assert np.all(hi - lo <= 2e-300)  # within the tail band, 0 at and beyond 1
        assert lo[-1] == hi[-1] == 0.0 and lo[-2] == hi[-2] == 0.0
    lo, hi = bump_n((np.array([0.9]), np.array([0.9])), 0)
    assert lo[0] <= math.exp(-9.0) <= hi[0] and hi[0] - lo[0] < 1e-17
    lo, hi = bump_n((np.array([0.0]), np.array([0.0])), 0)
    assert lo[0] <= 1.0 <= hi[0] and hi[0] - lo[0] < 1e-13
    lo, hi = bump_n((np.array([0.0]), np.array([0.0])), 1)
    assert lo[0] <= -1.0 <= hi[0]


def test_a_wrong_enclosure_is_caught():
    """The checker itself must fail on a known-false enclosure (sin without its maximum)."""
    lo = np.array([1.0])
    hi = np.array([2.0])
    wrong = (np.sin(lo), np.sin(hi))  # misses sin(pi/2) = 1 and the ordering
    bad = check(wrong, lambda x: x.sin(), [(lo, hi)], [[np.array([1.5707963267948966])]])
    assert bad


def test_enough_pairs_were_checked(request):
    # runs last in this module (pytest keeps file order): the total over all primitives,
    # meaningful only when this process ran every test of the module (pytest-xdist may
    # split them; each call of check() then still asserts its own share)
    others = {name for name in globals() if name.startswith("test_")} - {request.node.name, "test_many_more_pairs"}
    if not others <= RAN:
        pytest.skip("run with the whole module in one process to count pairs")
    assert PAIRS["count"] >= 1_000_000, PAIRS["count"]


@pytest.mark.slow
def test_many_more_pairs():
    """The same checks over 40 more seeds per primitive (about 10^7 pairs)."""
    unit = ["unit", "straddle", "point", "tiny", "huge", "halfpi", "zero_end", "wide"]
    for seed in range(1000, 1040):
        run_binary(seed, ALL, ALL, A.add, lambda x, y: x + y)
        run_binary(seed, ALL, ALL, A.mul, lambda x, y: x * y)
        run_binary(seed, ALL, ALL, A.div, _safe(lambda x, y: None if y.is_zero() else x / y))
        run_unary(seed, ALL, lambda a, seed=seed: A.ipow(a, 3 + seed % 5), lambda x, seed=seed: x ** (3 + seed % 5))
        run_unary(seed, ALL + ["positive"], A.sqrt, lambda x: None if x < 0 else x.sqrt())
        run_unary(seed, ALL, T.exp, lambda x: x.exp())
        run_unary(seed, ALL + ["positive"], T.log, lambda x: x.log() if x > 0 else None)
        run_unary(seed, unit, T.sin, lambda x: x.sin())
        run_unary(seed, unit, T.cos, lambda x: x.cos())
        run_unary(seed, unit, T.tan, lambda x: x.tan())
        run_binary(seed, unit, unit, T.atan2, lambda y, x: None if (y.is_zero() and x.is_zero()) else arb.atan2(y, x))
        run_unary(seed, ["near_one", "unit", "straddle", "wide"], lambda a, seed=seed: bump_n(a, seed % 4),
                  _arb_bump(seed % 4))
