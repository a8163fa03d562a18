"""STEER and DONE apply u0 = 0: inputs.decoupled and automaton.progress need 0 in U0.

With U0 = [1/2, 1] delta(0, u1) = 0 still holds on U1 (the unicycle's delta = u0), but u0 = 0 is not an input the
robot has: inputs.decoupled is REFUTED with the spec's U0 as its evidence, the kernel rejects a PROVED certificate
for it, and automaton.progress is never PROVED for such a spec.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from certify.api import load_spec
from certify.kernel import check_certificate
from certify.obligations.inputs import search_decoupled

ROOT = Path(__file__).resolve().parents[2]


def _spec(tmp_path: Path, u0: str) -> Path:
    text = (ROOT / "systems" / "unicycle.toml").read_text()
    assert "u0 = [-1.0, 1.0]" in text
    bent = text.replace("u0 = [-1.0, 1.0]", f"u0 = {u0}", 1)
    path = tmp_path / "systems" / "u.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(bent)
    return path


def _cert(path: Path, verdict: str, evidence: dict, obligation: str = "inputs.decoupled") -> dict:
    spec = path.read_bytes()
    return {"format": 1, "certify_version": "0.1.0", "system": "unicycle", "spec_path": "systems/u.toml",
            "spec_sha256": hashlib.sha256(spec).hexdigest(), "obligation": obligation, "verdict": verdict,
            "method": "exact", "evidence": evidence}


def test_u0_without_zero_is_refuted_and_the_refutation_checks(tmp_path):
    path = _spec(tmp_path, "[0.5, 1.0]")
    ev = search_decoupled(load_spec(path))
    assert ev.claim == "REFUTED" and "0 is not in U0" in ev.reason
    verdict = check_certificate(_cert(path, "REFUTED", ev.certificate), path.read_bytes())
    assert verdict.status == "ACCEPTED", verdict.reason
    assert check_certificate(_cert(path, "PROVED", {}), path.read_bytes()).status == "REJECTED"


@pytest.mark.parametrize("u0,evidence", [
    ("[-1.0, 1.0]", {"u0": ["-1", "1"]}),      # U0 holds 0: no such refutation
    ("[0.5, 1.0]", {"u0": ["1/4", "1"]}),      # not the spec's U0
    ("[0.5, 1.0]", {"u0": ["1/2", "1"], "u1": "0"}),
])
def test_a_wrong_u0_refutation_is_rejected(tmp_path, u0, evidence):
    path = _spec(tmp_path, u0)
    assert check_certificate(_cert(path, "REFUTED", evidence), path.read_bytes()).status == "REJECTED"


def test_progress_is_not_accepted_without_zero_in_u0(tmp_path):
    import json

    cert = json.loads((ROOT / "proofs" / "unicycle" / "automaton.progress.json").read_bytes())
    path = _spec(tmp_path, "[-1.0, 2.0]")  # 0 in U0 (and DRIVE's u0(v) = v still in it): the certificate holds
    moved = dict(cert, spec_path="systems/u.toml", spec_sha256=hashlib.sha256(path.read_bytes()).hexdigest())
    verdict = check_certificate(moved, path.read_bytes())
    assert verdict.status == "ACCEPTED", verdict.reason
    path = _spec(tmp_path, "[0.001, 1.0]")
    moved = dict(cert, spec_path="systems/u.toml", spec_sha256=hashlib.sha256(path.read_bytes()).hexdigest())
    verdict = check_certificate(moved, path.read_bytes())
    assert verdict.status == "REJECTED" and "0 is not in U0" in verdict.reason, verdict.reason


@pytest.mark.parametrize("obligation", ["plan.steer.decrease", "plan.done.decrease"])
def test_the_plan_searches_say_why_before_the_kernel_does(tmp_path, obligation):
    from certify import pipeline

    path = _spec(tmp_path, "[0.5, 1.0]")
    (result,) = pipeline.run_system(load_spec(path), pipeline.RunOptions(proofs=tmp_path / "proofs", only=(obligation,)))
    assert result.verdict.value == "UNKNOWN" and "0 is not in U0" in result.detail
    assert "rejected" not in result.detail, result.detail
