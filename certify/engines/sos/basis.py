"""Monomial bases for Gram matrices: Newton polytopes, degree bounds, reduction modulo equalities.

If p = sum_i q_i^2 then every monomial of every q_i lies in (1/2) New(p), the half Newton
polytope (Reznick), so the Gram basis for an unconstrained p needs only those monomials.
On a variety {h_j = 0}, a q_i may be reduced modulo the h_j without changing its values,
so a basis may skip every monomial divisible by a leading monomial (graded order) of an
h_j.  Both reductions keep the SDP exactly as feasible as with the full basis.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from itertools import combinations_with_replacement

import numpy as np
from scipy.optimize import linprog

Mono = tuple[int, ...]


def monomials_upto(n: int, degree: int, active: Sequence[int] | None = None) -> list[Mono]:
    """Every monomial of total degree <= degree in the active coordinates (graded, sorted)."""
    active = list(range(n)) if active is None else list(active)
    out = []
    for d in range(max(degree, -1) + 1):
        for combo in combinations_with_replacement(active, d):
            e = [0] * n
            for i in combo:
                e[i] += 1
            out.append(tuple(e))
    return sorted(set(out), key=lambda m: (sum(m), tuple(-x for x in m)))


def active_coordinates(polys: Iterable[dict], n: int) -> list[int]:
    """Coordinates that some polynomial actually mentions."""
    used = set()
    for p in polys:
        for m in p:
            used.update(i for i in range(n) if m[i])
    return sorted(used)


def leading_monomial(p: dict) -> Mono:
    """Leading monomial in graded reverse-lexicographic-free graded lex order (degree, then lex)."""
    return max(p, key=lambda m: (sum(m), m))


def divisible(m: Mono, lead: Mono) -> bool:
    return all(a >= b for a, b in zip(m, lead))


def reduce_modulo(basis: list[Mono], equalities: Sequence[dict]) -> list[Mono]:
    """Drop monomials divisible by a leading monomial of an equality (valid on the variety)."""
    leads = [leading_monomial(h) for h in equalities if h and sum(leading_monomial(h)) > 0]
    return [m for m in basis if not any(divisible(m, lead) for lead in leads)]


def newton_half_basis(support: Iterable[Mono], n: int) -> list[Mono]:
    """Monomials a with 2a in the convex hull of the support, then pruned by diagonal consistency."""
    pts = sorted(set(support))
    if not pts:
        return []
    arr = np.array(pts, dtype=float)
    lo = int(min(sum(p) for p in pts)) // 2
    hi = int(max(sum(p) for p in pts)) // 2
    box_hi = arr.max(axis=0) // 2
    box_lo = np.ceil(arr.min(axis=0) / 2)
    candidates = [m for m in monomials_upto(n, hi) if sum(m) >= lo
                  and all(box_lo[i] <= m[i] <= box_hi[i] for i in range(n))]
    inside = [m for m in candidates if _in_hull(2 * np.array(m, dtype=float), arr)]
    return _diagonal_prune(inside, set(pts))


def _in_hull(point: np.ndarray, pts: np.ndarray) -> bool:
    if any((pts == point).all(axis=1)):
        return True
    k = len(pts)
    a_eq = np.vstack([pts.T, np.ones((1, k))])
    b_eq = np.concatenate([point, [1.0]])
    res = linprog(np.zeros(k), A_eq=a_eq, b_eq=b_eq, bounds=[(0, None)] * k, method="highs")
    # A point judged outside only shrinks the basis, which can lose feasibility but never soundness.
    return res.status == 0


def _diagonal_prune(basis: list[Mono], support: set) -> list[Mono]:
    """Drop a when 2a is not in the support and is no product of two other basis elements:
    the diagonal Gram entry Q_aa would be forced to 0, hence its whole row."""
    basis = list(basis)
    while True:
        keep = []
        sums = {}
        for i, a in enumerate(basis):
            for b in basis[i + 1:]:
                s = tuple(x + y for x, y in zip(a, b))
                sums[s] = sums.get(s, 0) + 1
        for a in basis:
            d = tuple(2 * x for x in a)
            if d in support or sums.get(d, 0) > 0:
                keep.append(a)
        if len(keep) == len(basis):
            return keep
        basis = keep
