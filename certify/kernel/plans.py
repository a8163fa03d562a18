"""The plan obligations: DRIVE realises delta and decreases phi; STEER and DONE decrease DIST(s - target).

plan.drive.realizes: delta(u0(v), u1(v)) = v exactly (polynomials in v) and u(v) in U for |v| <= drive_gain.
plan.drive.decrease: v = -drive_gain p / (1 + |p|) gives d/dt phi = pi v = -drive_gain pi p / (1 + |p|) <= 0,
with p = pi ("phi") or p = pi_log = pi / h, h = phi (1 - phi^k) / k > 0 where gamma > 0 ("log").
plan.steer/done.decrease: with u0 = 0 (delta(0, u1) = 0, b fixed), s' = -gain w / 2 gives exactly
-d/dt gamma - gain gamma (1 - gamma) = (gain / 4)(c^2 + w^2 - 1), so gamma decreases off s - target in {0, pi}.
The automaton applies the input saturated to U1 = [lo, hi]; saturation keeps the sign of u and u = 0 only
where it was 0 exactly when lo < 0 < hi, so that is required for PROVED.  REFUTED {"plan", "w"}: at
w = s - target with sin w != 0 the saturated input gives d/dt gamma >= 0 (on an interval S, for DONE only,
with s = n + w in S).  plan.drive.decrease REFUTED {"point": (s, b)}: b in int B, s in S, and the inputs
u(v) of DRIVE (saturated to U) give pi_log * delta(u) > 0, so d/dt phi = h pi_log delta > 0 there.
"""

from __future__ import annotations

from fractions import Fraction

from certify.kernel import poly as P
from certify.kernel.balls import DomainError, Tape, bounds, env, iv_add, iv_mul, make, nonzero, to_fmpq
from certify.kernel.boxes import CertError, evidence, integer, rational, vector
from certify.kernel.calculus import add, call, div, mul, num, power, substitute
from certify.kernel.exact import decoupled, saturation_keeps_sign
from certify.kernel.navigation import log_gradient
from certify.kernel.sos import PLANS, plan_claim

MAX_PIECES = 4096


def _drive(spec):
    """(u0(v), u1(v), delta(u0(v), u1(v))) of [plans.drive]."""
    spec.steering_coordinate()
    u0, (u1,) = spec.drive_inputs()
    return u0, u1, substitute(substitute(spec.delta, "u0", u0), "u1", u1)


def poly_range(p: dict, lo: Fraction, hi: Fraction) -> tuple[Fraction, Fraction]:
    """An enclosure (exact rational interval arithmetic, term by term) of the polynomial p(v) over [lo, hi]."""
    out_lo = out_hi = Fraction(0)
    for (e,), c in p.items():
        a, b = lo ** e, hi ** e
        x_lo, x_hi = (Fraction(0), max(a, b)) if e % 2 == 0 and e > 0 and lo < 0 < hi else (min(a, b), max(a, b))
        out_lo, out_hi = out_lo + min(c * x_lo, c * x_hi), out_hi + max(c * x_lo, c * x_hi)
    return out_lo, out_hi


def _realizes(spec, pieces) -> Fraction:
    """Re-derive plan.drive.realizes over `pieces` equal parts of [-drive_gain, drive_gain]; the gain."""
    pieces, gain = integer(pieces, 1, MAX_PIECES, "pieces"), spec.gain("drive_gain")
    u0, u1, composed = _drive(spec)
    try:
        polys = [P.from_node(node, ("v",)) for node in (composed, u0, u1)]
    except P.PolyError as err:
        raise CertError("realizes", f"u(v) or delta(u(v)) is not a polynomial in v ({err})") from None
    if P.sub(polys[0], P.variable(0, 1)):
        raise CertError("realizes", "delta(u0(v), u1(v)) - v is not the zero polynomial")
    for name, p, (lo, hi) in (("u0", polys[1], spec.u0), ("u1", polys[2], spec.u1)):
        for j in range(pieces):
            a, b = -gain + 2 * gain * Fraction(j, pieces), -gain + 2 * gain * Fraction(j + 1, pieces)
            r_lo, r_hi = poly_range(p, a, b)
            if not (lo <= r_lo and r_hi <= hi):
                raise CertError("realizes", f"{name}(v) for v in [{a}, {b}] is not certified inside [{lo}, {hi}]")
    return gain


def check_drive_realizes(cert: dict, spec) -> str:
    """PROVED {"pieces": N}; REFUTED {"v": r, "kind": "identity" | "u0" | "u1"}: at v that fails for certain."""
    ev = evidence(cert, {"pieces"}, {"v", "kind"})
    if cert["verdict"] == "PROVED":
        return f"delta(u0(v), u1(v)) = v exactly and u(v) in U for |v| <= {_realizes(spec, ev['pieces'])}"
    gain, v, kind = spec.gain("drive_gain"), rational(ev["v"], "v"), ev["kind"]
    if not -gain <= v <= gain or kind not in ("identity", "u0", "u1"):
        raise CertError("realizes", f"v = {v} must lie in [-{gain}, {gain}] and kind be identity, u0 or u1")
    u0, u1, composed = _drive(spec)
    node, (a, b) = {"identity": (composed, (v, v)), "u0": (u0, spec.u0), "u1": (u1, spec.u1)}[kind]
    lo, hi = bounds(Tape([node], ("v",)).run({"v": to_fmpq(v)})[0])
    if not (hi < to_fmpq(a) or lo > to_fmpq(b)):
        raise CertError("realizes", f"{kind} at v = {v} is not certified to fail (delta(u(v)) != v, u(v) outside U)")
    return f"{kind} fails at v = {v}"


def saturate(value, lo: Fraction, hi: Fraction):
    """The enclosure of min(max(u, lo), hi) for u in value: what the automaton applies."""
    u_lo, u_hi = bounds(value)
    a, b = to_fmpq(lo), to_fmpq(hi)
    return make(min(max(u_lo, a), b), min(max(u_hi, a), b))


def _drive_rate_at(spec, point) -> tuple:
    """(pi_log, delta(sat u(v))) at q = (s, b): b in int B with gamma > 0, s in S, v from the spec's projection."""
    names, ns = spec.steering + spec.body, len(spec.steering)
    if not spec.in_steering(point[:ns]):
        raise CertError("decrease", "the steering value of the point is not in S")
    k, gamma, entries = spec.k, spec.gamma, list(spec.entries)
    beta = entries[0]
    for e in entries[1:]:
        beta = mul(beta, e)
    total = add(power(gamma, num(k)), beta)  # phi = gamma total^(-1/k), 1 - phi^k = beta / total
    h = div(mul(mul(gamma, beta), power(total, num(Fraction(-1, k) - 1))), num(k))  # phi (1 - phi^k) / k
    tape = Tape(entries + [gamma, h] + log_gradient(spec) + list(spec.c), names)
    values = tape.run(env(names, point))
    m, n = len(entries), len(spec.body)
    if not all(v > 0 for v in values[:m + 1]):
        raise CertError("decrease", "the point is not certified inside int B with gamma > 0")
    g, c = values[m + 2:m + 2 + n], values[m + 2 + n:]
    pi_log = to_fmpq(0)
    for gi, ci in zip(g, c):
        pi_log = iv_add(pi_log, iv_mul(gi, ci))
    p = pi_log if spec.plans().get("projection", "log") == "log" else iv_mul(values[m + 1], pi_log)
    law = div(mul(num(-spec.gain("drive_gain")), ("var", "p")), add(num(1), call("abs", ("var", "p"))))
    v = Tape([law], ("p",)).run({"p": p})[0]
    u0, u1, _ = _drive(spec)
    inputs = Tape([u0, u1], ("v",)).run({"v": v})
    u = (saturate(inputs[0], *spec.u0), saturate(inputs[1], *spec.u1))
    return pi_log, Tape([spec.delta], ("u0", "u1")).run({"u0": u[0], "u1": u[1]})[0]


def check_drive_decrease(cert: dict, spec) -> str:
    """{"projection": the spec's, "pieces": N}: realizes re-checked, then d/dt phi = -drive_gain pi p / (1 + |p|)."""
    ev = evidence(cert, {"projection", "pieces"}, {"point"})
    if cert["verdict"] == "REFUTED":
        point = vector(ev["point"], len(spec.steering) + len(spec.body), "point")
        try:
            pi_log, rate = _drive_rate_at(spec, point)
        except DomainError as err:
            raise CertError("decrease", f"domain error at the point: {err}") from None
        if not iv_mul(pi_log, rate) > 0:
            raise CertError("decrease", "pi_log * delta(u) > 0 (phi rises under DRIVE) is not certified at the point")
        return "d/dt phi = h pi_log delta(u(v)) > 0 at the point (h > 0): DRIVE raises phi there"
    projection = spec.plans().get("projection", "log")
    if ev["projection"] != projection or projection not in ("log", "phi"):
        raise CertError("decrease", f"projection {ev['projection']!r:.20} is not the spec's {projection!r:.20}")
    gain = _realizes(spec, ev["pieces"])
    if projection == "phi":
        return f"d/dt phi = -{gain} * pi^2 / (1 + |pi|) <= 0, = 0 exactly where pi = 0"
    return (f"d/dt phi = -{gain} * h * pi_log^2 / (1 + |pi_log|) with h = phi (1 - phi^k) / k > 0 inside B "
            "where gamma > 0: <= 0, = 0 exactly where pi = 0")


def check_gain_decrease(cert: dict, spec) -> str:
    """plan.steer.decrease and plan.done.decrease by the exact identity (method "exact"; "sos" goes to sos.py)."""
    plan, key = PLANS[cert["obligation"]]
    ev = evidence(cert, {"plan"}, {"plan", "w"})
    if ev["plan"] != plan:
        raise CertError("format", f"evidence.plan must be {plan!r}")
    spec.steering_coordinate()
    gain = spec.gain(key)
    if cert["verdict"] == "REFUTED":
        return _gain_refuted(spec, plan, gain, rational(ev["w"], "w"))
    saturation_keeps_sign(spec)
    if not decoupled(spec):
        raise CertError("decoupled", "delta(0, u1) does not enclose exactly to 0 over U1: b is not fixed")
    circle = {(2, 0): Fraction(1), (0, 2): Fraction(1), (0, 0): Fraction(-1)}
    if P.sub(plan_claim(gain, gain), P.scale(circle, gain / 4)):
        raise CertError("decrease", "-d/dt gamma - gain gamma (1 - gamma) = (gain/4)(c^2 + w^2 - 1) fails")
    return (f"{plan.upper()}: d/dt gamma = -{gain} gamma (1 - gamma) with b fixed (also after saturation to U1, "
            f"which keeps the sign), so gamma decreases strictly away from {spec.steering[0]} - target in {{0, pi}}")


def _gain_refuted(spec, plan: str, gain: Fraction, w: Fraction) -> str:
    """At w = s - target, sin w != 0, the saturated s' = sat(-gain sin(w) / 2) gives d/dt DIST(w) >= 0."""
    if spec.steering_bounds is not None and (plan != "done" or not spec.in_steering((spec.nest[0] + w,))):
        raise CertError("decrease", "on an interval S a witness needs the DONE plan and s = n + w in S")
    sin_w = Tape([call("sin", ("var", "w"))], ("w",)).run({"w": to_fmpq(w)})[0]
    if not nonzero(sin_w):
        raise CertError("decrease", "sin(w) is not certified nonzero: w may be a critical point of DIST")
    applied = saturate(iv_mul(to_fmpq(-gain / 2), sin_w), *spec.u1)
    rate = iv_mul(iv_mul(to_fmpq(Fraction(1, 2)), sin_w), applied)  # d/dt DIST(w) = sin(w) / 2 * s'
    if not bounds(rate)[0] >= 0:
        raise CertError("decrease", "d/dt DIST(s - target) >= 0 after saturation is not certified at w")
    return (f"{plan.upper()}: at s - target = {w} the input saturated to U1 = [{spec.u1[0]}, {spec.u1[1]}] gives "
            "d/dt DIST >= 0: the plan as applied does not decrease DIST")


check_steer_decrease = check_done_decrease = check_gain_decrease
