"""The Krawczyk operator for zeros of a map f: R^n -> R^n, vectorised over candidate boxes.

For a box X, a point m in X and any real matrix Y,
    K(X) = m - Y f(m) + (I - Y F'(X)) (X - m),
where F'(X) encloses the Jacobian over X.  If K(X) lies in the interior of X, f has
exactly one zero in X and every matrix in F'(X) is nonsingular; if K(X) and X are
disjoint, f has no zero in X (Krawczyk 1969, Moore 1977).  Y is untrusted (the float
inverse of f'(m) is the usual choice): it enters as exact floats, and the interval
products and sums are outward rounded, so K is a rigorous enclosure.  m may be given as
a small interval enclosing a rational that is not a float: the enclosure of K over
that interval contains K for the exact m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from certify.engines import small_linalg
from certify.engines.interval import arith as A


@dataclass(frozen=True)
class KrawczykResult:
    """K(X) per candidate, with the two decisive tests."""

    lo: np.ndarray          # (c, n)
    hi: np.ndarray          # (c, n)
    unique: np.ndarray      # (c,) K inside int X: exactly one zero, F'(X) nonsingular
    excluded: np.ndarray    # (c,) K disjoint from X: no zero in X


def krawczyk(f_m: tuple[np.ndarray, np.ndarray], jac_x: tuple[np.ndarray, np.ndarray],
             m: tuple[np.ndarray, np.ndarray], x: tuple[np.ndarray, np.ndarray], Y: np.ndarray,
             shrink: float = 1.0) -> KrawczykResult:
    """K(X) for c candidates of dimension n.

    f_m: enclosure of f(m), arrays (c, n); jac_x: enclosure of F'(X), arrays (c, n, n)
    with jac[..., i, j] = d f_i / d x_j; m, x: boxes (c, n); Y: floats (c, n, n).
    `unique` asks K inside the box X shrunk about m by the factor `shrink` (1 = int X),
    a margin for a checker whose enclosures may be a little wider.
    """
    f_lo, f_hi = f_m
    j_lo, j_hi = jac_x
    m_lo, m_hi = m
    x_lo, x_hi = x
    c, n = x_lo.shape
    d_lo, d_hi = A.sub((x_lo, x_hi), (m_lo, m_hi))  # X - m
    k_lo = np.empty((c, n))
    k_hi = np.empty((c, n))
    for i in range(n):
        # m_i - sum_j Y_ij f_j(m)
        acc = (m_lo[:, i], m_hi[:, i])
        for j in range(n):
            y = (Y[:, i, j], Y[:, i, j])
            acc = A.sub(acc, A.mul(y, (f_lo[:, j], f_hi[:, j])))
        # + sum_l (delta_il - sum_j Y_ij J_jl) (X_l - m_l)
        for l in range(n):
            eye = np.float64(1.0 if i == l else 0.0)
            row = (eye, eye)
            for j in range(n):
                y = (Y[:, i, j], Y[:, i, j])
                row = A.sub(row, A.mul(y, (j_lo[:, j, l], j_hi[:, j, l])))
            acc = A.add(acc, A.mul(row, (d_lo[:, l], d_hi[:, l])))
        k_lo[:, i], k_hi[:, i] = acc
    if shrink == 1.0:
        in_lo, in_hi = x_lo, x_hi
    else:
        # the shrunk box about m, rounded inward so that it stays inside the exact shrunk box
        in_lo = np.maximum(A.up(m_hi - shrink * A.up(m_hi - x_lo)), x_lo)
        in_hi = np.minimum(A.down(m_lo + shrink * A.down(x_hi - m_lo)), x_hi)
    unique = np.all((k_lo > in_lo) & (k_hi < in_hi), axis=1)
    excluded = np.any((k_hi < x_lo) | (k_lo > x_hi), axis=1)
    return KrawczykResult(k_lo, k_hi, unique, excluded)


def float_inverse(jac: np.ndarray, mantissa_bits: int = 30) -> np.ndarray:
    """An approximate inverse of each matrix (c, n, n), entries rounded to `mantissa_bits`
    so that they are short exact rationals; NaN where a matrix is singular in floats."""
    out = np.full(jac.shape, np.nan)
    ok = np.all(np.isfinite(jac), axis=(1, 2))
    if np.any(ok):
        out[ok] = small_linalg.inverse(jac[ok])[0]  # not LAPACK: the certificate's Y is the same on every machine
    mant, expo = np.frexp(out)
    scale = float(2 ** mantissa_bits)
    return np.ldexp(np.round(mant * scale) / scale, expo)


def symmetric_member(j_lo: np.ndarray, j_hi: np.ndarray) -> np.ndarray:
    """The midpoint of F'(X) intersected with its transpose (float search value; the
    kernel recomputes it exactly).  NaN where an entry and its transpose are disjoint."""
    s_lo = np.maximum(j_lo, np.swapaxes(j_lo, -1, -2))
    s_hi = np.minimum(j_hi, np.swapaxes(j_hi, -1, -2))
    mid = 0.5 * s_lo + 0.5 * s_hi
    return np.where(s_lo <= s_hi, mid, np.nan)


def morse_index(j_lo: np.ndarray, j_hi: np.ndarray) -> np.ndarray:
    """Number of negative eigenvalues of the symmetric member, per candidate (search only)."""
    sym = symmetric_member(j_lo, j_hi)
    out = np.full(sym.shape[0], -1)
    ok = np.all(np.isfinite(sym), axis=(1, 2))
    if np.any(ok):
        eig = np.linalg.eigvalsh(sym[ok])
        out[ok] = np.sum(eig < 0, axis=1)
    return out
