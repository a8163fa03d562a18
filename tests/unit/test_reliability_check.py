"""Issue 16, `certify check` on hostile folders: every odd file is REJECTED, nothing blocks or grows.

A NUL byte in spec_path, a certificate that is a symlink to /dev/zero or a FIFO, a spec
that is a FIFO, a certificate linked in from another project: each is one REJECTED (or
STALE) line, and the rest of the folder is still checked.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from certify.kernel import canonical_bytes, check_file
from tests.conftest import PAPER
from tests.unit.test_reliability_expr import hang_guard

OBLIGATIONS = ("structure.decoupled_obstacles", "inputs.decoupled")


def make_project(tmp_path: Path, cli, description: str | None = None) -> Path:
    """tmp_path/systems/unicycle.toml and its certificates for two quick obligations; returns proofs/."""
    spec = tmp_path / "systems" / "unicycle.toml"
    spec.parent.mkdir(parents=True)
    text = PAPER["unicycle"].read_text()
    if description is not None:
        text = text.replace('description = "', f'description = "{description} ', 1)
    spec.write_text(text)
    only = [a for oid in OBLIGATIONS for a in ("--only", oid)]
    run = cli("run", spec, *only, "--proofs", tmp_path / "proofs")
    assert run.exit_code == 0, run.stderr
    return tmp_path / "proofs"


def statuses(cli, folder: Path) -> tuple[int, list[str]]:
    with hang_guard():
        run = cli("check", folder, "--json")
    assert run.exception is None and "Traceback" not in run.stderr
    return run.exit_code, [c["status"] for c in json.loads(run.stdout)["certificates"]]


def test_a_nul_byte_in_spec_path_is_rejected_and_the_rest_is_checked(tmp_path, cli):
    proofs = make_project(tmp_path, cli)
    path = proofs / "unicycle" / f"{OBLIGATIONS[0]}.json"
    cert = json.loads(path.read_text())
    cert["spec_path"] = "systems/uni\0cycle.toml"
    path.write_bytes(canonical_bytes(cert))
    code, found = statuses(cli, proofs)
    assert code == 1 and sorted(found) == ["ACCEPTED", "REJECTED"]
    assert "not a relative POSIX path" in check_file(path).reason


@pytest.mark.parametrize("kind", ["dev_zero", "fifo"])
def test_a_certificate_that_is_not_a_regular_file_is_rejected(tmp_path, cli, kind):
    proofs = make_project(tmp_path, cli)
    path = proofs / "unicycle" / "navigation.morse.json"
    if kind == "dev_zero":
        if not Path("/dev/zero").exists():
            pytest.skip("no /dev/zero")
        path.symlink_to("/dev/zero")
    else:
        os.mkfifo(path)
    code, found = statuses(cli, proofs)
    assert code == 1 and found.count("ACCEPTED") == 2 and found.count("REJECTED") == 1
    assert "not a regular file" in check_file(path).reason


@pytest.mark.parametrize("kind", ["fifo", "symlink_loop"])
def test_a_spec_that_is_not_a_regular_file_is_rejected(tmp_path, cli, kind):
    proofs = make_project(tmp_path, cli)
    spec = tmp_path / "systems" / "unicycle.toml"
    spec.unlink()
    os.mkfifo(spec) if kind == "fifo" else spec.symlink_to(spec)
    code, found = statuses(cli, proofs)
    assert code == 1 and found == ["REJECTED", "REJECTED"]
    reason = check_file(proofs / "unicycle" / f"{OBLIGATIONS[0]}.json").reason
    assert ("not a regular file" if kind == "fifo" else "cannot resolve") in reason


def test_an_oversized_certificate_is_rejected_without_reading_it_all(tmp_path, cli, monkeypatch):
    import certify.kernel as kernel

    proofs = make_project(tmp_path, cli)
    path = proofs / "unicycle" / f"{OBLIGATIONS[0]}.json"
    monkeypatch.setattr(kernel, "MAX_CERTIFICATE_BYTES", path.stat().st_size - 1)
    assert "larger than" in check_file(path).reason


def test_a_certificate_linked_from_another_project_is_checked_against_this_projects_spec(tmp_path, cli):
    other = make_project(tmp_path / "other", cli, description="another layout")
    mine = make_project(tmp_path / "mine", cli)
    target = other / "unicycle" / f"{OBLIGATIONS[0]}.json"
    link = mine / "unicycle" / f"{OBLIGATIONS[0]}.json"
    link.unlink()
    link.symlink_to(target)
    assert check_file(target).status == "ACCEPTED"  # valid in its own project
    verdict = check_file(link)
    assert verdict.status == "STALE"  # this project's spec has other bytes


def test_a_shipped_certificate_still_checks(root):
    assert check_file(root / "proofs" / "unicycle" / f"{OBLIGATIONS[0]}.json").status == "ACCEPTED"
