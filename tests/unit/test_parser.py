"""The expression parser: grammar, exact numbers, the language's functions, and its resource caps."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import sympy

from certify.expr.functions import DIST, bump
from certify.expr.numeric import run
from certify.expr.parser import MAX_DEPTH, MAX_EXPONENT, MAX_TEXT, ExprError, Scope, make_function, parse_expression
from certify.expr.program import Program

X, Y = sympy.symbols("x y", real=True)
XY = Scope(symbols={"x": X, "y": Y})


def parse(text, scope=XY):
    return parse_expression(text, scope)


def test_numbers_are_exact_and_pi_is_symbolic():
    assert parse("0.1 + 0.2") == sympy.Rational(3, 10)
    assert parse("1e-3") == sympy.Rational(1, 1000)
    assert parse("2.5E+2") == 250
    assert parse("pi") is sympy.pi
    assert parse("2^-2") == sympy.Rational(1, 4)


def test_constants_are_substituted_by_their_exact_values():
    scope = Scope(symbols={"x": X}, constants={"rho": sympy.Rational(1, 2)})
    assert parse("rho^2 * x", scope) == X / 4


def test_bump_and_dist_have_the_documented_values():
    t = sympy.Symbol("t", real=True)
    assert parse("bump(0)") == 1
    assert parse("bump(1)") == 0 and parse("bump(3)") == 0
    assert parse("bump(0.5)") == sympy.exp(-1)
    b = bump(t)
    assert sympy.diff(b, t).subs(t, 0) == -1  # bump'(0) = -1
    assert parse("DIST(pi)") == 1 and parse("DIST(0)") == 0
    assert sympy.simplify(parse("DIST(x)") - DIST(X)) == 0


def test_user_functions_inline_in_order_and_check_arity():
    f = make_function("f", "x^2 + 1", Scope())
    g = make_function("g", "f(x) * 2", Scope(functions={"f": f}))
    scope = Scope(symbols={"x": X, "y": Y}, functions={"f": f, "g": g})
    assert sympy.expand(parse("g(y)", scope) - (2 * Y**2 + 2)) == 0
    with pytest.raises(ExprError, match="takes 1 argument, given 2"):
        parse("f(x, y)", scope)
    with pytest.raises(ExprError, match="without arguments"):
        parse("f + 1", scope)
    with pytest.raises(ExprError, match="unknown function 'h'"):
        make_function("h", "h(x)", Scope())  # no recursion: a function sees only earlier ones


def test_inlining_counts_every_use_of_the_parameter():
    f = make_function("f", "x*x*x*x*x", Scope())
    assert f.uses == 5
    scope = Scope(symbols={"x": X}, functions={"f": f})
    assert parse("f(f(f(x)))", scope) == X**125
    with pytest.raises(ExprError, match="grows beyond"):
        parse("f(" * 10 + "x" + ")" * 10, scope)


def _calls(fn):
    """Python and C function calls made by fn(): a measure of work that a busy machine does not change."""
    calls = 0

    def count(frame, event, arg):
        nonlocal calls
        calls += event in ("call", "c_call")

    sys.setprofile(count)
    try:
        fn()
    finally:
        sys.setprofile(None)
    return calls


def test_inlining_blow_up_is_refused_with_bounded_work():
    g = make_function("g", "sin(x) + cos(x) + exp(x/9)", Scope())
    scope = Scope(symbols={"x": X}, functions={"g": g})

    def blow_up():
        with pytest.raises(ExprError, match="grows beyond"):
            parse("g(" * 12 + "x" + ")" * 12, scope)

    # 3^12 copies of x if inlined in full; refused after building about the cap's 20000 nodes
    assert _calls(blow_up) < 1_000_000


@pytest.mark.parametrize("text, fragment", [
    ("x" + "+x" * (MAX_TEXT // 2), "longer than"),
    ("(" * (MAX_DEPTH + 5) + "x" + ")" * (MAX_DEPTH + 5), "nests deeper"),
    ("-" * (MAX_DEPTH + 5) + "x", "nests deeper"),
    (f"x^{MAX_EXPONENT + 1}", "outside"),
    (f"x^-{MAX_EXPONENT + 1}", "outside"),
    ("2^10^10", "outside"),
    ("(10^100)^100", "4096 bits"),
    ("((1e300)^10)^10 * x", "4096 bits"),
    ("x^1e-300", "at most 256 bits"),
    ("1e400", "out of range"),
    ("1" * 70, "more than 60 digits"),
    ("sqrt(-2)", "not real"),
    ("(-8)^(1/3)", "not real"),
    ("log(-1) + x", "not real"),
    ("log(0)", "not finite"),
    ("tan(pi/2)", "not finite"),
    ("x / (y - y)", "division by zero"),
    ("0^-1", "non-positive power"),
    ("", "empty expression"),
    ("   ", "empty expression"),
    ("x y", "after a complete expression"),
    ("sin()", "takes 1 argument, given 0"),
    ("atan2(x, y, 1)", "takes 2 arguments, given 3"),
    ("(x", "expected ')'"),
    ("x)", "unexpected ')'"),
])
def test_caps_and_domain_errors(text, fragment):
    with pytest.raises(ExprError) as info:
        parse(text)
    assert fragment in info.value.message


def test_in_range_exponents_and_numbers_are_accepted():
    assert parse(f"x^{MAX_EXPONENT}") == X**MAX_EXPONENT
    assert parse(f"x^-{MAX_EXPONENT}") == X**-MAX_EXPONENT
    assert parse("(1e300)^4 / (1e300)^3") == sympy.Integer(10) ** 300
    assert parse("x^(1/3)") == X ** sympy.Rational(1, 3)
    assert parse("(-8)^(2)") == 64


def test_errors_name_the_offending_fragment_and_suggest():
    with pytest.raises(ExprError) as info:
        parse("x + coz(y)")
    assert "did you mean 'cos'" in info.value.message and info.value.text == "coz"
    with pytest.raises(ExprError) as info:
        parse("x + yy")
    assert info.value.text == "yy" and "did you mean 'y'" in info.value.message
    with pytest.raises(ExprError) as info:
        parse("x + 1 # comment")
    assert info.value.text.startswith("#")


def test_non_string_input_is_refused():
    for value in (3, None, ["x"], b"x"):
        with pytest.raises(ExprError, match="expected an expression string"):
            parse_expression(value, XY)


def test_names_must_resolve_in_the_scope():
    assert parse("x", Scope(symbols={"x": X})) == X
    with pytest.raises(ExprError, match="unknown name 'y'"):
        parse("x + y", Scope(symbols={"x": X}))
    with pytest.raises(ExprError, match="unknown name"):
        parse("E", XY)  # Euler's number is exp(1) in the language; sympy's names are not visible


def test_atan2_with_a_provably_positive_second_argument_lowers():
    for text in ("atan2(y, 2)", "atan2(y, exp(x))", "atan2(y, 1 + x^2)", "atan2(1, 3)"):
        expr = parse(text)
        program = Program.from_sympy([expr], (X, Y))
        got = run(program, [np.array([0.3]), np.array([-0.7])])[0][0]
        direct = {"atan2(y, 2)": np.arctan2(-0.7, 2), "atan2(y, exp(x))": np.arctan2(-0.7, np.exp(0.3)),
                  "atan2(y, 1 + x^2)": np.arctan2(-0.7, 1.09), "atan2(1, 3)": np.arctan2(1, 3)}[text]
        assert abs(got - direct) < 1e-12
