"""The language's own functions as sympy objects: bump and its derivatives, DIST.

bump(x) = exp(1 - 1/(1 - x)) for x < 1 and 0 for x >= 1: smooth, not analytic at 1,
bump(0) = 1, bump'(0) = -1.  With u = 1/(1 - x) every derivative has the form
bump^(n)(x) = exp(1 - u) P_n(u) for x < 1 (and 0 for x >= 1), where P_0 = 1 and
P_{n+1}(u) = u^2 (P_n'(u) - P_n(u)); `bump_poly(n)` returns P_n's integer coefficients.
"""

from __future__ import annotations

from functools import cache

import sympy


class bump_derivative(sympy.Function):
    """bump_derivative(n, x): the n-th derivative of bump at x (n a non-negative integer)."""

    nargs = 2

    @classmethod
    def eval(cls, n, x):
        if not (n.is_Integer and n >= 0):
            raise ValueError("bump_derivative needs a non-negative integer order")
        if x.is_Number and x.is_real:
            if x >= 1:
                return sympy.S.Zero
            u = 1 / (1 - x)
            coeffs = bump_poly(int(n))
            poly = sum(sympy.Integer(c) * u**i for i, c in enumerate(coeffs))
            return sympy.exp(1 - u) * poly
        return None

    def fdiff(self, argindex=2):
        if argindex != 2:
            raise sympy.ArgumentIndexError(self, argindex)
        n, x = self.args
        return bump_derivative(n + 1, x)

    def _eval_is_real(self):
        return self.args[1].is_real


class bump(sympy.Function):
    """bump(x) = exp(1 - 1/(1 - x)) for x < 1, else 0."""

    nargs = 1

    @classmethod
    def eval(cls, x):
        if x.is_Number and x.is_real:
            return bump_derivative(0, x)
        return None

    def fdiff(self, argindex=1):
        if argindex != 1:
            raise sympy.ArgumentIndexError(self, argindex)
        return bump_derivative(1, self.args[0])

    def _eval_is_real(self):
        return self.args[0].is_real


@cache
def bump_poly(n: int) -> tuple[int, ...]:
    """Coefficients (lowest degree first) of P_n with bump^(n)(x) = exp(1 - u) P_n(u)."""
    poly = [1]
    for _ in range(n):
        deriv = [i * c for i, c in enumerate(poly)][1:] or [0]
        width = max(len(deriv), len(poly))
        diff = [(deriv[i] if i < len(deriv) else 0) - (poly[i] if i < len(poly) else 0) for i in range(width)]
        poly = [0, 0] + diff
        while len(poly) > 1 and poly[-1] == 0:
            poly.pop()
    return tuple(poly)


def DIST(t):
    """The paper's distance on the circle, DIST(t) = (1 - cos t) / 2."""
    return (1 - sympy.cos(t)) / 2
