"""The pipeline's trust rules: only a kernel acceptance gives PROVED; engine errors are UNKNOWN."""

from __future__ import annotations

from pathlib import Path

import pytest

from certify import pipeline
from certify.obligations import IDS
from certify.system import load_system
from certify.verdict import Evidence, Verdict

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def unicycle():
    return load_system(ROOT / "systems" / "unicycle.toml")


def test_json_lists_every_id(unicycle, tmp_path):
    # the shape of the JSON, not the proofs: a small box budget (UNKNOWN is as good as PROVED here)
    opts = pipeline.RunOptions(samples=256, proofs=tmp_path / "proofs", seconds=3600.0, max_boxes=2000)
    results = pipeline.run_system(unicycle, opts)
    obj = pipeline.to_json(unicycle, results, reproducible=True)
    assert [o["id"] for o in obj["obligations"]] == list(IDS)
    assert obj["exit_code"] == pipeline.exit_code(results)
    assert all(o["seconds"] == 0.0 for o in obj["obligations"])


def test_kernel_rejection_is_unknown(unicycle, tmp_path, monkeypatch):
    """A certificate the kernel rejects never becomes PROVED, and is not written."""

    class Rejecting:
        status, verdict, reason = "REJECTED", None, "tampered: test"

    monkeypatch.setattr(pipeline, "check_certificate", lambda cert, spec, cpu_seconds=None: Rejecting())
    opts = pipeline.RunOptions(samples=64, proofs=tmp_path / "proofs", only=("inputs.full_steering_range",))
    (result,) = pipeline.run_system(unicycle, opts)
    assert result.verdict is Verdict.UNKNOWN
    assert "rejected" in result.detail
    assert not (tmp_path / "proofs").exists()


def test_engine_exception_is_unknown(unicycle, tmp_path, stub_search):
    def boom(system, ctx):
        raise RuntimeError("engine exploded")

    stub_search("inputs.decoupled", boom)
    opts = pipeline.RunOptions(samples=64, proofs=tmp_path / "proofs", only=("inputs.decoupled",))
    (result,) = pipeline.run_system(unicycle, opts)
    assert result.verdict is Verdict.UNKNOWN
    assert "engine exploded" in result.detail


def test_unwitnessed_refutation_is_not_refuted(unicycle, tmp_path, stub_search):
    """A REFUTED claim without a witness or an accepted certificate stays UNKNOWN."""
    stub_search("inputs.decoupled", lambda s, ctx: Evidence("exact", "REFUTED", "says so", certificate=None))
    opts = pipeline.RunOptions(samples=64, proofs=tmp_path / "proofs", only=("inputs.decoupled",))
    (result,) = pipeline.run_system(unicycle, opts)
    assert result.verdict is Verdict.UNKNOWN


def test_exit_code_priorities():
    from certify.verdict import Result

    def r(v):
        return Result("x", v, "m", "", 0.0)

    assert pipeline.exit_code([r(Verdict.PROVED), r(Verdict.NOT_APPLICABLE)]) == 0
    assert pipeline.exit_code([r(Verdict.PROVED), r(Verdict.UNKNOWN)]) == 3
    assert pipeline.exit_code([r(Verdict.UNKNOWN), r(Verdict.REFUTED)]) == 1


def test_the_cpu_cap_bounds_the_kernel_re_check_too(unicycle, tmp_path):
    # a cap spent before the re-check: the kernel stops at once, and the verdict is UNKNOWN naming the cap
    from certify.kernel import check_certificate

    proofs = tmp_path / "proofs"
    (proved,) = pipeline.run_system(unicycle, pipeline.RunOptions(samples=64, proofs=proofs,
                                                                  only=("navigation.boundary",)))
    assert proved.verdict is Verdict.PROVED
    import json

    cert = json.loads(Path(proved.certificate).read_bytes())
    spec = Path(unicycle.spec_path).read_bytes()
    assert check_certificate(cert, spec, cpu_seconds=0.0).status == "OUT_OF_TIME"
    assert check_certificate(cert, spec).status == "ACCEPTED"  # `certify check` has no cap


def test_the_cpu_cap_is_seconds_times_the_obligations_share():
    """automaton.progress (its work bounded by counts) has a generous cap; every other obligation has --seconds."""
    from certify.obligations.progress import CPU_SHARE
    from certify.pipeline import RunOptions, _cap

    options = RunOptions(seconds=10.0)
    assert _cap(options, "automaton.progress") == 10.0 * CPU_SHARE > 10.0
    assert _cap(options, "navigation.morse") == 10.0
