"""Issue 16, expressions: constants that used to crash or hang the loader are clean spec errors.

Every reproducer of the issue is loaded in-process through the real loader (a paper spec
with one expression changed) and must give one SpecError naming the file, the key and
the value.  Hangs are bounded by counting work (arb operations, sympy evalf calls), never
by timing; the SIGALRM guard only turns a regression into a failure instead of a stuck run.
"""

from __future__ import annotations

import re
import signal
from contextlib import contextmanager

import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from certify.expr import constants
from certify.expr.parser import MAX_FUNCTION_NESTING, ExprError, Scope, make_function, parse_expression
from certify.spec import SpecError
from certify.system import load_system
from tests.conftest import PAPER

GUARD_SECONDS = 120
S, U0 = sympy.Symbol("s", real=True), sympy.Symbol("u0", real=True)
SCOPE = Scope(symbols={"s": S, "u0": U0})


@contextmanager
def hang_guard(seconds: int = GUARD_SECONDS):
    """Turn a hang into a failure after a generous delay (a guard, not an assertion)."""
    def expired(*_):
        raise AssertionError(f"still running after {seconds} s: a hang")

    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def mutate(tmp_path, spec: str, old: str, new: str):
    text = PAPER[spec].read_text()
    assert old in text
    path = tmp_path / f"{spec}.toml"
    path.write_text(text.replace(old, new, 1))
    return path


TOWER = "^".join(["0.05"] * 20)
DELTA_CASES = [
    ("c = [\"cos(s)\", \"sin(s)\"]", "c = [\"cos(cos(exp(1e300)))\", \"sin(s)\"]", "[dynamics] c[0]", "too large"),
    ("c = [\"cos(s)\", \"sin(s)\"]", "c = [\"DIST(exp(1e300))\", \"sin(s)\"]", "[dynamics] c[0]", "too large"),
    ('delta = "u0"', f'delta = "{TOWER}"', "[dynamics] delta", "nests more than"),
    ('delta = "u0"', 'delta = "u0 + 0*(((sqrt(cos(atan2(1e300, -1e100))))^(-1))^(-100))"', "[dynamics] delta",
     "square root"),
    ('delta = "u0"', 'delta = "u0 + 0*(bump(tan(abs(exp(pi^100)))))"', "[dynamics] delta", "too large"),
    ('delta = "u0"', 'delta = "u0 + log(0)"', "[dynamics] delta", "not finite"),
    ('delta = "u0"', 'delta = "u0 + 1e99999999999999999999"', "[dynamics] delta", "out of range"),
    ('delta = "u0"', 'delta = "u0 * 0^(cos(pi/2))"', "[dynamics] delta", "non-positive power"),
]


@pytest.mark.parametrize("old, new, key, fragment", DELTA_CASES)
def test_issue_reproducers_are_spec_errors(tmp_path, old, new, key, fragment):
    path = mutate(tmp_path, "unicycle", old, new)
    with hang_guard(), pytest.raises(SpecError) as info:
        load_system(path)
    message = str(info.value)
    assert message.startswith(str(path)) and key in message and fragment in message
    assert re.findall(r'"([^"]+)"', new)[0][:20] in message  # the value is shown


def test_the_typeerror_reproducer_folds_to_the_input(tmp_path):
    # (1e-300)^bump(atan2(...)): bump's argument is decidedly >= 1, so the term is 0 * 1
    path = mutate(tmp_path, "unicycle", 'delta = "u0"', 'delta = "u0 + 0*((1e-300)^(bump(atan2(tan(3)^(-100), 1e-30))))"')
    with hang_guard():
        assert load_system(path).delta == U0


def test_complex_obstacle_at_the_destination_is_a_spec_error(tmp_path):
    path = mutate(tmp_path, "beads", 'obstacles = ["DIST(t1 - t2) - rho^2"]', 'obstacles = ["(log(t1 + 1/2))^(1/3)"]')
    with pytest.raises(SpecError) as info:
        load_system(path)
    assert "[task] destination" in str(info.value) and "obstacle entry obstacles[0] is not a real number" in str(info.value)


def test_destination_on_an_obstacle_names_the_value(tmp_path):
    path = mutate(tmp_path, "beads", 'obstacles = ["DIST(t1 - t2) - rho^2"]', 'obstacles = ["t1 - 1"]')
    with pytest.raises(SpecError) as info:
        load_system(path)
    assert "obstacle entry obstacles[0] is -1 there" in str(info.value)


@pytest.mark.parametrize("height, accepted", [(constants.MAX_CONSTANT_DEPTH, True),
                                              (constants.MAX_CONSTANT_DEPTH + 1, False)])
def test_tower_height_is_capped_at_the_documented_depth(height, accepted):
    text = "^".join(["0.05"] * (height + 1))  # height + 1 numbers make `height` non-integer powers
    with hang_guard():
        if accepted:
            value = parse_expression(text, SCOPE)
            assert value.is_number and not value.is_Rational
        else:
            with pytest.raises(ExprError, match="nests more than"):
                parse_expression(text, SCOPE)


def test_user_functions_check_the_constants_they_build():
    # the body is fine for a symbol; called on a large constant it builds exp(exp(...))
    fn = make_function("f", "cos(exp(exp(x)))", SCOPE)
    scope = Scope(symbols=SCOPE.symbols, functions={"f": fn})
    assert parse_expression("f(s)", scope).has(S)
    with pytest.raises(ExprError, match=r"in f\(\.\.\.\).*too large"):
        parse_expression("f(10)", scope)


def test_function_chains_are_capped():
    functions = {}
    for i in range(MAX_FUNCTION_NESTING + 1):  # f_i inlines i + 1 bodies
        body = "x + 1" if i == 0 else f"f{i - 1}(x)"
        functions[f"f{i}"] = make_function(f"f{i}", body, Scope(functions=dict(functions)))
    scope = Scope(symbols=SCOPE.symbols, functions=functions)
    assert parse_expression(f"f{MAX_FUNCTION_NESTING - 1}(s)", scope) == S + 1
    with pytest.raises(ExprError, match="levels deep"):
        parse_expression(f"f{MAX_FUNCTION_NESTING}(s)", scope)


def test_sympy_cot_from_a_shifted_tan_lowers():
    import numpy as np

    from certify.expr.numeric import Compiled
    from certify.expr.program import Program

    e = parse_expression("tan(s + pi/2)", SCOPE)
    got = Compiled(Program.from_sympy([e], [S]))(np.array([0.3]))[0, 0]
    assert got == pytest.approx(np.tan(0.3 + np.pi / 2), rel=1e-12)


# grammar-generated constant expressions: bounded work, and never anything but a value or an ExprError
_leaf = st.sampled_from(["0", "1", "2", "0.05", "3", "1e300", "1e-300", "pi", "1e-30", "100"])
_un = st.sampled_from(["sin", "cos", "tan", "exp", "log", "sqrt", "abs", "bump", "DIST", "-"])


def _grammar():
    def extend(inner):
        return st.one_of(
            st.tuples(_un, inner).map(lambda t: f"-({t[1]})" if t[0] == "-" else f"{t[0]}({t[1]})"),
            st.tuples(inner, st.sampled_from(["+", "-", "*", "/", "^"]), inner).map(lambda t: f"({t[0]}){t[1]}({t[2]})"),
            st.tuples(inner, inner).map(lambda t: f"atan2({t[0]}, {t[1]})"),
        )
    return st.recursive(_leaf, extend, max_leaves=12)


class _Counter:
    def __init__(self):
        self.arb = 0
        self.evalf = 0


@settings(max_examples=60, deadline=None, database=None)
@given(text=_grammar())
def test_constant_grammar_is_a_value_or_an_error_with_bounded_work(text):
    counter = _Counter()
    real_apply = constants.apply
    real_evalf = sympy.core.evalf.evalf

    def counted_apply(*a, **k):
        counter.arb += 1
        return real_apply(*a, **k)

    def counted_evalf(*a, **k):
        counter.evalf += 1
        return real_evalf(*a, **k)

    constants.apply, sympy.core.evalf.evalf = counted_apply, counted_evalf
    try:
        with hang_guard():
            try:
                value = parse_expression(f"u0 + 0*({text})", SCOPE)
            except ExprError as exc:
                assert exc.message and "Traceback" not in exc.message
            else:
                assert value.free_symbols <= {U0}
    finally:
        constants.apply, sympy.core.evalf.evalf = real_apply, real_evalf
    operations = len(re.findall(r"[-+*/^(]", text)) + 1
    assert counter.arb <= 4 * operations + 8
    assert counter.evalf <= 20_000  # sympy's own folding, bounded by the depth cap
