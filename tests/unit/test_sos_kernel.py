"""The trusted SOS checker: exact polynomials from text, exact PSD, identities, tampering."""

import copy
import json
from fractions import Fraction as F
from pathlib import Path

import pytest

from certify.kernel import poly as P
from certify.kernel.expr import parse
from certify.kernel.sos import check, claim_sha256, is_psd
from certify.kernel.spec import read_spec

XY = frozenset({"x", "y"})


def poly_of(text, variables=("x", "y")):
    node = parse(text, frozenset(variables), {}, {})
    coords = P.lifted_coordinates(variables, [node])
    return coords, P.from_node(node, coords)


def test_polynomial_from_text_is_exact():
    _, p = poly_of("(x + 1/3)^2 - x*y/2")
    assert p == {(2, 0): F(1), (1, 0): F(2, 3), (0, 0): F(1, 9), (1, 1): F(-1, 2)}


@pytest.mark.parametrize("text", ["x^(1/2)", "1/x", "exp(x)", "sin(x + 1)", "x^y", "pi*x", "sqrt(2)*x"])
def test_non_polynomials_are_refused(text):
    with pytest.raises(P.PolyError):
        poly_of(text)


def test_trig_lifting():
    coords, p = poly_of("DIST(x) + sin(-x)^2", ("x",))
    assert coords == ("x", "cos(x)", "sin(x)")
    assert p == {(0, 0, 0): F(1, 2), (0, 1, 0): F(-1, 2), (0, 0, 2): F(1)}


def test_relation_split():
    assert P.relation("x^2 <= 1") == ("x^2 ", "<=", " 1")
    for bad in ["x > 0", "x >= 0 >= y", "x = 1", "x"]:
        with pytest.raises(P.PolyError):
            P.relation(bad)


def test_psd_exact_including_singular():
    assert is_psd([[F(1), F(1)], [F(1), F(1)]])             # singular PSD
    assert not is_psd([[F(1), F(1)], [F(1), F(1) - F(1, 10**30)]])   # barely indefinite
    assert is_psd([[F(2), F(-1), F(0)], [F(-1), F(2), F(-1)], [F(0), F(-1), F(2)]])
    assert not is_psd([[F(0), F(1)], [F(1), F(0)]])
    assert not is_psd([[F(1), F(2)], [F(0), F(1)]])           # not symmetric


def _cert(expression, gram, basis, variables=("x", "y"), constraints=(), lambdas=None, obligation="sos.nonnegative"):
    claim = {"expression": expression, "variables": list(variables), "constraints": list(constraints)}
    return {"format": 1, "system": "adhoc", "spec_sha256": claim_sha256(claim), "obligation": obligation,
            "verdict": "PROVED", "method": "sos",
            "evidence": {"claim": claim, "coordinates": list(variables),
                         "sigma": [{"multiplier": [], "basis": basis, "gram": gram}],
                         "lambda": lambdas or []}}


# x^2 - 2xy + 2y^2 = (x - y)^2 + y^2 on basis (x, y): Q = [[1, -1], [-1, 2]]
GOOD = _cert("x^2 - 2*x*y + 2*y^2", [["1", "-1"], ["-1", "2"]], [[1, 0], [0, 1]])


def test_accepts_a_valid_certificate():
    ok, msg = check(GOOD, None)
    assert ok, msg


@pytest.mark.parametrize("tamper", [
    lambda c: c["evidence"]["sigma"][0]["gram"][0].__setitem__(1, "-2"),       # breaks the identity
    lambda c: c["evidence"]["sigma"][0]["gram"].__setitem__(0, ["1", "-3/2"]),  # not symmetric
    lambda c: c["evidence"]["claim"].__setitem__("expression", "x^2 - 2*x*y + y^2 - 1"),  # claim changed
    lambda c: c.__setitem__("spec_sha256", "0" * 64),
    lambda c: c["evidence"]["sigma"][0].__setitem__("basis", [[1, 0], [1, 0]]),
    lambda c: c["evidence"]["sigma"][0]["gram"][0].__setitem__(0, "1.0"),       # not an exact rational
    lambda c: c.__setitem__("obligation", "navigation.morse"),
])
def test_rejects_tampered_certificates(tamper):
    cert = copy.deepcopy(GOOD)
    tamper(cert)
    ok, msg = check(cert, None)
    assert not ok and msg.split(":")[0] in {"sos", "format", "envelope", "budget"}  # one "RULE: reason"


def test_rejects_an_identity_with_an_indefinite_gram():
    # x^2 + y^2 - 3xy is not >= 0; its only Gram matrix on (x, y) is indefinite.
    cert = _cert("x^2 + y^2 - 3*x*y", [["1", "-3/2"], ["-3/2", "1"]], [[1, 0], [0, 1]])
    ok, msg = check(cert, None)
    assert not ok and "not positive semidefinite" in msg


def test_lower_bound_above_the_minimum_is_rejected():
    # x^2 - 2x + 3 = (x - 1)^2 + 2: bound 2 holds, 5/2 does not.
    good = _cert("x^2 - 2*x + 3", [["1", "-1"], ["-1", "1"]], [[0], [1]], variables=("x",),
                 obligation="sos.lower_bound")
    claim = good["evidence"]["claim"]
    claim["lower_bound"] = "2"
    good["spec_sha256"] = claim_sha256(claim)
    assert check(good, None)[0]
    bad = copy.deepcopy(good)
    bad["evidence"]["claim"]["lower_bound"] = "5/2"
    bad["spec_sha256"] = claim_sha256(bad["evidence"]["claim"])
    assert not check(bad, None)[0]


def test_constraints_and_equality_multipliers():
    # 1 - x^2 >= 0 on x^2 + y^2 == 1: 1 - x^2 = y^2 - (x^2 + y^2 - 1) * 1 ... lambda = -1
    cert = _cert("1 - x^2", [["1"]], [[0, 1]], constraints=["x^2 + y^2 == 1"],
                 lambdas=[[[[0, 0], "-1"]]])
    ok, msg = check(cert, None)
    assert ok, msg
    cert["evidence"]["lambda"] = [[[[0, 0], "1"]]]
    assert not check(cert, None)[0]


def test_refutation_is_evaluated_exactly():
    claim = {"expression": "x^2 - 1", "variables": ["x"], "constraints": ["x >= 1/2"]}
    cert = {"system": "adhoc", "spec_sha256": claim_sha256(claim), "obligation": "sos.nonnegative",
            "verdict": "REFUTED", "evidence": {"claim": claim, "point": {"x": "3/4"}}}
    assert check(cert, None)[0]
    cert["evidence"]["point"] = {"x": "1/4"}     # violates the constraint
    assert not check(cert, None)[0]
    cert["evidence"]["point"] = {"x": "1"}       # value 0 is not negative
    assert not check(cert, None)[0]


def test_trig_refutation_uses_balls():
    claim = {"expression": "cos(x) - 1/2", "variables": ["x"], "constraints": []}
    cert = {"system": "adhoc", "spec_sha256": claim_sha256(claim), "obligation": "sos.nonnegative",
            "verdict": "REFUTED", "evidence": {"claim": claim, "point": {"x": "2"}}}
    assert check(cert, None)[0]
    cert["evidence"]["point"] = {"x": "1"}       # cos(1) > 1/2
    assert not check(cert, None)[0]


PLAN_FIXTURE = Path(__file__).resolve().parents[1] / "conformance" / "fixtures" / "proofs" / "disk1"


def _plan(obligation):
    cert = json.loads((PLAN_FIXTURE / f"{obligation}.json").read_bytes())
    return cert, read_spec((PLAN_FIXTURE.parents[1] / cert["spec_path"]).read_bytes())


@pytest.mark.parametrize("obligation", ["plan.steer.decrease", "plan.done.decrease"])
def test_plan_certificate_checks_its_own_verdict_and_keys(obligation):
    cert, spec = _plan(obligation)
    assert check(cert, spec)[0]
    relabelled = dict(cert, verdict="REFUTED")
    ok, msg = check(relabelled, spec)
    assert not ok and "REFUTED" in msg
    for extra in ({"note": "1"}, {"reason": "spurious_minimum"}):
        ok, msg = check(dict(cert, evidence=dict(cert["evidence"], **extra)), spec)
        assert not ok and "keys" in msg
    dropped = copy.deepcopy(cert)
    del dropped["evidence"]["margin"]
    assert not check(dropped, spec)[0]


def test_adhoc_certificate_rejects_unknown_keys():
    assert check(GOOD, None)[0]
    extra = copy.deepcopy(GOOD)
    extra["evidence"]["note"] = "trust me"
    assert not check(extra, None)[0]
    block = copy.deepcopy(GOOD)
    block["evidence"]["sigma"][0]["scale"] = "2"
    assert not check(block, None)[0]
    claim = copy.deepcopy(GOOD)
    claim["evidence"]["claim"]["lower_bound"] = "0"   # a lower bound on a nonnegativity claim
    claim["spec_sha256"] = claim_sha256(claim["evidence"]["claim"])
    assert not check(claim, None)[0]


def test_plan_certificate_needs_b_fixed():
    """The SOS plan identity holds for any spec; the claim needs delta(0, u1) = 0 on U1 (u0 = 0 holds b fixed)."""
    cert, _ = _plan("plan.steer.decrease")
    coupled = (PLAN_FIXTURE.parents[1] / "systems" / "disk1.toml").read_text().replace('delta = "u0"', 'delta = "u0 + u1"')
    assert 'u0 + u1' in coupled
    ok, msg = check(cert, read_spec(coupled.encode()))
    assert not ok and "decoupled" in msg
