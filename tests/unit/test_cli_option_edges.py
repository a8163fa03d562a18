"""Options at their edges: an empty --name or --junit is a usage error (not silently the default or nothing),
and an --only id given twice is checked and shown once."""

import json
from pathlib import Path

from tests.conftest import certify_cli, in_project

ROOT = Path(__file__).resolve().parents[2]


def _project(tmp_path: Path) -> Path:
    in_project(tmp_path, ROOT / "systems" / "unicycle.toml")
    return tmp_path


_certify = certify_cli


def test_empty_name_and_junit_are_usage_errors_that_write_nothing(tmp_path):
    project = _project(tmp_path)
    for args, key in ((("sweep", "systems/unicycle.toml", "--name", ""), "--name"),
                      (("run", "systems/unicycle.toml", "--junit", ""), "--junit")):
        out = _certify(project, *args, "--only", "navigation.destination")
        assert out.returncode == 2 and key in out.stderr and "Traceback" not in out.stderr, out.stderr
    assert sorted(p.name for p in project.iterdir()) == ["systems"]


def test_an_only_id_given_twice_runs_once(tmp_path):
    project = _project(tmp_path)
    out = _certify(project, "run", "systems/unicycle.toml", "--only", "navigation.destination", "--only",
                   "inputs.decoupled", "--only", "navigation.destination", "--json")
    assert out.returncode == 0, out.stderr
    assert [o["id"] for o in json.loads(out.stdout)["obligations"]] == ["navigation.destination", "inputs.decoupled"]


def test_a_usage_error_is_one_line_naming_the_option(tmp_path):
    project = _project(tmp_path)
    for args, word in ((("run", "systems/unicycle.toml", "--seconds", "nan"), "--seconds"),
                       (("run", "systems/unicycle.toml", "--bogus"), "--bogus"),
                       (("frobnicate",), "frobnicate")):
        out = _certify(project, *args)
        lines = out.stderr.strip().splitlines()
        assert out.returncode == 2 and len(lines) == 1 and word in lines[0] and "--help" in lines[0], out.stderr
    assert sorted(p.name for p in project.iterdir()) == ["systems"]
    bare = _certify(project)
    assert bare.returncode == 2 and "Commands:" in bare.stderr  # no arguments: the help
    helped = _certify(project, "run", "--help")
    assert helped.returncode == 0 and "Usage:" in helped.stdout
