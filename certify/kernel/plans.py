"""Kernel checks of the plan obligations: DRIVE realises delta and decreases phi; STEER and DONE decrease DIST.

plan.drive.realizes: with u(v) = ([plans.drive] u0, u1), delta(u0(v), u1(v)) = v is an exact
polynomial identity in v, and u(v) lies in U = U0 x U1 for every |v| <= drive_gain
(exact rational interval evaluation over `pieces` equal parts of [-drive_gain, drive_gain]).
REFUTED: a rational v with |v| <= drive_gain where the identity or the range fails for certain.

plan.drive.decrease: DRIVE asks v = -drive_gain p / (1 + |p|), so |v| < drive_gain and, with
the identity, d/dt phi = dphi c delta(u(v)) = pi v = -drive_gain pi p / (1 + |p|).
"phi": p = pi, so d/dt phi = -drive_gain pi^2 / (1 + |pi|).  "log": p = pi_log = g . c with
g = grad log(gamma^k / beta), and pi = h pi_log, h = phi (1 - phi^k) / k > 0 wherever
gamma > 0 and beta > 0 (the identity grad phi = h g of the construction (12)), so
d/dt phi = -drive_gain h pi_log^2 / (1 + |pi_log|).  Either way d/dt phi <= 0 on Q, with
equality exactly where pi = 0.

plan.steer.decrease / plan.done.decrease (method "exact"): with u0 = 0, delta(0, u1) = 0 on U1
(exactly), so b and the target t are fixed; with gamma_t = DIST(s - t), c = cos(s - t),
w = sin(s - t) and s' = -gain w / 2, the kernel checks the exact identity
    -d/dt gamma_t - gain gamma_t (1 - gamma_t) = (gain / 4) (c^2 + w^2 - 1),
so d/dt gamma_t = -gain gamma_t (1 - gamma_t) < 0 away from s - t in {0, pi}.
"""

from __future__ import annotations

from fractions import Fraction

from flint import fmpq

from certify.kernel import poly as P
from certify.kernel.balls import ENCLOSE, DomainError, Tape, bounds, box_value, to_fmpq
from certify.kernel.boxes import CertError, is_int, keys, rational
from certify.kernel.calculus import num
from certify.kernel.expr import ExprError, substitute
from certify.kernel.sos import plan_claim

MAX_PIECES = 4096
PLANS = {"plan.steer.decrease": ("steer", "steer_gain"), "plan.done.decrease": ("done", "nest_gain")}


def _plans_table(spec) -> dict:
    table = spec.toml.get("plans", {})
    if not isinstance(table, dict):
        raise CertError("plans", "[plans] is not a table")
    return table


def _gain(spec, key: str) -> Fraction:
    value = _plans_table(spec).get(key, 1)
    if not (type(value) is int or isinstance(value, Fraction)):
        raise CertError("plans", f"[plans] {key} = {value!r:.40} is not an exact number")
    value = Fraction(value)
    if value <= 0:
        raise CertError("plans", f"[plans] {key} = {value} must be > 0")
    return value


def _drive_inputs(spec):
    drive = _plans_table(spec).get("drive")
    if not isinstance(drive, dict) or not all(isinstance(drive.get(k), str) for k in ("u0", "u1")):
        raise CertError("plans", "[plans.drive] u0 and u1 must be expressions in v")
    try:
        return spec.parse(drive["u0"], {"v"}), spec.parse(drive["u1"], {"v"})
    except ExprError as err:
        raise CertError("plans", f"[plans.drive]: {err}") from None


def _poly(node, what: str) -> dict:
    try:
        return P.from_node(node, ("v",))
    except P.PolyError as err:
        raise CertError("realizes", f"{what} is not a polynomial in v ({err}); no exact identity can be checked")


def _power(lo: Fraction, hi: Fraction, e: int) -> tuple[Fraction, Fraction]:
    """The exact range of x^e over [lo, hi]."""
    a, b = lo ** e, hi ** e
    if e % 2 == 0 and lo < 0 < hi:
        return Fraction(0), max(a, b)
    return min(a, b), max(a, b)


def poly_range(p: dict, lo: Fraction, hi: Fraction) -> tuple[Fraction, Fraction]:
    """An enclosure (exact rational interval arithmetic) of the polynomial p(v) over [lo, hi]."""
    out_lo = out_hi = Fraction(0)
    for (e,), c in p.items():
        a, b = _power(lo, hi, e) if e else (Fraction(1), Fraction(1))
        t1, t2 = c * a, c * b
        out_lo += min(t1, t2)
        out_hi += max(t1, t2)
    return out_lo, out_hi


def _realizes(spec, pieces) -> tuple[Fraction, str]:
    """Re-derive and check plan.drive.realizes; returns (drive_gain, summary)."""
    if not is_int(pieces) or not 1 <= pieces <= MAX_PIECES:
        raise CertError("format", f"pieces must be an integer in [1, {MAX_PIECES}]")
    gain = _gain(spec, "drive_gain")
    u0, u1 = _drive_inputs(spec)
    composed = substitute(substitute(spec.delta, "u0", u0), "u1", u1)
    if P.sub(_poly(composed, "delta(u0(v), u1(v))"), P.variable(0, 1)):
        raise CertError("realizes", "delta(u0(v), u1(v)) - v is not the zero polynomial")
    for name, node, (lo, hi) in (("u0", u0, spec.u0), ("u1", u1, spec.u1)):
        p = _poly(node, name)
        for j in range(pieces):
            a, b = -gain + 2 * gain * Fraction(j, pieces), -gain + 2 * gain * Fraction(j + 1, pieces)
            r_lo, r_hi = poly_range(p, a, b)
            if not (lo <= r_lo and r_hi <= hi):
                raise CertError("realizes", f"{name}(v) for v in [{a}, {b}] is not certified inside [{lo}, {hi}]")
    return gain, f"delta(u0(v), u1(v)) = v exactly and u(v) in U for |v| <= {gain}"


def check_drive_realizes(cert: dict, spec) -> str:
    if cert["verdict"] == "PROVED":
        ev = keys(cert["evidence"], {"pieces"}, "evidence")
        return _realizes(spec, ev["pieces"])[1]
    ev = keys(cert["evidence"], {"v", "kind"}, "evidence")
    gain = _gain(spec, "drive_gain")
    v = rational(ev["v"], "v")
    if not -gain <= v <= gain:
        raise CertError("realizes", f"v = {v} is not in [-{gain}, {gain}]")
    u0, u1 = _drive_inputs(spec)
    point = {"v": to_fmpq(v)}
    try:
        if ev["kind"] == "identity":
            composed = substitute(substitute(spec.delta, "u0", u0), "u1", u1)
            value = Tape([composed], ("v",)).run(point, ENCLOSE)[0] - to_fmpq(v)
            lo, hi = bounds(value)
            if not (lo > 0 or hi < 0):
                raise CertError("realizes", f"delta(u(v)) - v at v = {v} is not certified nonzero")
            return f"delta(u0({v}), u1({v})) != {v}"
        if ev["kind"] in ("u0", "u1"):
            node, (a, b) = (u0, spec.u0) if ev["kind"] == "u0" else (u1, spec.u1)
            lo, hi = bounds(Tape([node], ("v",)).run(point, ENCLOSE)[0])
            if not (hi < to_fmpq(a) or lo > to_fmpq(b)):
                raise CertError("realizes", f"{ev['kind']}({v}) is not certified outside [{a}, {b}]")
            return f"{ev['kind']}({v}) lies outside U"
    except DomainError as err:
        raise CertError("domain", str(err)) from None
    raise CertError("format", "kind must be \"identity\", \"u0\" or \"u1\"")


def check_drive_decrease(cert: dict, spec) -> str:
    if cert["verdict"] != "PROVED":
        raise CertError("format", "plan.drive.decrease has no REFUTED form")
    ev = keys(cert["evidence"], {"projection", "pieces"}, "evidence")
    projection = _plans_table(spec).get("projection", "log")
    if ev["projection"] != projection or projection not in ("log", "phi"):
        raise CertError("decrease", f"projection {ev['projection']!r:.20} is not the spec's {projection!r:.20}")
    gain, _ = _realizes(spec, ev["pieces"])
    if projection == "phi":
        return f"d/dt phi = -{gain} * pi^2 / (1 + |pi|) <= 0, = 0 exactly where pi = 0"
    return (f"d/dt phi = -{gain} * h * pi_log^2 / (1 + |pi_log|) with h = phi (1 - phi^k) / k > 0 inside B "
            "where gamma > 0: <= 0, = 0 exactly where pi = 0")


def _decoupled(spec) -> None:
    lo, hi = spec.u1
    try:
        value = Tape([substitute(spec.delta, "u0", num(0))], ("u1",)).run({"u1": box_value(lo, hi)}, ENCLOSE)[0]
    except DomainError as err:
        raise CertError("decoupled", f"delta(0, u1): {err}") from None
    if not (isinstance(value, fmpq) and value == 0):
        raise CertError("decoupled", "delta(0, u1) does not enclose exactly to 0 over U1: b is not fixed")


def check_gain_decrease(cert: dict, spec) -> str:
    """plan.steer.decrease and plan.done.decrease by the exact identity (method "exact")."""
    if cert["verdict"] != "PROVED":
        raise CertError("format", f"{cert['obligation']} has no REFUTED form")
    plan, key = PLANS[cert["obligation"]]
    ev = keys(cert["evidence"], {"plan"}, "evidence")
    if ev["plan"] != plan:
        raise CertError("format", f"evidence.plan must be {plan!r}")
    if len(spec.steering) != 1:
        raise CertError("plans", f"the plan claim is stated for one steering coordinate, the spec has "
                                 f"{len(spec.steering)}")
    gain = _gain(spec, key)
    _decoupled(spec)
    circle = {(2, 0): Fraction(1), (0, 2): Fraction(1), (0, 0): Fraction(-1)}
    if P.sub(plan_claim(gain, gain), P.scale(circle, gain / 4)):
        raise CertError("decrease", "-d/dt gamma - gain gamma (1 - gamma) = (gain/4)(c^2 + w^2 - 1) fails")
    lo, hi = spec.u1
    saturated = " (also after saturation to U1, which keeps the sign)" if lo < 0 < hi else ""
    return (f"{plan.upper()}: d/dt gamma = -{gain} gamma (1 - gamma) with b fixed{saturated}, so gamma "
            "decreases strictly away from s - target in {0, pi}")


check_steer_decrease = check_gain_decrease
check_done_decrease = check_gain_decrease
