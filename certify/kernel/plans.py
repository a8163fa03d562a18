"""The plan obligations: DRIVE realises delta and decreases phi; STEER and DONE decrease DIST(s - target).

plan.drive.realizes: delta(u0(v), u1(v)) = v exactly (polynomials in v) and u(v) in U for |v| <= drive_gain
(u1(v) one polynomial per steering coordinate, each in its interval of U1).
plan.drive.decrease: v = -drive_gain p / (1 + |p|) gives d/dt phi = pi v = -drive_gain pi p / (1 + |p|) <= 0,
with p = pi ("phi") or p = pi_log = pi / h, h = phi (1 - phi^k) / k > 0 where gamma > 0 ("log").
plan.steer/done.decrease: with u0 = 0 (delta(0, u1) = 0, b fixed), s' = -gain w / 2 gives exactly
-d/dt gamma - gain gamma (1 - gamma) = (gain / 4)(c^2 + w^2 - 1), so gamma decreases off s - target in {0, pi}.
When dim S = m >= 2 the plans act coordinate by coordinate, s_i' = -gain sin(s_i - target_i) / 2, the same
identity holds for each i, and sum_i DIST(s_i - target_i) decreases off {every s_i - target_i in {0, pi}}.
The automaton applies each input saturated to its interval [lo_i, hi_i] of the box U1; saturation keeps the
sign of u and u = 0 only where it was 0 exactly when lo_i < 0 < hi_i, so that is required for PROVED, and an
interval coordinate of S must be no wider than pi (then the law points into S at both ends).  REFUTED
{"plan", "w"}: at w = s - target (one rational per coordinate when m >= 2) with some sin w_i != 0 the saturated
inputs give d/dt sum_i DIST(w_i) >= 0 (on an interval S, for DONE only, with s = n + w in S).
plan.drive.decrease REFUTED {"point": (s, b)}: b in int B, s in S, and the inputs
u(v) of DRIVE (saturated to U) give pi_log * delta(u) > 0, so d/dt phi = h pi_log delta > 0 there.
"""

from __future__ import annotations

from fractions import Fraction

from certify.kernel import poly as P
from certify.kernel.balls import DomainError, Tape, bounds, env, iv_add, iv_mul, make, nonzero, to_fmpq
from certify.kernel.boxes import CertError, evidence, integer, rational, vector
from certify.kernel.calculus import add, call, div, mul, num, power, substitute
from certify.kernel.domain import TWO_PI, headings_periodic, witness_in_b
from certify.kernel.exact import decoupled, saturation_keeps_sign, steering_invariant, zero_in_u0
from certify.kernel.navigation import beta_and_total, log_gradient
from certify.kernel.sos import PLANS, plan_claim
from certify.kernel.witness import Refuted, approx, refutation

MAX_PIECES = 4096


def _drive(spec):
    """(inputs, delta(inputs)): inputs = (u0(v), u1_1(v), ..., u1_m(v)) of [plans.drive], in the order of spec.inputs."""
    u0, u1 = spec.drive_inputs()
    inputs = (u0, *u1)
    composed = spec.delta
    for name, node in zip(spec.inputs, inputs):
        composed = substitute(composed, name, node)  # u_j(v) mentions v only: no capture
    return inputs, composed


def _input_box(spec) -> tuple:
    return (spec.u0, *spec.u1_box)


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
    inputs, composed = _drive(spec)
    try:
        polys = [P.from_node(node, ("v",)) for node in (composed, *inputs)]
    except P.PolyError as err:
        raise CertError("realizes", f"u(v) or delta(u(v)) is not a polynomial in v ({err})") from None
    if P.sub(polys[0], P.variable(0, 1)):
        raise CertError("realizes", "delta(u0(v), u1(v)) - v is not the zero polynomial")
    for name, p, (lo, hi) in zip(spec.inputs, polys[1:], _input_box(spec)):
        for j in range(pieces):
            a, b = -gain + 2 * gain * Fraction(j, pieces), -gain + 2 * gain * Fraction(j + 1, pieces)
            r_lo, r_hi = poly_range(p, a, b)
            if not (lo <= r_lo and r_hi <= hi):
                raise CertError("realizes", f"{name}(v) for v in [{a}, {b}] is not certified inside [{lo}, {hi}]")
    return gain


def check_drive_realizes(cert: dict, spec) -> str | Refuted:
    """PROVED {"pieces": N}; REFUTED {"v": r, "kind": "identity" | an input name}: at v that fails for certain.

    The input names are u0 and u1 (dim S = 1) or u1_1, ..., u1_m; each u_j(v) must lie in its interval of U."""
    ev = evidence(cert, {"pieces"}, {"v", "kind"})
    if cert["verdict"] == "PROVED":
        return f"delta(u0(v), u1(v)) = v exactly and u(v) in U for |v| <= {_realizes(spec, ev['pieces'])}"
    gain, v, kind = spec.gain("drive_gain"), rational(ev["v"], "v"), ev["kind"]
    if not -gain <= v <= gain or kind not in ("identity", *spec.inputs):
        raise CertError("realizes", f"v = {v} must lie in [-{gain}, {gain}] and kind be identity or one of "
                        f"{', '.join(spec.inputs)}")
    inputs, composed = _drive(spec)
    node, (a, b) = (dict(zip(spec.inputs, zip(inputs, _input_box(spec)))) | {"identity": (composed, (v, v))})[kind]
    value = Tape([node], ("v",)).run({"v": to_fmpq(v)})[0]
    lo, hi = bounds(value)
    if not (hi < to_fmpq(a) or lo > to_fmpq(b)):
        raise CertError("realizes", f"{kind} at v = {v} is not certified to fail (delta(u(v)) != v, u(v) outside U)")
    if kind == "identity":
        return refutation(f"{kind} fails at v = {v}", "drive_mismatch", ("v",), (v,), residual=approx(value) - float(v))
    return refutation(f"{kind} fails at v = {v}", "drive_outside_U", ("v",), (v,), **{kind: approx(value)})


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
    if spec.steering_bounds is None and not all(0 <= x <= TWO_PI[0] for x in point[:ns]):
        headings_periodic(spec, "decrease")  # a heading past [0, 2 pi) is a point of S only modulo 2 pi
    witness_in_b(spec, tuple((x, x) for x in point[ns:]), "decrease", "the body point")
    k, gamma, entries = spec.k, spec.gamma, list(spec.entries)
    beta, total = beta_and_total(spec)  # phi = gamma total^(-1/k), 1 - phi^k = beta / total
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
    nodes, _ = _drive(spec)
    u = [saturate(value, *box) for value, box in zip(Tape(list(nodes), ("v",)).run({"v": v}), _input_box(spec))]
    return pi_log, Tape([spec.delta], spec.inputs).run(dict(zip(spec.inputs, u)))[0]


def check_drive_decrease(cert: dict, spec) -> str | Refuted:
    """{"projection": the spec's, "pieces": N}: realizes re-checked, then d/dt phi = -drive_gain pi p / (1 + |p|)."""
    ev = evidence(cert, {"projection", "pieces"}, {"point"})
    if cert["verdict"] == "REFUTED":
        point = vector(ev["point"], len(spec.steering) + len(spec.body), "point")
        try:
            pi_log, rate = _drive_rate_at(spec, point)
        except DomainError as err:
            raise CertError("decrease", f"domain error at the point: {err}") from None
        product = iv_mul(pi_log, rate)
        if not product > 0:
            raise CertError("decrease", "pi_log * delta(u) > 0 (phi rises under DRIVE) is not certified at the point")
        return refutation("d/dt phi = h pi_log delta(u(v)) > 0 at the point (h > 0): DRIVE raises phi there", "phi_rises",
                          spec.steering + spec.body, point, pi_log_delta=approx(product))
    projection = spec.plans().get("projection", "log")
    if ev["projection"] != projection or projection not in ("log", "phi"):
        raise CertError("decrease", f"projection {ev['projection']!r:.20} is not the spec's {projection!r:.20}")
    gain = _realizes(spec, ev["pieces"])
    if projection == "phi":
        return f"d/dt phi = -{gain} * pi^2 / (1 + |pi|) <= 0, = 0 exactly where pi = 0"
    return (f"d/dt phi = -{gain} * h * pi_log^2 / (1 + |pi_log|) with h = phi (1 - phi^k) / k > 0 inside B "
            "where gamma > 0: <= 0, = 0 exactly where pi = 0")


def check_gain_decrease(cert: dict, spec) -> str | Refuted:
    """plan.steer.decrease and plan.done.decrease by the exact identity (method "exact"; "sos" goes to sos.py).

    Coordinate by coordinate (s_i' = sat_i(-gain sin(w_i) / 2), w_i = s_i - target_i) the identity is the same one
    in (c, w) = (cos, sin)(w_i), so d/dt sum_i DIST(w_i) = -gain sum_i gamma_i (1 - gamma_i) before saturation,
    and every term keeps its sign and zeros after it: the sum decreases strictly off {w : every sin w_i = 0}.
    REFUTED {"plan", "w"}: w = s - target (a rational, or one per steering coordinate when dim S >= 2)."""
    plan, key = PLANS[cert["obligation"]]
    ev = evidence(cert, {"plan"}, {"plan", "w"})
    if ev["plan"] != plan:
        raise CertError("format", f"evidence.plan must be {plan!r}")
    gain, ns = spec.gain(key), len(spec.steering)
    if cert["verdict"] == "REFUTED":
        w = (rational(ev["w"], "w"),) if ns == 1 else vector(ev["w"], ns, "w")
        return _gain_refuted(spec, plan, gain, w)
    saturation_keeps_sign(spec)
    steering_invariant(spec)
    if not zero_in_u0(spec):
        raise CertError("decoupled", f"0 is not in U0 = [{spec.u0[0]}, {spec.u0[1]}]: u0 = 0 (STEER, DONE) is not an input")
    if not decoupled(spec):
        raise CertError("decoupled", "delta(0, u1) does not enclose exactly to 0 over U1: b is not fixed")
    circle = {(2, 0): Fraction(1), (0, 2): Fraction(1), (0, 0): Fraction(-1)}
    if P.sub(plan_claim(gain, gain), P.scale(circle, gain / 4)):
        raise CertError("decrease", "-d/dt gamma - gain gamma (1 - gamma) = (gain/4)(c^2 + w^2 - 1) fails")
    if ns == 1:
        return (f"{plan.upper()}: d/dt gamma = -{gain} gamma (1 - gamma) with b fixed (also after saturation to U1, "
                f"which keeps the sign), so gamma decreases strictly away from {spec.steering[0]} - target in {{0, pi}}")
    return (f"{plan.upper()}: d/dt sum_i gamma_i = -{gain} sum_i gamma_i (1 - gamma_i), gamma_i = DIST(s_i - target_i), "
            f"with b fixed (also after saturation to each interval of U1, which keeps the sign of every term), so "
            f"the sum decreases strictly away from every s_i - target_i in {{0, pi}} ({', '.join(spec.steering)})")


def _gain_refuted(spec, plan: str, gain: Fraction, w: tuple[Fraction, ...]) -> Refuted:
    """At w = s - target with some sin w_i != 0, the saturated s_i' = sat_i(-gain sin(w_i) / 2) give
    d/dt sum_i DIST(w_i) >= 0: the plan as applied does not decrease it at a point off its critical set."""
    if spec.steering_bounds is not None and (
            plan != "done" or not spec.in_steering(tuple(n + x for n, x in zip(spec.nest, w)))):
        raise CertError("decrease", "on an interval S a witness needs the DONE plan and s = n + w in S")
    names = tuple(f"w{i}" for i in range(len(w)))
    sines = Tape([call("sin", ("var", name)) for name in names], names).run(dict(zip(names, map(to_fmpq, w))))
    if not any(nonzero(x) for x in sines):
        raise CertError("decrease", "no sin(w_i) is certified nonzero: w may be a critical point of DIST")
    rate = to_fmpq(0)
    for sin_w, (lo, hi) in zip(sines, spec.u1_box):
        applied = saturate(iv_mul(to_fmpq(-gain / 2), sin_w), lo, hi)
        rate = iv_add(rate, iv_mul(iv_mul(to_fmpq(Fraction(1, 2)), sin_w), applied))  # d/dt DIST(w_i) = sin(w_i)/2 s_i'
    if not bounds(rate)[0] >= 0:
        raise CertError("decrease", "d/dt DIST(s - target) >= 0 after saturation is not certified at w")
    where = ", ".join(str(x) for x in w)
    box = " x ".join(f"[{lo}, {hi}]" for lo, hi in spec.u1_box)
    target = "n" if plan == "done" else "z(b)"
    return refutation(f"{plan.upper()}: at s - target = ({where}) the input saturated to U1 = {box} gives d/dt DIST >= 0: "
                      "the plan as applied does not decrease DIST", "no_decrease",
                      (f"{name} - {target}" for name in spec.steering), w, rate=approx(rate))


check_steer_decrease = check_done_decrease = check_gain_decrease
