"""Brockett's necessary condition at (n, d) (paper, section 2): a witness velocity and its certified distance.

f(q, u) = (u1, c(s, b) delta(u0, u1)).  Witness: w = (0, eps v) with no steering part, in one of two forms:

- orthogonal (dim B >= 2): v orthogonal to c(n, d) (any fixed direction when c(n, d) = 0, e.g. (1, -1) for the
  beads); over a box N about (n, d) the interval engine certifies (|v|^2 - mu) |c|^2 >= (v . c)^2, so w stays at
  distance >= |eps| sqrt(mu) from f(N x U) for every eps;
- half-space (any dim B, the only one for dim B = 1): v . c(q) delta(u) <= 0 on N x U (the body is pushed one way
  only near (n, d), or not at all), so w stays at distance >= eps |v| from f(N x U) for every eps > 0.

Either way the image of a neighbourhood holds no neighbourhood of 0, and no continuous feedback stabilises (n, d).
When v . c delta takes both signs on N x U for every candidate v, no half-space witness exists: UNKNOWN, saying so.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import sympy

from certify.engines.interval.backend import IntervalFunction
from certify.engines.subdivision import Deadline
from certify.expr.numeric import run
from certify.expr.program import Program
from certify.obligations.contact import BudgetExceeded, subdivide
from certify.obligations.declaration import Obligation, Prover, SearchContext
from certify.verdict import Evidence

EPS = Fraction(1, 10)  # the witness velocity's size; the bound scales with it


def _direction(c0: np.ndarray) -> list[Fraction]:
    """A short rational vector orthogonal to c(n, d) (or (1, -1, 0, ...) when c(n, d) = 0)."""
    n = c0.size
    if np.linalg.norm(c0) < 1e-12:
        return [Fraction(1), Fraction(-1)] + [Fraction(0)] * (n - 2)
    basis = np.eye(n)
    j = int(np.argmin(np.abs(c0)))
    w = basis[j] - c0 * c0[j] / float(c0 @ c0)
    w /= np.linalg.norm(w)
    return [Fraction(round(x * 2 ** 20), 2 ** 20) for x in w]


def search_obstruction(system, ctx: SearchContext = SearchContext()) -> Evidence:
    n = len(system.body_syms)
    syms = system.steer_syms + system.body_syms
    centre = [float(x) for x in system.nest] + [float(x) for x in system.destination]
    c0 = np.array([float(v[0]) if np.ndim(v) else float(v)
                   for v in run(Program.from_sympy(list(system.c), syms), [np.array([x]) for x in centre])])
    if n < 2:
        return _halfspace(system, c0, ctx, "")
    found = _orthogonal(system, c0, ctx)
    return found if found.claim == "PROVED" else _halfspace(system, c0, ctx, found.reason + "; ")


def _orthogonal(system, c0: np.ndarray, ctx: SearchContext) -> Evidence:
    budget, progress = ctx.budget, ctx.progress
    syms = system.steer_syms + system.body_syms
    v = _direction(c0)
    norm2 = sum(x * x for x in v)
    if norm2 == 0:
        return Evidence("interval", None, "no witness direction was found")
    cc = sum(cj * cj for cj in system.c)
    vc = sum(sympy.Rational(x.numerator, x.denominator) * cj for x, cj in zip(v, system.c))
    reasons = []
    deadline = Deadline.of(_small(budget))  # one clock for every radius and mu tried
    for mu in (norm2 / 2, norm2 / 8):
        gap = sympy.Rational((norm2 - mu).numerator, (norm2 - mu).denominator) * cc - vc * vc
        fn = IntervalFunction([gap], syms)
        for radius in (Fraction(1, 4), Fraction(1, 16), Fraction(1, 64), Fraction(1, 256)):
            lo = [float(Fraction(x) - radius) for x in list(system.nest) + list(system.destination)]
            hi = [float(Fraction(x) + radius) for x in list(system.nest) + list(system.destination)]

            def classify(blo, bhi, fn=fn):
                # the kernel's boxes have the spec's exact (n, d) and exact midpoints: these float
                # boxes are within rounding of them, so test a slightly larger box
                glo, _ = fn((blo - 1e-9)[None, :], (bhi + 1e-9)[None, :])
                # outward rounding turns an exact 0 into -1 ulp of the smallest subnormal; the
                # kernel's exact arithmetic decides the sign itself
                return "d" if glo[0, 0] > -1e-300 else None

            try:
                tree, nodes = subdivide(lo, hi, classify, list(range(len(syms))),
                                        budget=_small(budget), progress=progress, deadline=deadline)
            except BudgetExceeded as exc:
                reasons.append(f"radius {radius}: {exc}")
                continue
            bound = float(EPS) * math.sqrt(float(mu))
            velocity = [0.0] * len(system.steer_syms) + [float(EPS * x) for x in v]
            cert = {"v": [str(x) for x in v], "mu": str(mu), "radius": str(radius), "tree": tree}
            return Evidence("interval", "PROVED", f"the velocity {_fmt(velocity)} is at distance >= {bound:.4g} from "
                            f"f(N x U) on the box N of radius {float(radius):g} about (n, d) (and eps v at "
                            f"|eps| sqrt(mu) for every eps): Brockett's condition fails, so switching is necessary",
                            certificate=cert,
                            detail={"velocity": velocity, "distance_bound": bound, "radius": float(radius),
                                    "leaves": sum(isinstance(t, str) for t in tree)})
    return Evidence("interval", None, "no certified distance: " + "; ".join(reasons[-2:]))


def _candidates(c0: np.ndarray) -> list[list[Fraction]]:
    """Witness directions for the half-space form: -c(n, d) and c(n, d) (rounded), else +-e_1."""
    norm = float(np.linalg.norm(c0))
    if norm < 1e-12:
        e = [Fraction(1)] + [Fraction(0)] * (c0.size - 1)
        return [e, [-x for x in e]]
    w = [Fraction(round(-x / norm * 2 ** 20), 2 ** 20) for x in c0]
    return [w, [-x for x in w]]


def _halfspace(system, c0: np.ndarray, ctx: SearchContext, before: str) -> Evidence:
    """v . c(q) delta(u) <= 0 on N x U0 x U1, N a box about (n, d): first screened on samples, then certified."""
    syms = system.steer_syms + system.body_syms + (system.u0,) + tuple(system.u1_syms)
    point = list(system.nest) + list(system.destination)
    inputs = [system.U0] + list(system.U1_box)
    rng = np.random.default_rng(0)
    deadline = Deadline.of(_small(ctx.budget))
    reasons, signs = [], 0
    for v in _candidates(c0):
        product = sum(sympy.Rational(x.numerator, x.denominator) * cj for x, cj in zip(v, system.c)) * system.delta
        fn, program = IntervalFunction([product], syms), Program.from_sympy([product], syms)
        for radius in (Fraction(1, 4), Fraction(1, 16), Fraction(1, 64), Fraction(1, 256)):
            lo = [float(x - radius) for x in point] + [float(a) for a, _ in inputs]
            hi = [float(x + radius) for x in point] + [float(b) for _, b in inputs]
            samples = rng.uniform(lo, hi, size=(4096, len(lo)))
            values = np.asarray(run(program, list(samples.T))[0], float) * np.ones(len(samples))
            worst = int(np.argmax(values))
            if values[worst] > 0:
                reasons.append(f"v = ({', '.join(f'{float(x):.3g}' for x in v)}): v . c delta = {values[worst]:.3g} > 0 "
                               f"at {_fmt(samples[worst])} within {float(radius):g} of (n, d)")
                signs += 1
                continue

            pad = np.array([1e-9] * len(point) + [0.0] * len(inputs))

            def classify(blo, bhi, fn=fn, pad=pad):
                # a slightly larger box about (n, d) than the kernel's exact one (not in U, whose ends are often
                # exactly where c delta = 0); the kernel decides the sign in exact arithmetic
                _, ghi = fn((blo - pad)[None, :], (bhi + pad)[None, :])
                return "d" if ghi[0, 0] < 1e-300 else None

            try:
                tree, _ = subdivide(lo, hi, classify, list(range(len(lo))), budget=_small(ctx.budget),
                                    progress=ctx.progress, deadline=deadline)
            except BudgetExceeded as exc:
                reasons.append(f"radius {radius}: {exc}")
                continue
            norm = math.sqrt(sum(float(x) ** 2 for x in v))
            velocity = [0.0] * len(system.steer_syms) + [float(EPS * x) for x in v]
            cert = {"v": [str(x) for x in v], "radius": str(radius), "halfspace_tree": tree}
            return Evidence("interval", "PROVED", f"the velocity {_fmt(velocity)} is at distance >= "
                            f"{float(EPS) * norm:.4g} from f(N x U) on the box N of radius {float(radius):g} about "
                            f"(n, d) (v . c delta <= 0 there, so eps v is at eps |v| for every eps > 0): Brockett's "
                            f"condition fails, so switching is necessary", certificate=cert,
                            detail={"velocity": velocity, "distance_bound": float(EPS) * norm, "radius": float(radius),
                                    "leaves": sum(isinstance(t, str) for t in tree)})
    both = signs == 8  # every candidate, every radius: a sampled point pushes the body along v
    return Evidence("interval", None, before + "no half-space witness: " + "; ".join(reasons[-2:]) + (
        " (c delta takes both signs along both candidate directions at every radius tried: the body can be pushed "
        "either way near (n, d), so no witness of this form exists there)" if both else ""))


def _small(budget):
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class _B:
        max_boxes: int
        seconds: float

    return _B(min(getattr(budget, "max_boxes", 20000), 20000), min(getattr(budget, "seconds", 10.0), 10.0))


def _fmt(p) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in p) + ")"


DECLARATIONS = (
    Obligation("brockett.obstruction", "Brockett obstruction",
               "some small velocity is not in the image of the vector field near (n, d): no continuous "
               "feedback stabilises (n, d), so switching is necessary", "Q",
               places=(("task", "nest"), ("dynamics", "c")),
               provers=(Prover("interval", "certify.obligations.brockett:search_obstruction"),),
               falsifier="certify.obligations.falsify:falsify_brockett"),
)
