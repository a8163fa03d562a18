"""Certificates outside a folder named proofs: run says how to check them (the --root it prints works), and
certify check --root that is no folder is a usage error (exit 2), not a rejection."""

import shlex
from pathlib import Path

from tests.conftest import certify_cli, in_project

ROOT = Path(__file__).resolve().parents[2]


_certify = certify_cli


def test_run_into_another_folder_says_how_to_check_it(tmp_path):
    in_project(tmp_path, ROOT / "systems" / "unicycle.toml")
    out = _certify(tmp_path, "run", "systems/unicycle.toml", "--only", "navigation.destination", "--proofs", "mine",
                   "-q")
    assert out.returncode == 0, out.stderr
    note = out.stderr.strip().splitlines()[-1]
    assert "not in a folder named proofs" in note
    command = shlex.split(note.split("`")[1])
    assert command[:3] == ["certify", "check", "mine"]
    plain = _certify(tmp_path, "check", "mine")
    assert plain.returncode == 1 and "--root" in plain.stdout
    told = _certify(tmp_path, *command[1:])
    assert told.returncode == 0 and "1 accepted, 0 rejected" in told.stdout
    again = _certify(tmp_path, "run", "systems/unicycle.toml", "--only", "navigation.destination", "-q")
    assert again.returncode == 0 and "note" not in again.stderr  # proofs/: nothing to say


def test_check_root_that_is_no_folder_is_a_usage_error(tmp_path):
    (tmp_path / "file").write_text("x\n")
    for root in ("nope", "file"):
        out = _certify(tmp_path, "check", str(ROOT / "proofs" / "unicycle"), "--root", root)
        assert out.returncode == 2 and "--root" in out.stderr and root in out.stderr and "Traceback" not in out.stderr
