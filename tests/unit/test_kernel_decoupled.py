"""structure.decoupled_obstacles REFUTED: the kernel needs a witness (s1, b), s2 with rigorously different values."""

from __future__ import annotations

import copy
import hashlib
import json
from pathlib import Path

import pytest

from certify.kernel import check_certificate
from certify.obligations import structure
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "conformance" / "fixtures"
ADVERSARIAL = ROOT / "tests" / "conformance" / "adversarial"


def _badplane():
    cert = json.loads((FIXTURES / "proofs" / "badplane" / "structure.decoupled_obstacles.json").read_bytes())
    return cert, (FIXTURES / cert["spec_path"]).read_bytes()


def _refutation(spec_file: Path, point, other):
    spec = spec_file.read_bytes()
    return {"format": 1, "certify_version": "0.1.0", "system": spec_file.stem, "spec_path": "spec.toml",
            "spec_sha256": hashlib.sha256(spec).hexdigest(), "obligation": "structure.decoupled_obstacles",
            "verdict": "REFUTED", "method": "exact",
            "evidence": {"entry": "obstacles[0]", "coordinate": "s", "point": point, "other_steering": other}}, spec


def test_the_stored_refutation_has_a_witness_and_is_accepted():
    cert, spec = _badplane()
    assert set(cert["evidence"]) == {"entry", "coordinate", "point", "other_steering"}
    assert check_certificate(cert, spec).status == "ACCEPTED"


@pytest.mark.parametrize("change", [
    lambda ev: ev.update(other_steering=list(ev["point"][:1])),   # the same heading twice
    lambda ev: ev.update(other_steering=["2"], point=["-2", "0", "0"]),  # DIST(2) = DIST(-2)
    lambda ev: ev.update(point=["0", "2", "0"]),                  # body point outside [body] bounds
    lambda ev: ev.update(point=["0", "0"]),                       # too short
    lambda ev: ev.update(other_steering=["3", "0"]),              # too long
    lambda ev: ev.update(other_steering=["6/2"]),                 # not canonical
    lambda ev: ev.pop("point"),
])
def test_a_refutation_without_a_true_witness_is_rejected(change):
    cert, spec = _badplane()
    bad = copy.deepcopy(cert)
    change(bad["evidence"])
    assert check_certificate(bad, spec).status == "REJECTED"


@pytest.mark.parametrize("name", ["trig_identity_obstacle", "cancelling_obstacle"])
@pytest.mark.parametrize("point, other", [(["0", "1/2", "0"], ["1"]), (["-3", "0", "1/3"], ["3"])])
def test_an_entry_that_only_mentions_s_has_no_witness(name, point, other):
    cert, spec = _refutation(ADVERSARIAL / f"{name}.toml", point, other)
    verdict = check_certificate(cert, spec)
    assert verdict.status == "REJECTED" and "rigorously different" in verdict.reason, verdict


def test_the_engine_writes_a_witness_the_kernel_accepts():
    system = load_system(ROOT / "systems" / "failing" / "heading_obstacle.toml")
    ev = structure.search_decoupled_obstacles(system)
    assert ev.claim == "REFUTED"
    spec = (ROOT / "systems" / "failing" / "heading_obstacle.toml").read_bytes()
    cert = {"format": 1, "certify_version": "0.1.0", "system": system.name, "spec_path": "spec.toml",
            "spec_sha256": hashlib.sha256(spec).hexdigest(), "obligation": "structure.decoupled_obstacles",
            "verdict": "REFUTED", "method": "exact", "evidence": ev.certificate}
    assert check_certificate(cert, spec).status == "ACCEPTED", check_certificate(cert, spec).reason
    cert["evidence"] = dict(ev.certificate, other_steering=ev.certificate["point"][:1])
    assert check_certificate(cert, spec).status == "REJECTED"
