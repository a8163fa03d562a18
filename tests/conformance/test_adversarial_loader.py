"""Hostile spec texts: nothing is executed, everything is refused (or read) quickly, and both readers agree.

The spec loader (certify.spec + certify.expr.parser, sympy) and the kernel's reader
(certify.kernel.spec / expr) read the same text; a text one accepts and the other reads
differently would make the engines and the kernel talk about different functions.
"""

from __future__ import annotations

import json
import sys
from fractions import Fraction
from pathlib import Path

import pytest
import sympy

from certify.expr.parser import Scope, parse_expression
from certify.kernel.balls import Tape, bounds, to_fmpq
from certify.kernel.expr import ExprError as KernelExprError
from certify.kernel.expr import parse as kernel_parse
from certify.kernel.spec import SpecError as KernelSpecError
from certify.kernel.spec import read_spec
from certify.spec.errors import SpecError
from certify.system import load_system
from tests.generated_specs import DRIVE, plane_spec

sys.path.insert(0, str(Path(__file__).resolve().parent / "adversarial"))
import craft  # noqa: E402

TEMPLATE = plane_spec("hostile", """obstacles = [{obstacle}]
bounds = [[-1.0, 1.0], [-1.0, 1.0]]
""", "0.5, 0.0", delta="{delta}", head="[constants]\n{constants}\n\n[functions]\n{functions}\n\n",
                      navigation="gamma = {gamma}\n", tail=DRIVE)


def _spec(gamma='"x^2 + y^2"', obstacle='"1 - x^2 - y^2"', delta='"u0"', functions="", constants="") -> str:
    return TEMPLATE.format(gamma=gamma, obstacle=obstacle, delta=delta, functions=functions, constants=constants)


MARKER = "certify_adversarial_marker"

INJECTIONS = [
    f"__import__('os').system('touch {MARKER}')",
    f"eval(\"open('{MARKER}', 'w')\")",
    "exec('import os')",
    "x.__class__",
    "x.__class__.__mro__",
    "lambda: 1",
    "[x for x in (1,)]",
    "x if x else 1",
    "x; import os",
    "`id`",
    "$(id)",
    "x @ y",
    "x % 2",
    "x // 2",
    "x == 1",
    "'x'",
    "Symbol('x')",
    "sympify('x')",
    "S.Pi",
    "E + x",
    "I * x",
    "oo",
    "nan",
    "zoo",
    "x[0]",
    "{x}",
    "x.subs(x, 1)",
    "getattr(x, 'is_real')",
    "Integer(1)",
    "Heaviside(x)",
    "DiracDelta(x)",
    "sign(x)",
    "atan(x)",
    "floor(x)",
    "x\\n+1",
    "\u2212x",
]


@pytest.mark.parametrize("text", INJECTIONS)
def test_no_expression_outside_the_language_is_accepted_or_executed(text, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "hostile.toml"
    path.write_text(_spec(gamma=json.dumps(text)))
    with pytest.raises(SpecError):
        load_system(path)
    with pytest.raises(KernelSpecError):
        read_spec(path.read_bytes())
    assert not (tmp_path / MARKER).exists()


@pytest.mark.parametrize("where", ["constants", "functions"])
@pytest.mark.parametrize("name", ["sin", "pi", "x", "v", "s", "exp", "1a", "a-b", "a b", ""])
def test_names_that_shadow_or_are_not_names_are_refused(where, name, tmp_path):
    body = f'"{name}" = 2' if where == "constants" else f'"{name}" = "x + 1"'
    path = tmp_path / "hostile.toml"
    path.write_text(_spec(constants=body if where == "constants" else "",
                          functions=body if where == "functions" else ""))
    with pytest.raises(SpecError):
        load_system(path)


@pytest.mark.parametrize("name", ["__import__", "__class__", "eval", "exec", "os"])
def test_python_looking_names_are_plain_names(name, tmp_path):
    # accepted as names, and they mean only what the spec says: a number and a polynomial
    path = tmp_path / "hostile.toml"
    path.write_text(_spec(gamma=json.dumps(f"{name}C * x^2 + {name}F(y)"), constants=f"{name}C = 3",
                          functions=f'{name}F = "x^2"'))
    system = load_system(path)
    x, y = system.body_syms
    assert sympy.expand(system.gamma - (3 * x**2 + y**2)) == 0
    kernel = read_spec(path.read_bytes())
    value = Tape([kernel.gamma], ("x", "y")).run({"x": to_fmpq(2), "y": to_fmpq(5)})[0]
    assert value == 37


HEAVY = [
    '"9^9^9^9"', '"x^100^100"', '"(x^100)^100"', '"' + "(" * 5000 + "x" + ")" * 5000 + '"',
    '"' + "-" * 3000 + 'x"', '"' + "exp(" * 200 + "x" + ")" * 200 + '"', '"1e300000"', '"1e-300000"',
    '"' + "9" * 3990 + '"', '"' + "x*" * 1999 + 'x"', '"' + "+".join(["x"] * 1999) + '"',
    '"123456789012345678901234567890123456789012345678901234567890123^99"',
    '"(123456789/987654321)^100 * (987654321/123456789)^100"', '"' + "x^" * 1000 + '2"',
]
FUNCTION_BOMB = "\n".join(['f0 = "x*x*x*x"'] + [f'f{i} = "f{i - 1}(f{i - 1}(x))"' for i in range(1, 12)])


def test_heavy_expressions_are_refused_or_read_with_bounded_work(tmp_path):
    # all of them in one fresh interpreter, the work counted in function calls (not seconds);
    # a hang shows as the hang guard, not as a slow suite
    specs = [_spec(gamma=text) for text in HEAVY] + [_spec(gamma='"f11(x) + y^2"', functions=FUNCTION_BOMB)]
    for i, text in enumerate(specs):
        (tmp_path / f"h{i}.toml").write_text(text)
    script = f"""
from pathlib import Path
from certify.system import load_system
from certify.spec.errors import SpecError
from certify.kernel.spec import read_spec, SpecError as KernelSpecError
import sys
sys.path.insert(0, "tests/conformance/adversarial")
import craft
most = 0
for i in range({len(specs)}):
    p = Path({str(tmp_path)!r}) / f"h{{i}}.toml"
    for read in (load_system, lambda q: read_spec(q.read_bytes())):
        def attempt():
            try:
                read(p)
            except (SpecError, KernelSpecError):
                pass
        most = max(most, craft.counted(attempt, python_only=True)[1])
print("done", most)
"""
    finished, code, out = craft.run_isolated(script, timeout=600.0)
    assert finished and code == 0 and out.split()[-2:-1] == ["done"], out[-2000:]
    assert int(out.split()[-1]) < 10_000_000, out  # the most calls any one of them took


# -- the two readers agree ---------------------------------------------------------------------

AGREE = ["-x^2", "2^3^2", "-2^-2", "x/2/3", "x - -x", "+x", "--x", "x**2**-1", "x^-1^2", "1e3*x", ".5*x", "5.*x",
         "2*x^3/3", "x^(1/2)", "x^(-3/2)", "(x + y)^2 - x^2", "DIST(x - y)", "bump(x)", "bump(-x)", "bump(x/2)",
         "atan2(y, x)", "atan2(-y, -x)", "abs(x - y)", "sqrt(x^2 + y^2)", "exp(-x) * log(y + 2)", "tan(x / 2)",
         "sin(x)^2 + cos(x)^2", "x^0", "pi * x", "1e-3", "0.1 + 0.2 - 0.3", "2 ** -1 ** 2"]
POINTS = [(Fraction(1, 3), Fraction(1, 2)), (Fraction(7, 10), Fraction(-1, 5)), (Fraction(1, 9), Fraction(3, 4))]


@pytest.mark.parametrize("text", AGREE)
def test_both_readers_give_the_same_function(text):
    x, y = sympy.symbols("x y", real=True)
    expr = parse_expression(text, Scope(symbols={"x": x, "y": y}))
    tape = Tape([kernel_parse(text, {"x", "y"}, {}, {})], ("x", "y"))
    for px, py in POINTS:
        lo, hi = bounds(tape.run({"x": to_fmpq(px), "y": to_fmpq(py)})[0])
        want = sympy.N(expr.subs({x: sympy.Rational(px), y: sympy.Rational(py)}), 60)
        slack = sympy.Rational(1, 10 ** 40) * (1 + abs(want))
        assert sympy.Rational(str(lo)) - slack <= want <= sympy.Rational(str(hi)) + slack, (text, px, py, want)


@pytest.mark.parametrize("text", ["x + \u0661", "x\u00a0+ 1", "x +\u20031"])
def test_both_readers_refuse_the_same_texts(text):
    x = sympy.Symbol("x", real=True)
    try:
        parse_expression(text, Scope(symbols={"x": x}))
        loader = True
    except Exception:
        loader = False
    try:
        kernel_parse(text, {"x"}, {}, {})
        kernel = True
    except KernelExprError:
        kernel = False
    assert loader == kernel


def test_numbers_in_toml_are_read_exactly_by_the_kernel():
    # the kernel reads 0.1 as 1/10 (not the nearest double): a certificate is about the spec's text
    spec = read_spec(_spec(obstacle='"1 - x^2 - y^2"').replace("destination = [0.5, 0.0]",
                                                                   "destination = [0.1, 0.3]").encode())
    assert spec.destination == (Fraction(1, 10), Fraction(3, 10))
