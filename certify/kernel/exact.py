"""The exactly decided obligations: the kernel decides them from the spec and a small witness."""

from __future__ import annotations

import re

from flint import fmpq

from certify.kernel.balls import CONTINUOUS, ENCLOSE, DomainError, Tape, env, iv_add, nonzero, to_fmpq
from certify.kernel.boxes import CertError, evidence, rational, vector
from certify.kernel.calculus import collapse, free_vars

_ENTRY = re.compile(r"obstacles\[(0|[1-9][0-9]*)\]")


def delta(spec, u0, u1, mode: int = ENCLOSE):  # u0, u1: rational points or (lo, hi) ranges
    """delta over u0, u1 (each a rational point or a (lo, hi) range)."""
    try:
        return Tape([spec.delta], ("u0", "u1")).run(env(("u0", "u1"), (u0, u1)), mode)[0]
    except DomainError as err:
        raise CertError("delta", f"domain error: {err}") from None


def decoupled(spec) -> bool:
    """delta(0, u1) encloses exactly to 0 over U1: u0 = 0 holds b fixed."""
    value = delta(spec, 0, spec.u1)
    return isinstance(value, fmpq) and value == 0


def saturation_keeps_sign(spec) -> None:
    """U1 = [lo, hi] with lo < 0 < hi: saturating s' to U1 keeps its sign and its zeros (STEER and DONE as applied)."""
    if not spec.u1[0] < 0 < spec.u1[1]:
        raise CertError("decrease", f"U1 = [{spec.u1[0]}, {spec.u1[1]}] is not a neighbourhood of 0: saturation to U1 "
                        "may stop or reverse the plan's input")


def check_decoupled_obstacles(cert: dict, spec) -> str:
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
    tape = Tape([named[entry]], names)
    try:
        a, b = (tape.run(env(names, p))[0] for p in (point, other))
    except DomainError as err:
        raise CertError("decoupled", f"domain error: {err}") from None
    if not nonzero(iv_add(a, -b)):
        raise CertError("decoupled", f"{entry} is not rigorously different at the two steering values")
    return f"{entry} depends on {coordinate}"


def check_inputs_decoupled(cert: dict, spec) -> str:
    """inputs.decoupled: delta(0, u1) = 0 for every u1 in U1 (the enclosure is exactly 0)."""
    ev = evidence(cert, set(), {"u1"})
    if cert["verdict"] == "PROVED":
        if not decoupled(spec):
            raise CertError("decoupled", "delta(0, u1) does not enclose exactly to 0 over U1")
        return "delta(0, U1) = {0}"
    u1 = rational(ev["u1"], "evidence.u1")
    if not spec.u1[0] <= u1 <= spec.u1[1] or not nonzero(delta(spec, 0, u1)):
        raise CertError("decoupled", f"u1 = {u1} is not in U1 with delta(0, u1) certainly nonzero")
    return f"delta(0, {u1}) != 0"


def check_steering_range(cert: dict, spec) -> str:
    """inputs.full_steering_range: U1 = [lo, hi] with lo < 0 < hi; REFUTED repeats the spec's failing bounds."""
    lo, hi = spec.u1
    ev = evidence(cert, set(), {"u1"})
    if cert["verdict"] == "PROVED":
        if not lo < 0 < hi:
            raise CertError("steering", f"U1 = [{lo}, {hi}] is not a neighbourhood of 0")
        return f"U1 = [{lo}, {hi}] contains a neighbourhood of 0"
    if vector(ev["u1"], 2, "evidence.u1") != (lo, hi) or lo < 0 < hi:
        raise CertError("steering", "evidence.u1 is not the spec's U1 failing lo < 0 < hi")
    return f"U1 = [{lo}, {hi}] misses a neighbourhood of 0"


def check_driving_range(cert: dict, spec) -> str:
    """inputs.full_driving_range: delta(u+) >= floor > 0 >= -floor >= delta(u-), u+-  in U, delta continuous on U.

    The intermediate value theorem then gives [-floor, floor] in delta(U).  REFUTED {"side": "+", "bound": r}:
    r <= 0 and delta <= r on U; side "-": r >= 0 and delta >= r on U.
    """
    ev = evidence(cert, {"u_plus", "u_minus", "floor"}, {"side", "bound"})
    if cert["verdict"] == "REFUTED":
        bound = rational(ev["bound"], "evidence.bound")
        value = delta(spec, spec.u0, spec.u1)
        if ev["side"] == "+" and bound <= 0 and value <= to_fmpq(bound):
            return f"delta <= {bound} on U"
        if ev["side"] == "-" and bound >= 0 and value >= to_fmpq(bound):
            return f"delta >= {bound} on U"
        raise CertError("driving", "the enclosure of delta over U does not keep to the stated side")
    floor = rational(ev["floor"], "evidence.floor")
    if floor <= 0:
        raise CertError("driving", "floor is not > 0")
    delta(spec, spec.u0, spec.u1, CONTINUOUS)
    for side, name in ((1, "u_plus"), (-1, "u_minus")):
        u = vector(ev[name], 2, f"evidence.{name}")
        if not (spec.u0[0] <= u[0] <= spec.u0[1] and spec.u1[0] <= u[1] <= spec.u1[1]):
            raise CertError("driving", f"{name} is not in U")
        value = delta(spec, u[0], u[1])
        if not (value >= to_fmpq(floor) if side > 0 else value <= to_fmpq(-floor)):
            raise CertError("driving", f"delta({name}) does not reach {'' if side > 0 else '-'}floor")
    return f"[-{floor}, {floor}] lies in delta(U)"


def check_destination(cert: dict, spec) -> str:
    """navigation.destination: every e_j(d) > 0 (d in the interior of B); REFUTED: e_j(d) <= 0."""
    values = Tape(list(spec.entries), spec.body).run(env(spec.body, spec.destination))
    j = evidence(cert, set(), {"entry"}).get("entry")
    if cert["verdict"] == "PROVED":
        bad = [j for j, v in enumerate(values) if not v > 0]
        if bad:
            raise CertError("destination", f"e_{bad[0]}(d) is not certainly > 0")
        return "every e_j(d) > 0"
    if not isinstance(j, int) or isinstance(j, bool) or not 0 <= j < len(values) or not values[j] <= 0:
        raise CertError("destination", f"entry {j!r:.20}: e_j(d) is not certainly <= 0")
    return f"e_{j}(d) <= 0"
