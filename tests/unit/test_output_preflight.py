"""Outputs that could not be written are found before any work: a folder at a certificate's, report's,
picture's or sweep file's path, or a file where a folder must be, is one message naming it and exit code 2,
and nothing is written (no certificate, no variant, no summary)."""

from pathlib import Path

import pytest

from certify.faults import outputs_problem
from tests.conftest import certify_cli, in_project

ROOT = Path(__file__).resolve().parents[2]


def _project(tmp_path: Path) -> Path:
    in_project(tmp_path, ROOT / "systems" / "unicycle.toml")
    return tmp_path


_certify = certify_cli


def _files(project: Path) -> set[str]:
    return {p.relative_to(project).as_posix() for p in project.rglob("*") if p.is_file()}


def test_a_read_only_file_is_refused_only_where_it_is_written_in_place(tmp_path, monkeypatch):
    """Certificates, reports and variants are replaced by rename (and only when their bytes change): a read-only
    one is fine; pictures and sweep summaries are written in place."""
    import os

    target = tmp_path / "a.json"
    target.write_text("{}\n")
    monkeypatch.setattr(os, "access", lambda path, mode: False)  # as a user without write permission on it
    assert outputs_problem([(target, "--proofs")]) is None
    assert outputs_problem([(target, "--out")], in_place=True) == f"--out {target}: not writable"


def test_report_keeps_no_root_rule(tmp_path):
    """certify report wrote reports for specs outside the working project before the outputs check; it still
    does (only certify run refuses them, since certify check would reject their certificates)."""
    from certify.cli import UsageFailure, _check_outputs
    from certify.system import load_system

    system = load_system(ROOT / "systems" / "unicycle.toml")  # outside tmp_path
    proofs = tmp_path / "proofs"
    _check_outputs([system], proofs, None, files=[(tmp_path / "reports" / "unicycle.html", "-o")], root=False)
    with pytest.raises(UsageFailure, match="outside"):
        _check_outputs([system], proofs, None)


def test_outputs_problem_names_the_file_and_leaves_nothing_behind(tmp_path):
    (tmp_path / "taken").mkdir()
    (tmp_path / "plain").write_text("x\n")
    assert outputs_problem([(tmp_path / "a" / "b.json", "--x"), (tmp_path / "c.json", "--x")]) is None
    assert outputs_problem([(tmp_path / "taken", "--x")]) == f"--x {tmp_path / 'taken'}: is a folder"
    why = outputs_problem([(tmp_path / "plain" / "b.json", "--y")])
    assert why.startswith(f"--y {tmp_path / 'plain'}: ") and "is not a folder" in why and "b.json" in why
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plain", "taken"]  # no probe left, nothing created


def test_a_folder_at_a_later_certificate_path_stops_the_run_before_any_certificate(tmp_path):
    project = _project(tmp_path)
    (project / "proofs" / "unicycle" / "navigation.morse.json").mkdir(parents=True)
    before = _files(project)
    out = _certify(project, "run", "systems/unicycle.toml", "-q")
    assert out.returncode == 2, out.stderr
    assert "proofs/unicycle/navigation.morse.json: is a folder" in out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert _files(project) == before  # navigation.destination, checked first, wrote nothing either


def test_only_the_certificates_of_the_obligations_asked_for_are_checked(tmp_path):
    project = _project(tmp_path)
    (project / "proofs" / "unicycle" / "navigation.morse.json").mkdir(parents=True)
    out = _certify(project, "run", "systems/unicycle.toml", "-q", "--only", "navigation.destination")
    assert out.returncode == 0, out.stderr
    assert (project / "proofs" / "unicycle" / "navigation.destination.json").is_file()


def test_a_folder_at_the_report_path_stops_the_report_before_the_run(tmp_path):
    project = _project(tmp_path)
    (project / "reports" / "unicycle.html").mkdir(parents=True)
    out = _certify(project, "report", "systems/unicycle.toml", "-o", "reports")
    assert out.returncode == 2, out.stderr
    assert "-o reports/unicycle.html: is a folder" in out.stderr
    assert not (project / "proofs").exists()


def test_a_file_where_the_pictures_folder_must_be_stops_simulate(tmp_path):
    project = _project(tmp_path)
    (project / "reports").write_text("a file\n")
    out = _certify(project, "simulate", "systems/unicycle.toml", "--runs", "2", "--force")
    assert out.returncode == 2, out.stderr
    assert "reports is not a folder" in out.stderr and "Traceback" not in out.stderr
    out = _certify(project, "simulate", "systems/unicycle.toml", "--runs", "2", "--force", "--out", "reports/x")
    assert out.returncode == 2 and "--out reports/x" in out.stderr


@pytest.mark.parametrize("blocker", ["sweeps", "sweeps/unicycle/unicycle-1.toml", "proofs/unicycle-0"])
def test_sweep_outputs_are_checked_before_any_variant_is_written(tmp_path, blocker):
    project = _project(tmp_path)
    path = project / blocker
    path.parent.mkdir(parents=True, exist_ok=True)
    if blocker.endswith(".toml"):
        path.mkdir()
    else:
        path.write_text("a file\n")
    before = _files(project)
    out = _certify(project, "sweep", "systems/unicycle.toml", "--grid", "navigation.k=3,4",
                   "--only", "navigation.destination")
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert _files(project) == before
