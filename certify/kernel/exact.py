"""The exactly decided obligations: the kernel decides them from the spec and a small witness."""

from __future__ import annotations

import re
from fractions import Fraction

from flint import fmpq

from certify.kernel.balls import CONTINUOUS, ENCLOSE, DomainError, Tape, env, iv_add, nonzero, to_fmpq
from certify.kernel.boxes import CertError, evidence, integer, rational, vector
from certify.kernel.calculus import collapse, free_vars
from certify.kernel.witness import Refuted, approx, refutation

_ENTRY = re.compile(r"obstacles\[(0|[1-9][0-9]*)\]")


def delta(spec, u0, u1, mode: int = ENCLOSE):
    """delta at u0 and u1 = one value per steering coordinate (each a rational point or a (lo, hi) range)."""
    try:
        return Tape([spec.delta], spec.inputs).run(env(spec.inputs, (u0, *u1)), mode)[0]
    except DomainError as err:
        raise CertError("delta", f"domain error: {err}") from None


def decoupled(spec) -> bool:
    """delta(0, u1) encloses exactly to 0 over the box U1: u0 = 0 holds b fixed."""
    value = delta(spec, 0, spec.u1_box)
    return isinstance(value, fmpq) and value == 0


def zero_in_u0(spec) -> bool:
    """0 in U0: the input u0 = 0 that STEER and DONE apply is admissible."""
    return spec.u0[0] <= 0 <= spec.u0[1]


def _in_u1(spec, u1) -> bool:
    return all(lo <= x <= hi for (lo, hi), x in zip(spec.u1_box, u1))


def saturation_keeps_sign(spec) -> None:
    """U1 = prod [lo_i, hi_i] with every lo_i < 0 < hi_i: saturating each s_i' to [lo_i, hi_i] keeps its sign and
    its zeros (STEER and DONE as applied, coordinate by coordinate)."""
    for i, (lo, hi) in enumerate(spec.u1_box):
        if not lo < 0 < hi:
            which = "U1" if len(spec.u1_box) == 1 else f"U1[{i}]"
            raise CertError("decrease", f"{which} = [{lo}, {hi}] is not a neighbourhood of 0: saturation to U1 "
                            "may stop or reverse the plan's input")


# A rational just below pi: an interval steering coordinate no wider than it keeps the plans inside S.
PI_BELOW = Fraction(314159265358979, 10**14)


def steering_invariant(spec) -> None:
    """On an interval coordinate [lo_i, hi_i] with hi_i - lo_i <= PI_BELOW < pi, the law s_i' = sat_i(-gain sin(s_i -
    t_i) / 2) with t_i in [lo_i, hi_i] points inward at both ends (s_i - t_i in [-pi, 0] at lo_i, in [0, pi] at hi_i),
    so S stays invariant under STEER and DONE; on a wider interval it may leave S (circle coordinates: nothing)."""
    for i, (lo, hi) in enumerate(spec.steering_bounds or ()):
        if hi - lo > PI_BELOW:
            raise CertError("decrease", f"[steering] bounds[{i}] = [{lo}, {hi}] is wider than pi: STEER and DONE may "
                            "drive s out of S")


def check_decoupled_obstacles(cert: dict, spec) -> str | Refuted:
    """structure.decoupled_obstacles: no obstacle entry nor gamma mentions s (read after dropping 0 * s).

    REFUTED: the entry takes rigorously different values at (s1, b) and (s2, b), so it is not a function of b.
    """
    named = {f"obstacles[{j}]": e for j, e in enumerate(spec.entries)} | {"gamma": spec.gamma}
    mentions = {what: free_vars(collapse(node)) & set(spec.steering) for what, node in named.items()}
    ev = evidence(cert, set(), {"entry", "coordinate", "point", "other_steering"})
    if cert["verdict"] == "PROVED":
        bad = sorted(what for what, found in mentions.items() if found)
        if bad:
            raise CertError("decoupled", f"{bad[0]} mentions {sorted(mentions[bad[0]])[0]}")
        return "no entry mentions a steering coordinate"
    entry, coordinate = ev["entry"], ev["coordinate"]
    if not isinstance(entry, str) or not (entry == "gamma" or _ENTRY.fullmatch(entry)) or entry not in named:
        raise CertError("format", f"evidence.entry {entry!r:.40} names no obstacle entry nor gamma")
    if coordinate not in spec.steering or coordinate not in mentions[entry]:
        raise CertError("decoupled", f"{entry} does not mention {coordinate!r:.40}")
    names, ns = spec.steering + spec.body, len(spec.steering)
    point = vector(ev["point"], len(names), "evidence.point")
    other = vector(ev["other_steering"], ns, "evidence.other_steering") + point[ns:]
    if spec.bounds is not None and not all(lo <= p <= hi for (lo, hi), p in zip(spec.bounds, point[ns:])):
        raise CertError("decoupled", "the body point is outside [body] bounds")
    if not (spec.in_steering(point[:ns]) and spec.in_steering(other[:ns])):
        raise CertError("decoupled", "a steering value of the witness is not in S")
    tape = Tape([named[entry]], names)
    try:
        a, b = (tape.run(env(names, p))[0] for p in (point, other))
    except DomainError as err:
        raise CertError("decoupled", f"domain error: {err}") from None
    if not nonzero(iv_add(a, -b)):
        raise CertError("decoupled", f"{entry} is not rigorously different at the two steering values")
    return refutation(f"{entry} depends on {coordinate}", "steering_dependence", names, point, entry=entry,
                      coordinate=coordinate, other_steering=[float(x) for x in other[:ns]], values=[approx(a), approx(b)])


def check_inputs_decoupled(cert: dict, spec) -> str | Refuted:
    """inputs.decoupled: delta(0, u1) = 0 for every u1 in the box U1 (the enclosure is exactly 0).

    REFUTED {"u1": r} (dim S = 1) or {"u1": [r_1, ..., r_m]}: a point of U1 with delta(0, u1) certainly nonzero;
    or {"u0": [lo, hi]}: the spec's U0, which does not hold 0, so the input u0 = 0 of STEER and DONE is not
    admissible (PROVED needs 0 in U0).
    """
    refuted_u0 = cert["verdict"] == "REFUTED" and isinstance(cert["evidence"], dict) and "u0" in cert["evidence"]
    ev = evidence(cert, set(), {"u0"} if refuted_u0 else {"u1"})
    if cert["verdict"] == "PROVED":
        if not zero_in_u0(spec):
            raise CertError("decoupled", f"0 is not in U0 = [{spec.u0[0]}, {spec.u0[1]}]: u0 = 0 is not an input")
        if not decoupled(spec):
            raise CertError("decoupled", "delta(0, u1) does not enclose exactly to 0 over U1")
        return "delta(0, U1) = {0}"
    if refuted_u0:
        if vector(ev["u0"], 2, "evidence.u0") != spec.u0 or zero_in_u0(spec):
            raise CertError("decoupled", "evidence.u0 is not the spec's U0, or U0 holds 0")
        return refutation(f"0 is not in U0 = [{spec.u0[0]}, {spec.u0[1]}]: STEER and DONE (u0 = 0) are not admissible",
                          "zero_not_in_U0", (f"{spec.inputs[0]}_lo", f"{spec.inputs[0]}_hi"), spec.u0)
    ns = len(spec.steering)
    u1 = (rational(ev["u1"], "evidence.u1"),) if ns == 1 else vector(ev["u1"], ns, "evidence.u1")
    shown = ", ".join(str(x) for x in u1)
    value = delta(spec, 0, u1) if _in_u1(spec, u1) else 0
    if not nonzero(value):
        raise CertError("decoupled", f"u1 = ({shown}) is not in U1 with delta(0, u1) certainly nonzero")
    return refutation(f"delta(0, {shown}) != 0", "coupled_inputs", spec.inputs, (0, *u1), delta=approx(value))


def check_steering_range(cert: dict, spec) -> str | Refuted:
    """inputs.full_steering_range: the box U1 contains a neighbourhood of 0 in R^m, i.e. lo_i < 0 < hi_i for every i.

    REFUTED repeats the spec's failing bounds: {"u1": [lo, hi]}, with "coordinate": i when dim S >= 2.
    """
    ns = len(spec.steering)
    ev = evidence(cert, set(), {"u1"} if ns == 1 else {"u1", "coordinate"})
    if cert["verdict"] == "PROVED":
        bad = [i for i, (lo, hi) in enumerate(spec.u1_box) if not lo < 0 < hi]
        if bad:
            lo, hi = spec.u1_box[bad[0]]
            raise CertError("steering", f"U1[{bad[0]}] = [{lo}, {hi}] is not a neighbourhood of 0")
        return "U1 = " + " x ".join(f"[{lo}, {hi}]" for lo, hi in spec.u1_box) + " contains a neighbourhood of 0"
    i = 0 if ns == 1 else integer(ev["coordinate"], 0, ns - 1, "evidence.coordinate")
    lo, hi = spec.u1_box[i]
    if vector(ev["u1"], 2, "evidence.u1") != (lo, hi) or lo < 0 < hi:
        raise CertError("steering", "evidence.u1 is not the spec's U1 failing lo < 0 < hi")
    name = spec.inputs[1 + i]
    return refutation(f"U1{'' if ns == 1 else f'[{i}]'} = [{lo}, {hi}] misses a neighbourhood of 0", "steering_range",
                      (f"{name}_lo", f"{name}_hi"), (lo, hi))


def check_driving_range(cert: dict, spec) -> str | Refuted:
    """inputs.full_driving_range: delta(u+) >= floor > 0 >= -floor >= delta(u-), u+- = (u0, u1_1, ..., u1_m) in the
    box U = U0 x U1, delta continuous on U.

    U is convex, so the segment from u- to u+ lies in U and the intermediate value theorem along it gives
    [-floor, floor] in delta(U).  REFUTED {"side": "+", "bound": r}:
    r <= 0 and delta <= r on U; side "-": r >= 0 and delta >= r on U.
    """
    ev = evidence(cert, {"u_plus", "u_minus", "floor"}, {"side", "bound"})
    if cert["verdict"] == "REFUTED":
        bound = rational(ev["bound"], "evidence.bound")
        value = delta(spec, spec.u0, spec.u1_box)
        if ev["side"] == "+" and bound <= 0 and value <= to_fmpq(bound):
            said = f"delta <= {bound} on U"
        elif ev["side"] == "-" and bound >= 0 and value >= to_fmpq(bound):
            said = f"delta >= {bound} on U"
        else:
            raise CertError("driving", "the enclosure of delta over U does not keep to the stated side")
        box = (spec.u0, *spec.u1_box)  # no point: the whole box U, on which delta keeps to one side
        return refutation(said, "driving_range", (f"{name}_{end}" for name in spec.inputs for end in ("lo", "hi")),
                          (x for pair in box for x in pair), side=ev["side"], bound=float(bound))
    floor = rational(ev["floor"], "evidence.floor")
    if floor <= 0:
        raise CertError("driving", "floor is not > 0")
    delta(spec, spec.u0, spec.u1_box, CONTINUOUS)
    for side, name in ((1, "u_plus"), (-1, "u_minus")):
        u = vector(ev[name], 1 + len(spec.steering), f"evidence.{name}")
        if not (spec.u0[0] <= u[0] <= spec.u0[1] and _in_u1(spec, u[1:])):
            raise CertError("driving", f"{name} is not in U")
        value = delta(spec, u[0], u[1:])
        if not (value >= to_fmpq(floor) if side > 0 else value <= to_fmpq(-floor)):
            raise CertError("driving", f"delta({name}) does not reach {'' if side > 0 else '-'}floor")
    return f"[-{floor}, {floor}] lies in delta(U)"


def check_destination(cert: dict, spec) -> str | Refuted:
    """navigation.destination: every e_j(d) > 0 and, with declared [body] bounds, d strictly inside them (d in the
    interior of B, the free space inside the box); REFUTED: e_j(d) <= 0."""
    values = Tape(list(spec.entries), spec.body).run(env(spec.body, spec.destination))
    j = evidence(cert, set(), {"entry"}).get("entry")
    if cert["verdict"] == "PROVED":
        if spec.bounds is not None and spec.sphere_world is None and not spec.periodic and not all(
                lo < x < hi for x, (lo, hi) in zip(spec.destination, spec.bounds)):
            raise CertError("destination", "d is not strictly inside [body] bounds (B is the free space inside the box)")
        bad = [j for j, v in enumerate(values) if not v > 0]
        if bad:
            raise CertError("destination", f"e_{bad[0]}(d) is not certainly > 0")
        return "every e_j(d) > 0"
    if not isinstance(j, int) or isinstance(j, bool) or not 0 <= j < len(values) or not values[j] <= 0:
        raise CertError("destination", f"entry {j!r:.20}: e_j(d) is not certainly <= 0")
    return refutation(f"e_{j}(d) <= 0", "destination_outside", spec.body, spec.destination, entry=j,
                      value=approx(values[j]))
