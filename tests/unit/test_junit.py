"""JUnit XML from pipeline Results: REFUTED and UNKNOWN fail, N/A is skipped, the file always parses."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from certify.obligations.registry import IDS
from certify.report.junit import to_xml, write_junit
from certify.system import load_system
from certify.verdict import Result, Verdict, Witness

ROOT = Path(__file__).resolve().parents[2]


def _results():
    out = [Result(oid, Verdict.PROVED, "exact", "ok", 0.25, certificate=f"proofs/unicycle/{oid}.json",
                  methods=("exact",)) for oid in IDS]
    out[5] = Result(IDS[5], Verdict.REFUTED, "sampling", "gamma = -0.6 < 0 inside B", 0.5,
                    witness=Witness((3.25, 0.5), ("x", "y"), "gamma_negative", {"gamma": -0.6}))
    out[6] = Result(IDS[6], Verdict.UNKNOWN, "interval", "budget of 5 s ran out\x07 <&>", 5.0)
    out[7] = Result(IDS[7], Verdict.NOT_APPLICABLE, "none", "one steering coordinate only", 0.0)
    return out


def test_junit_counts_and_outcomes(tmp_path):
    system = load_system(ROOT / "systems" / "unicycle.toml")
    path = write_junit(tmp_path / "sub" / "certify.xml", [(system, _results())])
    root = ET.parse(path).getroot()
    assert root.tag == "testsuites" and root.get("tests") == str(len(IDS))
    assert root.get("failures") == "2" and root.get("skipped") == "1"
    (suite,) = root.findall("testsuite")
    assert suite.get("name") == "unicycle"
    cases = {c.get("name"): c for c in suite.findall("testcase")}
    assert list(cases) == list(IDS)
    refuted = cases[IDS[5]].find("failure")
    assert refuted.get("type") == "REFUTED"
    assert "x = 3.25" in refuted.text and "gamma_negative" in refuted.text
    assert f"certify run {system.spec_path} --only {IDS[5]}" in refuted.text
    unknown = cases[IDS[6]].find("failure")
    assert unknown.get("type") == "UNKNOWN" and "<&>" in unknown.get("message") and "\x07" not in unknown.text
    assert cases[IDS[7]].find("skipped") is not None
    assert cases[IDS[0]].find("failure") is None and cases[IDS[0]].find("skipped") is None
    props = {p.get("name"): p.get("value") for p in cases[IDS[0]].find("properties")}
    assert props == {"verdict": "PROVED", "method": "exact", "certificate": f"proofs/unicycle/{IDS[0]}.json"}
    assert cases[IDS[4]].get("file") == system.spec_path
    assert cases[IDS[4]].get("line") == "35"  # [task] destination in systems/unicycle.toml


def test_junit_reproducible_bytes_do_not_depend_on_timing():
    system = load_system(ROOT / "systems" / "unicycle.toml")
    fast = _results()
    slow = [Result(r.id, r.verdict, r.method, r.detail, r.seconds * 7 + 1, r.witness, r.certificate, r.methods)
            for r in fast]
    assert to_xml([(system, fast)], reproducible=True) == to_xml([(system, slow)], reproducible=True)
    assert to_xml([(system, fast)]) != to_xml([(system, slow)])


def test_junit_all_proved_has_no_failures():
    system = load_system(ROOT / "systems" / "beads.toml")
    results = [Result(oid, Verdict.PROVED, "interval", "ok", 0.0) for oid in IDS]
    root = ET.fromstring(to_xml([(system, results), (system, results)]))
    assert root.get("tests") == str(2 * len(IDS)) and root.get("failures") == "0"
    assert not root.findall(".//failure")
