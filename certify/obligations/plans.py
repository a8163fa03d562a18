"""The three plans of section 4: DRIVE realises delta and decreases phi; STEER and DONE decrease DIST.

plan.drive.realizes: the [plans.drive] inputs give delta(u0(v), u1(v)) = v (an exact
polynomial identity in v) and lie in U = U0 x U1 for |v| <= drive_gain.
plan.drive.decrease: with that identity, DRIVE (v = -drive_gain p / (1 + |p|)) gives
d/dt phi = -drive_gain pi p / (1 + |p|): -drive_gain pi^2 / (1 + |pi|) for p = pi, and
-drive_gain h pi_log^2 / (1 + |pi_log|), h = phi (1 - phi^k) / k > 0, for p = pi_log.
plan.steer.decrease, plan.done.decrease: u0 = 0 fixes b (inputs.decoupled) and
s' = -gain sin(s - t) / 2 gives d/dt DIST(s - t) = -gain DIST(s - t) (1 - DIST(s - t)).
Every claim is decided by the kernel from the spec; these functions only propose.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import sympy

from certify.engines.arb_eval import arb_float, run_arb, sign_of, to_arb
from certify.expr.program import Program, as_sympy
from certify.kernel.exact import PI_BELOW
from certify.obligations.declaration import Obligation, Prover, SearchContext
from certify.obligations.inputs import PLAN_U0, u0_without_zero
from certify.verdict import Evidence, Witness


def _composed(system):
    return as_sympy(system.delta).xreplace({system.u0: system.plans.drive_u0,
                                            **dict(zip(system.u1_syms, system.plans.drive_u1s))})


def _drive_inputs(system):
    """(name, u_j(v), interval of U) for u0 and every steering input u1 (dim S = 1) or u1_1, ..., u1_m."""
    return (("u0", system.plans.drive_u0, system.U0),
            *zip((s.name for s in system.u1_syms), system.plans.drive_u1s, system.U1_box))


def _is_poly(expr, v) -> bool:
    try:
        return sympy.Poly(sympy.expand(expr), v) is not None and not (as_sympy(expr).free_symbols - {v})
    except sympy.PolynomialError:
        return False


def _range_pieces(system) -> int:
    v = system.v
    degree = max(sympy.Poly(sympy.expand(e), v).degree() for _, e, _ in _drive_inputs(system))
    return 1 if degree <= 1 else 64


def _range_witness(system):
    """A rational v in [-g, g] where u(v) leaves U for certain (endpoints and critical points)."""
    v, g = system.v, system.plans.drive_gain
    candidates = {-g, g, Fraction(0)}
    for _, e, _ in _drive_inputs(system):
        for root in sympy.real_roots(sympy.Poly(sympy.diff(sympy.expand(e), v), v)) if sympy.diff(e, v) != 0 else []:
            q = Fraction(float(root)).limit_denominator(10 ** 6)
            if -g <= q <= g:
                candidates.add(q)
    for q in sorted(candidates):
        for kind, e, (lo, hi) in _drive_inputs(system):
            val = run_arb(Program.from_sympy([e], (v,)), [q])[0]
            if val < to_arb(lo) or val > to_arb(hi):
                return q, kind, arb_float(val)
    return None


def search_drive_realizes(system, ctx: SearchContext = SearchContext()) -> Evidence:
    v = system.v
    composed = _composed(system)
    if not (_is_poly(composed, v) and all(_is_poly(e, v) for _, e, _ in _drive_inputs(system))):
        return Evidence("exact", None, "the [plans.drive] inputs or delta(u0(v), u1(v)) are not polynomial in v: "
                        "no exact identity can be checked")
    residual = sympy.expand(composed - v)
    g = system.plans.drive_gain
    if residual != 0:
        for q in (g, -g, g / 2, -g / 2, g / 3):
            val = run_arb(Program.from_sympy([residual], (v,)), [q])[0]
            if sign_of(val) in (1, -1):
                return Evidence("exact", "REFUTED", f"delta(u0(v), u1(v)) = {arb_float(val) + float(q):.6g} != v "
                                f"at v = {float(q):g}: DRIVE does not realise the requested driving value",
                                certificate={"v": str(q), "kind": "identity"},
                                witness=Witness((float(q),), ("v",), "drive_mismatch", {"residual": arb_float(val)}))
        return Evidence("exact", None, "delta(u0(v), u1(v)) - v is not identically 0, but no v certified it")
    bad = _range_witness(system)
    if bad is not None:
        q, kind, val = bad
        return Evidence("exact", "REFUTED", f"{kind}({float(q):g}) = {val:.6g} lies outside U", certificate={
            "v": str(q), "kind": kind}, witness=Witness((float(q),), ("v",), "drive_outside_U", {kind: val}))
    pieces = _range_pieces(system)
    return Evidence("exact", "PROVED", f"delta(u0(v), u1(v)) = v exactly, and u(v) lies in U for |v| <= {float(g):g}",
                    certificate={"pieces": pieces}, detail={"drive_gain": float(g)})


def search_drive_decrease(system, ctx: SearchContext = SearchContext()) -> Evidence:
    """DRIVE: d/dt phi = -drive_gain h p^2 / (1 + |p|) by the realising identity (h = 1 for p = pi)."""
    realizes = search_drive_realizes(system)
    if realizes.claim != "PROVED":
        return Evidence("exact", None, f"needs plan.drive.realizes, which is not established: {realizes.reason}")
    g, proj = float(system.plans.drive_gain), system.plans.projection
    rate = (f"-{g:g} * pi^2 / (1 + |pi|)" if proj == "phi"
            else f"-{g:g} * h * pi_log^2 / (1 + |pi_log|)")
    where = "" if proj == "phi" else " (h = phi (1 - phi^k) / k > 0)"
    return Evidence("exact", "PROVED", f"d/dt phi = {rate} <= 0 under DRIVE{where}; = 0 exactly where pi = 0",
                    certificate={"projection": proj, "pieces": realizes.certificate["pieces"]},
                    detail={"rate": f"d/dt phi = {rate}", "projection": proj})


def _gain_decrease(system, which: str) -> Evidence:
    """s_i' = -gain sin(s_i - t_i) / 2 on every steering coordinate: d/dt sum_i DIST(s_i - t_i) < 0 off the critical set."""
    gain = system.plans.steer_gain if which == "steer" else system.plans.nest_gain
    why = u0_without_zero(system)
    if why:
        return Evidence("exact", None, why + PLAN_U0)
    at_zero = sympy.simplify(as_sympy(system.delta).xreplace({system.u0: sympy.Integer(0)}))
    if at_zero != 0:
        return Evidence("exact", None, "delta(0, u1) is not identically 0: u0 = 0 does not fix b (inputs.decoupled)")
    target = "z(b)" if which == "steer" else "n"
    if not all(lo < 0 < hi for lo, hi in system.U1_box):
        return _saturation_refutation(system, which, gain, target)
    if system.steering_space == "interval":
        wide = [i for i, (lo, hi) in enumerate(system.steer_box) if hi - lo > PI_BELOW]
        if wide:
            lo, hi = system.steer_box[wide[0]]
            return Evidence("exact", None, f"[steering] bounds[{wide[0]}] = [{float(lo):g}, {float(hi):g}] is wider "
                            f"than pi: {which.upper()} (s' = -gain sin(s - target) / 2) may drive s out of S")
    if len(system.steer_syms) == 1:
        s = system.steer_coords[0]
        return Evidence("exact", "PROVED", f"{which.upper()}: d/dt DIST({s} - {target}) = -{float(gain):g} DIST "
                        f"(1 - DIST) < 0 away from {s} - {target} in {{0, pi}}, b fixed", certificate={"plan": which},
                        detail={"rate": f"-{float(gain):g} gamma (1 - gamma)", "gain": float(gain)})
    s = ", ".join(system.steer_coords)
    return Evidence("exact", "PROVED", f"{which.upper()}: d/dt sum_i DIST(s_i - {target}_i) = -{float(gain):g} sum_i "
                    f"DIST_i (1 - DIST_i) < 0 away from every s_i - {target}_i in {{0, pi}} (s = ({s})), b fixed",
                    certificate={"plan": which},
                    detail={"rate": f"-{float(gain):g} sum_i gamma_i (1 - gamma_i)", "gain": float(gain)})


def search_steer_decrease(system, ctx: SearchContext = SearchContext()) -> Evidence:
    return _gain_decrease(system, "steer")


def search_done_decrease(system, ctx: SearchContext = SearchContext()) -> Evidence:
    return _gain_decrease(system, "done")


def _saturation_refutation(system, which: str, gain, target: str) -> Evidence:
    """U1[i] = [lo, hi] not around 0: at w = s - target with w_j = 0 for j != i and sin w_i of the sign the plan
    needs, the automaton's saturated input sat(-gain sin(w_i) / 2) is >= 0 where it should be < 0 (or the reverse),
    so d/dt sum_j DIST(w_j) = sin(w_i) / 2 * sat(...) >= 0: the plan as applied does not decrease it."""
    i = next(j for j, (lo, hi) in enumerate(system.U1_box) if not lo < 0 < hi)
    lo, hi = system.U1_box[i]
    want = 1 if lo >= 0 else -1  # lo >= 0 cannot apply a negative input: sin w > 0 asks for one
    if system.steering_space == "circle":
        candidates = [Fraction(3, 2) * want]
    elif which == "done":
        s_lo, s_hi = system.steer_box[i]
        n = system.nest[i]
        candidates = [s_lo - n + (s_hi - s_lo) * Fraction(j, 64) for j in range(65)]
        candidates = sorted((w for w in candidates if w != 0 and float(np.sin(float(w))) * want > 0),
                            key=lambda w: -abs(float(np.sin(float(w)))))
    else:
        return Evidence("exact", None, f"U1 = [{float(lo):g}, {float(hi):g}] is not a neighbourhood of 0, so "
                        "saturation may stop STEER; on an interval S no witness heading is certified")
    if candidates:
        w = candidates[0]
        rate = 0.5 * float(np.sin(float(w))) * min(max(-float(gain) * float(np.sin(float(w))) / 2, float(lo)), float(hi))
        m, name = len(system.U1_box), system.steer_coords[i]
        ws = [Fraction(0)] * m
        ws[i] = w
        which_u1 = "U1" if m == 1 else f"U1[{i}]"
        return Evidence("exact", "REFUTED", f"{which.upper()}: {which_u1} = [{float(lo):g}, {float(hi):g}] is not a "
                        f"neighbourhood of 0: at {name} - {target} = {float(w):.4g} the plan asks "
                        f"u1 = {-float(gain) * float(np.sin(float(w))) / 2:.4g}, saturated to U1 it gives "
                        f"d/dt DIST = {rate:.4g} >= 0",
                        certificate={"plan": which, "w": str(w) if m == 1 else [str(x) for x in ws]},
                        witness=Witness(tuple(float(x) for x in ws), tuple(f"{c} - {target}" for c in system.steer_coords),
                                        "no_decrease", {"rate": rate}))
    return Evidence("exact", None, f"U1 = [{float(lo):g}, {float(hi):g}] is not a neighbourhood of 0, but no "
                    "witness heading lies in S")


DECLARATIONS = (
    Obligation("plan.drive.realizes", "DRIVE realises delta",
               "the [plans.drive] inputs lie in U and give delta(u0(v), u1(v)) = v for |v| <= drive_gain", "U",
               places=(("plans.drive", None), ("dynamics", "delta")),
               provers=(Prover("exact", "certify.obligations.plans:search_drive_realizes"),)),
    Obligation("plan.drive.decrease", "DRIVE decreases phi",
               "under DRIVE d/dt phi = pi * delta(p(q)) <= 0 on Q, with equality only where pi = 0", "Q",
               places=(("plans", "drive_gain"), ("plans", "projection"), ("plans.drive", None), ("plans", None)),
               provers=(Prover("exact", "certify.obligations.plans:search_drive_decrease"),),
               falsifier="certify.obligations.falsify:falsify_drive_decrease"),
    Obligation("plan.steer.decrease", "STEER decreases gamma_c",
               "under STEER (u0 = 0, b fixed) gamma_c = DIST(s - z(b)) strictly decreases away from its "
               "critical points", "Q",
               places=(("plans", "steer_gain"), ("inputs", "u1"), ("plans", None)),
               provers=(Prover("exact", "certify.obligations.plans:search_steer_decrease"),
                        Prover("sos", "certify.obligations.plan_sos:search_steer_decrease_sos")),
               falsifier="certify.obligations.falsify:falsify_steer_decrease"),
    Obligation("plan.done.decrease", "DONE decreases gamma_n",
               "under DONE gamma_n = DIST(s - n) strictly decreases away from s = n and s = n + pi; b fixed", "S",
               places=(("plans", "nest_gain"), ("inputs", "u1"), ("task", "nest")),
               provers=(Prover("exact", "certify.obligations.plans:search_done_decrease"),
                        Prover("sos", "certify.obligations.plan_sos:search_done_decrease_sos")),
               falsifier="certify.obligations.falsify:falsify_done_decrease"),
)
