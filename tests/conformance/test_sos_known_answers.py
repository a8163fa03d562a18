"""Known answers for the SOS engine and kernel, and known-false claims that must not pass.

Problems from the SOS literature (SOSTOOLS demos, SumOfSquares.jl tutorials); every
PROVED below is the kernel's acceptance of an exact certificate.
"""

import copy
from fractions import Fraction as F

import pytest
import sympy

from certify.engines.sos.claims import certify_lower_bound, prove_nonnegative, solve_program
from certify.engines.sos.polys import read_claim, to_text
from certify.engines.sos.program import Program, build_constraint
from certify.kernel import poly as P
from certify.kernel.sos import check, gram_polynomial, is_psd

MOTZKIN = "x^4*y^2 + x^2*y^4 - 3*x^2*y^2 + 1"


def proved(expr, variables=("x", "y"), constraints=(), degree=None):
    ev = prove_nonnegative(read_claim(expr, variables, constraints), degree)
    if ev.claim != "PROVED":
        return False, ev.reason
    return check(ev.certificate, None)


def test_parrilo_quartic_is_sos():
    ok, msg = proved("2*x^4 + 2*x^3*y - x^2*y^2 + 5*y^4")
    assert ok, msg


@pytest.mark.parametrize("degree", [None, 8, 10])
def test_motzkin_is_never_proved(degree):
    ev = prove_nonnegative(read_claim(MOTZKIN, ("x", "y")), degree)
    assert ev.claim is None and ev.certificate is None


def test_motzkin_on_a_disk():
    # Nonnegative, and on a compact set Putinar's form finds it at degree 6 ...
    ok, msg = proved(MOTZKIN, constraints=("x^2 + y^2 <= 4",), degree=6)
    assert ok, msg
    # ... while Motzkin - 1/100 is negative at (1, 1) inside the disk: REFUTED, never PROVED.
    ev = prove_nonnegative(read_claim(f"{MOTZKIN} - 1/100", ("x", "y"), ("x^2 + y^2 <= 4",)), 6)
    assert ev.claim == "REFUTED" and check(ev.certificate, None)[0]


def test_motzkin_times_sum_of_squares_is_sos():
    ok, msg = proved(f"({MOTZKIN})*(x^2 + y^2 + 1)")
    assert ok, msg


def test_sostools_rational_gram_example_checks_exactly():
    expr = "4*x^4*y^6 + x^2 - x*y^2 + y^2"
    ev = prove_nonnegative(read_claim(expr, ("x", "y")))
    assert ev.claim == "PROVED"
    ok, msg = check(ev.certificate, None)
    assert ok, msg
    # The exact identity, recomputed here from the certificate's numbers.
    block = ev.certificate["evidence"]["sigma"][0]
    gram = [[F(x) for x in row] for row in block["gram"]]
    assert is_psd(gram)
    assert gram_polynomial([tuple(b) for b in block["basis"]], gram) == read_claim(expr, ("x", "y")).p


def test_bounds_in_probability():
    # SOSTOOLS sosdemo8: E[x] = 1, Var = 1/4, support [0, 5]: sup P(x in [4, 5]) = 1/37.
    x, one = P.variable(0, 1), P.constant(1, 1)
    parts = ({}, one, x, P.mul(x, x))                   # a + b x + c x^2
    on_support = P.mul(x, P.sub(P.constant(5, 1), x))
    on_event = P.mul(P.sub(x, P.constant(4, 1)), P.sub(P.constant(5, 1), x))
    c1 = build_constraint(("x",), parts, (on_support,), (), degree=2)
    c2 = build_constraint(("x",), (P.constant(-1, 1),) + parts[1:], (on_event,), (), degree=2)
    res = solve_program(Program((c1, c2), decisions=3, objective=(F(1), F(1), F(5, 4))))
    assert res.ok, res.reason
    assert F(1, 37) <= res.objective <= F(1, 37) + F(1, 10**4)
    # Each constraint's exact certificate is checked by the kernel from text.
    for _con, cert, target, g in zip((c1, c2), res.certificates, res.targets, ("x*(5 - x) >= 0", "(x - 4)*(5 - x) >= 0")):
        env = _adhoc(to_text(target, ("x",)), ("x",), (g,), cert)
        ok, msg = check(env, None)
        assert ok, msg


def test_two_polynomials_sharing_t_give_one_quarter():
    xy = P.mul(P.variable(0, 2), P.variable(1, 2))
    y, one = P.variable(1, 2), P.constant(1, 2)
    sq = lambda p: P.mul(p, p)  # noqa: E731
    p1 = (P.add(P.scale(xy, -1), sq(P.sub(one, y))), sq(P.add(one, xy)))
    p2 = (P.add(sq(P.sub(one, xy)), xy), sq(P.add(one, y)))
    cons = (build_constraint(("x", "y"), p1), build_constraint(("x", "y"), p2))
    res = solve_program(Program(cons, decisions=1, objective=(F(1),)))
    assert res.ok, res.reason
    t = res.decisions[0]
    assert F(1, 4) <= t <= F(1, 4) + F(1, 10**4)
    for cert, target in zip(res.certificates, res.targets):
        ok, msg = check(_adhoc(to_text(target, ("x", "y")), ("x", "y"), (), cert), None)
        assert ok, msg
    # Below the optimum no certificate exists.
    low = tuple(P.add(p[0], P.scale(p[1], F(24, 100))) for p in (p1, p2))
    ev = prove_nonnegative(read_claim(to_text(low[0], ("x", "y")), ("x", "y")))
    ev2 = prove_nonnegative(read_claim(to_text(low[1], ("x", "y")), ("x", "y")))
    assert ev.claim != "PROVED" or ev2.claim != "PROVED"


@pytest.mark.slow
def test_icosahedral_form_bound():
    # Klein's sextic (phi^2 x^2 - y^2)(phi^2 y^2 - z^2)(phi^2 z^2 - x^2), phi^2 = (3 + r)/2, r^2 = 5,
    # has minimum -(2 + sqrt 5)/5 on the unit sphere.
    x, y, z, r = sympy.symbols("x y z r")
    phi2 = (3 + r) / 2
    form = sympy.expand((phi2 * x**2 - y**2) * (phi2 * y**2 - z**2) * (phi2 * z**2 - x**2))
    reduced = sympy.rem(sympy.Poly(form, r), sympy.Poly(r**2 - 5, r)).as_expr()
    text = str(sympy.expand(reduced)).replace("**", "^")
    claim = read_claim(text, ("x", "y", "z", "r"), ("r^2 == 5", "x^2 + y^2 + z^2 == 1"))
    ev, bound = certify_lower_bound(claim)
    assert ev.claim == "PROVED", ev.reason
    assert check(ev.certificate, None)[0]
    truth = -(2 + 5 ** 0.5) / 5
    assert float(bound) <= truth and truth - float(bound) < 1e-3


def test_lyapunov_identity():
    # x' = -x^3 + y, y' = -x - y, V = x^2 + y^2: -V' = 2x^4 + 2y^2.
    x, y = sympy.symbols("x y")
    v_dot = sympy.expand(2 * x * (-x**3 + y) + 2 * y * (-x - y))
    assert sympy.expand(-v_dot - (2 * x**4 + 2 * y**2)) == 0
    ok, msg = proved(str(-v_dot).replace("**", "^"))
    assert ok, msg


def test_known_false_claims():
    ev = prove_nonnegative(read_claim("x^2 - 1", ("x",)))
    assert ev.claim == "REFUTED"
    point = F(ev.certificate["evidence"]["point"]["x"])
    assert point**2 - 1 < 0 and check(ev.certificate, None)[0]


def test_tampered_gram_is_rejected():
    ev = prove_nonnegative(read_claim("2*x^4 + 2*x^3*y - x^2*y^2 + 5*y^4", ("x", "y")))
    for i, j, delta in [(0, 0, F(1, 10**12)), (0, 1, F(-1, 3)), (2, 2, F(-100))]:
        cert = copy.deepcopy(ev.certificate)
        gram = cert["evidence"]["sigma"][0]["gram"]
        gram[i][j] = str(F(gram[i][j]) + delta)
        gram[j][i] = gram[i][j]
        assert not check(cert, None)[0]


def test_a_bound_above_the_minimum_is_never_proved():
    # min of x^4 - 3x^2 + 1 is -5/4: a certificate for -1 must not exist, and a tampered
    # certified bound must be rejected.
    claim = read_claim("x^4 - 3*x^2 + 1", ("x",))
    ev, bound = certify_lower_bound(claim)
    assert ev.claim == "PROVED" and bound <= F(-5, 4)
    assert prove_nonnegative(read_claim("x^4 - 3*x^2 + 1 + 1", ("x",))).claim != "PROVED"
    cert = copy.deepcopy(ev.certificate)
    from certify.kernel.sos import claim_sha256
    cert["evidence"]["claim"]["lower_bound"] = "-1"
    cert["spec_sha256"] = claim_sha256(cert["evidence"]["claim"])
    assert not check(cert, None)[0]


def _adhoc(expression, variables, constraints, cert):
    from certify.engines.sos.certificate import adhoc_envelope, sos_evidence
    claim = {"expression": expression, "variables": list(variables), "constraints": list(constraints)}
    coords = read_claim(expression, variables, constraints).coords
    return adhoc_envelope("sos.nonnegative", "PROVED", claim, sos_evidence(coords, cert))
