"""The padded rounding of the interval engine, checked exactly with rationals.

The engine never steps with np.nextafter: it pads a correctly rounded result r by
fl(|r| 2^-52) (eta below 2^-1022) and keeps float sums that Fast2Sum shows to lie on
the right side of the exact sum.  These tests check the lemmas behind that (R1-R4 in
arith's docstring) on floats chosen to be hard (binade edges, subnormals, MAX, signed
zeros) and at random, with fractions.Fraction as the exact reference; they check that
a box's enclosure does not depend on the other boxes evaluated with it (the array-wide
shortcuts only choose between two computations of one formula); and that the exact
zeros the navigation search relies on survive (gamma >= 0 on boxes containing d).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import sympy

from certify.engines.interval import arith as A
from certify.engines.interval import elementary as T
from certify.engines.interval.backend import IntervalFunction, run_interval
from certify.expr.functions import DIST
from certify.expr.program import Instr, Program

MAX = A.MAX_FLOAT
ETA = A.ETA
TINY = A.TINY


def hard_floats(rng, n_random=4000):
    """Floats at binade edges (2^k and its neighbours), subnormals, MAX, zeros, random."""
    vals = [0.0, -0.0, ETA, 2 * ETA, 3 * ETA, TINY, TINY - ETA, TINY + ETA, MAX, np.nextafter(MAX, 0)]
    for k in list(range(-1074, -1000, 7)) + list(range(-1022, 1024, 37)) + [-1, 0, 1, 52, 53, 1023]:
        p = math.ldexp(1.0, k)
        vals += [p, np.nextafter(p, 0), np.nextafter(p, np.inf), 1.5 * p if k < 1023 else p]
    rnd = np.concatenate([rng.uniform(-10, 10, n_random // 2),
                          np.ldexp(rng.uniform(1, 2, n_random // 2), rng.integers(-1074, 1023, n_random // 2))])
    out = np.array([v for v in vals if math.isfinite(v)] + rnd.tolist())
    return np.concatenate([out, -out])


def below(bound: float, q: Fraction) -> bool:
    """bound <= q for a float bound that may be infinite."""
    return bound == -math.inf or (bound != math.inf and Fraction(bound) <= q)


def above(bound: float, q: Fraction) -> bool:
    return bound == math.inf or (bound != -math.inf and Fraction(bound) >= q)


def test_padding_lemma_r1_r3():
    """lo_round(r) <= pred(r) and hi_round(r) >= succ(r) for every finite r (R1); the
    nonnegative forms likewise (R3); zero is marked by exactly -+eta."""
    rng = np.random.default_rng(5)
    r = hard_floats(rng)
    with np.errstate(over="ignore"):
        lo, hi = A.lo_round(r.copy()), A.hi_round(r.copy())
    pred, succ = np.nextafter(r, -np.inf), np.nextafter(r, np.inf)
    assert np.all(lo <= pred) and np.all(hi >= succ)
    assert np.all((lo == -ETA) == (r == 0)) and np.all((hi == ETA) == (r == 0))
    # not wasteful: within a few steps of r (so the engine stays tight)
    finite = np.abs(r) < MAX / 4
    assert np.all(np.nextafter(np.nextafter(np.nextafter(pred, -np.inf), -np.inf), -np.inf)[finite] <= lo[finite])
    nn = np.abs(r)
    with np.errstate(over="ignore"):
        lo_n, hi_n = A.lo_nonneg(nn.copy()), A.hi_nonneg(nn.copy())
    assert np.all((lo_n <= np.nextafter(nn, -np.inf)) | (lo_n == 0)) and np.all(lo_n >= 0)
    assert np.all(hi_n >= np.nextafter(nn, np.inf))
    # sums need no eta (R2): below 2^-1022 a float sum is exact, and the pad of a sum
    # stays within one eta of it there; a zero sum stays exactly 0
    small = np.abs(r) < TINY
    slo, shi = A.lo_sum(r.copy()), A.hi_sum(r.copy())
    assert np.all(slo[small] <= r[small]) and np.all(slo[small] >= r[small] - ETA)
    assert np.all(shi[small] >= r[small]) and np.all(shi[small] <= r[small] + ETA)
    assert np.all(slo[r == 0] == 0) and np.all(shi[r == 0] == 0)
    assert np.all(slo[~small] <= pred[~small]) and np.all(shi[~small] >= succ[~small])


def test_overflowed_bounds_become_finite():
    """R4: an overflowed lower bound is MAX (or below), never +inf; -inf stays -inf."""
    big = np.array([MAX, MAX, -MAX, 1e308])
    with np.errstate(over="ignore"):
        lo, hi = A.add((big, big), (big, big))
        assert lo[0] <= MAX and np.isinf(hi[0]) and lo[2] == -np.inf
        lo, hi = A.mul((big, big), (np.full(4, 2.0), np.full(4, 3.0)))
        assert np.all(lo[[0, 1, 3]] <= MAX) and np.all(np.isfinite(lo[[0, 1, 3]]))
        lo, hi = A.mul(A.point(np.float64(3.0)), (big, big))
        assert np.all(np.isfinite(lo[[0, 1, 3]])) and np.isfinite(hi[2])
        lo, hi = A.inv((np.array([1e-320]), np.array([1e-320])))
        assert np.isfinite(lo[0]) and lo[0] > 0
        lo, hi = T.exp((np.array([800.0]), np.array([801.0])))
        assert np.isfinite(lo[0]) and lo[0] > 1e308


def _random_pairs(rng, n):
    a = hard_floats(rng, n)
    b = rng.permutation(a)
    # pairs meant to cancel, to round exactly half-way, and to be exact
    c = np.ldexp(rng.integers(1, 2**20, n).astype(float), rng.integers(-30, 30, n))
    d = -np.ldexp(rng.integers(1, 2**20, n).astype(float), rng.integers(-30, 30, n))
    e = np.ones(n) + np.ldexp(rng.integers(0, 2, n).astype(float) + 0.5, -52)
    return np.concatenate([a, c, c, e]), np.concatenate([b, d, -c * 0.75, np.full(n, 2.0**-53)])


def test_sums_are_bounds_and_keep_the_right_side_exactly():
    """lo <= a + b <= hi with Fraction arithmetic; a float sum on the right side of the
    exact sum (every exact sum) is kept as it is, every other one is moved off it."""
    rng = np.random.default_rng(11)
    a, b = _random_pairs(rng, 3000)
    with np.errstate(all="ignore"):
        s = a + b
        lo, hi = A.add((a, a), (b, b))
        dlo, dhi = A.sub((a, a), (-b, -b))
    assert np.array_equal(lo, dlo) and np.array_equal(hi, dhi)
    kept_lo = kept_hi = exact = 0
    for x, y, f, L, H in zip(a.tolist(), b.tolist(), s.tolist(), lo.tolist(), hi.tolist()):
        if not math.isfinite(f):
            assert L <= MAX
            continue
        q = Fraction(x) + Fraction(y)
        assert below(L, q) and above(H, q), (x, y)
        assert (L == f) == (Fraction(f) <= q)
        assert (H == f) == (Fraction(f) >= q)
        kept_lo += L == f
        kept_hi += H == f
        exact += Fraction(f) == q
    assert exact > 1000 and kept_lo > exact and kept_hi > exact  # the test data reaches every case


def test_products_and_quotients_against_fractions():
    rng = np.random.default_rng(12)
    a, b = _random_pairs(rng, 1500)
    with np.errstate(all="ignore"):
        plo, phi = A.mul((a, a), (b, b))
        qlo, qhi = A.div((a, a), (b, b))
    checked = 0
    for x, y, L, H, QL, QH in zip(a.tolist(), b.tolist(), plo.tolist(), phi.tolist(), qlo.tolist(), qhi.tolist()):
        p = Fraction(x) * Fraction(y)
        assert below(L, p) and above(H, p), (x, y)
        if y != 0:
            q = Fraction(x) / Fraction(y)
            assert below(QL, q) and above(QH, q), (x, y)
        checked += 1
    assert checked == a.size


def test_scaling_by_constants_against_fractions():
    rng = np.random.default_rng(13)
    x = hard_floats(rng, 2000)
    for c in (2.0, 0.5, -4.0, 2.0**-60, 2.0**900, 3.0, -0.1, 1e-300):
        with np.errstate(all="ignore"):
            lo, hi = A.mul(A.point(np.float64(c)), (x, x))
        for v, L, H in zip(x.tolist(), lo.tolist(), hi.tolist()):
            p = Fraction(c) * Fraction(v)
            assert below(L, p) and above(H, p), (c, v)
            if math.frexp(c)[0] in (0.5, -0.5) and Fraction(2.0**-1020) <= abs(p) <= Fraction(MAX):
                assert Fraction(L) == p == Fraction(H)  # a power of two scales exactly


def test_a_missing_pad_is_caught():
    """The exact check above fails for products that are not padded: the test can fail."""
    rng = np.random.default_rng(14)
    a, b = _random_pairs(rng, 500)
    with np.errstate(all="ignore"):
        raw = a * b
    bad = sum(1 for x, y, r in zip(a.tolist(), b.tolist(), raw.tolist())
              if math.isfinite(r) and Fraction(r) > Fraction(x) * Fraction(y))
    assert bad > 100


def test_a_box_does_not_depend_on_its_neighbours():
    """Each element's enclosure depends on its own operands only: the same boxes alone,
    and mixed with zeros, subnormals, infinities and NaN, give the same bits."""
    rng = np.random.default_rng(15)
    n = 3000
    c = rng.uniform(-5, 5, n)
    w = 10.0 ** rng.uniform(-12, 0, n)
    a = (c - w, c + w)
    b = (a[0][::-1] + 0.25, a[1][::-1] + 0.5)
    specials = np.array([0.0, -0.0, ETA, -ETA, TINY / 3, np.inf, -np.inf, np.nan, MAX, -MAX])
    sa = (np.concatenate([a[0], specials]), np.concatenate([a[1], np.abs(specials)]))
    sb = (np.concatenate([b[0], -np.abs(specials)]), np.concatenate([b[1], specials[::-1]]))
    three = A.rational(Fraction(3, 10))
    ops = [lambda p, q: A.add(p, q), lambda p, q: A.sub(p, q), lambda p, q: A.mul(p, q),
           lambda p, q: A.div(p, q), lambda p, q: A.sqr(p), lambda p, q: A.ipow(p, 3), lambda p, q: A.ipow(p, 4),
           lambda p, q: A.mul(three, p), lambda p, q: A.mul(A.point(np.float64(0.5)), p),
           lambda p, q: A.sqrt(p), lambda p, q: A.inv(q), lambda p, q: T.exp(p), lambda p, q: T.log(q),
           lambda p, q: T.cos(p), lambda p, q: T.atan2(p, q)]
    with np.errstate(all="ignore"):
        for i, op in enumerate(ops):
            alone = op(a, b)
            mixed = op(sa, sb)
            for j in (0, 1):
                assert np.array_equal(alone[j], mixed[j][:n], equal_nan=True), (i, j)
        f = IntervalFunction([sympy.Symbol("x") ** 2 * 3 - sympy.Symbol("y") / 7 + 1],
                             (sympy.Symbol("x"), sympy.Symbol("y")))
        lo = np.stack([a[0], b[0]], axis=1)
        hi = np.stack([a[1], b[1]], axis=1)
        one = f(lo, hi)
        parts = [f(lo[i:i + 7], hi[i:i + 7]) for i in range(0, n, 7)]
    assert np.array_equal(one[0], np.concatenate([p[0] for p in parts]))
    assert np.array_equal(one[1], np.concatenate([p[1] for p in parts]))


def test_exact_sums_keep_zero():
    """1 - 1/2 - 1/2 is [0, 0] on arrays; sums that are only nearly 0 are not, on the
    side where the float sum was rounded past the exact one."""
    one = (np.ones(4), np.ones(4))
    half = (np.full(4, 0.5), np.full(4, 0.5))
    lo, hi = A.sub(A.sub(one, half), half)
    assert np.all(lo == 0) and np.all(hi == 0)
    lo, hi = A.add(A.add(one, A.neg(half)), A.neg(half))
    assert np.all(lo == 0) and np.all(hi == 0)
    eps = (np.full(4, 2.0**-60), np.full(4, 2.0**-60))
    # 1 + 2^-60 rounds down to 1: 1 is a lower bound, the upper bound must move
    lo, hi = A.sub(A.add(one, eps), one)
    assert np.all(lo == 0) and np.all(hi >= 2.0**-60)
    # 1 - 2^-60 rounds up to 1: the claim "1 - 2^-60 - 1 >= 0" must not follow
    lo, hi = A.sub(A.sub(one, eps), one)
    assert np.all(lo <= -(2.0**-60)) and np.all(hi == 0)


def _gamma_function(system):
    return IntervalFunction([system.gamma], system.body_syms)


@pytest.mark.parametrize("spec", ["unicycle", "beads"])
def test_gamma_is_nonnegative_on_boxes_containing_d(spec):
    """The navigation search needs gamma >= 0 on every box around the destination d,
    including boxes with d on an edge or a corner; a known-false claim (gamma >= 2^-60
    there) must not follow from the enclosure."""
    from pathlib import Path

    from certify.system import load_system

    system = load_system(Path(__file__).resolve().parents[2] / "systems" / f"{spec}.toml")
    d = np.array([float(v) for v in system.destination])
    rng = np.random.default_rng(16)
    n = 4000
    below = 10.0 ** rng.uniform(-15, 0, (n, d.size))
    above = 10.0 ** rng.uniform(-15, 0, (n, d.size))
    corner = rng.random((n, d.size)) < 0.3  # d exactly on the box's boundary in some axes
    below = np.where(corner & (rng.random((n, d.size)) < 0.5), 0.0, below)
    above = np.where(corner & (below > 0), 0.0, above)
    lo, hi = d - below, d + above
    assert np.all(lo <= d) and np.all(d <= hi)
    glo, ghi = _gamma_function(system)(lo, hi)
    assert np.all(glo[:, 0] >= 0), glo[glo[:, 0] < 0][:5]
    assert np.all(ghi[:, 0] >= 0)
    shifted = IntervalFunction([system.gamma - sympy.Rational(1, 2**60)], system.body_syms)(lo, hi)
    assert not np.any(shifted[0][:, 0] >= 0)
    # the degenerate box {d}: gamma's enclosure contains 0 and nothing below it
    plo, phi = _gamma_function(system)(d[None, :], d[None, :])
    assert plo[0, 0] == 0.0 and phi[0, 0] >= 0.0


def test_repeated_register_is_a_square():
    """x * x in a program is one value squared: >= 0 even across 0, where the product of
    two independent copies would not be; and it encloses the true square."""
    x = sympy.Symbol("x")
    prog = Program(inputs=(x,), code=(Instr("var", (), 0), Instr("mul", (0, 0))), outputs=(1,))
    (lo, hi), = run_interval(prog, [np.array([-1.0, 2.0, -3.0])], [np.array([2.0, 3.0, -2.0])])
    assert lo[0] == 0.0 and hi[0] >= 4.0
    assert lo[1] <= 4.0 and 9.0 <= hi[1] and lo[1] > 3.9
    assert lo[2] <= 4.0 and 9.0 <= hi[2] and lo[2] > 3.9
    ilo, ihi = A.mul((np.array([-1.0]), np.array([2.0])), (np.array([-1.0]), np.array([2.0])))
    assert ilo[0] < 0  # the product of independent intervals keeps the negative part


def test_dist_gamma_form_keeps_the_exact_zero():
    """DIST(t) = (1 - cos t)/2 summed in sympy's normal form 1 - cos(a)/2 - cos(b)/2."""
    t1, t2 = sympy.symbols("t1 t2", real=True)
    g = DIST(t1) + DIST(t2 - sympy.Rational(3, 2))
    f = IntervalFunction([g], (t1, t2))
    lo, hi = f(np.array([[-1e-9, 1.5], [0.0, 1.5 - 1e-3]]), np.array([[1e-9, 1.5], [1e-3, 1.5]]))
    assert np.all(lo[:, 0] == 0.0) and np.all(hi[:, 0] > 0)
