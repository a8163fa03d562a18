"""The exactly decided obligations: the kernel decides them from the spec and a small witness."""

from __future__ import annotations

import re

from flint import fmpq

from certify.kernel.balls import CONTINUOUS, ENCLOSE, DomainError, Tape, box_value, nonzero, to_fmpq
from certify.kernel.boxes import CertError, is_int, keys, rational, vector
from certify.kernel.calculus import simplify
from certify.kernel.expr import free_vars

_ENTRY = re.compile(r"obstacles\[(0|[1-9][0-9]*)\]")


def _exactly_zero(v) -> bool:
    return isinstance(v, fmpq) and v == 0


def _delta(spec, env: dict, mode: int = ENCLOSE):
    try:
        return Tape([spec.delta], ("u0", "u1")).run(env, mode)[0]
    except DomainError as err:
        raise CertError("delta", f"domain error: {err}") from None


def check_decoupled_obstacles(cert: dict, spec) -> str:
    """structure.decoupled_obstacles: Q = S x B, no obstacle entry nor gamma mentions s.

    "Mentions" is read on the inlined tree after dropping identically-zero products.
    """
    named = {f"obstacles[{j}]": e for j, e in enumerate(spec.entries)} | {"gamma": spec.gamma}
    mentions = {what: free_vars(simplify(node)) & set(spec.steering) for what, node in named.items()}
    if cert["verdict"] == "PROVED":
        keys(cert["evidence"], set(), "evidence")
        bad = sorted(what for what, found in mentions.items() if found)
        if bad:
            raise CertError("decoupled", f"{bad[0]} mentions {sorted(mentions[bad[0]])[0]}")
        return "no entry mentions a steering coordinate"
    ev = keys(cert["evidence"], {"entry", "coordinate"}, "evidence")
    entry, coordinate = ev["entry"], ev["coordinate"]
    if not isinstance(entry, str) or not (entry == "gamma" or _ENTRY.fullmatch(entry)) or entry not in named:
        raise CertError("format", f"evidence.entry {entry!r:.40} names no obstacle entry nor gamma")
    if coordinate not in spec.steering or coordinate not in mentions[entry]:
        raise CertError("decoupled", f"{entry} does not mention {coordinate!r:.40}")
    return f"{entry} mentions {coordinate}"


def check_inputs_decoupled(cert: dict, spec) -> str:
    """inputs.decoupled: delta(0, u1) = 0 for every u1 in U1 (the enclosure is exactly 0)."""
    lo, hi = spec.u1
    if cert["verdict"] == "PROVED":
        keys(cert["evidence"], set(), "evidence")
        if not _exactly_zero(_delta(spec, {"u0": fmpq(0), "u1": box_value(lo, hi)})):
            raise CertError("decoupled", "delta(0, u1) does not enclose exactly to 0 over U1")
        return "delta(0, U1) = {0}"
    u1 = rational(keys(cert["evidence"], {"u1"}, "evidence")["u1"], "evidence.u1")
    if not lo <= u1 <= hi:
        raise CertError("decoupled", f"u1 = {u1} is not in U1")
    if not nonzero(_delta(spec, {"u0": fmpq(0), "u1": to_fmpq(u1)})):
        raise CertError("decoupled", f"delta(0, {u1}) is not certainly nonzero")
    return f"delta(0, {u1}) != 0"


def check_steering_range(cert: dict, spec) -> str:
    """inputs.full_steering_range: U1 = [lo, hi] with lo < 0 < hi (a neighbourhood of 0).

    REFUTED evidence {"u1": [lo, hi]} repeats the spec's bounds, which must fail lo < 0 < hi.
    """
    lo, hi = spec.u1
    if cert["verdict"] == "PROVED":
        keys(cert["evidence"], set(), "evidence")
        if not lo < 0 < hi:
            raise CertError("steering", f"U1 = [{lo}, {hi}] is not a neighbourhood of 0")
        return f"U1 = [{lo}, {hi}] contains a neighbourhood of 0"
    bounds = vector(keys(cert["evidence"], {"u1"}, "evidence")["u1"], 2, "evidence.u1")
    if bounds != (lo, hi) or lo < 0 < hi:
        raise CertError("steering", f"{[str(b) for b in bounds]} are not the spec's U1 failing lo < 0 < hi")
    return f"U1 = [{lo}, {hi}] misses a neighbourhood of 0"


def check_driving_range(cert: dict, spec) -> str:
    """inputs.full_driving_range: [-floor, floor] lies in delta(U), floor > 0.

    delta(u+) >= floor, delta(u-) <= -floor with u+, u- in the box U, and delta is
    continuous on U (so the intermediate value theorem fills the interval).  REFUTED
    {"side": "+", "bound": r}: r <= 0 and delta <= r on U (no positive value);
    {"side": "-", "bound": r}: r >= 0 and delta >= r on U.
    """
    box = {"u0": box_value(*spec.u0), "u1": box_value(*spec.u1)}
    if cert["verdict"] == "REFUTED":
        ev = keys(cert["evidence"], {"side", "bound"}, "evidence")
        bound = rational(ev["bound"], "evidence.bound")
        value = _delta(spec, box)
        if ev["side"] == "+" and bound <= 0 and value <= to_fmpq(bound):
            return f"delta <= {bound} on U"
        if ev["side"] == "-" and bound >= 0 and value >= to_fmpq(bound):
            return f"delta >= {bound} on U"
        raise CertError("driving", "the enclosure of delta over U does not keep to the stated side")
    ev = keys(cert["evidence"], {"u_plus", "u_minus", "floor"}, "evidence")
    floor = rational(ev["floor"], "evidence.floor")
    if floor <= 0:
        raise CertError("driving", "floor is not > 0")
    _delta(spec, box, CONTINUOUS)
    for side, name in ((1, "u_plus"), (-1, "u_minus")):
        u = vector(ev[name], 2, f"evidence.{name}")
        if not (spec.u0[0] <= u[0] <= spec.u0[1] and spec.u1[0] <= u[1] <= spec.u1[1]):
            raise CertError("driving", f"{name} is not in U")
        value = _delta(spec, {"u0": to_fmpq(u[0]), "u1": to_fmpq(u[1])})
        if not (value >= to_fmpq(floor) if side > 0 else value <= to_fmpq(-floor)):
            raise CertError("driving", f"delta({name}) does not reach {'' if side > 0 else '-'}floor")
    return f"[-{floor}, {floor}] lies in delta(U)"


def check_destination(cert: dict, spec) -> str:
    """navigation.destination: every e_j(d) > 0 (d in the interior of B)."""
    tape = Tape(list(spec.entries), spec.body)
    try:
        values = tape.run({name: to_fmpq(v) for name, v in zip(spec.body, spec.destination)})
    except DomainError as err:
        raise CertError("destination", f"domain error: {err}") from None
    if cert["verdict"] == "PROVED":
        keys(cert["evidence"], set(), "evidence")
        bad = [j for j, v in enumerate(values) if not v > 0]
        if bad:
            raise CertError("destination", f"e_{bad[0]}(d) is not certainly > 0")
        return "every e_j(d) > 0"
    j = keys(cert["evidence"], {"entry"}, "evidence")["entry"]
    if not is_int(j) or not 0 <= j < len(values) or not values[j] <= 0:
        raise CertError("destination", f"entry {j!r:.20}: e_j(d) is not certainly <= 0")
    return f"e_{j}(d) <= 0"
