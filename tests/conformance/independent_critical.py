"""An independent computation of the critical points of phi, for the held-out navigation.morse checks.

Written from the formulas, not from certify: phi = gamma / (gamma^k + beta)^(1/k), and inside B (every e_j > 0,
gamma > 0) grad log phi = c g with c = beta / (k (gamma^k + beta)) > 0 and g = k grad(gamma) / gamma -
sum_j grad(e_j) / e_j.  So the critical points of phi other than d are the zeros of g, found by scipy's root
finder from many seeded starts, and at such a zero Hess log phi = c Dg: the Morse index is the number of
negative eigenvalues of the symmetrised central-difference Jacobian of g.  d itself (gamma = 0) is a minimum.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import root

TWO_PI = 2 * math.pi


class Necklace:
    """Beads t on a circle: e_ij = DIST(ti - tj) - rho^2, DIST(x) = (1 - cos x) / 2, gamma = sum DIST(ti - di)."""

    periodic = True

    def __init__(self, destination, k: int, rho: float = 0.5, component: bool = True):
        self.d, self.k, self.rho2, self.component = np.asarray(destination, float), k, rho * rho, component
        self.n = self.d.size
        self.pairs = [(i, j) for i in range(self.n) for j in range(i + 1, self.n)]

    def entries(self, t):
        return np.array([(1 - math.cos(t[i] - t[j])) / 2 - self.rho2 for i, j in self.pairs])

    def g(self, t):
        gam = np.sum((1 - np.cos(t - self.d)) / 2)
        out = self.k * (np.sin(t - self.d) / 2) / gam
        for (i, j), e in zip(self.pairs, self.entries(t)):
            s = math.sin(t[i] - t[j]) / 2
            out[i] -= s / e
            out[j] += s / e
        return out

    def in_b(self, t) -> bool:
        """Free, and (component = True) the beads in the cyclic order of d (the component of d)."""
        if not np.all(self.entries(t) > 0):
            return False
        return not self.component or _cyclic(t) == _cyclic(self.d)

    def starts(self, count: int, rng):
        return rng.uniform(0, TWO_PI, size=(count, self.n))

    def same(self, a, b, tol=1e-6) -> bool:
        diff = (np.asarray(a) - np.asarray(b) + math.pi) % TWO_PI - math.pi
        return bool(np.max(np.abs(diff)) < tol)


def _cyclic(t) -> tuple[int, ...]:
    order = list(np.argsort(np.mod(t, TWO_PI), kind="stable"))
    first = order.index(0)
    return tuple(order[first:] + order[:first])


class BallWorld:
    """A ball of radius R about 0 in R^n with balls (c_i, r_i) removed; gamma = |x - d|^2."""

    periodic = False

    def __init__(self, destination, k: int, balls, R: float):
        self.d, self.k, self.R = np.asarray(destination, float), k, R
        self.balls = [(np.asarray(c, float), float(r)) for c, r in balls]
        self.n = self.d.size

    def entries(self, x):
        return np.array([self.R ** 2 - x @ x] + [(x - c) @ (x - c) - r * r for c, r in self.balls])

    def g(self, x):
        diff = x - self.d
        out = self.k * 2 * diff / (diff @ diff)
        e = self.entries(x)
        out = out - (-2 * x) / e[0]
        for (c, _), ej in zip(self.balls, e[1:]):
            out = out - 2 * (x - c) / ej
        return out

    def in_b(self, x) -> bool:
        return bool(np.all(self.entries(x) > 0))

    def starts(self, count: int, rng):
        pts = rng.normal(size=(count, self.n))
        pts *= (self.R * rng.uniform(0, 1, size=(count, 1)) ** (1 / self.n)) / np.linalg.norm(pts, axis=1)[:, None]
        return pts

    def same(self, a, b, tol=1e-6) -> bool:
        return bool(np.max(np.abs(np.asarray(a) - np.asarray(b))) < tol)


def critical_points(world, starts: int = 400, seed: int = 0) -> list[tuple[tuple[float, ...], int]]:
    """(point, Morse index of phi) for d and every zero of g in B found from `starts` seeded starts."""
    rng = np.random.default_rng(seed)
    found: list[tuple[np.ndarray, int]] = [(world.d, 0)]
    for x0 in world.starts(starts, rng):
        if not world.in_b(x0):
            continue
        with np.errstate(all="ignore"):
            sol = root(world.g, x0, method="hybr", options={"xtol": 1e-13})
        x = sol.x
        if not sol.success or not world.in_b(x) or np.max(np.abs(world.g(x))) > 1e-8:
            continue
        if world.same(x, world.d, 1e-4) or any(world.same(x, p, 1e-5) for p, _ in found):
            continue
        h = 1e-6
        jac = np.array([(world.g(x + h * e) - world.g(x - h * e)) / (2 * h) for e in np.eye(world.n)]).T
        eig = np.linalg.eigvalsh(0.5 * (jac + jac.T))
        if np.min(np.abs(eig)) < 1e-6:
            continue  # degenerate or not resolved: not counted
        found.append((x, int(np.sum(eig < 0))))
    return [(tuple(float(v) for v in p), i) for p, i in found]
