"""The certificate envelope and files: spellings, duplicates, locations, spec paths, staleness, `certify check`.

One value has one spelling, one certificate one byte string and one location, and the
spec it is checked against is the file its spec_path names inside the project.
"""

from __future__ import annotations

import copy
import json
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from certify.cli import main
from certify.kernel import canonical_bytes, check_file

sys.path.insert(0, str(Path(__file__).resolve().parent / "adversarial"))
import craft  # noqa: E402

SPELLINGS = ["2/4", "+1", "1e3", " 1", "1 ", "1/1", "-0", "01", "1.0", ".5", "0/1", "1_000", "\u0661", "1/-2",
             "-1/2/3", "1//2", "0x10", "", "1 /2", "1/ 2", "\uff11", "1/0", "1/02"]


def _disk1(obligation="navigation.morse"):
    return craft.fixture("disk1", obligation)


@pytest.mark.parametrize("text", SPELLINGS)
@pytest.mark.parametrize("where", ["domain", "m", "Y", "box"])
def test_non_canonical_rationals_are_rejected(text, where):
    cert, spec = _disk1()
    ev = cert["evidence"]
    z = ev["zeros"][0]
    target = {"domain": ev["domain"]["lo"], "m": z["m"], "Y": z["Y"][0], "box": z["box"]["hi"]}[where]
    target[0] = text
    assert craft.verdict(cert, spec).status == "REJECTED"


@pytest.mark.parametrize("value", [1, 1.0, -1, True, None, ["1"], {"p": 1}])
def test_numbers_that_are_not_strings_are_rejected(value):
    cert, spec = _disk1()
    cert["evidence"]["zeros"][0]["m"][0] = value
    assert craft.verdict(cert, spec).status == "REJECTED"


def test_non_canonical_spellings_in_an_exact_certificate_are_rejected():
    cert, spec = craft.fixture("disk1", "inputs.full_driving_range")
    for text in ("2/2", "+1", "1.0", " 1"):
        bad = copy.deepcopy(cert)
        bad["evidence"]["floor"] = text
        assert craft.verdict(bad, spec).status == "REJECTED", text


@pytest.mark.parametrize("change", [
    lambda c: c.update(extra=1), lambda c: c.pop("certify_version"), lambda c: c.update(format=2),
    lambda c: c.update(format=True), lambda c: c.update(format="1"), lambda c: c.update(verdict="proved"),
    lambda c: c.update(verdict="UNKNOWN"), lambda c: c.update(evidence=[]), lambda c: c.update(system=None),
    lambda c: c.update(obligation="navigation.Morse"), lambda c: c["evidence"].update(extra=[]),
])
def test_a_malformed_envelope_is_rejected(change):
    cert, spec = _disk1()
    change(cert)
    assert craft.verdict(cert, spec).status == "REJECTED"


def test_the_stored_bytes_are_canonical_and_located(tmp_path):
    cert, spec = _disk1()
    path = craft.write_tree(tmp_path, cert, spec, "systems/disk1.toml")
    assert check_file(path).status == "ACCEPTED"
    text = json.dumps(json.loads(path.read_bytes()), sort_keys=True, indent=1) + "\n"
    path.write_text(text)
    assert check_file(path).status == "REJECTED"
    path.write_bytes(canonical_bytes(dict(cert, spec_path="systems/disk1.toml")))
    moved = tmp_path / "proofs" / "disk1" / "navigation.boundary.json"
    path.rename(moved)
    assert check_file(moved).status == "REJECTED"
    other = tmp_path / "proofs" / "trap" / "navigation.morse.json"
    other.parent.mkdir()
    moved.rename(other)
    assert check_file(other).status == "REJECTED"


def test_duplicate_keys_and_non_finite_numbers_are_rejected(tmp_path):
    cert, spec = _disk1("navigation.destination")
    path = craft.write_tree(tmp_path, cert, spec, "disk1.toml")
    data = path.read_bytes()
    path.write_bytes(data.replace(b'"verdict":"PROVED"', b'"verdict":"REFUTED","verdict":"PROVED"'))
    v = check_file(path)
    assert v.status == "REJECTED" and "duplicate" in v.reason
    path.write_bytes(data.replace(b'"evidence":{}', b'"evidence":{"x":NaN}'))
    assert check_file(path).status == "REJECTED"
    path.write_bytes(data.replace(b'"format":1', b'"format":1.0'))
    assert check_file(path).status == "REJECTED"


def test_a_changed_spec_makes_the_certificate_stale(tmp_path):
    cert, spec = _disk1()
    path = craft.write_tree(tmp_path, cert, spec, "systems/disk1.toml")
    (tmp_path / "systems" / "disk1.toml").write_bytes(spec + b"\n# one more line\n")
    v = check_file(path)
    assert v.status == "STALE" and v.verdict is None
    assert craft.verdict(cert, spec + b" ").status == "STALE"


@pytest.mark.parametrize("spec_path", ["/etc/passwd", "C:\\disk1.toml", "systems\\disk1.toml", "", None, 7])
def test_spec_paths_that_are_not_relative_posix_are_rejected(spec_path, tmp_path):
    cert, spec = _disk1("navigation.destination")
    path = craft.write_tree(tmp_path, cert, spec, "systems/disk1.toml")
    path.write_bytes(canonical_bytes(dict(cert, spec_path=spec_path)))
    assert check_file(path).status == "REJECTED"


def test_a_spec_path_leaving_the_project_is_rejected(tmp_path):
    cert, spec = _disk1("navigation.destination")
    (tmp_path / "outside.toml").write_bytes(spec)
    project = tmp_path / "project"
    path = craft.write_tree(project, cert, spec, "systems/disk1.toml")
    path.write_bytes(canonical_bytes(dict(cert, spec_path="../outside.toml")))
    assert check_file(path).status == "REJECTED"


def test_the_hash_binds_a_certificate_to_the_file_it_names(tmp_path):
    # a second spec with the same system name: the certificate is checked against the
    # file it names, and a changed copy there is stale, never a silent acceptance
    cert, spec = _disk1()
    path = craft.write_tree(tmp_path, cert, spec, "elsewhere/disk1.toml")
    (tmp_path / "systems").mkdir()
    (tmp_path / "systems" / "disk1.toml").write_bytes(spec.replace(b"radius = 0.25", b"radius = 0.26"))
    assert check_file(path).status == "ACCEPTED"
    (tmp_path / "elsewhere" / "disk1.toml").write_bytes(spec.replace(b"radius = 0.25", b"radius = 0.26"))
    assert check_file(path).status == "STALE"


def test_a_certificate_without_a_spec_cannot_pose_as_an_ad_hoc_claim():
    for obligation in ("navigation.morse", "navigation.destination", "plan.steer.decrease", "plan.done.decrease"):
        cert, _ = _disk1(obligation if obligation.startswith("navigation") else "navigation.destination")
        cert.update(system="adhoc", spec_path=None, method="sos", obligation=obligation)
        assert craft.verdict(cert, None).status == "REJECTED", obligation


def test_an_ad_hoc_certificate_in_the_wrong_file_is_rejected(tmp_path):
    from certify.kernel.sos import claim_sha256

    claim = {"constraints": [], "expression": "x^2", "variables": ["x"]}
    cert = {"format": 1, "certify_version": "0.1.0", "system": "adhoc", "spec_path": None,
            "spec_sha256": claim_sha256(claim), "obligation": "sos.nonnegative", "verdict": "PROVED",
            "method": "sos", "evidence": {"claim": claim, "coordinates": ["x"], "lambda": [],
                                          "sigma": [{"multiplier": [], "basis": [[1]], "gram": [["1"]]}]}}
    good = tmp_path / "proofs" / "adhoc" / f"sos.nonnegative-{cert['spec_sha256'][:16]}.json"
    good.parent.mkdir(parents=True)
    good.write_bytes(canonical_bytes(cert))
    assert check_file(good).status == "ACCEPTED"
    for wrong in (good.with_name("sos.nonnegative-0000000000000000.json"), good.with_name("sos.nonnegative.json")):
        good.rename(wrong)
        assert check_file(wrong).status == "REJECTED"
        wrong.rename(good)


def test_certify_check_exits_nonzero_on_any_rejection_and_never_crashes(tmp_path):
    cert, spec = _disk1("navigation.destination")
    good = craft.write_tree(tmp_path, cert, spec, "systems/disk1.toml")
    runner = CliRunner()
    ok = runner.invoke(main, ["check", str(tmp_path / "proofs")])
    assert ok.exit_code == 0, ok.output
    bad = tmp_path / "proofs" / "disk1" / "navigation.boundary.json"
    bad.write_bytes(good.read_bytes().replace(b'"navigation.destination"', b'"navigation.boundary"'))
    (tmp_path / "proofs" / "disk1" / "garbage.json").write_bytes(b"\xff\xfe{not json")
    out = runner.invoke(main, ["check", "--json", str(tmp_path / "proofs")])
    assert out.exit_code == 1, out.output
    report = json.loads(out.output)
    assert report["checked"] == 3 and report["rejected"] == 2
