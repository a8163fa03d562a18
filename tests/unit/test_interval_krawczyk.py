"""Krawczyk's test: existence and uniqueness where it says so, exclusion where it says so,
and never a uniqueness claim at a degenerate zero or with a useless Y."""

from __future__ import annotations

import numpy as np
import sympy

from certify.engines.interval.backend import IntervalFunction
from certify.engines.interval.krawczyk import float_inverse, krawczyk, morse_index, symmetric_member

x, y = sympy.symbols("x y", real=True)


def _setup(exprs):
    jac = [sympy.diff(e, s) for e in exprs for s in (x, y)]
    return IntervalFunction(list(exprs), (x, y)), IntervalFunction(jac, (x, y))


def _run(exprs, m, r, Y=None):
    f, J = _setup(exprs)
    m = np.atleast_2d(np.asarray(m, dtype=float))
    c = m.shape[0]
    r = np.broadcast_to(np.asarray(r, dtype=float), (c,))[:, None]
    xlo, xhi = m - r, m + r
    fm = f(m, m)
    jl, jh = J(xlo, xhi)
    jac = (jl.reshape(c, 2, 2), jh.reshape(c, 2, 2))
    if Y is None:
        jm_lo, _ = J(m, m)
        Y = float_inverse(jm_lo.reshape(c, 2, 2))
    return krawczyk(fm, jac, (m, m), (xlo, xhi), Y), jac


CIRCLE_LINE = [x**2 + y**2 - 1, x - y]
ROOT = 1 / np.sqrt(2)


def test_unique_zero_is_certified_and_contains_the_zero():
    res, _ = _run(CIRCLE_LINE, [[ROOT + 1e-3, ROOT - 2e-3]], 0.05)
    assert res.unique[0] and not res.excluded[0]
    assert np.all(res.lo[0] <= ROOT) and np.all(ROOT <= res.hi[0])


def test_box_without_zero_is_excluded_not_unique():
    res, _ = _run(CIRCLE_LINE, [[0.2, -0.1], [3.0, 3.0]], 0.1)
    assert not res.unique.any()
    assert res.excluded.all()


def test_two_zeros_in_one_box_are_never_unique():
    # x^2 - 1/4 = 0, y = 0 has zeros at x = +-1/2: one box holding both
    exprs = [x**2 - sympy.Rational(1, 4), y]
    res, _ = _run(exprs, [[0.01, 0.0]], 1.0)
    assert not res.unique[0]


def test_degenerate_zero_is_never_unique():
    # x^3 = 0 at the origin: singular Jacobian there, at every radius
    exprs = [x**3, y]
    for r in (1e-1, 1e-3, 1e-6):
        res, _ = _run(exprs, [[1e-9, 0.0]], r, Y=np.array([[[1e6, 0.0], [0.0, 1.0]]]))
        assert not res.unique[0]


def test_a_bad_Y_cannot_create_a_claim():
    rng = np.random.default_rng(5)
    for _ in range(50):
        Y = rng.normal(size=(1, 2, 2)) * 10 ** rng.uniform(-3, 3)
        res, _ = _run([x**2 - sympy.Rational(1, 4), y], [[0.01, 0.0]], 1.0, Y=Y)
        assert not res.unique[0]  # two zeros inside: no Y may claim uniqueness


def test_morse_index_of_saddle_minimum_maximum():
    # gradients of x^2 - y^2, x^2 + y^2, -(x^2 + y^2): indices 1, 0, 2
    for grad, want in (([2 * x, -2 * y], 1), ([2 * x, 2 * y], 0), ([-2 * x, -2 * y], 2)):
        res, jac = _run(grad, [[1e-4, -1e-4]], 0.01)
        assert res.unique[0]
        assert morse_index(*jac)[0] == want
        sym = symmetric_member(*jac)[0]
        assert np.allclose(sym, sym.T)


def test_float_inverse_is_short_and_close():
    a = np.array([[[2.0, 1.0], [1.0, 3.0]]])
    Y = float_inverse(a)
    assert np.allclose(Y[0] @ a[0], np.eye(2), atol=1e-8)
    mant, _ = np.frexp(Y)
    assert np.all(mant * 2**30 == np.round(mant * 2**30))
    assert np.isnan(float_inverse(np.zeros((1, 2, 2)))).all()
