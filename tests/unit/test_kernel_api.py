"""check_file / check_certificate: accepted fixtures, stale specs, false claims and malformed files."""

import copy
import json
import shutil
from pathlib import Path

import pytest

from certify.kernel import CHECKERS, KernelVerdict, canonical_bytes, check_certificate, check_file

FIXTURES = Path(__file__).resolve().parents[1] / "conformance" / "fixtures"
PROOFS = sorted((FIXTURES / "proofs").glob("*/*.json"))


def load(system, obligation):
    cert = json.loads((FIXTURES / "proofs" / system / f"{obligation}.json").read_bytes())
    return cert, (FIXTURES / cert["spec_path"]).read_bytes()


@pytest.mark.parametrize("path", PROOFS, ids=[f"{p.parent.name}/{p.stem}" for p in PROOFS])
def test_fixtures_are_accepted_with_their_claim(path):
    verdict = check_file(path)
    assert isinstance(verdict, KernelVerdict)
    assert verdict.status == "ACCEPTED", verdict.reason
    assert verdict.verdict == json.loads(path.read_bytes())["verdict"]
    assert verdict.system == path.parent.name and verdict.obligation == path.stem


def test_every_obligation_has_a_fixture_and_a_method():
    committed = sorted((FIXTURES.parents[2] / "proofs").glob("*/*.json"))
    with_spec = {oid for oid, method in CHECKERS if not oid.startswith("sos.")}
    assert {p.stem for p in PROOFS + committed} >= with_spec
    assert {method for _, method in CHECKERS} == {"interval", "exact", "sos"}


def test_changed_spec_is_stale(tmp_path):
    shutil.copytree(FIXTURES, tmp_path / "f")
    spec = tmp_path / "f/systems/disk1.toml"
    spec.write_text(spec.read_text().replace("\nk = 5", "\nk = 6"))
    verdict = check_file(tmp_path / "f/proofs/disk1/navigation.morse.json")
    assert verdict.status == "STALE" and verdict.verdict is None and "stale" in verdict.reason


def test_missing_spec_misplaced_and_non_canonical_files_are_rejected(tmp_path):
    shutil.copytree(FIXTURES / "proofs", tmp_path / "proofs")
    assert check_file(tmp_path / "proofs/disk1/navigation.morse.json").status == "REJECTED"  # no systems/
    shutil.copytree(FIXTURES / "systems", tmp_path / "systems")
    path = tmp_path / "proofs/disk1/navigation.morse.json"
    assert check_file(path).status == "ACCEPTED"
    cert = json.loads(path.read_bytes())
    path.write_text(json.dumps(cert, indent=1))
    assert "canonical" in check_file(path).reason
    moved = tmp_path / "proofs/disk1/navigation.boundary.json"
    moved.write_bytes(canonical_bytes(cert))
    assert check_file(moved).status == "REJECTED"
    path.write_bytes(b'{"format": 1, "format": 1}\n')
    assert check_file(path).status == "REJECTED"
    path.write_bytes(b"not json")
    assert check_file(path).status == "REJECTED"
    cert["spec_path"] = "../systems/disk1.toml"
    path.write_bytes(canonical_bytes(cert))
    assert check_file(path).status == "REJECTED"


def _flip(cert, verdict, evidence):
    out = copy.deepcopy(cert)
    out["verdict"], out["evidence"] = verdict, evidence
    return out


@pytest.mark.parametrize("system,obligation,verdict,evidence", [
    ("badplane", "structure.decoupled_obstacles", "PROVED", {}),
    ("badplane", "inputs.decoupled", "PROVED", {}),
    ("badplane", "inputs.full_steering_range", "PROVED", {}),
    ("badplane", "navigation.destination", "PROVED", {}),
    ("badplane", "inputs.full_driving_range", "PROVED", {"u_plus": ["1", "1"], "u_minus": ["0", "0"], "floor": "1"}),
    ("disk1", "structure.decoupled_obstacles", "REFUTED", {"entry": "gamma", "coordinate": "s"}),
    ("disk1", "inputs.decoupled", "REFUTED", {"u1": "1/2"}),
    ("disk1", "inputs.full_steering_range", "REFUTED", {"u1": ["-1", "1"]}),
    ("disk1", "navigation.destination", "REFUTED", {"entry": 1}),
    ("disk1", "inputs.full_driving_range", "REFUTED", {"side": "+", "bound": "0"}),
    ("disk1", "inputs.full_driving_range", "PROVED", {"u_plus": ["1", "0"], "u_minus": ["-1", "0"], "floor": "2"}),
])
def test_known_false_exact_claims_are_rejected(system, obligation, verdict, evidence):
    cert, spec = load(system, obligation)
    assert check_certificate(_flip(cert, verdict, evidence), spec).status == "REJECTED"


def test_known_false_navigation_claims_are_rejected():
    trap, trap_spec = load("trap", "navigation.morse")
    assert check_certificate(_flip(trap, "PROVED", {k: v for k, v in trap["evidence"].items() if k != "reason"}),
                             trap_spec).status == "REJECTED"
    disk, disk_spec = load("disk1", "navigation.morse")
    counted = dict(disk["evidence"], reason="count")  # a count refutes a declared chi, never phi
    assert check_certificate(_flip(disk, "REFUTED", counted), disk_spec).status == "REJECTED"
    spurious = dict(disk["evidence"], reason="spurious_minimum")
    assert check_certificate(_flip(disk, "REFUTED", spurious), disk_spec).status == "REJECTED"
    wrong, wrong_spec = load("wrongchi", "navigation.morse")
    proved = {k: v for k, v in wrong["evidence"].items() if k != "reason"}
    # a wrong declared chi is named loudly, but the complete certified list still proves the claim on phi
    verdict = check_certificate(_flip(wrong, "PROVED", proved), wrong_spec)
    assert verdict.status == "ACCEPTED" and "euler_characteristic 1 is wrong" in verdict.reason
    assert "chi(B) = 0" in verdict.reason
    assert check_certificate(_flip(wrong, "REFUTED", dict(proved, reason="count")), wrong_spec).status == "REJECTED"
    # the same world with the right chi: the disk1 zeros, but a count refutation must fail there
    assert check_certificate(disk, disk_spec).status == "ACCEPTED"


def test_other_methods_and_obligations_have_no_checker_yet():
    cert, spec = load("disk1", "navigation.destination")
    other = dict(cert, obligation="contact.complete")
    assert check_certificate(other, spec).status == "REJECTED"
    assert check_certificate(dict(cert, method="interval"), spec).status == "REJECTED"
    assert check_certificate("not a dict", spec).status == "REJECTED"


def test_same_input_same_verdict():
    cert, spec = load("ring", "navigation.morse")
    assert check_certificate(cert, spec) == check_certificate(copy.deepcopy(cert), spec)
