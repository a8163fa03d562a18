"""The kernel's reader: the exact tree it builds, and everything outside the language it refuses."""

from fractions import Fraction

import pytest
import sympy

from certify.expr.parser import Scope, make_function, parse_expression
from certify.kernel.calculus import derivative, nonnegative, periodic, simplify
from certify.kernel.expr import ExprError, free_vars, parse

V = {"x", "y", "t"}


def test_tree_is_exact_and_inlines_constants_and_functions():
    funcs = {"sq": ("x", parse("x^2", {"x"}, {}, {}))}
    node = parse("-a*sq(y) + 0.1", V, {"a": Fraction(3, 2)}, funcs)
    assert node == ("add", ("mul", ("neg", ("num", Fraction(3, 2))), ("pow", ("var", "y"), ("num", Fraction(2)))),
                    ("num", Fraction(1, 10)))
    assert parse("2^3^2", V, {}, {}) == ("pow", ("num", Fraction(2)), ("pow", ("num", Fraction(3)), ("num", Fraction(2))))
    assert parse("-x^2", V, {}, {}) == ("neg", ("pow", ("var", "x"), ("num", Fraction(2))))
    assert parse("atan2(y, x) ** 2", V, {}, {})[1] == ("call", "atan2", (("var", "y"), ("var", "x")))
    assert parse("1.5e-3", V, {}, {}) == ("num", Fraction(3, 2000))
    assert free_vars(parse("sin(x) + pi * DIST(t)", V, {}, {})) == {"x", "t"}


@pytest.mark.parametrize("text", [
    "x.y", "x[0]", "'a'", "\"a\"", "lambda: 1", "[x for x in y]", "__import__('os')", "x if y else t",
    "unknown(x)", "sin(x, y)", "atan2(x)", "z", "sin", "1/0", "x/(2-2)", "0^-1", "0^0", "x^101", "x^(-101)",
    "(" * 61 + "x" + ")" * 61, "", "   ", "x +", "x y", "\u0663", "x ** ** 2", "1e400", "1" * 61, "x" * 4001,
    "x; y", "x = 1", "x @ y", "x % 2", "x // 2", "abs()", "pi(1)", "x,", "(x", "x)", "#x", "x\u00a0+ 1", "1_0",
    "sq(x, y)", "sq",
])
def test_refuses_everything_outside_the_language(text):
    with pytest.raises(ExprError):
        parse(text, V, {}, {"sq": ("x", ("pow", ("var", "x"), ("num", Fraction(2))))})


def test_refuses_non_strings_and_size_blowups():
    with pytest.raises(ExprError):
        parse(3, V, {}, {})
    funcs = {"f0": ("x", parse("x * x * x * x", {"x"}, {}, {}))}
    with pytest.raises(ExprError, match="grows beyond"):
        for i in range(1, 30):  # inlining doubles the size at every level
            funcs[f"f{i}"] = ("x", parse(f"f{i - 1}(x) + f{i - 1}(x)", {"x"}, {}, funcs))


def _sympy(text, symbols):
    scope = Scope(symbols={n: sympy.Symbol(n, real=True) for n in symbols})
    return parse_expression(text, scope)


def _to_sympy(node, symbols):
    op = node[0]
    if op == "num":
        return sympy.Rational(node[1].numerator, node[1].denominator)
    if op == "pi":
        return sympy.pi
    if op == "var":
        return symbols[node[1]]
    if op == "neg":
        return -_to_sympy(node[1], symbols)
    if op == "sign":
        return sympy.sign(_to_sympy(node[1], symbols))
    if op == "bumpd":
        from certify.expr.functions import bump_derivative
        return bump_derivative(node[1], _to_sympy(node[2], symbols))
    if op == "call":
        from certify.expr.functions import DIST, bump
        fns = {"sin": sympy.sin, "cos": sympy.cos, "tan": sympy.tan, "exp": sympy.exp, "log": sympy.log,
               "sqrt": sympy.sqrt, "abs": sympy.Abs, "atan2": sympy.atan2, "DIST": DIST, "bump": bump}
        return fns[node[1]](*(_to_sympy(a, symbols) for a in node[2]))
    a, b = _to_sympy(node[1], symbols), _to_sympy(node[2], symbols)
    return {"add": a + b, "sub": a - b, "mul": a * b, "div": a / b, "pow": a ** b}[op]


EXPRESSIONS = ["x^3 - 2*x*y + 1/3", "sin(x) * cos(y)^2", "exp(-x^2) / (1 + y^2)", "log(2 + x^2) + sqrt(3 + y)",
               "DIST(x - y) - 1/4", "bump(x / 2)", "atan2(y + 3, x + 4)", "abs(x - 5) * tan(y / 3)",
               "(2 + x^2)^(3/2)", "(2 + y^2)^x", "x^-2 + y^-1"]


@pytest.mark.parametrize("text", EXPRESSIONS)
def test_reader_and_derivative_agree_with_the_sympy_pipeline(text):
    symbols = {n: sympy.Symbol(n, real=True) for n in ("x", "y")}
    node = parse(text, {"x", "y"}, {}, {})
    reference = _sympy(text, ("x", "y"))
    point = {symbols["x"]: sympy.Rational(3, 7), symbols["y"]: sympy.Rational(-2, 5)}
    mine = _to_sympy(node, symbols)
    assert abs(sympy.N((mine - reference).subs(point), 40)) < 1e-30
    for var in ("x", "y"):
        d_mine = _to_sympy(simplify(derivative(node, var)), symbols)
        d_ref = sympy.diff(reference, symbols[var])
        assert abs(sympy.N((d_mine - d_ref).subs(point), 40)) < 1e-25, (text, var)


def test_user_functions_match_the_spec_loader():
    funcs = {"xi": ("x", parse("bump(x / eps)", {"x"}, {"eps": Fraction(1, 20)}, {}))}
    node = parse("xi(DIST(t))", {"t"}, {"eps": Fraction(1, 20)}, funcs)
    t = sympy.Symbol("t", real=True)
    consts = {"eps": sympy.Rational(1, 20)}
    xi = make_function("xi", "bump(x / eps)", Scope(constants=consts))
    ref = parse_expression("xi(DIST(t))", Scope(symbols={"t": t}, constants=consts, functions={"xi": xi}))
    for value in (sympy.Rational(1, 10), sympy.Rational(1, 3)):
        assert abs(sympy.N((_to_sympy(node, {"t": t}) - ref).subs(t, value), 30)) < 1e-25


def test_periodicity_and_sign_tests():
    def p(text, var):
        return periodic(parse(text, V, {}, {}), var)

    assert p("DIST(t - x) - 1/4", "t") and p("sin(2*t) + cos(t - 1)", "t") and p("x^2", "t")
    assert not p("t", "t") and not p("sin(t / 2)", "t") and not p("DIST(t) + t", "t") and not p("sin(pi * t)", "t")
    def n(text):
        return nonnegative(parse(text, V, {}, {}))

    assert n("(x - 1)^2 + DIST(y) + abs(t)") and n("x^4 * 2")
    assert not n("x^3") and not n("(x - 1)^2 - 1") and not n("sin(x)^1")
