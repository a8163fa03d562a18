"""Numerical search on a polynomial claim: negative values (witnesses) and exact zeros.

Untrusted: local minimisation in floating point only proposes points.  A witness is
kept only after its rational snap is re-evaluated exactly (or with arb balls for lifted
sin/cos coordinates); a zero only after p vanishes at it exactly.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
from scipy.optimize import minimize

from certify.engines.sos.polys import Claim
from certify.kernel import poly as P

SEED = 0
STARTS = 24
SAMPLES = 4096


class _Compiled:
    def __init__(self, p: dict, n: int):
        items = sorted(p.items())
        self.e = np.array([m for m, _ in items], dtype=float).reshape(len(items), n)
        self.c = np.array([float(c) for _, c in items])

    def __call__(self, y: np.ndarray) -> np.ndarray:
        if not len(self.c):
            return np.zeros(y.shape[0])
        return (y[:, None, :] ** self.e[None, :, :]).prod(axis=2) @ self.c


def _lift(claim: Claim, x: np.ndarray) -> np.ndarray:
    cols = []
    idx = {v: i for i, v in enumerate(claim.variables)}
    for c in claim.coords:
        if c.startswith("cos("):
            cols.append(np.cos(x[:, idx[c[4:-1]]]))
        elif c.startswith("sin("):
            cols.append(np.sin(x[:, idx[c[4:-1]]]))
        else:
            cols.append(x[:, idx[c]])
    return np.stack(cols, axis=1)


class _Below(Exception):
    """A local search reached a value below its stop level (p may be unbounded below: stop there)."""

    def __init__(self, x):
        self.x = np.array(x, dtype=float)


def local_minima(claim: Claim, p: dict | None = None, stop_below: float | None = None) -> list[tuple[np.ndarray, float]]:
    """Local minima of p on K from deterministic starts (feasible ones only), best first.

    With `stop_below`, an unconstrained search stops at the first point where p < stop_below:
    on p = t that is a start point, where BFGS would otherwise walk to t = -1e152.
    """
    p = claim.p if p is None else p
    n, nv = len(claim.coords), len(claim.variables)
    f = _Compiled(p, n)
    gs = [_Compiled(g, n) for g in claim.inequalities]
    hs = [_Compiled(h, n) for h in claim.equalities[:claim.user_equalities]]
    rng = np.random.default_rng(SEED)
    samples = np.concatenate([rng.normal(size=(SAMPLES, nv)) * s for s in (0.5, 1.0, 3.0)] + [np.zeros((1, nv))])
    with np.errstate(all="ignore"):
        y = _lift(claim, samples)
        vals = f(y)
        penalty = sum(np.minimum(g(y), 0) ** 2 for g in gs) + sum(h(y) ** 2 for h in hs) if (gs or hs) else 0
        score = vals + 1e3 * penalty
    order = np.argsort(np.nan_to_num(score, nan=np.inf), kind="stable")[:STARTS]
    cons = [{"type": "ineq", "fun": (lambda x, g=g: g(_lift(claim, x[None, :]))[0])} for g in gs]
    cons += [{"type": "eq", "fun": (lambda x, h=h: h(_lift(claim, x[None, :]))[0])} for h in hs]
    found = []
    def objective(x):
        value = f(_lift(claim, x[None, :]))[0]
        if stop_below is not None and not cons and value < stop_below:
            raise _Below(x)
        return value

    for i in order:
        x0 = samples[i]
        try:
            with np.errstate(all="ignore"):
                x = minimize(objective, x0, method="SLSQP" if cons else "BFGS", constraints=cons,
                             options={"maxiter": 200}).x
        except _Below as below:
            x = below.x
        yy = _lift(claim, x[None, :])
        ok = all(g(yy)[0] >= -1e-9 for g in gs) and all(abs(h(yy)[0]) <= 1e-9 for h in hs)
        with np.errstate(all="ignore"):
            value = float(f(yy)[0])
        if ok and np.isfinite(value):
            found.append((x, value))
    found.sort(key=lambda t: t[1])
    return found


def snap(x: float, max_den: int) -> Fraction:
    return Fraction(float(x)).limit_denominator(max_den)


def exact_value(claim: Claim, p: dict, point: dict):
    """p at a point of the declared variables: a Fraction, or an arb ball if lifted; None if infeasible."""
    values = P.point_values(point, claim.coords)
    exact = not any(c.startswith("cos(") for c in claim.coords)
    for h in claim.equalities[:claim.user_equalities]:
        lifted = {k for k, c in enumerate(claim.coords) if c.startswith(("cos(", "sin("))}
        if any(m[k] for m in h for k in lifted):
            return None
        if P.evaluate(h, [point[c] if k not in lifted else Fraction(0) for k, c in enumerate(claim.coords)]) != 0:
            return None
    for g in claim.inequalities:
        v = P.evaluate(g, values)
        if not (v >= 0 if exact else v.lower() >= 0):
            return None
    return P.evaluate(p, values)


def find_witness(claim: Claim, p: dict | None = None) -> dict | None:
    """A rational point of K where p < 0, shown exactly (or rigorously with arb), or None."""
    p = claim.p if p is None else p
    exact = not any(c.startswith("cos(") for c in claim.coords)
    for x, val in local_minima(claim, p, stop_below=0.0):
        if val >= 0:
            break
        for den in (1, 10, 1000, 10**6, 10**9):
            point = {v: snap(xi, den) for v, xi in zip(claim.variables, x)}
            val_exact = exact_value(claim, p, point)
            if val_exact is not None and (val_exact < 0 if exact else val_exact.upper() < 0):
                return point
    return None


def find_zeros(claim: Claim, p: dict | None = None, tol: float = 1e-7) -> list[tuple[Fraction, ...]]:
    """Exact points of K (in lifted coordinates) where p vanishes, from near-zero local minima."""
    p = claim.p if p is None else p
    n = len(claim.coords)
    out: list[tuple[Fraction, ...]] = []
    for x, val in local_minima(claim, p):
        if abs(val) > tol:
            continue
        y = _lift(claim, x[None, :])[0]
        base = [snap(v, 1000) for v in y]
        flips = itertools.product((1, -1), repeat=n) if n <= 6 else [(1,) * n]
        for signs in flips:
            cand = tuple(s * v for s, v in zip(signs, base))
            if cand in out:
                continue
            if _exact_zero(claim, p, cand):
                out.append(cand)
    return sorted(out)


def _exact_zero(claim: Claim, p: dict, y: tuple[Fraction, ...]) -> bool:
    if P.evaluate(p, list(y)) != 0:
        return False
    if any(P.evaluate(h, list(y)) != 0 for h in claim.equalities):
        return False
    return all(P.evaluate(g, list(y)) >= 0 for g in claim.inequalities)


def find_directions_at_infinity(claim: Claim, p: dict | None = None, tol: float = 1e-9) -> list[tuple[Fraction, ...]]:
    """Exact rational directions v where the top-degree form of p vanishes (no lifted coordinates).

    If p = sum q_i^2 has degree 2d, its degree-2d part is sum (q_i)_d^2, so every (q_i)_d
    vanishes at v: the Gram matrix annihilates the vector of degree-d monomials at v.
    """
    p = claim.p if p is None else p
    n = len(claim.coords)
    if any(c.startswith("cos(") for c in claim.coords) or not p:
        return []
    top_deg = P.degree(p)
    top = {m: c for m, c in p.items() if sum(m) == top_deg}
    f = _Compiled(top, n)
    rng = np.random.default_rng(SEED)
    starts = rng.normal(size=(SAMPLES, n))
    starts /= np.linalg.norm(starts, axis=1)[:, None]
    with np.errstate(all="ignore"):
        vals = np.abs(f(starts))
    out: list[tuple[Fraction, ...]] = []
    for i in np.argsort(vals, kind="stable")[:STARTS]:
        with np.errstate(all="ignore"):
            res = minimize(lambda v: f((v / np.linalg.norm(v))[None, :])[0] ** 2, starts[i], method="BFGS")
        v = res.x / np.linalg.norm(res.x)
        if abs(f(v[None, :])[0]) > tol ** 0.5:
            continue
        k = int(np.argmax(np.abs(v)))
        cand = tuple(Fraction(1) if j == k else snap(v[j] / v[k], 1000) for j in range(n))
        if cand not in out and P.evaluate(top, list(cand)) == 0:
            out.append(cand)
    return sorted(out)
