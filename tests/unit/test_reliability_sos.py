"""Issue 16, `certify sos`: size caps before the SDP is built, --out to a device, unbounded claims refuted fast.

Work is bounded by counting (objective evaluations, calls into the SDP builder), never by time.
"""

from __future__ import annotations

import json
import stat
from pathlib import Path

import pytest
import sympy
from click.testing import CliRunner

from certify.engines.sos import claims, program, search
from certify.engines.sos.polys import ClaimError, read_claim
from certify.kernel import poly as P
from certify.sos_cli import sos


def invoke(*args):
    res = CliRunner().invoke(sos, list(args), catch_exceptions=True)
    if isinstance(res.exception, SystemExit):  # sys.exit(code): the exit code says it all
        res.exception = None
    return res


def test_out_to_dev_null_proves_and_leaves_the_device(tmp_path):
    if not Path("/dev/null").exists():
        pytest.skip("no /dev/null")
    res = invoke("nonnegative", "x^2 + 1", "--vars", "x", "--out", "/dev/null", "--json")
    assert res.exit_code == 0 and res.exception is None, res.output
    assert json.loads(res.output)["verdict"] == "PROVED"
    assert stat.S_ISCHR(Path("/dev/null").stat().st_mode)


def test_out_to_a_folder_is_a_usage_error(tmp_path):
    res = invoke("nonnegative", "x^2 + 1", "--vars", "x", "--out", str(tmp_path))
    assert res.exit_code == 2 and "is a folder" in res.output


def test_the_written_certificate_is_atomic_and_checks(tmp_path):
    out = tmp_path / "a" / "c.json"
    res = invoke("nonnegative", "x^2 - 2*x + 1", "--vars", "x", "--out", str(out))
    assert res.exit_code == 0, res.output
    from certify.kernel.sos import check

    assert check(json.loads(out.read_text()), None)[0]
    assert [p.name for p in out.parent.iterdir()] == ["c.json"]


@pytest.mark.parametrize("command, expr, variables, extra", [
    ("lower-bound", "(x+y+1)^60", ["x", "y", "z"], []),      # 1891 coefficient equations > MAX_EQUATIONS
    ("nonnegative", "cos(x)^20*sin(y)^20", ["x", "y"], []),  # 4 lifted coordinates at degree 40
    ("nonnegative", "x^2*y^2*z^2*w^2 + 1", ["x", "y", "z", "w"], ["--degree", "40"]),
    ("nonnegative", "y^40", ["x", "y"], ["--where", "x >= 0"]),  # blocks of 229 and 209: 5.7 GB of cone scaling
])
def test_programs_beyond_the_caps_are_refused_before_the_sdp_is_built(tmp_path, monkeypatch, command, expr, variables,
                                                                     extra):
    def never(*_args, **_kw):
        raise AssertionError("the SDP was built")

    monkeypatch.setattr(claims, "build_and_solve", never)
    out = tmp_path / "c.json"
    res = invoke(command, expr, "--vars", *variables, *extra, "--out", str(out))
    assert res.exit_code == 2 and res.exception is None, res.output
    assert "refused before building the SDP" in res.output and not out.exists()


def test_size_check_counts_monomials_only():
    small = read_claim("x^2 + y^2 + z^2 + 1", ["x", "y", "z"])
    program.check_size(3, (small.p,))
    with pytest.raises(program.TooLarge, match="coefficient equations"):
        program.check_size(3, (small.p,), degree=40)  # C(43, 3) = 12341 equations
    lifted = read_claim("t^2 + cos(t)", ["t"])  # coordinates t, cos(t), sin(t) on the circle
    program.check_size(3, (lifted.p,), equalities=lifted.equalities, degree=10)
    with pytest.raises(program.TooLarge):
        program.check_size(3, (lifted.p,), equalities=lifted.equalities, degree=40)


def test_an_expansion_beyond_the_cap_is_refused_before_sympy_expands(monkeypatch):
    def never(*_args, **_kw):
        raise AssertionError("sympy.expand ran")

    monkeypatch.setattr(sympy, "expand", never)
    with pytest.raises(ClaimError, match="expansion could have"):
        read_claim("(x+y+z+w+1)^100", ["x", "y", "z", "w"])


@pytest.mark.parametrize("expr", ["t", "t + 100", "-t^3 + 5"])
def test_a_polynomial_unbounded_below_is_refuted_with_few_evaluations(monkeypatch, expr):
    claim = read_claim(expr, ["t"])
    calls = {"n": 0}
    real = search._Compiled.__call__

    def counted(self, y):
        calls["n"] += 1
        return real(self, y)

    monkeypatch.setattr(search._Compiled, "__call__", counted)
    point = search.find_witness(claim)
    assert point is not None and P.evaluate(claim.p, [point["t"]]) < 0
    assert abs(point["t"]) < 10**6  # a modest witness, not t = -3.4e152
    assert calls["n"] <= 20 * search.STARTS  # each start stops at its first negative value (was 168,913 on t)


def test_a_coefficient_beyond_the_float_range_is_a_usage_error(tmp_path):
    out = tmp_path / "c.json"
    res = invoke("nonnegative", "1e300*1e300 + x^2", "--vars", "x", "--where", "x >= 0", "--out", str(out))
    assert res.exit_code == 2 and res.exception is None and "beyond about 1e301" in res.output
    assert not out.exists()


def test_an_exact_projection_beyond_the_equation_cap_is_refused(monkeypatch):
    # found by the campaign (seed 7151216): 3060 coefficient equations, solved densely over Q, ran for minutes
    claim = read_claim("((-(cos(y)))^7)^2", ["x", "y"], ("x == y",))
    with pytest.raises(program.TooLarge, match="coefficient equations"):
        claims.certify_lower_bound(claim)


def test_a_block_at_the_side_cap_is_accepted_and_one_beyond_refused():
    side = program.MAX_GRAM_SIDE
    half = next(h for h in range(1, 100) if (h + 1) * (h + 2) // 2 > side) - 1  # the largest full 2-variable basis
    fits = read_claim(f"x^{2 * half} + y^{2 * half} + 1", ["x", "y"])
    program.build_constraint(fits.coords, (fits.p,))
    beyond = read_claim(f"x^{2 * half + 2} + y^{2 * half + 2} + 1", ["x", "y"])
    with pytest.raises(program.TooLarge, match="Gram blocks of sides"):
        program.build_constraint(beyond.coords, (beyond.p,))
