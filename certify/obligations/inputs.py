"""The input assumptions of section 3.3: Decoupled Inputs, Full Steering and Driving Range.

U1 is a box, one interval [lo_i, hi_i] per steering coordinate (s_i' = u1_i).
inputs.decoupled: delta(0, u1) = 0 for every u1 in U1 (sympy decides delta(0, u1) == 0;
a refutation is a u1 with delta(0, u1) != 0, re-evaluated with arb).
inputs.full_steering_range: lo_i < 0 < hi_i for every interval of U1 (exact rationals), so the
box U1 contains a neighbourhood of 0 in R^m.
inputs.full_driving_range: witnesses u+ and u- in the box U with delta(u+) >= dl and
delta(u-) <= -dl; U is a box, hence connected, and delta continuous on it, so the
intermediate value theorem puts [-dl, dl] in Im delta.  A refutation is a certified sign:
delta >= 0 (or <= 0) on all of U.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import sympy

from certify.engines.arb_eval import arb_float, run_arb, sign_of, to_arb
from certify.expr.numeric import run
from certify.expr.program import Program
from certify.obligations.declaration import Obligation, Prover, SearchContext
from certify.verdict import Evidence, Witness

DRIVING_GRID = 33  # grid points per input coordinate where the driving-range witnesses are looked for


def _grid(lo: Fraction, hi: Fraction, samples: int) -> list[Fraction]:
    return [lo + (hi - lo) * Fraction(i, samples - 1) for i in range(samples)] if lo < hi else [lo]


def _u1_names(system) -> tuple[str, ...]:
    return tuple(s.name for s in system.u1_syms)


PLAN_U0 = ": the plan's u0 = 0 is not an input (inputs.decoupled is REFUTED)"  # the plan searches' reason


def u0_without_zero(system) -> str | None:
    """"0 is not in U0 = [lo, hi]" when U0 excludes the input u0 = 0 that STEER and DONE apply, else None."""
    lo, hi = system.U0
    return None if lo <= 0 <= hi else f"0 is not in U0 = [{float(lo):g}, {float(hi):g}]"


def search_decoupled(system, ctx: SearchContext = SearchContext()) -> Evidence:
    why = u0_without_zero(system)
    if why:
        return Evidence("exact", "REFUTED", f"{why}: STEER and DONE apply u0 = 0, which is not an admissible input",
                        certificate={"u0": [str(x) for x in system.U0]},
                        witness=Witness(tuple(float(x) for x in system.U0), ("u0_lo", "u0_hi"), "zero_not_in_U0"))
    at_zero = sympy.simplify(system.delta.xreplace({system.u0: sympy.Integer(0)}))
    if at_zero == 0:
        return Evidence("exact", "PROVED", "delta(0, u1) simplifies to 0", certificate={})
    program = Program.from_sympy([at_zero], system.u1_syms)
    if len(system.U1_box) == 1:
        lo, hi = system.U1
        candidates = [(q,) for q in [lo, hi, (lo + hi) / 2] + [lo + (hi - lo) * Fraction(i, 64) for i in range(1, 64)]]
    else:  # corners and centre first, then a grid of about 4096 points
        per = max(2, round(4096 ** (1 / len(system.U1_box))))
        candidates = [tuple((lo + hi) / 2 for lo, hi in system.U1_box)]
        candidates += list(itertools.product(*system.U1_box)) + list(itertools.product(
            *(_grid(lo, hi, per) for lo, hi in system.U1_box)))
    for u1 in candidates:
        try:
            val = run_arb(program, list(u1))[0]
        except ValueError:
            continue
        if sign_of(val) in (1, -1):
            shown = ", ".join(f"{float(q):g}" for q in u1)
            return Evidence("exact", "REFUTED", f"delta(0, {shown}) = {arb_float(val):.6g} != 0: "
                            "steering also drives the body",
                            certificate={"u1": str(u1[0]) if len(u1) == 1 else [str(q) for q in u1]},
                            witness=Witness((0.0, *(float(q) for q in u1)), ("u0", *_u1_names(system)),
                                            "coupled_inputs", {"delta": arb_float(val)}))
    return Evidence("exact", None, "delta(0, u1) does not simplify to 0, and no u1 with delta(0, u1) != 0 "
                    "was certified")


def search_full_steering_range(system, ctx: SearchContext = SearchContext()) -> Evidence:
    box = system.U1_box
    shown = " x ".join(f"[{float(lo):g}, {float(hi):g}]" for lo, hi in box)
    bad = [i for i, (lo, hi) in enumerate(box) if not lo < 0 < hi]
    if not bad:
        return Evidence("exact", "PROVED", f"U1 = {shown} contains a neighbourhood of 0",
                        certificate={}, detail={"margin": float(min(min(-lo, hi) for lo, hi in box))})
    i = bad[0]
    lo, hi = box[i]
    certificate: dict = {"u1": [str(lo), str(hi)]}
    if len(box) > 1:
        certificate["coordinate"] = i
    which = "U1" if len(box) == 1 else f"U1 = {shown}: its interval {i} ({system.steer_coords[i]})"
    names = ("u1_lo", "u1_hi") if len(box) == 1 else (f"u1_{i + 1}_lo", f"u1_{i + 1}_hi")
    return Evidence("exact", "REFUTED", f"{which} = [{float(lo):g}, {float(hi):g}] does not contain a neighbourhood "
                    "of 0", certificate=certificate,
                    witness=Witness((float(lo), float(hi)), names, "steering_range", {}))


def search_full_driving_range(system, ctx: SearchContext = SearchContext()) -> Evidence:
    inputs = (system.U0, *system.U1_box)
    samples = max(2, round((DRIVING_GRID ** 2) ** (1 / len(inputs))))  # DRIVING_GRID per coordinate when dim S = 1
    program = Program.from_sympy([system.delta], (system.u0, *system.u1_syms))
    pts = list(itertools.product(*(_grid(lo, hi, samples) for lo, hi in inputs)))
    vals = run(program, [np.array([float(p[j]) for p in pts]) for j in range(len(inputs))])[0]
    vals = np.nan_to_num(vals, nan=0.0)
    i_plus, i_minus = int(np.argmax(vals)), int(np.argmin(vals))
    if vals[i_plus] > 0 and vals[i_minus] < 0:
        u_plus, u_minus = pts[i_plus], pts[i_minus]
        try:
            d_plus = run_arb(program, u_plus)[0]
            d_minus = run_arb(program, u_minus)[0]
        except ValueError as exc:
            return Evidence("exact", None, f"delta could not be evaluated rigorously at the witnesses: {exc}")
        if d_plus > 0 and d_minus < 0:
            floor = Fraction(min(float(d_plus.lower()), float(-d_minus.upper()))).limit_denominator(10**6)
            floor = min(floor, Fraction(float(d_plus.lower())), Fraction(float(-d_minus.upper())))
            if floor > 0 and d_plus >= to_arb(floor) and -d_minus >= to_arb(floor):
                return Evidence("exact", "PROVED",
                                f"delta({_fmt(u_plus)}) >= {float(floor):.6g} and delta({_fmt(u_minus)}) <= "
                                f"-{float(floor):.6g}; U is a box, so [-dl, dl] lies in Im delta with "
                                f"dl = {float(floor):.6g}",
                                certificate={"u_plus": [str(q) for q in u_plus], "u_minus": [str(q) for q in u_minus],
                                             "floor": str(floor)},
                                detail={"driving_floor": float(floor)})
    side = "-" if vals[i_minus] >= 0 else "+"
    sign = _certified_sign(system, program, side)
    if sign is not None:
        word = "negative" if side == "-" else "positive"
        names = tuple(f"{name}_{end}" for name in ("u0", *_u1_names(system)) for end in ("lo", "hi"))
        return Evidence("exact", "REFUTED", f"delta takes no {word} value on U (certified {sign}), so Im delta "
                        "contains no interval around 0", certificate={"side": side, "bound": "0"},
                        witness=Witness(tuple(float(x) for pair in inputs for x in pair), names, "driving_range",
                                        {"side": side, "bound": 0.0}))
    return Evidence("exact", None, f"sampling found delta of one sign only ({'>= 0' if side == '-' else '<= 0'}) "
                    f"in {len(pts)} points, but no certificate of the sign was found")


def _certified_sign(system, program, side):
    """'delta >= 0 on U' (side '-') or 'delta <= 0 on U' (side '+') from one interval enclosure over U."""
    from certify.engines.interval.backend import run_interval

    inputs = (system.U0, *system.U1_box)
    (lo, hi), = run_interval(program, [np.array([float(a)]) for a, _ in inputs], [np.array([float(b)]) for _, b in inputs])
    if side == "-" and lo[0] >= 0:
        return "delta >= 0"
    if side == "+" and hi[0] <= 0:
        return "delta <= 0"
    return None


def _fmt(u) -> str:
    return ", ".join(f"{float(q):g}" for q in u)


DECLARATIONS = (
    Obligation("inputs.decoupled", "Decoupled Inputs", "u0 = 0 implies delta(0, u1) = 0 for every u1 in U1", "U",
               places=(("dynamics", "delta"), ("inputs", "u0")),
               provers=(Prover("exact", "certify.obligations.inputs:search_decoupled"),)),
    Obligation("inputs.full_steering_range", "Full Steering Range", "U1 contains a neighbourhood of 0", "U",
               places=(("inputs", "u1"),),
               provers=(Prover("exact", "certify.obligations.inputs:search_full_steering_range"),)),
    Obligation("inputs.full_driving_range", "Full Driving Range",
               "[-dl, dl] lies in Im delta for a certified dl > 0", "U",
               places=(("dynamics", "delta"), ("inputs", "u0")),
               provers=(Prover("exact", "certify.obligations.inputs:search_full_driving_range"),)),
)
