"""The plan obligations: DRIVE realises delta and decreases phi; STEER and DONE decrease DIST(s - target).

plan.drive.realizes: delta(u0(v), u1(v)) = v exactly (polynomials in v) and u(v) in U for |v| <= drive_gain.
plan.drive.decrease: v = -drive_gain p / (1 + |p|) gives d/dt phi = pi v = -drive_gain pi p / (1 + |p|) <= 0,
with p = pi ("phi") or p = pi_log = pi / h, h = phi (1 - phi^k) / k > 0 where gamma > 0 ("log").
plan.steer/done.decrease: with u0 = 0 (delta(0, u1) = 0, b fixed), s' = -gain w / 2 gives exactly
-d/dt gamma - gain gamma (1 - gamma) = (gain / 4)(c^2 + w^2 - 1), so gamma decreases off s - target in {0, pi}.
"""

from __future__ import annotations

from fractions import Fraction

from certify.kernel import poly as P
from certify.kernel.balls import Tape, bounds, to_fmpq
from certify.kernel.boxes import CertError, evidence, integer, rational
from certify.kernel.calculus import substitute
from certify.kernel.exact import decoupled
from certify.kernel.sos import PLANS, plan_claim

MAX_PIECES = 4096


def _drive(spec):
    """(u0(v), u1(v), delta(u0(v), u1(v))) of [plans.drive]."""
    drive = spec.plans().get("drive")
    if not isinstance(drive, dict) or not all(isinstance(drive.get(k), str) for k in ("u0", "u1")):
        raise CertError("plans", "[plans.drive] u0 and u1 must be expressions in v")
    u0, u1 = (spec.parse(drive[k], {"v"}, "[plans.drive]") for k in ("u0", "u1"))
    return u0, u1, substitute(substitute(spec.delta, "u0", u0), "u1", u1)


def poly_range(p: dict, lo: Fraction, hi: Fraction) -> tuple[Fraction, Fraction]:
    """An enclosure (exact rational interval arithmetic, term by term) of the polynomial p(v) over [lo, hi]."""
    out_lo = out_hi = Fraction(0)
    for (e,), c in p.items():
        a, b = lo ** e, hi ** e
        x_lo, x_hi = (Fraction(0), max(a, b)) if e % 2 == 0 and lo < 0 < hi else (min(a, b), max(a, b))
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


def check_drive_decrease(cert: dict, spec) -> str:
    """{"projection": the spec's, "pieces": N}: realizes re-checked, then d/dt phi = -drive_gain pi p / (1 + |p|)."""
    ev = evidence(cert, {"projection", "pieces"})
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
    if evidence(cert, {"plan"})["plan"] != plan:
        raise CertError("format", f"evidence.plan must be {plan!r}")
    spec.steering_coordinate()
    gain = spec.gain(key)
    if not decoupled(spec):
        raise CertError("decoupled", "delta(0, u1) does not enclose exactly to 0 over U1: b is not fixed")
    circle = {(2, 0): Fraction(1), (0, 2): Fraction(1), (0, 0): Fraction(-1)}
    if P.sub(plan_claim(gain, gain), P.scale(circle, gain / 4)):
        raise CertError("decrease", "-d/dt gamma - gain gamma (1 - gamma) = (gain/4)(c^2 + w^2 - 1) fails")
    saturated = " (also after saturation to U1, which keeps the sign)" if spec.u1[0] < 0 < spec.u1[1] else ""
    return (f"{plan.upper()}: d/dt gamma = -{gain} gamma (1 - gamma) with b fixed{saturated}, so gamma "
            "decreases strictly away from s - target in {0, pi}")


check_steer_decrease = check_done_decrease = check_gain_decrease
