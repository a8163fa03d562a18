"""Exact inertia of a symmetric rational matrix (charpoly and Descartes' rule, never floats)."""

from __future__ import annotations

from fractions import Fraction

from flint import fmpq, fmpq_mat


def _sign_changes(coeffs) -> int:
    signs = [c > 0 for c in coeffs if c != 0]
    return sum(1 for a, b in zip(signs, signs[1:]) if a != b)


def inertia(rows) -> tuple[int, int, int]:
    """(negative, zero, positive) eigenvalue counts of the symmetric rational matrix `rows`.

    p(t) = det(t I - A) has only real roots for symmetric A, and for a real-rooted
    polynomial Descartes' rule of signs is exact: the sign changes of p(t)/t^z count
    the positive roots, those of p(-t)/t^z the negative ones (z = multiplicity of 0).
    """
    n = len(rows)
    if any(len(row) != n for row in rows):
        raise ValueError("inertia needs a square matrix")
    entries = [v if isinstance(v, fmpq) else fmpq(Fraction(v).numerator, Fraction(v).denominator)
               for row in rows for v in row]
    a = fmpq_mat(n, n, entries)
    if any(a[i, j] != a[j, i] for i in range(n) for j in range(i)):
        raise ValueError("inertia needs a symmetric matrix")
    coeffs = a.charpoly().coeffs() if n else [fmpq(1)]
    coeffs += [fmpq(0)] * (n + 1 - len(coeffs))
    zero = next(i for i, c in enumerate(coeffs) if c != 0)
    rest = coeffs[zero:]
    positive = _sign_changes(rest)
    negative = _sign_changes([c if (i + zero) % 2 == 0 else -c for i, c in enumerate(rest)])
    if positive + negative + zero != n:
        raise ArithmeticError("characteristic polynomial is not real-rooted")
    return negative, zero, positive
