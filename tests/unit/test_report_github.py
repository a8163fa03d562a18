"""GitHub workflow commands: ::error for REFUTED, ::warning for UNKNOWN, pointing at the spec line."""

from __future__ import annotations

from pathlib import Path

from certify.obligations.registry import IDS
from certify.report.github import annotation_path, annotations, escape_data, escape_property
from certify.report.locations import spec_line
from certify.system import load_system
from certify.verdict import Result, Verdict, Witness

ROOT = Path(__file__).resolve().parents[2]


def test_annotations_for_refuted_and_unknown_only():
    system = load_system(ROOT / "systems" / "unicycle.toml")
    results = [Result(oid, Verdict.PROVED, "exact", "ok", 0.0) for oid in IDS]
    results[1] = Result("inputs.decoupled", Verdict.REFUTED, "exact", "delta(0, 0.5) = 1 != 0", 0.0,
                        witness=Witness((0.0, 0.5), ("u0", "u1"), "coupled_inputs", {}))
    results[6] = Result("navigation.morse", Verdict.UNKNOWN, "interval", "budget: 100% done\nmore", 0.0)
    results[7] = Result("contact.complete", Verdict.NOT_APPLICABLE, "none", "n/a", 0.0)
    lines = annotations([(system, results)], cwd=ROOT)
    assert len(lines) == 2
    err, warn = lines
    text = system.spec.text
    path = annotation_path(system.spec_path, ROOT)
    assert path == "systems/unicycle.toml"
    assert err.startswith(f"::error file={path},line={spec_line(text, 'inputs.decoupled')},title=")
    assert text.splitlines()[spec_line(text, "inputs.decoupled") - 1].startswith("delta")
    assert "u1 = 0.5" in err and "--only inputs.decoupled" in err
    assert warn.startswith(f"::warning file={path},line={spec_line(text, 'navigation.morse')},")
    assert text.splitlines()[spec_line(text, "navigation.morse") - 1].startswith("k = ")
    # One physical line per annotation: newlines and percent signs are escaped.
    assert "\n" not in warn and "100%25 done%0Amore" in warn
    assert "title=unicycle%3A navigation.morse UNKNOWN::" in warn


def test_escaping_follows_the_workflow_command_rules():
    assert escape_data("a%b\r\nc:d,e") == "a%25b%0D%0Ac:d,e"
    assert escape_property("a%b\nc:d,e") == "a%25b%0Ac%3Ad%2Ce"


def test_annotation_path_is_relative_to_the_checkout(tmp_path):
    spec = tmp_path / "systems" / "x.toml"
    assert annotation_path(str(spec), tmp_path) == "systems/x.toml"
    assert annotation_path("systems/x.toml", tmp_path) == "systems/x.toml"


def test_spec_line_points_at_the_relevant_key_or_table():
    text = (ROOT / "systems" / "beads.toml").read_text()
    lines = text.splitlines()
    assert lines[spec_line(text, "structure.decoupled_obstacles") - 1].startswith("obstacles")
    assert lines[spec_line(text, "contact.smooth_cover") - 1].startswith("branches")
    assert lines[spec_line(text, "plan.drive.realizes") - 1].startswith("[plans.drive]")
    uni = (ROOT / "systems" / "unicycle.toml").read_text()
    assert uni.splitlines()[spec_line(uni, "structure.decoupled_obstacles") - 1] == "[body.sphere_world]"
    assert spec_line("", "navigation.morse") == 1
