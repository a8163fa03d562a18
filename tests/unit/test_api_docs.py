"""docs/api.md: its worked example runs as written (doctest) and the verdicts it shows are the ones it gets.

The example builds the unicycle world from a dict, proves three obligations at k = 4,
reads the witness of the spurious minimum at k = 3, and replays the certificates with
the kernel; here it runs in a fresh folder, and `certify check` (the command line) then
accepts every certificate it wrote.
"""

from __future__ import annotations

import doctest
import json
import os
import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[2] / "docs" / "api.md"
BLOCK = re.compile(r"^```pycon\n(.*?)^```", re.S | re.M)


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    """Run every pycon block of docs/api.md in one namespace, in a fresh folder: (results, folder, names, output)."""
    folder = tmp_path_factory.mktemp("api_doc")
    source = "\n".join(BLOCK.findall(DOC.read_text()))
    test = doctest.DocTestParser().get_doctest(source, {}, "docs/api.md", str(DOC), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    out: list[str] = []
    here = os.getcwd()
    os.chdir(folder)
    try:
        results = runner.run(test, out=out.append, clear_globs=False)
    finally:
        os.chdir(here)
    return results, folder, test.globs, "".join(out)


def test_the_example_runs_as_written(example):
    results, _, _, report = example
    assert results.attempted >= 15
    assert results.failed == 0, report


def test_the_verdicts_are_those_the_text_shows(example):
    _, _, names, _ = example
    assert [(r.id, r.verdict.value) for r in names["report"].results] == [
        ("inputs.decoupled", "PROVED"), ("navigation.destination", "PROVED"), ("navigation.morse", "PROVED")]
    morse = names["refuted"]["navigation.morse"]
    assert morse.verdict.value == "REFUTED" and morse.witness.kind == "minimum"
    assert names["refuted"].exit_code == 1 and names["report"].exit_code == 0


def test_certify_check_accepts_the_certificates_the_api_wrote(example, cli):
    _, folder, _, _ = example
    here = os.getcwd()
    os.chdir(folder)
    try:
        run = cli("check", "--json", "proofs")
    finally:
        os.chdir(here)
    assert run.exit_code == 0, run.stdout
    obj = json.loads(run.stdout)
    assert obj["checked"] == 4 and obj["rejected"] == 0
    assert {c["status"] for c in obj["certificates"]} == {"ACCEPTED"}
    specs = {json.loads((folder / c["path"]).read_text())["spec_path"] for c in obj["certificates"]}
    assert specs == {"proofs/unicycle/spec.toml", "proofs/unicycle-k3/spec.toml"}


def test_a_changed_dict_makes_the_old_certificates_stale(example, tmp_path):
    """The written spec is what the kernel hashes: tampering with it is caught as a stale certificate."""
    import shutil

    import certify

    _, folder, _, _ = example
    copy = tmp_path / "proofs"
    shutil.copytree(folder / "proofs", copy)
    spec = copy / "unicycle" / "spec.toml"
    spec.write_text(spec.read_text().replace("k = 4", "k = 5"))
    statuses = {v.obligation: v.status for v in certify.check_certificates(copy / "unicycle")}
    assert set(statuses.values()) == {"STALE"} and len(statuses) == 3
