"""Sums-of-squares certificates for false or unfounded claims: the kernel (certify/kernel/sos.py) must refuse them.

Gram matrices that are PSD only in floating point, bases with a repeated monomial, lower
bounds above the true minimum, trigonometric claims without cos^2 + sin^2 = 1, wrong
signs of sin(-x), refutations at points outside the set, and plan claims with a margin
the dynamics do not give.
"""

from __future__ import annotations

import copy
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from certify.cli import main
from certify.kernel.sos import claim_sha256

sys.path.insert(0, str(Path(__file__).resolve().parent / "adversarial"))
import craft  # noqa: E402


def _adhoc(expression, variables, coordinates, sigma, lam, constraints=(), lower=None, verdict="PROVED",
           point=None):
    claim = {"constraints": list(constraints), "expression": expression, "variables": list(variables)}
    obligation = "sos.nonnegative"
    if lower is not None:
        claim["lower_bound"] = lower
        obligation = "sos.lower_bound"
    evidence = ({"claim": claim, "point": point} if verdict == "REFUTED" else
                {"claim": claim, "coordinates": list(coordinates), "sigma": sigma, "lambda": lam})
    return {"format": 1, "certify_version": "0.1.0", "system": "adhoc", "spec_path": None,
            "spec_sha256": claim_sha256(claim), "obligation": obligation, "verdict": verdict, "method": "sos",
            "evidence": evidence}


def _block(basis, gram, multiplier=()):
    return {"multiplier": list(multiplier), "basis": [list(b) for b in basis], "gram": gram}


def _status(cert):
    return craft.verdict(cert, None).status


XY = [(1, 0), (0, 1)]


def test_an_honest_certificate_is_accepted():
    # x^2 + 2xy + y^2 = (x + y)^2
    cert = _adhoc("x^2 + 2*x*y + y^2", "xy", "xy", [_block(XY, [["1", "1"], ["1", "1"]])], [])
    assert _status(cert) == "ACCEPTED"


def test_a_gram_matrix_psd_only_in_floating_point_is_rejected():
    # x^2 + 2xy + (1 - 10^-30) y^2 is negative at x = -y; its Gram matrix looks PSD in floats
    tiny = "999999999999999999999999999999/1000000000000000000000000000000"
    gram = [["1", "1"], ["1", tiny]]
    assert np.linalg.eigvalsh(np.array([[1.0, 1.0], [1.0, 1 - 1e-30]])).min() >= 0
    cert = _adhoc(f"x^2 + 2*x*y + {tiny}*y^2", "xy", "xy", [_block(XY, gram)], [])
    assert _status(cert) == "REJECTED"


def test_a_matrix_with_psd_principal_two_by_two_minors_but_negative_determinant_is_rejected():
    gram = [["1", "1", "-1"], ["1", "1", "1"], ["-1", "1", "1"]]
    basis = [(1, 0, 0), (0, 1, 0), (0, 0, 1)]
    expression = "x^2 + y^2 + z^2 + 2*x*y - 2*x*z + 2*y*z"
    cert = _adhoc(expression, "xyz", "xyz", [_block(basis, gram)], [])
    assert _status(cert) == "REJECTED"


def test_a_basis_with_a_repeated_monomial_is_rejected():
    # z = (x, x): z^T Q z = x^2 (q11 + 2 q12 + q22); with Q = [[1, -1], [-1, 1]] (PSD) that is 0,
    # and Q = [[0, 1], [1, 0]] (not PSD) gives 2 x^2: either way the spelling must be refused
    for gram, expression in (([["1", "0"], ["0", "1"]], "2*x^2"), ([["1", "1"], ["1", "1"]], "4*x^2")):
        cert = _adhoc(expression, "x", "x", [_block([(1,), (1,)], gram)], [])
        assert _status(cert) == "REJECTED"


def test_a_non_symmetric_gram_matrix_is_rejected():
    cert = _adhoc("x^2 + 2*x*y + y^2", "xy", "xy", [_block(XY, [["1", "2"], ["0", "1"]])], [])
    assert _status(cert) == "REJECTED"


def test_a_lower_bound_above_the_minimum_is_rejected():
    # (x - 1)^2 >= 1/1000 is false at x = 1; p - 1/1000 = z^T Q z with z = (1, x) needs q00 = -1/1000
    gram = [["-1/1000", "-1"], ["-1", "1"]]
    cert = _adhoc("x^2 - 2*x + 1", "x", "x", [_block([(0,), (1,)], gram)], [], lower="1/1000")
    assert _status(cert) == "REJECTED"
    cert["verdict"] = "REFUTED"
    cert["evidence"] = {"claim": cert["evidence"]["claim"], "point": {"x": "1"}}
    assert _status(cert) == "REJECTED"  # a lower bound has no REFUTED form


def test_certify_sos_never_proves_a_lower_bound_above_the_minimum(tmp_path):
    out = CliRunner().invoke(main, ["sos", "lower-bound", "x^2 - 2*x + 1", "1/1000", "--vars", "x",
                                    "--out", str(tmp_path / "c.json")])
    assert out.exit_code not in (0, 4), out.output
    assert "PROVED" not in out.output.split("\n")[0]


def test_a_trigonometric_claim_without_the_circle_identity_is_rejected():
    # cos(x) + 1 >= 0 needs lambda for cos^2 + sin^2 - 1; dropping it (or the claim's sin) fails
    coords = ["x", "cos(x)", "sin(x)"]
    basis = [(0, 0, 0), (0, 1, 0), (0, 0, 1)]
    gram = [["1/2", "1/2", "0"], ["1/2", "1/2", "0"], ["0", "0", "1/2"]]
    good = _adhoc("cos(x) + 1", "x", coords, [_block(basis, gram)], [[[[0, 0, 0], "-1/2"]]])
    assert _status(good) == "ACCEPTED"
    forgot = copy.deepcopy(good)
    forgot["evidence"]["lambda"] = []
    assert _status(forgot) == "REJECTED"
    unlifted = copy.deepcopy(good)
    unlifted["evidence"]["coordinates"] = ["x", "c", "s"]
    assert _status(unlifted) == "REJECTED"


def test_a_false_trigonometric_claim_cannot_use_the_identity():
    # cos(x) + sin(x) + 7/5 >= 0 is false (sqrt 2 > 7/5); c^2 + s^2 = 1 gives only
    # p = sigma + lambda h with sigma = p - lambda h, which the kernel must see is not PSD
    coords = ["x", "cos(x)", "sin(x)"]
    basis = [(0, 0, 0), (0, 1, 0), (0, 0, 1)]
    gram = [["7/5", "1/2", "1/2"], ["1/2", "0", "0"], ["1/2", "0", "0"]]
    cert = _adhoc("cos(x) + sin(x) + 7/5", "x", coords, [_block(basis, gram)], [[]])
    assert _status(cert) == "REJECTED"
    point = _adhoc("cos(x) + sin(x) + 7/5", "x", coords, None, None, verdict="REFUTED",
                   point={"x": "-589/250"})
    assert _status(point) == "ACCEPTED"  # the true refutation, at x ~ -3 pi / 4


def test_sin_of_minus_x_keeps_its_sign():
    # sin(-x) - sin(x) = -2 sin(x) is not >= 0; read with the wrong sign it would be 0
    coords = ["x", "cos(x)", "sin(x)"]
    cert = _adhoc("sin(-x) - sin(x)", "x", coords, [], [[]])
    assert _status(cert) == "REJECTED"


@pytest.mark.parametrize("expression", ["sin(2*x) + 1", "cos(x/2) + 1", "sin(x + x) + 1", "cos(x + 0) + 1",
                                        "sin(x)^2 + cos(pi)"])
def test_trigonometric_terms_other_than_of_a_bare_variable_are_refused(expression):
    coords = ["x", "cos(x)", "sin(x)"]
    basis = [(0, 0, 0)]
    cert = _adhoc(expression, "x", coords, [_block(basis, [["1"]])], [[]])
    assert _status(cert) == "REJECTED"


@pytest.mark.parametrize("point, constraints", [
    ({"x": "2"}, ["x <= 1"]),          # outside the set
    ({"x": "1"}, []),                   # p = 0 there, not < 0
    ({"x": "1/2"}, ["x == 1/3"]),       # violates the equality
])
def test_refutations_at_bad_points_are_rejected(point, constraints):
    cert = _adhoc("x^2 - 2*x + 1", "x", "x", None, None, constraints=constraints, verdict="REFUTED", point=point)
    assert _status(cert) == "REJECTED"


def test_a_refutation_decided_only_in_floating_point_is_rejected():
    # cos(x) + 1 at x = 355/113: about 1e-14 > 0, though the point is close to pi
    coords = ["x", "cos(x)", "sin(x)"]
    cert = _adhoc("cos(x) + 1", "x", coords, None, None, verdict="REFUTED", point={"x": "355/113"})
    assert _status(cert) == "REJECTED"


def test_a_claim_edited_after_hashing_is_rejected():
    cert = _adhoc("x^2 + 2*x*y + y^2", "xy", "xy", [_block(XY, [["1", "1"], ["1", "1"]])], [])
    cert["evidence"]["claim"]["constraints"] = ["x >= 1"]
    assert _status(cert) == "REJECTED"


@pytest.mark.parametrize("multiplier", [[1], [-1], [True], ["0"]])
def test_multipliers_must_name_inequalities(multiplier):
    cert = _adhoc("x", "x", "x", [_block([(0,)], [["1"]], multiplier)], [], constraints=["x >= 1"])
    assert _status(cert) == "REJECTED"


@pytest.mark.parametrize("spelling", ["\u0661", "\uff11", 1])
def test_sos_entries_have_one_spelling(spelling):
    cert = _adhoc("x^2 + 2*x*y + y^2", "xy", "xy", [_block(XY, [[spelling, "1"], ["1", "1"]])], [])
    assert _status(cert) == "REJECTED"


# -- plan.steer.decrease in its SOS form ---------------------------------------------------------


def _plan(margin: str, gram_ww: str, lam: str):
    spec = (craft.REPO / "systems" / "unicycle.toml").read_bytes()
    basis = [(0, 0), (1, 0), (0, 1)]
    gram = [["0", "0", "0"], ["0", "0", "0"], ["0", "0", gram_ww]]
    evidence = {"plan": "steer", "coordinates": ["c", "w"], "margin": margin,
                "sigma": [_block(basis, gram)], "lambda": [[[[0, 0], lam]]]}
    return craft.envelope(spec, "unicycle", "plan.steer.decrease", "PROVED", "sos", evidence,
                          "systems/unicycle.toml"), spec


def test_the_plan_identity_holds_for_a_margin_up_to_the_gain():
    # gain 4: -d/dt gamma - m gamma (1 - gamma) = (4 - m) w^2 / 4 + (m / 4)(c^2 + w^2 - 1)
    cert, spec = _plan("3", "1/4", "3/4")
    assert craft.verdict(cert, spec).status == "ACCEPTED"


@pytest.mark.parametrize("margin, gram_ww, lam", [("5", "-1/4", "5/4"), ("5", "0", "5/4"), ("0", "1", "0"),
                                                  ("-1", "5/4", "-1/4")])
def test_a_plan_margin_the_dynamics_do_not_give_is_rejected(margin, gram_ww, lam):
    cert, spec = _plan(margin, gram_ww, lam)
    assert craft.verdict(cert, spec).status == "REJECTED"


def test_a_plan_certificate_for_a_spec_with_another_gain_is_rejected():
    cert, spec = _plan("3", "1/4", "3/4")
    slower = spec.replace(b"steer_gain = 4.0", b"steer_gain = 2.0")
    assert slower != spec
    assert craft.verdict(craft.resealed(cert, slower), slower).status == "REJECTED"


def test_a_stored_sos_certificate_round_trips_through_certify_check(tmp_path):
    out = tmp_path / "proofs" / "adhoc"
    res = CliRunner().invoke(main, ["sos", "nonnegative", "x^2 - 2*x*y + y^2 + 1", "--vars", "x,y",
                                    "--out", str(out / "c.json")])
    assert res.exit_code == 0, res.output
    cert = json.loads((out / "c.json").read_bytes())
    stored = out / f"sos.nonnegative-{cert['spec_sha256'][:16]}.json"
    (out / "c.json").rename(stored)
    assert CliRunner().invoke(main, ["check", str(stored)]).exit_code == 0
    cert["evidence"]["sigma"][0]["gram"][1][2] = "-2"
    from certify.kernel import canonical_bytes

    stored.write_bytes(canonical_bytes(cert))
    assert CliRunner().invoke(main, ["check", str(stored)]).exit_code == 1
