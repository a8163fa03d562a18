"""SOS proofs of plan.done.decrease and plan.steer.decrease (trigonometric, on the circle c^2 + w^2 = 1).

DONE steers s' = -nest_gain sin(s - n)/2 with b fixed, so gamma_n = DIST(s - n) =
(1 - cos(s - n))/2 has d/dt gamma_n = -nest_gain sin^2(s - n)/4.  STEER is the same with
the target z(b) of a contact branch (constant while u0 = 0 keeps b fixed) and steer_gain.
With c = cos(s - target), w = sin(s - target) the claim is the polynomial inequality

    -d/dt gamma - m gamma (1 - gamma) >= 0   on  c^2 + w^2 = 1,   m > 0,

and gamma (1 - gamma) = (1 - c^2)/4 vanishes exactly at s - target in {0, pi}: gamma
strictly decreases everywhere else.  When dim S >= 2 the plans act on every steering coordinate by the same
law, so the same inequality in (cos, sin)(s_i - target_i) holds for each i and, summed, bounds the decrease
of sum_i DIST(s_i - target_i).  The certificate (Gram matrix on {1, c, w} and a
multiplier of c^2 + w^2 - 1) is checked by certify.kernel.sos from the spec's gains.
"""

from __future__ import annotations

from fractions import Fraction

import sympy

from certify.engines.sos import certificate as C
from certify.engines.sos.claims import below, certify_constraint
from certify.engines.sos.polys import to_poly
from certify.engines.sos.program import Program, build_constraint
from certify.engines.sos.sdp import build_and_solve
from certify.expr.functions import DIST
from certify.kernel import poly as P
from certify.obligations.declaration import SearchContext
from certify.obligations.inputs import PLAN_U0, u0_without_zero
from certify.verdict import Evidence

COORDS = ("c", "w")
# The zeros of the claim on the circle: s - target = 0 and s - target = pi.
ZEROS = ((Fraction(1), Fraction(0)), (Fraction(-1), Fraction(0)))


def decrease_polynomials(gain: Fraction) -> tuple[dict, dict]:
    """(-d/dt gamma, gamma (1 - gamma)) in (c, w), derived from the plan with sympy."""
    s, target = sympy.symbols("s target", real=True)
    gamma = DIST(s - target)
    s_dot = -sympy.Rational(gain.numerator, gain.denominator) * sympy.sin(s - target) / 2
    gamma_dot = sympy.diff(gamma, s) * s_dot
    c, w = sympy.symbols("c w", real=True)
    lift = {sympy.cos(s - target): c, sympy.sin(s - target): w}
    rate = to_poly(-gamma_dot, [c, w], lift, "-d/dt gamma")
    vanishing = to_poly(gamma * (1 - gamma), [c, w], lift, "gamma (1 - gamma)")
    return rate, vanishing


def _check(system, plan: str, gain: Fraction) -> Evidence:
    why = u0_without_zero(system)  # the kernel needs 0 in U0: the plan applies u0 = 0
    if why:
        return Evidence("sos", None, why + PLAN_U0)
    rate, vanishing = decrease_polynomials(Fraction(gain))
    circle = P.trig_identities(("x", "cos(x)", "sin(x)"))[0]
    circle = {m[1:]: v for m, v in circle.items()}
    con = build_constraint(COORDS, (rate, P.scale(vanishing, -1)), (), (circle,), degree=2)
    sol = build_and_solve(Program((con,), decisions=1, objective=(Fraction(-1),)), mode="optimize")
    if not sol.ok:
        return Evidence("sos", None, f"no decrease rate found: {sol.reason}")
    best = sol.decisions[0]
    if best <= 0:
        return Evidence("sos", None, f"the best decrease rate found is {best:.3g}, not positive")
    detail = {"sdp_rate": best}
    why = ""
    for margin in (below(best * (1 - 1e-6), best * 1e-3), below(best / 2, best / 4)):
        if margin <= 0:
            continue
        target = P.sub(rate, P.scale(vanishing, margin))
        fixed = build_constraint(COORDS, (target,), (), (circle,), degree=2, zeros=ZEROS)
        cert, why = certify_constraint(fixed, target)
        if cert is not None:
            evidence = dict(C.sos_evidence(COORDS, cert), plan=plan, margin=str(margin))
            return Evidence("sos", "PROVED", f"d/dt gamma <= -{margin} gamma (1 - gamma) on the circle",
                            certificate=evidence, detail=dict(detail, margin=str(margin)))
    return Evidence("sos", None, f"the decrease rate {best:.6g} could not be certified exactly: {why}", detail=detail)


def search_done_decrease_sos(system, ctx: SearchContext = SearchContext()) -> Evidence:
    """plan.done.decrease: under DONE, gamma_n = DIST(s - n) decreases strictly away from s - n in {0, pi}."""
    return _check(system, "done", system.plans.nest_gain)


def search_steer_decrease_sos(system, ctx: SearchContext = SearchContext()) -> Evidence:
    """plan.steer.decrease: under STEER, gamma_c = DIST(s - z(b)) decreases strictly away from its critical points."""
    return _check(system, "steer", system.plans.steer_gain)
