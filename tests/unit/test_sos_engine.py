"""The untrusted SOS engine: bases, claims, SDP statuses, rounding and projection."""

from fractions import Fraction as F

import pytest

from certify.engines.sos import basis as B
from certify.engines.sos.claims import below, certify_lower_bound, prove_nonnegative
from certify.engines.sos.polys import ClaimError, read_claim
from certify.engines.sos.program import Program, build_constraint
from certify.engines.sos.rationalize import exact_certificate
from certify.engines.sos.sdp import build_and_solve
from certify.kernel.sos import check


def test_newton_basis_of_a_sparse_polynomial():
    # x^4 y^2 + x^2 y^4 + 1 (Motzkin's support): half polytope has 1, x^2 y, x y^2, x y
    support = [(4, 2), (2, 4), (2, 2), (0, 0)]
    assert sorted(B.newton_half_basis(support, 2)) == [(0, 0), (1, 1), (1, 2), (2, 1)]


def test_newton_basis_drops_monomials_outside():
    basis = B.newton_half_basis([(4, 0), (0, 2)], 2)
    assert sorted(basis) == [(0, 1), (2, 0)]          # not 1, x, y^2, x*y


def test_reduction_modulo_equalities():
    monos = B.monomials_upto(2, 2)
    reduced = B.reduce_modulo(monos, [{(2, 0): F(1), (0, 2): F(1), (0, 0): F(-1)}])
    assert (2, 0) not in reduced and (1, 1) in reduced and (0, 2) in reduced


def test_claim_reading_and_usage_errors():
    claim = read_claim("x^2 + cos(y)", ["x", "y"], ["x <= 1"])
    assert claim.coords == ("x", "y", "cos(y)", "sin(y)")
    assert claim.inequalities == ({(0, 0, 0, 0): F(1), (1, 0, 0, 0): F(-1)},)
    for expr, variables, cons in [("x^2 + z", ["x"], []), ("exp(x)", ["x"], []), ("x", [], []),
                                  ("x", ["x"], ["x > 0"]), ("x*pi", ["x"], []), ("x", ["x", "x"], []),
                                  ("__import__('os')", ["x"], [])]:
        with pytest.raises(ClaimError):
            read_claim(expr, variables, cons)


def test_status_other_than_optimal_is_not_passed_on():
    # x^2 - 3xy + y^2 has no Gram matrix: the centred SDP is infeasible.
    claim = read_claim("x^2 - 3*x*y + y^2", ["x", "y"])
    con = build_constraint(claim.coords, (claim.p,))
    sol = build_and_solve(Program((con,)), mode="center")
    assert not sol.ok and "infeasible" in sol.reason


def test_projection_makes_the_identity_exact():
    claim = read_claim("2*x^4 + 2*x^3*y - x^2*y^2 + 5*y^4", ["x", "y"])
    con = build_constraint(claim.coords, (claim.p,))
    sol = build_and_solve(Program((con,)), mode="center")
    assert sol.ok
    cert, why = exact_certificate(con, claim.p, sol.grams[0], sol.lambdas[0])
    assert cert is not None, why
    from certify.kernel.sos import gram_polynomial
    block = cert.blocks[0]
    assert gram_polynomial(list(block.basis), [list(r) for r in block.gram]) == claim.p


def test_a_perturbed_target_breaks_the_projected_certificate():
    claim = read_claim("x^2 + y^2", ["x", "y"])
    ev = prove_nonnegative(claim)
    assert ev.claim == "PROVED" and check(ev.certificate, None)[0]
    ev.certificate["evidence"]["sigma"][0]["gram"][0][0] = "2"
    assert not check(ev.certificate, None)[0]


def test_below_is_never_above():
    for x in (0.1, -0.3333333333, 2.0000001, -1e-9):
        q = below(x, 1e-6)
        assert q <= F(x) and float(q) >= x - 1e-6


def test_certified_bound_is_below_the_minimum():
    # (x - 1)^2 + (y + 2)^2 + 3/7: minimum 3/7
    claim = read_claim("(x - 1)^2 + (y + 2)^2 + 3/7", ["x", "y"])
    ev, bound = certify_lower_bound(claim)
    assert ev.claim == "PROVED" and check(ev.certificate, None)[0]
    assert F(3, 7) - F(1, 10**3) <= bound <= F(3, 7)


def test_deterministic_certificates():
    from certify.engines.sos.certificate import canonical
    a = prove_nonnegative(read_claim("x^4 - 2*x^2*y + y^2 + x^2", ["x", "y"]))
    b = prove_nonnegative(read_claim("x^4 - 2*x^2*y + y^2 + x^2", ["x", "y"]))
    assert a.claim == "PROVED"
    assert canonical(a.certificate) == canonical(b.certificate)
