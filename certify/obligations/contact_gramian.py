"""Complete Contact (paper 3.3) by a discrete contact Gramian: the search for the kernel's certificate.

contact.complete: for all b in B, sum_i c(z_i(b), b) c(z_i(b), b)^T >= kappa2 I with probe
headings z_i (the [contact] branches, else constant headings).  Then for b outside E_phi
some probe has |pi(z_i(b), b)| >= sqrt(kappa2 / m) |dphi(b)|, since
sum_i pi(z_i(b), b)^2 = dphi G dphi^T >= kappa2 |dphi|^2.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np
import sympy

from certify.engines.certificate_numbers import SAFETY, dyadic, rational_strings
from certify.engines.contact_separated import torus_transform_n
from certify.engines.interval import arith as A
from certify.engines.interval.backend import IntervalFunction
from certify.engines.subdivision import BudgetExceeded, Deadline, subdivide
from certify.expr.numeric import run
from certify.expr.program import Program, as_sympy
from certify.obligations.contact_domain import body_root, interior_samples
from certify.obligations.contact_stuck import refute_stuck
from certify.obligations.declaration import SearchContext
from certify.system import TWO_PI_UP
from certify.verdict import Evidence


def probe_sets(system):
    """Candidate probe sets, cheapest first: (certificate probes, sympy headings z_i(b)), every heading in S.

    On a circle: the branch hints, then m equally spaced headings.  On an interval S = [lo, hi]: m rational
    headings spread over [lo, hi] (branch hints z(b) could leave S, so they are not used there)."""
    n, k = len(system.body_syms), len(system.steer_syms)
    circle = system.steering_space != "interval"
    if system.branches and circle and k == 1:
        yield [{"branch": i} for i in range(len(system.branches))], [(z,) for z in system.branches]
    if k >= 2:  # a product grid of p points per steering coordinate (at most 64 probes)
        for p in (2, 3, 4):
            axes = [_heads(circle, system.steer_box[i], p) for i in range(k)]
            if p ** k > 64:
                break
            points = [tuple(x) for x in itertools.product(*axes)]
            yield ([{"s": [str(h) for h in pt]} for pt in points],
                   [tuple(sympy.Rational(h.numerator, h.denominator) for h in pt) for pt in points])
        return
    for m in (2 * n, 4 * n, 8 * n):
        heads = _heads(circle, system.steer_box[0], m)
        yield [{"s": str(h)} for h in heads], [(sympy.Rational(h.numerator, h.denominator),) for h in heads]


def _heads(circle: bool, interval, m: int) -> list[Fraction]:
    """m headings equally spaced on a circle, or spread over the interval [lo, hi] (its ends included)."""
    if circle:
        return [dyadic(2 * math.pi * i / m, 2 ** 10) for i in range(m)]
    lo, hi = (Fraction(x) for x in interval)
    return sorted({lo + (hi - lo) * Fraction(i, m - 1) for i in range(m)}) if m > 1 else [lo]


def search_complete(system, ctx: SearchContext = SearchContext()) -> Evidence:
    """contact.complete by a discrete contact Gramian: sum_i c(z_i) c(z_i)^T - kappa2 I > 0 on B.

    Budget.seconds bounds the whole call (every probe set); Budget.max_boxes bounds each
    subdivision of B.  A budget that runs out leaves the claim undecided (claim None)."""
    budget, progress = ctx.budget, ctx.progress
    deadline = Deadline.of(budget)
    body, n = system.body_syms, len(system.body_syms)
    reasons: list[str] = []
    sets = list(probe_sets(system))
    for pos, (probes, heads) in enumerate(sets):
        if deadline.expired():
            untried = ", ".join(str(len(p)) for p, _ in sets[pos:])
            said = any("CPU-time safety cap" in r for r in reasons)
            reasons.append(("" if said else f"{deadline.ran_out()}; ") + f"the probe sets of {untried} headings "
                           "were not tried")
            break
        vectors = [[as_sympy(cj).xreplace(dict(zip(system.steer_syms, z))) for cj in system.c] for z in heads]
        gram = [[sum(v[j] * v[k] for v in vectors) for k in range(n)] for j in range(n)]
        free = set().union(*[as_sympy(e).free_symbols for row in gram for e in row]) & set(body)
        kappa2 = _kappa2(system, gram, bool(free))
        if kappa2 is None:
            reasons.append(f"{len(probes)} probes: the probe Gramian is singular somewhere")
            continue
        entries = [gram[j][k] - (kappa2 if j == k else 0) for j in range(n) for k in range(j, n)]
        fn = IntervalFunction(entries, body)
        detail = {"probes": len(probes), "kappa2": float(kappa2),
                  "bound": f"max_i |pi(z_i(b), b)| >= {math.sqrt(float(kappa2) / len(probes)):.4g} |dphi(b)|",
                  "excluded": []}
        if not free:
            lo, hi = fn(np.zeros((1, n)), np.zeros((1, n)))
            if not definite(lo[0], hi[0], n):
                reasons.append(f"{len(probes)} probes: not certified positive definite")
                continue
            cert = {"probes": probes, "kappa2": str(kappa2), "domain": None, "tree": ["p"]}
            return Evidence("interval", "PROVED", f"the probe Gramian of {len(probes)} headings is >= "
                            f"{float(kappa2):.4g} I for every b (c does not depend on b), so some heading has "
                            "pi != 0 wherever dphi != 0", certificate=cert, detail=detail)
        root, T, ys, split, bmap = body_root(system), None, body, list(range(n)), {}
        if root is None:
            return Evidence("interval", None, "B is not known to be bounded: declare [body] bounds")
        if n >= 3 and "branch" in probes[0]:  # branch probes on a torus: the Gramian sees differences only
            T = torus_transform_n(system)
        if T is not None:
            ys = tuple(sympy.Symbol(f"y{i}_", real=True) for i in range(n))
            bmap = {b: sum(T[i][j] * ys[j] for j in range(n)) for i, b in enumerate(body)}
            moved = [as_sympy(e).xreplace(bmap) for e in entries]
            fn = IntervalFunction(moved, ys)
            free_y = set().union(*[e.free_symbols for e in moved])
            split = [j for j, y in enumerate(ys) if y in free_y] or [0]
            root = ([0.0] * n, [float(TWO_PI_UP)] * n)
        levels = IntervalFunction([as_sympy(e).xreplace(bmap) for e in system.obstacles], ys)

        def classify(lo, hi, fn=fn, levels=levels):
            elo, ehi = levels(lo[None, :], hi[None, :])
            out = np.flatnonzero(ehi[0] < 0)
            if out.size:
                return f"o:{int(out[0])}"
            glo, ghi = fn(lo[None, :], hi[None, :])
            return "p" if definite(glo[0], ghi[0], n) else None

        try:
            tree, nodes = subdivide(root[0], root[1], classify, split, budget, progress, deadline)
        except BudgetExceeded as exc:
            reasons.append(f"{len(probes)} probes, over the box holding B: {exc}")
            continue
        leaves = sum(isinstance(t, str) for t in tree)
        detail |= {"leaves": leaves, "boxes": nodes, "seconds": round(deadline.elapsed(), 3)}
        cert = {"probes": probes, "kappa2": str(kappa2),
                "domain": {"lo": rational_strings(root[0]), "hi": rational_strings(root[1])}, "tree": tree}
        if T is not None:
            cert["transform"] = T
        return Evidence("interval", "PROVED", f"the probe Gramian of {len(probes)} headings is >= "
                        f"{float(kappa2):.4g} I on B ({leaves} leaves), so some heading has pi != 0 wherever "
                        "dphi != 0", certificate=cert, detail=detail)
    stuck = refute_stuck(system)
    if stuck is not None:
        return stuck
    return Evidence("interval", None, "; ".join(reasons) or "no probe set worked")


def _kappa2(system, gram, body_dependent) -> Fraction | None:
    """Half the smallest eigenvalue of the probe Gramian seen at sample points of B (a guess)."""
    n = len(system.body_syms)
    flat = [gram[j][k] for j in range(n) for k in range(n)]
    prog = Program.from_sympy(flat, system.body_syms)
    if body_dependent:
        pts = interior_samples(system, 2048)
        if pts is None or pts.shape[1] == 0:
            return None
    else:
        pts = np.zeros((n, 1))
    vals = np.array([np.broadcast_to(v, pts.shape[1]) for v in run(prog, list(pts))])
    mats = vals.T.reshape(-1, n, n)
    if not np.all(np.isfinite(mats)):
        return None
    lam = float(np.min(np.linalg.eigvalsh(mats)))
    if not lam > 1e-9:
        return None
    return dyadic(lam / 2, 2 ** 16) if dyadic(lam / 2, 2 ** 16) > 0 else None


def definite(lo, hi, n) -> bool:
    """Whether every symmetric matrix with upper-triangle entries in [lo, hi] (row by row) is
    positive definite: Sylvester's criterion for n <= 2, strict diagonal dominance above."""
    a = {}
    pos = 0
    for j in range(n):
        for k in range(j, n):
            a[j, k] = a[k, j] = (np.float64(lo[pos]), np.float64(hi[pos]))
            pos += 1
    if any(np.isnan(a[key][0]) or np.isnan(a[key][1]) for key in a):
        return False
    if n == 1:
        return bool(a[0, 0][0] > 0)
    if n == 2:
        det = A.sub(A.mul(a[0, 0], a[1, 1]), A.mul(a[0, 1], a[0, 1]))
        return bool(a[0, 0][0] > 0 and det[0] > SAFETY)
    for j in range(n):
        rest = sum(max(abs(a[j, k][0]), abs(a[j, k][1])) for k in range(n) if k != j)
        if not a[j, j][0] - rest > SAFETY:
            return False
    return True
