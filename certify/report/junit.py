"""JUnit XML for CI: one test case per (system, obligation); REFUTED and UNKNOWN fail, N/A is skipped.

A CI job that reads this file fails exactly when an obligation lacks an accepted
certificate (UNKNOWN) or has a witness against it (REFUTED).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

from certify.obligations.registry import OBLIGATIONS
from certify.report.locations import spec_line
from certify.verdict import Result, Verdict

# Characters XML 1.0 cannot carry at all; they are replaced so the file always parses.
_BAD_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _clean(text: str) -> str:
    return _BAD_XML.sub("?", text)


def witness_text(r: Result) -> str:
    """The witness of a REFUTED result in one line (point, kind, values)."""
    if r.witness is None:
        return ""
    w = r.witness
    pt = ", ".join(f"{c} = {x:.6g}" for c, x in zip(w.coords, w.point))
    vals = "; ".join(f"{k} = {v}" for k, v in sorted(w.values.items()))
    return f"witness {w.kind}: ({pt})" + (f"; {vals}" if vals else "")


def failure_message(system, r: Result) -> str:
    """What a failing test case says: verdict, detail, witness, and the command that replays it."""
    parts = [f"{r.id} {r.verdict.value}: {r.detail}"]
    if r.witness is not None:
        parts.append(witness_text(r))
    parts.append(f"replay: certify run {system.spec_path} --only {r.id}")
    return "\n".join(parts)


def testsuite(system, results: list[Result], reproducible: bool = False) -> ET.Element:
    failures = sum(r.verdict in (Verdict.REFUTED, Verdict.UNKNOWN) for r in results)
    skipped = sum(r.verdict is Verdict.NOT_APPLICABLE for r in results)
    total = 0.0 if reproducible else sum(r.seconds for r in results)
    suite = ET.Element("testsuite", {"name": system.name, "tests": str(len(results)), "failures": str(failures),
                                     "errors": "0", "skipped": str(skipped), "time": f"{total:.3f}"})
    props = ET.SubElement(suite, "properties")
    ET.SubElement(props, "property", {"name": "spec", "value": _clean(system.spec_path)})
    ET.SubElement(props, "property", {"name": "spec_sha256", "value": system.spec_sha256})
    for r in results:
        seconds = 0.0 if reproducible else r.seconds
        case = ET.SubElement(suite, "testcase", {
            "classname": f"certify.{system.name}", "name": r.id, "time": f"{seconds:.3f}",
            "file": _clean(system.spec_path), "line": str(spec_line(system.spec.text, r.id))})
        cprops = ET.SubElement(case, "properties")
        ET.SubElement(cprops, "property", {"name": "verdict", "value": r.verdict.value})
        ET.SubElement(cprops, "property", {"name": "method", "value": "+".join(r.methods) or r.method})
        if r.certificate:
            ET.SubElement(cprops, "property", {"name": "certificate", "value": _clean(r.certificate)})
        title = OBLIGATIONS[r.id].title if r.id in OBLIGATIONS else r.id
        if r.verdict is Verdict.REFUTED:
            el = ET.SubElement(case, "failure", {"type": "REFUTED", "message": _clean(f"{title} REFUTED: {r.detail}")})
            el.text = _clean(failure_message(system, r))
        elif r.verdict is Verdict.UNKNOWN:
            el = ET.SubElement(case, "failure", {"type": "UNKNOWN", "message": _clean(f"{title} UNKNOWN: {r.detail}")})
            el.text = _clean(failure_message(system, r))
        elif r.verdict is Verdict.NOT_APPLICABLE:
            ET.SubElement(case, "skipped", {"message": _clean(f"not applicable: {r.detail}")})
    return suite


def to_xml(outputs, reproducible: bool = False) -> bytes:
    """The JUnit document for [(system, results), ...] as UTF-8 bytes (deterministic for fixed inputs)."""
    root = ET.Element("testsuites", {"name": "certify"})
    tests = failures = skipped = 0
    for system, results in outputs:
        suite = testsuite(system, results, reproducible)
        tests += int(suite.get("tests"))
        failures += int(suite.get("failures"))
        skipped += int(suite.get("skipped"))
        root.append(suite)
    root.set("tests", str(tests))
    root.set("failures", str(failures))
    root.set("errors", "0")
    root.set("skipped", str(skipped))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def write_junit(path: Path | str, outputs, reproducible: bool = False) -> Path:
    """Write the JUnit XML of [(system, results), ...] to `path` (folders are created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(to_xml(outputs, reproducible))
    return path
