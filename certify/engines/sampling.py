"""Quasi-random sampling and local search: finds candidate counterexamples, proves nothing.

Sobol points (scrambled with the run's seed: scipy.stats.qmc's numbers, made by
certify.engines.sobol up to its MAXDIM dimensions) over root boxes; periodic coordinates
wrap.  Descents run on psi = log(gamma^k / beta), which has the critical points and minima
of phi and never saturates (phi -> 1 for large k).
"""

from __future__ import annotations

import math

import numpy as np


def sobol(box, n: int, seed: int) -> np.ndarray:
    """n scrambled Sobol points in the box [(lo, hi), ...]; shape (dim, n)."""
    from certify.engines import sobol

    dim = len(box)
    m = max(1, math.ceil(math.log2(max(n, 2))))
    if dim <= sobol.MAXDIM:
        pts = sobol.points(dim, m, seed)[:n]
    else:  # scipy.stats costs about a second to import: only past the dimensions certify carries
        from scipy.stats import qmc

        pts = qmc.Sobol(d=dim, scramble=True, seed=np.random.default_rng(seed)).random_base2(m)[:n]
    lo = np.array([float(a) for a, _ in box])
    hi = np.array([float(b) for _, b in box])
    return (lo[:, None] + (hi - lo)[:, None] * pts.T)


def descend(ns, starts: np.ndarray, box, periodic, iters: int = 300) -> np.ndarray:
    """Vectorised normalised gradient descent on psi from every start (shape (n, N)).

    Steps shrink when psi does not decrease; points that would leave B stay put.
    """
    x = starts.copy()
    width = np.array([float(b) - float(a) for a, b in box])
    step = np.repeat((0.05 * width)[:, None], x.shape[1], axis=1)
    f = ns.psi(x)
    for _ in range(iters):
        g = ns.g(x)
        norm = np.sqrt(np.sum(g * g, axis=0))
        norm = np.where(np.isfinite(norm) & (norm > 0), norm, 1.0)
        trial = x - step * g / norm
        trial = _wrap(trial, box, periodic)
        ft = ns.psi(trial)
        better = np.isfinite(ft) & (ft < f)
        x = np.where(better, trial, x)
        f = np.where(better, ft, f)
        step = np.where(better, step * 1.2, step * 0.5)
        if np.all(step < 1e-12 * width[:, None]):
            break
    return x


def _wrap(x, box, periodic):
    out = x.copy()
    for i, (per, (a, b)) in enumerate(zip(periodic, box)):
        if per:
            out[i] = float(a) + np.mod(out[i] - float(a), 2 * np.pi)
        else:
            out[i] = np.clip(out[i], float(a), float(b))
    return out


def cluster(points: np.ndarray, radius: float, periodic) -> list[np.ndarray]:
    """Greedy clustering of points (shape (n, N)) within `radius` (periodic distance)."""
    reps: list[np.ndarray] = []
    for p in points.T:
        if not np.all(np.isfinite(p)):
            continue
        if not any(periodic_distance(p, r, periodic) < radius for r in reps):
            reps.append(p)
    return reps


def periodic_distance(a, b, periodic) -> float:
    d = np.abs(np.asarray(a, float) - np.asarray(b, float))
    for i, per in enumerate(periodic):
        if per:
            d[i] = min(d[i] % (2 * np.pi), 2 * np.pi - d[i] % (2 * np.pi))
    return float(np.sqrt(np.sum(d * d)))


def hessian_fd(ns, p: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central-difference Hessian of psi at p (the Jacobian of g)."""
    n = len(p)
    H = np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = h * max(1.0, abs(p[j]))
        gp = ns.g((p + e)[:, None])[:, 0]
        gm = ns.g((p - e)[:, None])[:, 0]
        H[:, j] = (gp - gm) / (2 * e[j])
    return (H + H.T) / 2
