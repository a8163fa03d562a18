"""The interval backend on whole programs: enclosures contain arb's values, NaN discipline,
derivative programs, determinism."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import sympy
from flint import ctx

from certify.engines.arb_eval import run_arb
from certify.engines.interval.backend import IntervalFunction, run_interval
from certify.expr.functions import DIST, bump
from certify.expr.program import Program

x, y = sympy.symbols("x y", real=True)
EXPRS = [
    (x - sympy.Rational(7, 2)) ** 2 + y**2,
    sympy.sin(x) * sympy.cos(y) - DIST(x - y) + sympy.Rational(1, 4),
    sympy.exp(-x**2) * sympy.atan2(y, x + 3) + sympy.sqrt(x**2 + 1),
    bump((x**2 + y**2) / 2) + sympy.log(2 + sympy.cos(x * y)),
    x**5 - 3 * x * y**3 + 1 / (y**2 + 1) + sympy.pi * sympy.E,
    sympy.tan(x / 4) + sympy.Abs(y - 1) + (x**2 + 1) ** sympy.Rational(1, 3),
]


def _boxes(rng, n, width):
    c = rng.uniform(-2.5, 2.5, (n, 2))
    w = width * rng.random((n, 2))
    return c - w, c + w


def test_programs_enclose_arb_values():
    rng = np.random.default_rng(1)
    prog = Program.from_sympy(EXPRS, (x, y))
    lo, hi = _boxes(rng, 400, 0.3)
    outs = run_interval(prog, list(lo.T), list(hi.T))
    ctx.prec = 200
    checked = 0
    for i in range(lo.shape[0]):
        for t in (0.0, 1.0, rng.random()):
            p = lo[i] + t * (hi[i] - lo[i])
            vals = run_arb(prog, [Fraction(float(v)) for v in p])
            for (olo, ohi), v in zip(outs, vals):
                assert not (v < float(olo[i])) and not (v > float(ohi[i])), (p, v, olo[i], ohi[i])
                checked += 1
    assert checked == 400 * 3 * len(EXPRS)


def test_interval_function_matches_run_interval_and_is_deterministic():
    rng = np.random.default_rng(2)
    f = IntervalFunction(EXPRS, (x, y))
    lo, hi = _boxes(rng, 20000, 0.01)  # spans more than one chunk
    a = f(lo, hi)
    b = f(lo, hi)
    assert a[0].shape == (20000, len(EXPRS))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    outs = run_interval(f.program, list(lo.T), list(hi.T))
    for j, (olo, ohi) in enumerate(outs):
        assert np.array_equal(olo, a[0][:, j]) and np.array_equal(ohi, a[1][:, j])
    assert np.all(a[0] <= a[1])


def test_derivatives_enclose_finite_differences_direction():
    # d/dx of the second expression, lowered from sympy, encloses arb's value of the derivative
    e = EXPRS[1]
    de = sympy.diff(e, x)
    f = IntervalFunction([de], (x, y))
    prog = Program.from_sympy([de], (x, y))
    rng = np.random.default_rng(3)
    lo, hi = _boxes(rng, 200, 0.05)
    dlo, dhi = f(lo, hi)
    for i in range(200):
        p = 0.5 * (lo[i] + hi[i])
        v = run_arb(prog, [Fraction(float(q)) for q in p])[0]
        assert not (v < float(dlo[i, 0])) and not (v > float(dhi[i, 0]))


def test_domain_errors_give_nan_and_no_claim():
    f = IntervalFunction([sympy.sqrt(x - 5) + y, sympy.log(x - 5)], (x, y))
    lo, hi = f(np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]]))
    assert np.isnan(lo).all() and np.isnan(hi).all()


def test_bump_composite_is_finite_at_its_edge():
    f = IntervalFunction([bump(x) * y], (x, y))
    lo, hi = f(np.array([[0.999999, 1.0], [1.0, -2.0]]), np.array([[1.000001, 2.0], [3.0, 2.0]]))
    assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))
    assert lo[1, 0] == 0.0 and hi[1, 0] == 0.0
