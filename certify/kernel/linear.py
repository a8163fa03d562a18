"""The kernel's linear algebra over boxes: Krawczyk's inclusion test and the exact determinant.

Krawczyk (one zero in a box).  For F: R^k -> R^k C^1 on a box X, a point m in X (each caller checks that) and any
real matrix Y, let
K = m - Y F(m) + (I - Y DF(X)) (X - m), with DF(X) an interval enclosure of the Jacobian over X.  If K lies in the
interior of X, then F has exactly one zero in X (and DF is nonsingular there).  Here every product and sum is
exact interval arithmetic (intervals.py), so K is an enclosure of the true set.  Used for the critical points of
navigation.morse and automaton.progress, the gimbal-lock witness of contact_vertical and the branches of cover_n.

det: the exact determinant of a square rational matrix (Gaussian elimination over Fraction).
"""

from __future__ import annotations

from fractions import Fraction

from flint import fmpq

from certify.kernel.balls import bounds, box_value, iv_add, iv_mul, to_fmpq


def krawczyk_inside(m, y, fm, dfx, x) -> int | None:
    """None when K = m - Y F(m) + (I - Y DF(X)) (X - m) lies inside the interior of X, else the first
    coordinate where it does not (F(m): fm[j], DF(X): dfx[l][j] = d F_l / d x_j, exact intervals)."""
    k = len(m)
    for a in range(k):
        total = to_fmpq(m[a])
        for b in range(k):
            coeff = fmpq(int(a == b))
            for c in range(k):
                coeff = iv_add(coeff, -iv_mul(to_fmpq(y[a][c]), dfx[c][b]))
            total = iv_add(iv_add(total, -iv_mul(to_fmpq(y[a][b]), fm[b])),
                           iv_mul(coeff, box_value(x[b][0] - m[b], x[b][1] - m[b])))
        if not (bounds(total)[0] > to_fmpq(x[a][0]) and bounds(total)[1] < to_fmpq(x[a][1])):
            return a
    return None


def det(rows) -> Fraction:
    """The exact determinant of a square rational matrix (Gaussian elimination over the rationals)."""
    a, value = [[Fraction(x) for x in r] for r in rows], Fraction(1)
    for col in range(len(a)):
        pivot = next((r for r in range(col, len(a)) if a[r][col] != 0), None)
        if pivot is None:
            return Fraction(0)
        if pivot != col:
            a[col], a[pivot], value = a[pivot], a[col], -value
        value *= a[col][col]
        for r in range(col + 1, len(a)):
            f = a[r][col] / a[col][col]
            a[r] = [x - f * y for x, y in zip(a[r], a[col])]
    return value
