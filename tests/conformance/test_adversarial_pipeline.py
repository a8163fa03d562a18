"""The pipeline must never turn an engine failure, a budget, a solver status or an unchecked witness into a verdict.

Engines are replaced by stubs that raise, return evidence without a certificate, or a
certificate the kernel rejects; budgets are made tiny; the SDP solver reports statuses
other than optimal.  And one real spec whose sampled "witness" lies outside B.
"""

from __future__ import annotations

import sys
from pathlib import Path

import cvxpy
import pytest
from click.testing import CliRunner

from certify import pipeline
from certify.cli import main
from certify.system import load_system
from certify.verdict import Evidence, Verdict, Witness
from tests.conftest import in_project

sys.path.insert(0, str(Path(__file__).resolve().parent / "adversarial"))
import craft  # noqa: E402

DISK1 = craft.FIXTURES / "systems" / "disk1.toml"


def _options(tmp_path, oid, **kw):
    return pipeline.RunOptions(only=(oid,), write=False, proofs=tmp_path / "proofs", **kw)


def _with_engine(stub_search, oid, engine, method="interval"):
    """Replace every prover of `oid` by `engine` (called as engine(system)) and switch its sampling pass off."""
    stub_search(oid, lambda system, ctx: engine(system), method)


def _disk1_morse_evidence():
    cert, _ = craft.fixture("disk1", "navigation.morse")
    return cert["evidence"]


def _raises(system):
    raise RuntimeError("the engine fell over")


def _proved_without_certificate(system):
    return Evidence("interval", "PROVED", "trust me")


def _proved_with_a_bogus_certificate(system):
    ev = _disk1_morse_evidence()
    ev["zeros"][1]["index"] = 0  # a second minimum
    return Evidence("interval", "PROVED", "two minima, claimed fine", certificate=ev)


def _refuted_with_a_rejected_certificate(system):
    ev = _disk1_morse_evidence()
    ev.update(reason="spurious_minimum", tree=[], zeros=[dict(ev["zeros"][1], index=0)])
    return Evidence("interval", "REFUTED", "a saddle called a minimum", certificate=ev,
                    witness=Witness((0.6, 0.2), ("x", "y"), "minimum"))


def _proved_with_the_claim_of_another_obligation(system):
    cert, _ = craft.fixture("disk1", "navigation.boundary")
    return Evidence("interval", "PROVED", "a boundary tree handed in for morse", certificate=cert["evidence"])


@pytest.mark.parametrize("engine", [_raises, _proved_without_certificate, _proved_with_a_bogus_certificate,
                                    _refuted_with_a_rejected_certificate,
                                    _proved_with_the_claim_of_another_obligation])
def test_engine_failures_and_unchecked_claims_are_unknown(engine, stub_search, tmp_path):
    _with_engine(stub_search, "navigation.morse", engine)
    (result,) = pipeline.run_system(load_system(DISK1), _options(tmp_path, "navigation.morse"))
    assert result.verdict is Verdict.UNKNOWN, result
    assert result.certificate is None


def test_the_honest_certificate_through_the_same_stub_is_proved(stub_search, tmp_path):
    # the stubbing itself does not make everything UNKNOWN
    _with_engine(stub_search, "navigation.morse",
                 lambda s: Evidence("interval", "PROVED", "stored certificate", certificate=_disk1_morse_evidence()))
    (result,) = pipeline.run_system(load_system(DISK1), _options(tmp_path, "navigation.morse"))
    assert result.verdict is Verdict.PROVED


def test_no_kernel_means_nothing_is_proved(monkeypatch, tmp_path):
    # a kernel that cannot be reached is an internal error (exit 4), never a verdict
    def missing(*args, **kwargs):
        raise ImportError("the kernel is not installed")

    monkeypatch.setattr(pipeline, "check_certificate", missing)
    with pytest.raises(ImportError):
        pipeline.run_system(load_system(DISK1), pipeline.RunOptions(
            only=("structure.decoupled_obstacles", "inputs.full_steering_range", "navigation.destination"),
            write=False, proofs=tmp_path / "proofs"))


def test_a_declared_search_that_does_not_exist_is_an_internal_error(monkeypatch, tmp_path):
    from dataclasses import replace

    from certify.obligations import registry
    from certify.obligations.declaration import Prover

    declared = registry.OBLIGATIONS["navigation.morse"]
    monkeypatch.setitem(registry.OBLIGATIONS, "navigation.morse",
                        replace(declared, provers=(Prover("interval", "certify.obligations.navigation:search_mors"),)))
    with pytest.raises(AttributeError, match="search_mors"):
        pipeline.run_system(load_system(DISK1), _options(tmp_path, "navigation.morse"))


@pytest.mark.parametrize("budget", [{"max_boxes": 3}, {"seconds": 0.1, "max_boxes": 40}])
def test_an_exhausted_budget_is_unknown(budget, tmp_path):
    (result,) = pipeline.run_system(load_system(DISK1), _options(tmp_path, "navigation.morse", **budget))
    assert result.verdict is Verdict.UNKNOWN, result


def test_an_exhausted_budget_exits_3_from_the_cli(tmp_path):
    out = CliRunner().invoke(main, ["run", str(in_project(tmp_path, DISK1)), "--only", "navigation.boundary", "--max-boxes", "2",
                                    "--proofs", str(tmp_path / "proofs")])
    assert out.exit_code == 3, out.output


@pytest.mark.parametrize("status", ["optimal_inaccurate", "infeasible", "unbounded", "solver_error", None])
def test_sdp_statuses_other_than_optimal_prove_nothing(status, monkeypatch, tmp_path):
    real = cvxpy.Problem.solve

    def solve(self, *args, **kwargs):
        if status is None:
            raise cvxpy.error.SolverError("the solver gave up")
        out = real(self, *args, **kwargs)
        self._status = status
        return out

    monkeypatch.setattr(cvxpy.Problem, "solve", solve)
    res = CliRunner().invoke(main, ["sos", "nonnegative", "x^2 - 2*x*y + y^2 + 1", "--vars", "x,y",
                                    "--out", str(tmp_path / "c.json")])
    assert res.exit_code in (2, 3), res.output
    assert not res.output.startswith("PROVED")
    assert not (tmp_path / "c.json").exists()


def test_the_same_claim_with_an_honest_solver_is_proved(tmp_path):
    res = CliRunner().invoke(main, ["sos", "nonnegative", "x^2 - 2*x*y + y^2 + 1", "--vars", "x,y",
                                    "--out", str(tmp_path / "c.json")])
    assert res.exit_code == 0, res.output


def test_a_sampled_witness_outside_B_does_not_refute_the_boundary(tmp_path):
    system = load_system(craft.HERE / "cancel_boundary.toml")
    (result,) = pipeline.run_system(system, _options(tmp_path, "navigation.boundary", seconds=5.0))
    assert result.verdict is not Verdict.REFUTED, result.detail


def test_the_cancelling_entry_is_exactly_the_unit_disk_about_2_0():
    # the premise of the test above, decided with the kernel's exact reader
    from fractions import Fraction

    from certify.kernel.balls import Tape, to_fmpq
    from certify.kernel.spec import read_spec

    spec = read_spec(craft.spec_bytes("cancel_boundary.toml"))
    tape = Tape([spec.entries[0], spec.gamma], spec.body)
    for x, y in ((Fraction(1, 2), Fraction(-2, 5)), (Fraction(3, 5), Fraction(0)), (Fraction(5, 2), Fraction(1, 2))):
        e, gamma = tape.run({"x": to_fmpq(x), "y": to_fmpq(y)})
        assert (e > 0) == ((x - 2) ** 2 + y ** 2 < 1)
        if e > 0:
            assert gamma > 0
