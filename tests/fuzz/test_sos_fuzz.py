"""`certify sos` under fuzzing: grammar-generated polynomial claims end in a verdict or a clean exit 2.

Never exit 4, never a traceback, never a hang past the guard; a refused claim writes no
certificate.  A small derandomised sample runs by default, the campaign under `-m slow`.
"""

from __future__ import annotations

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from certify.sos_cli import sos
from tests.unit.test_reliability_expr import hang_guard

_leaf = st.sampled_from(["x", "y", "1", "2", "0.5", "1e300", "1e-300", "-3", "pi", "sin(x)", "cos(y)", "DIST(x)"])


def _extend(inner):
    suffix = st.tuples(inner, st.sampled_from(["^2", "^3", "^7", "^40", "/3", "/x"])).map(lambda t: f"({t[0]}){t[1]}")
    binary = st.tuples(inner, st.sampled_from(["+", "-", "*"]), inner).map(lambda t: f"({t[0]}){t[1]}({t[2]})")
    return st.one_of(suffix, binary, inner.map(lambda a: f"-({a})"))


claims = st.tuples(st.recursive(_leaf, _extend, max_leaves=8), st.sampled_from(["nonnegative", "lower-bound"]),
                   st.sampled_from([[], ["x >= 0"], ["x^2 + y^2 <= 1"], ["x == y"]]))


def assert_sos_contract(tmp_path, claim):
    expr, command, where = claim
    out = tmp_path / "c.json"
    args = [command, expr, "--vars", "x", "y", "--out", str(out)] + [a for w in where for a in ("--where", w)]
    with hang_guard():
        res = CliRunner().invoke(sos, args, catch_exceptions=True)
    replay = f"certify sos {' '.join(repr(a) for a in args[:-2])}"
    assert res.exception is None or isinstance(res.exception, SystemExit), (res.exception, replay)
    assert res.exit_code in (0, 1, 2, 3), (res.output[-500:], replay)
    assert "Traceback" not in res.output, replay
    if res.exit_code == 2:
        assert not out.exists(), replay


@settings(max_examples=10, deadline=None, database=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(claim=claims)
def test_sos_claims_end_in_a_verdict_or_a_usage_error(claim, tmp_path_factory):
    assert_sos_contract(tmp_path_factory.mktemp("sos"), claim)


@pytest.mark.slow
@settings(max_examples=600, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(claim=claims)
def test_campaign_sos_claims(claim, tmp_path_factory):
    assert_sos_contract(tmp_path_factory.mktemp("sos"), claim)
