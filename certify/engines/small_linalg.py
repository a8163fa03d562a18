"""Batched solves of small linear systems whose float results do not depend on the machine.

LAPACK (through np.linalg) picks its kernels by CPU and thread count, so the last bits of
a Newton step or an approximate inverse can differ from one machine to the next; the
search engines put such floats into certificates (Krawczyk centres and preconditioners),
so they must be a function of the inputs only.  Gaussian elimination with partial
pivoting written with numpy's elementwise operations (each one correctly rounded IEEE
arithmetic, no fused multiply-add, no reductions) gives the same bits everywhere.  The
matrices here are n x n with n = dim B, a handful of rows: the loops are over n only.
"""

from __future__ import annotations

import numpy as np


def solve(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x with a x = b for each matrix of the batch a (c, n, n) and right-hand sides b (c, n, r).

    Returns (x, ok): ok is False where a pivot is zero or a value is not finite (x is then NaN).
    """
    a = np.array(a, dtype=float)
    x = np.array(b, dtype=float)
    c, n = a.shape[0], a.shape[1]
    rows = np.arange(c)
    ok = np.all(np.isfinite(a), axis=(1, 2)) & np.all(np.isfinite(x), axis=(1, 2))
    with np.errstate(all="ignore"):
        for j in range(n):
            p = j + np.argmax(np.abs(a[:, j:, j]), axis=1)  # first maximum: ties break the same way everywhere
            if n - j > 1:
                a[rows, j], a[rows, p] = a[rows, p].copy(), a[rows, j].copy()
                x[rows, j], x[rows, p] = x[rows, p].copy(), x[rows, j].copy()
            piv = a[:, j, j]
            ok &= piv != 0
            safe = np.where(piv != 0, piv, 1.0)
            for i in range(j + 1, n):
                f = a[:, i, j] / safe
                a[:, i, j:] = a[:, i, j:] - f[:, None] * a[:, j, j:]
                x[:, i] = x[:, i] - f[:, None] * x[:, j]
        for j in range(n - 1, -1, -1):
            acc = x[:, j]
            for k in range(j + 1, n):
                acc = acc - a[:, j, k][:, None] * x[:, k]
            x[:, j] = acc / np.where(a[:, j, j] != 0, a[:, j, j], 1.0)[:, None]
    ok &= np.all(np.isfinite(x), axis=(1, 2))
    x[~ok] = np.nan
    return x, ok


def inverse(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The inverse of each matrix of the batch a (c, n, n); (inverses, ok) as for solve."""
    a = np.asarray(a, dtype=float)
    eye = np.broadcast_to(np.eye(a.shape[1]), a.shape)
    return solve(a, eye)
