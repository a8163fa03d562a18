"""Rigorous evaluation: exact values where exact, enclosures that contain the truth, domain errors."""

import random
from fractions import Fraction

import pytest
import sympy
from flint import ctx, fmpq
from test_kernel_expr import EXPRESSIONS, _sympy

from certify.kernel.balls import CONTINUOUS, ENCLOSE, SMOOTH, DomainError, Tape, bounds, box_value, bump_ball
from certify.kernel.calculus import derivative
from certify.kernel.expr import parse


def tape(text, variables=("x", "y")):
    return Tape([parse(text, set(variables), {}, {})], variables)


def test_rational_expressions_are_exact_at_rational_points():
    value = tape("x^3 - 2*x*y + 1/3 - (x - y) / (1 + x^2)").run({"x": fmpq(3, 7), "y": fmpq(-2, 5)})[0]
    x, y = Fraction(3, 7), Fraction(-2, 5)
    expected = x**3 - 2 * x * y + Fraction(1, 3) - (x - y) / (1 + x**2)
    assert isinstance(value, fmpq) and value == fmpq(expected.numerator, expected.denominator)


def test_special_values_are_exact():
    out = Tape([parse(t, {"x"}, {}, {}) for t in ("sin(x)", "cos(x)", "DIST(x)", "exp(x)", "tan(x)", "bump(x)",
                                                    "sqrt(x + 4)", "log(x + 1)", "atan2(x, 1)", "abs(x - 2)")],
               ("x",)).run({"x": fmpq(0)})
    assert out == [0, 1, 0, 1, 0, 1, 2, 0, 0, 2] and all(isinstance(v, fmpq) for v in out)


@pytest.mark.parametrize("text", EXPRESSIONS)
def test_enclosures_contain_exact_values_over_boxes(text):
    rng = random.Random(text)
    symbols = {n: sympy.Symbol(n, real=True) for n in ("x", "y")}
    reference = _sympy(text, ("x", "y"))
    node = parse(text, {"x", "y"}, {}, {})
    t = Tape([node, derivative(node, "x")], ("x", "y"))
    with ctx.workprec(128):
        for _ in range(5):
            lo = [Fraction(rng.randint(-30, 20), 16) for _ in range(2)]
            width = [Fraction(rng.randint(1, 8), 32) for _ in range(2)]
            env = {n: box_value(lo[i], lo[i] + width[i]) for i, n in enumerate(("x", "y"))}
            try:
                value, slope = t.run(env, ENCLOSE)
            except DomainError:
                continue
            for _ in range(6):
                p = {symbols[n]: sympy.Rational(str(lo[i] + width[i] * Fraction(rng.randint(0, 8), 8)))
                     for i, n in enumerate(("x", "y"))}
                for enclosure, expr in ((value, reference), (slope, sympy.diff(reference, symbols["x"]))):
                    exact = sympy.N(expr.subs(p), 50)
                    lo_b, hi_b = bounds(enclosure)
                    assert sympy.Rational(str(lo_b)) - sympy.Rational(1, 10**40) <= exact <= \
                        sympy.Rational(str(hi_b)) + sympy.Rational(1, 10**40), (text, p)


def test_trig_ranges_are_tight_and_correct():
    with ctx.workprec(128):
        cos = tape("cos(x)", ("x",)).run({"x": box_value(Fraction(-1, 10), Fraction(1, 5))})[0]
        assert cos.hi == 1 and cos.lo > fmpq(97, 100)
        sin = tape("sin(x)", ("x",)).run({"x": box_value(Fraction(1), Fraction(2))})[0]
        assert sin.hi == 1 and sin.lo < fmpq(842, 1000) and sin.lo > fmpq(841, 1000)
        dist = tape("DIST(x)", ("x",)).run({"x": box_value(Fraction(3), Fraction(13, 4))})[0]
        assert dist.hi == 1 and dist.lo > fmpq(99, 100)


@pytest.mark.parametrize("text,box,mode", [
    ("1 / x", (-1, 1), ENCLOSE), ("log(x)", (0, 1), ENCLOSE), ("sqrt(x)", (-1, 1), ENCLOSE),
    ("tan(x)", (1, 2), ENCLOSE), ("x^(1/2)", (-1, 1), ENCLOSE), ("x^-2", (-1, 1), ENCLOSE),
    ("atan2(x, x)", (-1, 1), ENCLOSE), ("atan2(x, -1)", (-1, 1), CONTINUOUS), ("abs(x)", (-1, 1), SMOOTH),
    ("sqrt(x)", (0, 1), SMOOTH), ("(x - 2)^x", (0, 1), ENCLOSE),
])
def test_domain_errors(text, box, mode):
    with pytest.raises(DomainError):
        tape(text, ("x",)).run({"x": box_value(Fraction(box[0]), Fraction(box[1]))}, mode)


def test_branch_cut_is_only_a_continuity_error():
    t = tape("atan2(x, -1)", ("x",))
    value = t.run({"x": box_value(Fraction(-1), Fraction(1))}, ENCLOSE)[0]
    assert value.lo <= fmpq(-3) and value.hi >= fmpq(3)


@pytest.mark.parametrize("n", range(5))
def test_bump_derivatives_have_finite_enclosures_across_one(n):
    with ctx.workprec(128):
        enclosure = bump_ball(n, fmpq(9, 10), fmpq(11, 10))
        assert enclosure.is_finite()
        x_sym = sympy.Symbol("x")
        f = sympy.exp(1 - 1 / (1 - x_sym))
        g = sympy.diff(f, x_sym, n)
        for p in (sympy.Rational(9, 10), sympy.Rational(95, 100), sympy.Rational(99, 100)):
            exact = sympy.N(g.subs(x_sym, p), 40)
            lo, hi = bounds(enclosure)
            assert sympy.Rational(str(lo)) <= exact <= sympy.Rational(str(hi))
        flat = Tape([("bumpd", n, ("var", "x")) if n else ("call", "bump", (("var", "x"),))], ("x",))
        assert flat.run({"x": box_value(Fraction(1), Fraction(2))}) == [0]


def test_interval_products_are_exact_hulls():
    from certify.kernel.balls import iv_mul

    rng = random.Random(1)
    for _ in range(3000):
        a = sorted(fmpq(rng.randint(-5, 5), rng.randint(1, 4)) for _ in range(2))
        b = sorted(fmpq(rng.randint(-5, 5), rng.randint(1, 4)) for _ in range(2))
        value = iv_mul(box_value(*a), box_value(*b))
        products = [x * y for x in a for y in b]
        assert bounds(value) == (min(products), max(products))


def test_ranges_keep_their_exact_endpoints():
    """A variable over [-53/2, -67/10] is that interval exactly (no ball rounding), and so is x * 1 + 0."""
    lo, hi = fmpq(-53, 2), fmpq(-67, 10)
    value = box_value(Fraction(-53, 2), Fraction(-67, 10))
    assert bounds(value) == (lo, hi)
    assert bounds(tape("x * 1 + 0", ("x",)).run({"x": value})[0]) == (lo, hi)
    assert bounds(tape("2 * x", ("x",)).run({"x": value})[0]) == (2 * lo, 2 * hi)


def test_pi_bounds_are_exact_and_tight():
    from certify.kernel.balls import PI, may_hit

    assert fmpq(314159265358979323846264338327950288419, 10**38) < PI[0] < PI[1] < fmpq(314159265358979323846264338327950288420, 10**38)
    assert PI[1] - PI[0] < fmpq(1, 2**150)
    assert may_hit(PI[1] + fmpq(1, 2**200), fmpq(4), fmpq(1), 2) is False   # pi lies just below the range
    assert may_hit(PI[0], PI[1], fmpq(1), 2) is True
    assert may_hit(fmpq(-1), fmpq(1), fmpq(0), 2) is True      # 0 = (0 + 2 * 0) pi
