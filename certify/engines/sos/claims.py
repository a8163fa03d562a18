"""The SOS engine's entry points: nonnegativity, certified lower bounds, and SOS programs.

Flow for "p >= 0 on K": search for a rational witness of p < 0 (REFUTED); otherwise find
exact zeros of p on K (facial reduction), solve a centred SDP, round and project exactly.
For "p >= t on K": maximise t, shrink it by a margin to a rational t_c, then certify
p - t_c >= 0 the same way, so the certified bound never exceeds the true minimum.  The
outcome is untrusted Evidence; only the kernel's acceptance makes it PROVED.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction

from certify.engines.sos import certificate as C
from certify.engines.sos import search
from certify.engines.sos.polys import Claim, substitute_decisions
from certify.engines.sos.program import Constraint, Program, build_constraint, check_size
from certify.engines.sos.rationalize import ExactCertificate, exact_certificate
from certify.engines.sos.sdp import build_and_solve
from certify.kernel import poly as P
from certify.verdict import Evidence, Witness

MARGINS = (1e-6, 1e-4, 1e-2)


@dataclass(frozen=True)
class ProgramResult:
    """An SOS program's certified outcome: exact decisions and one exact certificate per constraint."""

    ok: bool
    reason: str
    decisions: tuple[Fraction, ...] = ()
    objective: Fraction | None = None
    certificates: tuple[ExactCertificate, ...] = ()
    targets: tuple[dict, ...] = ()
    timings: dict = field(default_factory=dict)


def certify_constraint(con: Constraint, target: dict, timings: dict | None = None) -> tuple[ExactCertificate | None, str]:
    """A centred SDP for one fixed target, then exact rounding and projection."""
    fixed = Constraint(con.coords, (target,), con.inequalities, con.equalities, con.blocks, con.lambda_bases,
                       con.degree)
    sol = build_and_solve(Program((fixed,)), mode="center")
    if timings is not None:
        timings["build"] = timings.get("build", 0.0) + sol.build_seconds
        timings["solve"] = timings.get("solve", 0.0) + sol.solve_seconds
    if not sol.ok:
        return None, sol.reason
    start = time.perf_counter()
    cert, why = exact_certificate(fixed, target, sol.grams[0], sol.lambdas[0])
    if timings is not None:
        timings["rationalize"] = timings.get("rationalize", 0.0) + time.perf_counter() - start
    return cert, why


def prove_nonnegative(claim: Claim, degree: int | None = None, obligation: str = "sos.nonnegative") -> Evidence:
    """Evidence for p >= 0 on K: a certificate envelope, a witness, or a reason."""
    timings: dict = {}
    check_size(len(claim.coords), (claim.p,), claim.inequalities, claim.equalities, degree)
    start = time.perf_counter()
    witness = search.find_witness(claim)
    timings["search"] = time.perf_counter() - start
    if witness is not None:
        env = C.adhoc_envelope(obligation, "REFUTED", claim.text(),
                               {"point": {v: str(witness[v]) for v in claim.variables}})
        return Evidence("sos", "REFUTED", "a point of K where the expression is negative", env,
                        Witness(tuple(float(witness[v]) for v in claim.variables), claim.variables, "negative"),
                        {"timings": timings})
    zeros = search.find_zeros(claim)
    directions = search.find_directions_at_infinity(claim) if not claim.inequalities and not claim.equalities else []
    con = build_constraint(claim.coords, (claim.p,), claim.inequalities, claim.equalities, degree, zeros=zeros,
                           directions=directions)
    cert, why = certify_constraint(con, claim.p, timings)
    detail = {"timings": timings, "degree": _degree_of(con), "zeros": len(zeros)}
    if cert is None:
        return Evidence("sos", None, f"no certificate at degree {_degree_of(con)}: {why}", detail=detail)
    env = C.adhoc_envelope(obligation, "PROVED", claim.text(), C.sos_evidence(claim.coords, cert))
    return Evidence("sos", "PROVED", "sum-of-squares certificate", env, detail=detail)


def certify_lower_bound(claim: Claim, degree: int | None = None) -> tuple[Evidence, Fraction | None]:
    """Evidence for p >= t_c on K with t_c rational and below the SOS bound; (evidence, t_c)."""
    timings: dict = {}
    n = len(claim.coords)
    check_size(n, (claim.p,), claim.inequalities, claim.equalities, degree)
    directions = search.find_directions_at_infinity(claim) if not claim.inequalities and not claim.equalities else []
    con = build_constraint(claim.coords, (claim.p, P.constant(-1, n)), claim.inequalities, claim.equalities, degree,
                           directions=directions)
    sol = build_and_solve(Program((con,), decisions=1, objective=(Fraction(-1),)), mode="optimize")
    timings["build"], timings["solve"] = sol.build_seconds, sol.solve_seconds
    detail = {"timings": timings, "degree": _degree_of(con)}
    if not sol.ok:
        return Evidence("sos", None, f"no bound at degree {_degree_of(con)}: {sol.reason}", detail=detail), None
    best = sol.decisions[0]
    detail["sdp_bound"] = best
    why = ""
    for margin in MARGINS:
        slack = margin * max(1.0, abs(best))
        bound = below(best - slack, slack)
        target = P.sub(claim.p, P.constant(bound, n))
        cert, why = certify_constraint(con, target, timings)
        if cert is not None:
            env = C.adhoc_envelope("sos.lower_bound", "PROVED", claim.text(bound), C.sos_evidence(claim.coords, cert))
            detail["margin"] = margin
            return Evidence("sos", "PROVED", f"lower bound {bound}", env, detail=detail), bound
    return Evidence("sos", None, f"the bound {best:.9g} could not be certified exactly: {why}", detail=detail), None


def below(x: float, slack: float = 1e-3) -> Fraction:
    """A short rational q with x - slack <= q <= x (q <= x always)."""
    for den in (10, 10**2, 10**3, 10**4, 10**6, 10**9, 10**12):
        q = Fraction(math.floor(x * den), den)
        if q <= Fraction(x) and float(q) >= x - slack:
            return q
    return Fraction(x)


def solve_program(program: Program, margin: float = 1e-6) -> ProgramResult:
    """Optimise, move inside by a margin, round the decisions, and certify every constraint exactly."""
    timings: dict = {}
    sol = build_and_solve(program, mode="optimize")
    timings["build"], timings["solve"] = sol.build_seconds, sol.solve_seconds
    if not sol.ok:
        return ProgramResult(False, sol.reason, timings=timings)
    decisions = sol.decisions
    if program.objective is not None and program.decisions:
        best = sum(float(c) * t for c, t in zip(program.objective, decisions))
        centred = build_and_solve(program, mode="center", objective_bound=best + margin * max(1.0, abs(best)))
        timings["solve"] += centred.solve_seconds
        if not centred.ok:
            return ProgramResult(False, f"centring: {centred.reason}", timings=timings)
        decisions = centred.decisions
    exact = tuple(Fraction(t).limit_denominator(10**6) for t in decisions)
    certs, targets = [], []
    for con in program.constraints:
        target = substitute_decisions(con.target, exact)
        cert, why = certify_constraint(con, target, timings)
        if cert is None:
            return ProgramResult(False, why, exact, timings=timings)
        certs.append(cert)
        targets.append(target)
    objective = sum((c * t for c, t in zip(program.objective, exact)), Fraction(0)) if program.objective else None
    return ProgramResult(True, "certified", exact, objective, tuple(certs), tuple(targets), timings)


def _degree_of(con: Constraint) -> int:
    return con.degree
