"""Decoupled Obstacles (Q = S x B) and the destination's place in the interior of B.

structure.decoupled_obstacles: no obstacle entry e_j and not gamma depends on s.
Decided symbolically (sympy's free symbols); a refutation carries a witness: a body
point b and two headings s1, s2 at which the entry takes rigorously different values.
navigation.destination: every e_j(d) > 0, decided with arb at the exact rational d.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from certify.engines.arb_eval import arb_float, run_arb, sign_of
from certify.expr.program import Program
from certify.obligations.declaration import Obligation, Prover, SearchContext
from certify.system import entry_names
from certify.verdict import Evidence, Witness


def _entries(system):
    named = [(f"obstacles[{j}]", e) for j, e in enumerate(system.obstacles)]
    return named + [("gamma", system.gamma)]


def search_decoupled_obstacles(system, ctx: SearchContext = SearchContext()) -> Evidence:
    seed = ctx.seed
    steer = set(system.steer_syms)
    for name, expr in _entries(system):
        dep = sorted(expr.free_symbols & steer, key=lambda s: s.name)
        if not dep:
            continue
        witness = _dependence_witness(system, expr, seed)
        if witness is None:
            return Evidence("exact", None, f"{name} mentions {dep[0].name}, but no point was found where "
                            "its value changes with the steering variables")
        return Evidence("exact", "REFUTED", f"{name} depends on the steering coordinate {dep[0].name}",
                        certificate={"entry": name, "coordinate": dep[0].name,
                                     "point": [str(q) for q in witness["point"]],
                                     "other_steering": [str(q) for q in witness["other"]]},
                        witness=Witness(tuple(float(q) for q in witness["point"]),
                                        system.steer_coords + system.body_coords, "steering_dependence",
                                        {"values": witness["values"], "other_steering": [float(q) for q in witness["other"]]}))
    return Evidence("exact", "PROVED", "neither an obstacle entry nor gamma mentions a steering coordinate",
                    certificate={})


def _dependence_witness(system, expr, seed):
    syms = system.steer_syms + system.body_syms
    program = Program.from_sympy([expr], syms)
    rng = np.random.default_rng(seed)
    from certify.expr.numeric import run

    boxes = list(system.steer_box) + list(system.body_box or [(Fraction(-1), Fraction(1))] * len(system.body_syms))
    lo = np.array([float(a) for a, _ in boxes])
    hi = np.array([float(b) for _, b in boxes])
    pts = lo[:, None] + (hi - lo)[:, None] * rng.random((len(syms), 400))
    other = pts.copy()
    ns = len(system.steer_syms)
    other[:ns] = lo[:ns, None] + (hi - lo)[:ns, None] * rng.random((ns, 400))
    va = run(program, list(pts))[0]
    vb = run(program, list(other))[0]
    order = np.argsort(-np.nan_to_num(np.abs(va - vb), nan=-1))
    for i in order[:20]:
        p = [Fraction(float(x)).limit_denominator(10**6) for x in pts[:, i]]
        q = [Fraction(float(x)).limit_denominator(10**6) for x in other[:ns, i]]
        try:
            a = run_arb(program, p)[0]
            b = run_arb(program, q + p[ns:])[0]
        except ValueError:
            continue
        if sign_of(a - b) in (1, -1):
            return {"point": p, "other": q, "values": [arb_float(a), arb_float(b)]}
    return None


def search_destination(system, ctx: SearchContext = SearchContext()) -> Evidence:
    if any(e.free_symbols - set(system.body_syms) for e in system.obstacles):
        return Evidence("exact", None, "an obstacle entry depends on the steering variables (see "
                        "structure.decoupled_obstacles), so d's place in B is not defined")
    program = Program.from_sympy(list(system.obstacles), system.body_syms)
    values = run_arb(program, system.destination)
    margins = [arb_float(v) for v in values]
    for j, v in enumerate(values):
        s = sign_of(v)
        if s in (-1, 0):
            return Evidence("exact", "REFUTED", f"the obstacle entry {entry_names(system)[j]} is {margins[j]:.6g} <= 0 at d",
                            certificate={"entry": j},
                            witness=Witness(tuple(float(q) for q in system.destination), system.body_coords,
                                            "destination_outside", {"entry": j, "value": margins[j]}))
        if s is None:
            return Evidence("exact", None, f"the obstacle entry {entry_names(system)[j]} at d could not be separated from 0")
    return Evidence("exact", "PROVED", f"every obstacle entry is > 0 at d (smallest {min(margins):.6g})",
                    certificate={}, detail={"margins": margins})


DECLARATIONS = (
    Obligation("structure.decoupled_obstacles", "Decoupled Obstacles",
               "Q = S x B: neither an obstacle entry nor gamma depends on the steering variables", "spec",
               places=(("body", "obstacles"), ("body.sphere_world", None), ("navigation", "gamma"), ("body", None)),
               provers=(Prover("exact", "certify.obligations.structure:search_decoupled_obstacles"),)),
)
