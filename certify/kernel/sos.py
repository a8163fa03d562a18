"""Sums-of-squares certificates: p = sum_k z_k^T Q_k z_k prod_{i in I_k} g_i + sum_j lambda_j h_j, every Q_k PSD.

At a point of K = {g_i >= 0, h_j = 0} each term is >= 0 and the equalities vanish, so p >= 0 on K.  The
kernel re-derives p, g, h from text, expands the identity exactly and decides PSD exactly (never floats).
"""

from __future__ import annotations

import hashlib
from fractions import Fraction
from math import lcm

from certify.kernel import poly as P
from certify.kernel.boxes import CertError, canonical_bytes, integer, keys, rational
from certify.kernel.exact import decoupled, saturation_keeps_sign, steering_invariant, zero_in_u0
from certify.kernel.expr import parse
from certify.kernel.witness import Refuted, refutation

MAX_BASIS, MAX_BLOCKS, MAX_TERMS = 400, 64, 200000
# the integer characteristic polynomial costs about n^4 * bits: 2^37 is a few seconds at most
MAX_GRAM_DIM, MAX_ROW_DENOMINATOR_BITS, MAX_CHARPOLY_WORK = 200, 256, 2 ** 37
PLANS = {"plan.done.decrease": ("done", "nest_gain"), "plan.steer.decrease": ("steer", "steer_gain")}


def claim_sha256(claim: dict) -> str:
    """The identity of an ad hoc claim: sha256 of its canonical JSON bytes."""
    return hashlib.sha256(canonical_bytes(claim)).hexdigest()


def check(cert: dict, spec=None) -> tuple[bool, str]:
    """(True, what was proved) or (False, why not) for one sums-of-squares certificate, through the kernel's table
    (for callers that hold the evidence only; `certify.kernel.check_certificate` also checks the envelope)."""
    from certify.kernel.checkers import CHECKERS

    try:
        checker = CHECKERS.get((str(cert.get("obligation")), "sos"))
        if checker is None:
            raise CertError("sos", f"obligation {cert.get('obligation')!r:.60} has no sums-of-squares form")
        out = checker(cert, spec)
        return True, out.summary if isinstance(out, Refuted) else out
    except (ValueError, ArithmeticError) as exc:
        return False, str(exc)
    except (KeyError, TypeError, AttributeError, IndexError) as exc:
        return False, f"format: malformed certificate ({type(exc).__name__}: {exc})"


def _congruent_integers(rows) -> list:
    """D Q D with D = diag(lcm of row i's denominators): integer, symmetric, PSD exactly when Q is."""
    scale = [lcm(*(Fraction(v).denominator for v in r)) if r else 1 for r in rows]
    return [[Fraction(v) * scale[i] * scale[j] for j, v in enumerate(r)] for i, r in enumerate(rows)]


def affordable(rows, where: str) -> None:
    """Bound the exact PSD test: dimension, row denominators and the integer charpoly's work (CertError)."""
    n = len(rows)
    rows = [[Fraction(v) for v in r] for r in rows]
    if n > MAX_GRAM_DIM or any(lcm(*(v.denominator for v in r)).bit_length() > MAX_ROW_DENOMINATOR_BITS
                               for r in rows if r):
        raise CertError("budget", f"{where}: more than {MAX_GRAM_DIM} rows or a row denominator over "
                                  f"2^{MAX_ROW_DENOMINATOR_BITS}: too large to check")
    bits = max((abs(v.numerator).bit_length() for r in _congruent_integers(rows) for v in r), default=0)
    if n ** 4 * (bits + 16) > MAX_CHARPOLY_WORK:
        raise CertError("budget", f"{where}: {n} rows of {bits}-bit integers: too large to check")


def is_psd(rows) -> bool:
    """Exact: the rational matrix is symmetric with no negative eigenvalue (decided on D Q D, integer)."""
    n = len(rows)
    if any(len(r) != n for r in rows) or any(rows[i][j] != rows[j][i] for i in range(n) for j in range(i)):
        return False
    return n == 0 or P.inertia(_congruent_integers(rows))[0] == 0


def gram_polynomial(basis, gram) -> P.Poly:
    """z^T Q z for the monomial vector z = basis."""
    out: dict = {}
    for a, ma in enumerate(basis):
        for b in range(a, len(basis)):
            if gram[a][b]:
                m = tuple(x + y for x, y in zip(ma, basis[b]))
                out[m] = out.get(m, 0) + (1 if a == b else 2) * gram[a][b]
    return {m: c for m, c in out.items() if c}


def certified_sum(ev: dict, n: int, inequalities: list, equalities: list) -> P.Poly:
    """The right-hand side of the identity, after checking that every Gram block is PSD."""
    blocks, total = ev["sigma"], {}  # type: ignore[var-annotated]
    if not isinstance(blocks, list) or len(blocks) > MAX_BLOCKS:
        raise CertError("format", f"sigma must be a list of at most {MAX_BLOCKS} Gram blocks")
    for k, block in enumerate(blocks):
        keys(block, {"multiplier", "basis", "gram"}, f"sigma[{k}]")
        mult, basis = block["multiplier"], block["basis"]
        if not isinstance(mult, list) or not isinstance(basis, list) or len(basis) > MAX_BASIS:
            raise CertError("format", f"sigma[{k}]: multiplier and basis (at most {MAX_BASIS}) must be lists")
        mult = [integer(i, 0, len(inequalities) - 1, f"sigma[{k}].multiplier") for i in mult]
        basis = [P.exponent(e, n) for e in basis]
        rows = block["gram"]
        if len(set(basis)) != len(basis) or not isinstance(rows, list) or len(rows) != len(basis) or not all(
                isinstance(r, list) and len(r) == len(basis) for r in rows):
            raise CertError("format", f"sigma[{k}]: distinct monomials and a square Gram matrix on them")
        gram = [[rational(x, f"sigma[{k}].gram") for x in r] for r in rows]
        affordable(gram, f"sigma[{k}]")
        if not is_psd(gram):
            raise CertError("sos", f"sigma[{k}]: the Gram matrix is not positive semidefinite")
        term = gram_polynomial(basis, gram)
        for i in mult:
            term = P.mul(term, inequalities[i])
        if len(term) > MAX_TERMS:
            raise CertError("sos", f"sigma[{k}]: too many terms")
        total = P.add(total, term)
    if not isinstance(ev["lambda"], list) or len(ev["lambda"]) != len(equalities):
        raise CertError("format", f"lambda must hold one polynomial per equality ({len(equalities)})")
    for lam, h in zip(ev["lambda"], equalities):
        total = P.add(total, P.mul(P.from_terms(lam, n), h))
    return total


def read_claim(claim: dict):
    """(coordinates, p, inequalities g_i, equalities h_j) of an ad hoc claim's texts (no trig identities)."""
    variables = claim["variables"]
    if not isinstance(variables, list) or not variables or not all(isinstance(v, str) for v in variables) \
            or len(set(variables)) != len(variables) or not isinstance(claim["constraints"], list):
        raise CertError("format", "variables must be distinct names and constraints a list of texts")
    names = frozenset(variables)
    expr, sides = parse(claim["expression"], names, {}, {}), []
    for text in claim["constraints"]:
        left, op, right = P.relation(text)
        sides.append((parse(left, names, {}, {}), op, parse(right, names, {}, {})))
    coords = P.lifted_coordinates(variables, [expr] + [s for lhs, _, rhs in sides for s in (lhs, rhs)])
    inequalities: list = []
    equalities: list = []
    for lhs, op, rhs in sides:
        a, b = P.from_node(lhs, coords), P.from_node(rhs, coords)
        (equalities if op == "==" else inequalities).append(P.sub(b, a) if op == "<=" else P.sub(a, b))
    return coords, P.from_node(expr, coords), inequalities, equalities


def check_adhoc(cert: dict, spec=None) -> str | Refuted:
    """sos.nonnegative / sos.lower_bound: the identity (PROVED) or a point of K where p < 0 (REFUTED, nonnegative)."""
    refuted, lower = cert["verdict"] == "REFUTED", cert["obligation"] == "sos.lower_bound"
    if cert["verdict"] not in ("PROVED", "REFUTED") or (refuted and lower):
        raise CertError("format", f"{cert['obligation']} has no {cert['verdict']!r:.20} form")
    ev = keys(cert["evidence"], {"claim", "point"} if refuted else {"claim", "coordinates", "sigma", "lambda"},
              "evidence")
    claim = keys(ev["claim"], {"expression", "variables", "constraints"} | ({"lower_bound"} if lower else set()),
                 "evidence.claim")
    if cert.get("system") != "adhoc" or cert.get("spec_sha256") != claim_sha256(claim):
        raise CertError("envelope", "the envelope does not identify this claim (system adhoc, spec_sha256 of the claim)")
    coords, p, ineqs, eqs = read_claim(claim)
    if lower:
        p = P.sub(p, P.constant(rational(claim["lower_bound"], "lower_bound"), len(coords)))
    where = f" on {{{', '.join(claim['constraints'])}}}" if claim["constraints"] else ""
    if refuted:
        said = _check_refutation(ev["point"], claim, coords, p, ineqs, eqs) + where
        variables = claim["variables"]
        return refutation(said, "negative", variables, (rational(ev["point"][v], v) for v in variables))
    if list(ev["coordinates"]) != list(coords):
        raise CertError("sos", f"coordinates {ev['coordinates']!r:.80} differ from the claim's {list(coords)}")
    residual = P.sub(p, certified_sum(ev, len(coords), ineqs, eqs + P.trig_identities(coords)))
    if residual:
        m, c = sorted(residual.items())[0]
        raise CertError("sos", f"the identity fails: the coefficient of {list(m)} is off by {c}")
    return f"{claim['expression']} >= {claim['lower_bound'] if lower else 0}{where}"


def _check_refutation(raw, claim, coords, p, ineqs, eqs) -> str:
    """A point of K where p < 0: equalities exactly, the rest exactly or with arb balls when lifted."""
    variables = claim["variables"]
    if not isinstance(raw, dict) or sorted(raw) != sorted(variables):
        raise CertError("format", "point must give a rational value for every variable")
    point = {v: rational(raw[v], f"point.{v}") for v in variables}
    values, lifted = P.point_values(point, coords), [c.startswith(("cos(", "sin(")) for c in coords]
    for j, h in enumerate(eqs):
        if any(m[k] for m in h for k in range(len(coords)) if lifted[k]):
            raise CertError("sos", f"equality constraint {j} involves sin or cos: it cannot be decided at a point")
        if P.evaluate(h, [Fraction(0) if lifted[k] else point[c] for k, c in enumerate(coords)]) != 0:
            raise CertError("sos", f"the point violates equality constraint {j}")
    exact = not any(lifted)
    for i, g in enumerate(ineqs):
        val = P.evaluate(g, values)
        if not (val >= 0 if exact else val.lower() >= 0):
            raise CertError("sos", f"the point is not shown to satisfy inequality constraint {i}")
    val = P.evaluate(p, values)
    if not (val < 0 if exact else val.upper() < 0):
        raise CertError("sos", "the expression is not shown to be negative at the point")
    return f"{claim['expression']} < 0 at ({', '.join(f'{v} = {point[v]}' for v in variables)})"


def plan_claim(gain: Fraction, margin: Fraction) -> P.Poly:
    """-d/dt gamma - m gamma (1 - gamma) in (c, w) = (cos, sin)(s - target), gamma = (1 - c)/2, s' = -gain w/2.

    (c, w) moves by c' = -w s', w' = c s'; b is fixed (u0 = 0), so the target is constant along the flow.
    """
    c, w, one = P.variable(0, 2), P.variable(1, 2), P.constant(1, 2)
    gamma, s_dot = P.scale(P.sub(one, c), Fraction(1, 2)), P.scale(w, -Fraction(gain) / 2)
    gamma_dot = P.add(P.mul(P.diff(gamma, 0), P.mul(P.scale(w, -1), s_dot)), P.mul(P.diff(gamma, 1), P.mul(c, s_dot)))
    return P.sub(P.scale(gamma_dot, -1), P.scale(P.mul(gamma, P.sub(one, gamma)), margin))


def check_plan(cert: dict, spec) -> str:
    """-d/dt gamma - m gamma (1 - gamma) = sigma + lambda (c^2 + w^2 - 1), m > 0, gain from the spec, b fixed.

    The identity holds in (c, w) = (cos, sin)(s_i - target_i) for every steering coordinate i alike (s_i' = -gain
    sin(s_i - target_i) / 2), so summed over i it bounds d/dt sum_i gamma_i when dim S >= 2."""
    plan, key = PLANS[cert["obligation"]]
    if spec is None:
        raise CertError("sos", "plan obligations are re-derived from the spec; none was given")
    if cert["verdict"] != "PROVED":
        raise CertError("format", f"{cert['obligation']} has no REFUTED form")
    ev = keys(cert["evidence"], {"plan", "coordinates", "margin", "sigma", "lambda"}, "evidence")
    if ev["plan"] != plan or ev["coordinates"] != ["c", "w"]:
        raise CertError("format", f"evidence: plan must be {plan!r} and coordinates ['c', 'w'] = (cos, sin)(s - target)")
    margin, gain = rational(ev["margin"], "margin"), spec.gain(key)
    if margin <= 0:
        raise CertError("sos", f"margin {margin} must be > 0")
    if not zero_in_u0(spec):
        raise CertError("decoupled", f"0 is not in U0 = [{spec.u0[0]}, {spec.u0[1]}]: u0 = 0 (STEER, DONE) is not an input")
    if not decoupled(spec):
        raise CertError("decoupled", "delta(0, u1) does not enclose exactly to 0 over U1: b is not fixed")
    saturation_keeps_sign(spec)  # the automaton saturates each s_i' to U1[i]: only then is the sign kept
    steering_invariant(spec)
    circle = {(2, 0): Fraction(1), (0, 2): Fraction(1), (0, 0): Fraction(-1)}
    if P.sub(plan_claim(gain, margin), certified_sum(ev, 2, [], [circle])):
        raise CertError("sos", "the identity -d/dt gamma - m gamma (1 - gamma) = sigma + lambda (c^2 + w^2 - 1) fails")
    each = "" if len(spec.steering) == 1 else f" for each of {', '.join(spec.steering)} (summed over them)"
    return (f"{plan.upper()}: d/dt gamma <= -{margin} gamma (1 - gamma) with {key} = {gain}{each} (also after "
            f"saturation to U1, which keeps the sign), so gamma decreases strictly away from s - target in {{0, pi}}")
