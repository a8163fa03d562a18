"""The kernel's sum-of-squares checker: exact polynomial identities and exact PSD tests.

A Putinar / S-procedure certificate that p >= 0 on K = {g_i >= 0, h_j = 0} is

    p = sum_k z_k^T Q_k z_k * prod_{i in I_k} g_i + sum_j lambda_j h_j,   every Q_k PSD,

with monomial vectors z_k, rational Gram matrices Q_k and rational polynomials lambda_j.
At any point of K every term of the first sum is >= 0 and the second sum vanishes, so
p >= 0 there.  The kernel re-derives p, g and h from text (its own reader), expands the
identity in exact rationals and decides PSD exactly: a symmetric matrix is PSD iff every
elementary symmetric function of its (real) eigenvalues is >= 0, read off the exact
characteristic polynomial (Descartes' rule for a real-rooted polynomial).  Floating-point
eigenvalues are never consulted.

Obligations checked here: "sos.nonnegative" and "sos.lower_bound" (ad hoc claims of
`certify sos`, no spec; see docs/certificates.md, "SOS certificates") and
"plan.done.decrease", "plan.steer.decrease" (re-derived from the spec's [plans] gains).
Standard library and python-flint only.
"""

from __future__ import annotations

import hashlib
import json
from fractions import Fraction
from math import lcm

from certify.kernel import poly as P

MAX_BASIS = 400
MAX_BLOCKS = 64
MAX_TERMS = 200000

ADHOC = ("sos.nonnegative", "sos.lower_bound")
PLANS = {"plan.done.decrease": ("done", "nest_gain"), "plan.steer.decrease": ("steer", "steer_gain")}


class CertificateError(ValueError):
    """A certificate that is malformed or whose claim does not follow from its evidence."""


def claim_sha256(claim: dict) -> str:
    """The identity of an ad hoc claim: sha256 of its canonical JSON bytes."""
    text = json.dumps(claim, sort_keys=True, separators=(",", ":"), ensure_ascii=True) + "\n"
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def check(cert: dict, spec: object | None) -> tuple[bool, str]:
    """Check a certificate's evidence; (True, what was proved) or (False, why not)."""
    try:
        obligation = cert.get("obligation")
        if obligation in ADHOC:
            return True, _check_adhoc(cert)
        if obligation in PLANS:
            return True, _check_plan(cert, spec, *PLANS[obligation])
        raise CertificateError(f"obligation {obligation!r} is not a sums-of-squares obligation")
    except (CertificateError, P.PolyError, ValueError, ZeroDivisionError) as exc:
        return False, f"sos: {exc}"
    except (KeyError, TypeError, AttributeError, IndexError) as exc:
        return False, f"sos: malformed certificate ({type(exc).__name__}: {exc})"


# -- exact positive semidefiniteness ----------------------------------------------------------


def is_psd(rows: list[list[Fraction]]) -> bool:
    """Exact: the symmetric rational matrix has no negative eigenvalue."""
    import flint

    n = len(rows)
    if n == 0:
        return True
    if any(len(r) != n for r in rows) or any(rows[i][j] != rows[j][i] for i in range(n) for j in range(i)):
        return False
    if any(rows[i][i] < 0 for i in range(n)):
        return False
    den = lcm(*(x.denominator for r in rows for x in r))
    mat = flint.fmpz_mat([[int(x * den) for x in r] for r in rows])
    coeffs = [int(c) for c in mat.charpoly().coeffs()]
    coeffs += [0] * (n + 1 - len(coeffs))
    # det(t I - A) = sum_k (-1)^(n-k) e_{n-k} t^k; PSD iff every e_j >= 0.
    return all((-1) ** (n - k) * coeffs[k] >= 0 for k in range(n + 1))


# -- the identity -------------------------------------------------------------------------------


def gram_polynomial(basis: list[tuple[int, ...]], gram: list[list[Fraction]]) -> P.Poly:
    """z^T Q z for the monomial vector z = basis."""
    out: dict = {}
    for a, ma in enumerate(basis):
        for b in range(a, len(basis)):
            q = gram[a][b]
            if q:
                m = tuple(x + y for x, y in zip(ma, basis[b]))
                out[m] = out.get(m, 0) + (q if a == b else 2 * q)
    return {m: c for m, c in out.items() if c}


def _matrix(rows, size: int) -> list[list[Fraction]]:
    if not isinstance(rows, list) or len(rows) != size:
        raise CertificateError(f"a Gram matrix must have {size} rows")
    out = []
    for r in rows:
        if not isinstance(r, list) or len(r) != size:
            raise CertificateError(f"a Gram matrix row must have {size} entries")
        out.append([P.rational(x) for x in r])
    return out


def certified_sum(evidence: dict, n: int, inequalities: list[P.Poly], equalities: list[P.Poly]) -> P.Poly:
    """The right-hand side of the identity, after checking every Gram block is PSD."""
    blocks = evidence.get("sigma")
    if not isinstance(blocks, list) or len(blocks) > MAX_BLOCKS:
        raise CertificateError(f"'sigma' must be a list of at most {MAX_BLOCKS} Gram blocks")
    total: P.Poly = {}
    for k, block in enumerate(blocks):
        if not isinstance(block, dict) or set(block) != {"multiplier", "basis", "gram"}:
            raise CertificateError(f"sigma[{k}] must have exactly the keys basis, gram, multiplier")
        mult = block.get("multiplier")
        if not isinstance(mult, list) or not all(isinstance(i, int) and 0 <= i < len(inequalities) for i in mult):
            raise CertificateError(f"sigma[{k}]: multiplier must list indices of inequality constraints")
        basis = [P.exponent(e, n) for e in block.get("basis", [])]
        if len(basis) > MAX_BASIS or len(set(basis)) != len(basis):
            raise CertificateError(f"sigma[{k}]: the basis must be at most {MAX_BASIS} distinct monomials")
        gram = _matrix(block.get("gram"), len(basis))
        if not is_psd(gram):
            raise CertificateError(f"sigma[{k}]: the Gram matrix is not positive semidefinite")
        term = gram_polynomial(basis, gram)
        for i in mult:
            term = P.mul(term, inequalities[i])
        if len(term) > MAX_TERMS:
            raise CertificateError(f"sigma[{k}]: too many terms")
        total = P.add(total, term)
    lams = evidence.get("lambda")
    if not isinstance(lams, list) or len(lams) != len(equalities):
        raise CertificateError(f"'lambda' must hold one polynomial per equality ({len(equalities)})")
    for lam, h in zip(lams, equalities):
        total = P.add(total, P.mul(P.from_terms(lam, n), h))
    return total


# -- ad hoc claims of `certify sos` -------------------------------------------------------------


def read_claim(claim: dict):
    """(coordinates, p, inequalities g_i, equalities h_j) from the claim's text (trig identities not included)."""
    from certify.kernel.expr import parse

    if not isinstance(claim, dict) or not {"expression", "variables", "constraints"} <= set(claim) \
            or not set(claim) <= {"expression", "variables", "constraints", "lower_bound"}:
        raise CertificateError("'claim' must be an object with expression, variables, constraints (and lower_bound)")
    variables = claim.get("variables")
    if not isinstance(variables, list) or not all(isinstance(v, str) for v in variables) \
            or len(set(variables)) != len(variables) or not variables:
        raise CertificateError("'variables' must be a list of distinct names")
    names = frozenset(variables)
    expr = parse(claim.get("expression"), names, {}, {})
    sides = []
    texts = claim.get("constraints", [])
    if not isinstance(texts, list):
        raise CertificateError("'constraints' must be a list of texts")
    for text in texts:
        lhs, op, rhs = P.relation(text)
        sides.append((parse(lhs, names, {}, {}), op, parse(rhs, names, {}, {})))
    nodes = [expr] + [s for lhs, _, rhs in sides for s in (lhs, rhs)]
    coords = P.lifted_coordinates(variables, nodes)
    inequalities, equalities = [], []
    for lhs, op, rhs in sides:
        a, b = P.from_node(lhs, coords), P.from_node(rhs, coords)
        if op == "==":
            equalities.append(P.sub(a, b))
        else:
            inequalities.append(P.sub(a, b) if op == ">=" else P.sub(b, a))
    return coords, P.from_node(expr, coords), inequalities, equalities


def _evidence_keys(cert: dict, expected: set) -> dict:
    ev = cert.get("evidence")
    if not isinstance(ev, dict) or set(ev) != expected:
        found = sorted(ev) if isinstance(ev, dict) else type(ev).__name__
        raise CertificateError(f"evidence must have exactly the keys {sorted(expected)}, found {found}")
    return ev


def _check_adhoc(cert: dict) -> str:
    refuted = cert.get("verdict") == "REFUTED"
    ev = _evidence_keys(cert, {"claim", "point"} if refuted else {"claim", "coordinates", "sigma", "lambda"})
    claim = ev.get("claim")
    if cert.get("system") != "adhoc" or cert.get("spec_sha256") != claim_sha256(claim):
        raise CertificateError("the envelope does not identify this claim (system 'adhoc', spec_sha256 of the claim)")
    coords, p, ineqs, eqs = read_claim(claim)
    trig = P.trig_identities(coords)
    lower = cert["obligation"] == "sos.lower_bound"
    if lower != ("lower_bound" in claim):
        raise CertificateError("a claim has lower_bound exactly when the obligation is sos.lower_bound")
    if lower:
        bound = P.rational(claim.get("lower_bound"))
        p = P.sub(p, P.constant(bound, len(coords)))
    where = f" on {{{', '.join(claim.get('constraints', []))}}}" if claim.get("constraints") else ""
    if cert.get("verdict") == "REFUTED":
        if lower:
            raise CertificateError("a lower bound is refuted only by failing to be proved; no REFUTED form")
        return _check_refutation(ev, claim, coords, p, ineqs, eqs) + where
    if cert.get("verdict") != "PROVED":
        raise CertificateError("verdict must be PROVED or REFUTED")
    if list(ev.get("coordinates", [])) != list(coords):
        raise CertificateError(f"coordinates {ev.get('coordinates')} differ from the claim's {list(coords)}")
    residual = P.sub(p, certified_sum(ev, len(coords), ineqs, eqs + trig))
    if residual:
        m, c = sorted(residual.items())[0]
        raise CertificateError(f"the identity fails: the coefficient of {list(m)} is off by {c}")
    if lower:
        return f"{claim['expression']} >= {claim['lower_bound']}{where}"
    return f"{claim['expression']} >= 0{where}"


def _check_refutation(ev, claim, coords, p, ineqs, eqs) -> str:
    raw = ev.get("point")
    variables = claim["variables"]
    if not isinstance(raw, dict) or sorted(raw) != sorted(variables):
        raise CertificateError("'point' must give a rational value for every variable")
    point = {v: P.rational(raw[v]) for v in variables}
    values = P.point_values(point, coords)
    exact = not any(c.startswith("cos(") for c in coords)
    for j, h in enumerate(eqs):
        lifted = {k for k, c in enumerate(coords) if c.startswith(("cos(", "sin("))}
        if any(m[k] for m in h for k in lifted):
            raise CertificateError(f"equality constraint {j} involves sin or cos: it cannot be decided at a point")
        if P.evaluate(h, [point[c] if k not in lifted else Fraction(0) for k, c in enumerate(coords)]) != 0:
            raise CertificateError(f"the point violates equality constraint {j}")
    for i, g in enumerate(ineqs):
        val = P.evaluate(g, values)
        if not (val >= 0 if exact else val.lower() >= 0):
            raise CertificateError(f"the point is not shown to satisfy inequality constraint {i}")
    val = P.evaluate(p, values)
    if not (val < 0 if exact else val.upper() < 0):
        raise CertificateError("the expression is not shown to be negative at the point")
    shown = ", ".join(f"{v} = {point[v]}" for v in variables)
    return f"{claim['expression']} < 0 at ({shown})"


# -- the DONE and STEER plans ------------------------------------------------------------------


def plan_claim(gain: Fraction, margin: Fraction) -> P.Poly:
    """-d/dt gamma - m gamma (1 - gamma) in (c, w) = (cos(s - target), sin(s - target)).

    gamma = DIST(s - target) = (1 - c)/2 and the plan s' = -gain w / 2 move (c, w) by
    c' = -w s', w' = c s'; b is fixed (u0 = 0), so the target is constant along the flow.
    """
    n = 2
    c, w = P.variable(0, n), P.variable(1, n)
    gamma = P.scale(P.sub(P.constant(1, n), c), Fraction(1, 2))
    s_dot = P.scale(w, -gain / 2)
    gamma_dot = P.add(P.mul(P.diff(gamma, 0), P.mul(P.scale(w, -1), s_dot)),
                      P.mul(P.diff(gamma, 1), P.mul(c, s_dot)))
    vanishing = P.mul(gamma, P.sub(P.constant(1, n), gamma))
    return P.sub(P.scale(gamma_dot, -1), P.scale(vanishing, margin))


def plan_gain(spec: object, key: str) -> Fraction:
    """The [plans] gain as an exact rational, from the kernel's reading of the spec (default 1)."""
    doc = getattr(spec, "toml", spec)
    plans = doc.get("plans", {}) if isinstance(doc, dict) else None
    if not isinstance(plans, dict):
        raise CertificateError("the spec has no readable [plans] table")
    value = plans.get(key, 1)
    if not (type(value) is int or isinstance(value, Fraction)):
        raise CertificateError(f"[plans] {key} = {value!r:.40} is not an exact number")
    value = Fraction(value)
    if value <= 0:
        raise CertificateError(f"[plans] {key} = {value} must be > 0")
    return value


def _check_plan(cert: dict, spec: object, plan: str, key: str) -> str:
    if spec is None:
        raise CertificateError("plan obligations are re-derived from the spec; none was given")
    if cert.get("verdict") != "PROVED":
        raise CertificateError(f"{cert.get('obligation')} has no REFUTED form")
    ev = _evidence_keys(cert, {"plan", "coordinates", "margin", "sigma", "lambda"})
    if ev.get("plan") != plan:
        raise CertificateError(f"evidence must be an object with plan = {plan!r}")
    if ev.get("coordinates") != ["c", "w"]:
        raise CertificateError("coordinates must be ['c', 'w'] = (cos, sin) of s - target")
    margin = P.rational(ev.get("margin"))
    if margin <= 0:
        raise CertificateError(f"margin {margin} must be > 0")
    gain = plan_gain(spec, key)
    steering = getattr(spec, "steering", None)
    if steering is not None and len(steering) != 1:
        raise CertificateError(f"the plan claim is stated for one steering coordinate, the spec has {len(steering)}")
    target = plan_claim(gain, margin)
    circle = P.trig_identities(["x", "cos(x)", "sin(x)"])[0]
    circle = {m[1:]: c for m, c in circle.items()}
    residual = P.sub(target, certified_sum(ev, 2, [], [circle]))
    if residual:
        raise CertificateError("the identity -d/dt gamma - m gamma (1 - gamma) = sigma + lambda (c^2 + w^2 - 1) fails")
    return (f"{plan.upper()}: d/dt gamma <= -{margin} gamma (1 - gamma) with {key} = {gain}, "
            f"so gamma decreases strictly away from s - target in {{0, pi}}")
