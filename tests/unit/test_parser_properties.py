"""Property tests of the expression language: parse -> Program -> float run agrees with numpy.

Random whitelisted expressions are generated as text together with their value computed
directly with numpy and a bound K on their exposure to rounding (|error| is a small
multiple of eps * K); domains are guarded so every value is finite.  Random constructs
outside the language are refused with ExprError, and an audit hook checks that nothing
is compiled or executed while the parser reads them.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from certify.expr.numeric import run
from certify.expr.parser import ExprError, Scope, make_function, parse_expression
from certify.expr.program import Program

X, Y = sympy.symbols("x y", real=True)
POINTS = {"x": np.array([-1.9, -0.73, -0.1, 0.31, 0.8, 1.45, 2.0]),
          "y": np.array([0.6, -1.2, 1.7, -0.05, 0.9, -2.0, 0.25])}
F = make_function("f", "x^2 + sin(x)", Scope())
SCOPE = Scope(symbols={"x": X, "y": Y}, functions={"f": F})

# --- audit: nothing may be compiled or executed while parsing -----------------------------------
_WATCH = {"compile", "exec", "os.system", "subprocess.Popen", "os.exec", "os.posix_spawn", "os.spawn"}
_seen: list[str] = []
_active = [False]


def _from_a_module_file(event, args) -> bool:
    """Imports of installed modules execute their own files; user text has no file."""
    if event == "exec" and hasattr(args[0], "co_filename"):
        return Path(args[0].co_filename).is_file()
    if event == "compile" and len(args) > 1 and isinstance(args[1], (str, bytes)):
        return Path(os.fsdecode(args[1])).is_file()
    return False


def _audit(event, args):
    if _active[0] and event in _WATCH and not _from_a_module_file(event, args):
        _seen.append(event)


sys.addaudithook(_audit)  # cannot be removed; it is inert unless _active is set


def _parse_watched(text: str):
    _seen.clear()
    _active[0] = True
    try:
        return parse_expression(text, SCOPE)
    finally:
        _active[0] = False


# --- generation ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Gen:
    text: str
    value: np.ndarray  # direct numpy value at POINTS
    exposure: np.ndarray  # K: the absolute scale rounding errors are relative to


def _num(text: str) -> Gen:
    v = float(text)
    return Gen(text, np.full(7, v), np.full(7, abs(v)))


NUMBERS = st.sampled_from(["0", "1", "2", "3", "7", "0.5", "0.25", "1.5e-1", "2.75", "10", "1e-2", ".5", "3."])
LEAVES = st.one_of(NUMBERS.map(_num),
                   st.sampled_from(["x", "y"]).map(lambda n: Gen(n, POINTS[n], np.abs(POINTS[n]))))


def _unary(g: Gen, kind: str) -> Gen:
    a, k, t = g.value, g.exposure, g.text
    if kind == "neg":
        return Gen(f"-({t})", -a, k)
    if kind == "pos":
        return Gen(f"+({t})", a, k)
    if kind == "sin":
        return Gen(f"sin({t})", np.sin(a), k + 1)
    if kind == "cos":
        return Gen(f"cos({t})", np.cos(a), k + 1)
    if kind == "exp":  # guarded: the argument is squashed into [-1/2, 1/2]
        s = a / (1 + a * a)
        return Gen(f"exp(({t}) / (1 + ({t})^2))", np.exp(s), np.exp(s) * (3 * k + 1))
    if kind == "log":  # guarded: log(1 + a^2) >= 0
        return Gen(f"log(1 + ({t})^2)", np.log1p(a * a), 2 * np.abs(a) * k / (1 + a * a) + 1 + np.log1p(a * a))
    if kind == "sqrt":
        r = np.sqrt(1 + a * a)
        return Gen(f"sqrt(1 + ({t})**2)", r, np.abs(a) * k / r + r)
    if kind == "abs":
        return Gen(f"abs({t})", np.abs(a), k)
    if kind == "dist":
        return Gen(f"DIST({t})", (1 - np.cos(a)) / 2, k / 2 + 1)
    if kind == "bump":  # the argument a / (1 + a^2) stays in [-1/2, 1/2], where bump is smooth
        s = a / (1 + a * a)
        return Gen(f"bump(({t}) / (1 + ({t})^2))", np.exp(1 - 1 / (1 - s)), 3 * k + 1)
    if kind == "user":
        return Gen(f"f({t})", a * a + np.sin(a), (2 * np.abs(a) + 1) * k + a * a + 1)
    raise AssertionError(kind)


def _binary(a: Gen, b: Gen, kind: str) -> Gen:
    va, vb, ka, kb = a.value, b.value, a.exposure, b.exposure
    if kind == "add":
        return Gen(f"({a.text}) + ({b.text})", va + vb, ka + kb)
    if kind == "sub":
        return Gen(f"({a.text}) - ({b.text})", va - vb, ka + kb)
    if kind == "mul":
        return Gen(f"({a.text}) * ({b.text})", va * vb, ka * np.abs(vb) + kb * np.abs(va) + ka * kb)
    if kind == "div":  # guarded denominator 1 + b^2 >= 1
        d = 1 + vb * vb
        kd = 2 * np.abs(vb) * kb + d
        return Gen(f"({a.text}) / (1 + ({b.text})^2)", va / d, ka / d + np.abs(va) * kd / d ** 2)
    if kind == "atan2":
        # guarded: the second argument lies in [1.8, 4.2], away from the branch cut, and is not
        # provably positive to sympy (which would rewrite atan2 as atan, see test_parser.py)
        x = 3 + np.sin(vb) + POINTS["x"] / 10
        return Gen(f"atan2({a.text}, 3 + sin({b.text}) + x/10)", np.arctan2(va, x), (ka + kb + 1) / 1.8 + 1)
    raise AssertionError(kind)


def _power(a: Gen, n: int, spelling: str) -> Gen:
    va, ka = a.value, a.exposure
    return Gen(f"({a.text}){spelling}{n}", va ** n, n * np.abs(va) ** max(n - 1, 0) * ka + np.abs(va) ** n)


UNARY = ["neg", "pos", "sin", "cos", "exp", "log", "sqrt", "abs", "dist", "bump", "user"]
BINARY = ["add", "sub", "mul", "div", "atan2"]


def _extend(children):
    return st.one_of(
        st.builds(_unary, children, st.sampled_from(UNARY)),
        st.builds(_binary, children, children, st.sampled_from(BINARY)),
        st.builds(_power, children, st.integers(1, 4), st.sampled_from(["^", "**"])),
    )


EXPRESSIONS = st.recursive(LEAVES, _extend, max_leaves=12)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(EXPRESSIONS)
def test_whitelisted_expressions_evaluate_like_numpy(g):
    assume(np.all(np.isfinite(g.value)) and np.all(np.abs(g.value) < 1e12) and np.all(g.exposure < 1e12))
    expr = _parse_watched(g.text)
    assert _seen == []
    assert expr.free_symbols <= {X, Y}
    program = Program.from_sympy([expr], (X, Y))
    got = run(program, [POINTS["x"], POINTS["y"]])[0]
    tol = 1e-9 * (np.abs(g.value) + g.exposure) + 1e-300
    assert np.all(np.abs(got - g.value) <= tol), (g.text, got, g.value)


# --- refusals -----------------------------------------------------------------------------------
BAD_TEMPLATES = [
    "({t}).real", "({t}).__class__", "x.__globals__", "({t})[0]", "[{t}]", "lambda: {t}", "lambda x: {t}",
    "'{t}'", '"{t}"', "{t} < 1", "{t} == 1", "{t} != y", "{t} >= x", "{t} & 1", "{t} | y", "~({t})",
    "({t}) >> 1", "({t}) << 2", "({t}) // 2", "({t}) % 2", "sin(x={t})", "atan2({t}, x=1)", "__import__('os')",
    "__class__", "__builtins__", "__import__", "{t}; {t}", "(a := {t})", "[{t} for x in y]", "({t} for x in y)",
    "{t} if x else y", "{t} @ x", "{t}, {t}", "{{{t}}}", "open('{t}')", "eval('{t}')", "exec('{t}')",
    "globals()", "getattr(x, 'y')", "sin", "f", "f({t}, {t})", "sin({t}, {t})", "atan2({t})", "({t}",
    "{t})", "{t} +", "* {t}", "{t} ! 2", "{t} ? 1", "${t}", "{t} \\ 2", "u0 + {t}", "z", "Sin({t})",
]


@settings(max_examples=200, deadline=None)
@given(EXPRESSIONS, st.sampled_from(BAD_TEMPLATES))
def test_constructs_outside_the_language_are_refused(g, template):
    text = template.format(t=g.text)
    with pytest.raises(ExprError) as info:
        _parse_watched(text)
    assert _seen == []
    assert info.value.message


def test_the_audit_hook_would_see_an_execution():
    """The watch works: compiling code while the flag is set is recorded."""
    _seen.clear()
    _active[0] = True
    try:
        compile("1 + 1", "<probe>", "eval")
    finally:
        _active[0] = False
    assert _seen == ["compile"]


def test_a_shell_command_in_an_expression_creates_no_file(tmp_path):
    target = tmp_path / "created"
    for text in (f"__import__('os').system('touch {target}')", f"os.system('touch {target}')",
                 f"exec(\"open('{target}', 'w')\")"):
        with pytest.raises(ExprError):
            _parse_watched(text)
        assert _seen == []
    assert not target.exists()


@given(st.integers(-10**6, 10**6), st.integers(1, 10**6), st.from_regex(r"\A[0-9]{1,12}\.[0-9]{0,12}\Z"),
       st.integers(-40, 40))
def test_decimal_and_rational_text_is_kept_exact(p, q, decimal, exponent):
    assert parse_expression(f"{p} / {q}", Scope()) == sympy.Rational(p, q)
    # fractions.Fraction reads decimal text exactly: an independent oracle
    for text in (decimal, f"{decimal}e{exponent}", f"{decimal}E{exponent:+d}"):
        expected = Fraction(text)
        assert parse_expression(text, Scope()) == sympy.Rational(expected.numerator, expected.denominator)


@given(st.floats(-3, 3, allow_nan=False), st.floats(-3, 3, allow_nan=False))
def test_power_and_unary_minus_precedence(a, b):
    """-x^2 = -(x^2); ^ and ** are right-associative; * binds tighter than +."""
    scope = Scope(symbols={"x": X, "y": Y})
    pts = [np.array([a]), np.array([b])]

    def value(text):
        return run(Program.from_sympy([parse_expression(text, scope)], (X, Y)), pts)[0][0]

    assert math.isclose(value("-x^2"), -(a * a), rel_tol=1e-12, abs_tol=1e-300)
    assert math.isclose(value("2^3^2 + 0*x"), 512.0)
    assert math.isclose(value("2**3**2 + 0*x"), 512.0)
    assert math.isclose(value("x + y * 3"), a + b * 3, rel_tol=1e-12, abs_tol=1e-12)
    assert math.isclose(value("x - y - 1"), a - b - 1, rel_tol=1e-12, abs_tol=1e-12)
    assert math.isclose(value("x / 2 / 4"), a / 8, rel_tol=1e-12, abs_tol=1e-300)
