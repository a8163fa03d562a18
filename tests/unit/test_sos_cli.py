"""`certify sos`: verdicts, exit codes, JSON, usage errors."""

import json

import pytest
from click.testing import CliRunner

from certify.kernel.sos import check
from certify.sos_cli import sos


def run(args, tmp_path):
    return CliRunner().invoke(sos, args + ["--out", str(tmp_path / "cert.json")], catch_exceptions=False)


def test_proved_writes_a_certificate_the_kernel_accepts(tmp_path):
    res = run(["nonnegative", "2*x^4 + 2*x^3*y - x^2*y^2 + 5*y^4", "--vars", "x", "y", "--json"], tmp_path)
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["verdict"] == "PROVED"
    cert = json.loads((tmp_path / "cert.json").read_text())
    assert check(cert, None)[0]


def test_refuted_with_a_point(tmp_path):
    res = run(["nonnegative", "x^2 - 1", "--vars", "x", "--json"], tmp_path)
    assert res.exit_code == 1
    out = json.loads(res.output)
    assert out["verdict"] == "REFUTED"
    x = float(out["witness"]["point"]["x"].split("/")[0]) / float((out["witness"]["point"]["x"] + "/1").split("/")[1])
    assert x * x - 1 < 0


def test_unknown_for_motzkin(tmp_path):
    res = run(["nonnegative", "x^4*y^2 + x^2*y^4 - 3*x^2*y^2 + 1", "--vars", "x,y"], tmp_path)
    assert res.exit_code == 3 and res.output.startswith("UNKNOWN")


def test_lower_bound_json(tmp_path):
    res = run(["lower-bound", "x^2 - 2*x + 3", "--vars", "x", "--json"], tmp_path)
    assert res.exit_code == 0
    out = json.loads(res.output)
    assert out["verdict"] == "PROVED" and out["certificate"].endswith("cert.json")
    num, _, den = out["lower_bound"].partition("/")
    assert int(num) / int(den or 1) <= 2


def test_constraints(tmp_path):
    res = run(["nonnegative", "x*y + 1", "--vars", "x", "y", "--where", "x^2 + y^2 <= 2"], tmp_path)
    assert res.exit_code == 0, res.output


def test_usage_errors_exit_2_without_traceback(tmp_path):
    for args in (["nonnegative", "x^2 + open('f')", "--vars", "x"],
                 ["nonnegative", "exp(x)", "--vars", "x"],
                 ["nonnegative", "x", "--vars", "x", "--where", "x > 0"],
                 ["nonnegative", "x", "--vars", "x", "--degree", "-2"],
                 ["nonnegative", "x^2"]):
        res = CliRunner().invoke(sos, args)
        assert res.exit_code == 2, (args, res.output)
        assert "Traceback" not in res.output


@pytest.mark.parametrize("command,engine", [("nonnegative", "prove_nonnegative"), ("lower-bound", "certify_lower_bound")])
def test_an_engine_answering_another_claim_is_not_believed(tmp_path, monkeypatch, command, engine):
    """The engine is untrusted: one that certifies x^2 when asked about x^2 - 1 (a valid certificate of another
    claim) gets UNKNOWN, exit 3, and no certificate is written; the verdict, the claim and the lower bound printed
    are those of the checked certificate."""
    from certify.cli import main
    from certify.engines.sos import claims
    from certify.sos_cli import _claim

    honest = getattr(claims, engine)
    monkeypatch.setattr(claims, engine, lambda claim, degree=None: honest(_claim("x^2", ("x",), (), ()), degree))
    out = tmp_path / "c.json"
    with pytest.raises(SystemExit) as done:
        main(["sos", command, "x^2 - 1", "--vars", "x", "--json", "--out", str(out)], standalone_mode=False)
    assert done.value.code == 3
    assert not out.exists()
    monkeypatch.setattr(claims, engine, honest)
    with pytest.raises(SystemExit) as done:
        main(["sos", command, "x^2 + 1", "--vars", "x", "--json", "--out", str(out)], standalone_mode=False)
    assert done.value.code == 0 and out.exists()
    assert json.loads(out.read_text())["evidence"]["claim"]["expression"] == "x^2 + 1"
