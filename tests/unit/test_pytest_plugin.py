"""The pytest plugin: one item per obligation (len(IDS)) per spec under systems/, failing exactly when an obligation is not PROVED."""

from __future__ import annotations

from pathlib import Path

import pytest

from certify.obligations.registry import IDS

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parents[2]
FAST = ("--certify-samples=64", "--certify-seconds=3600", "--certify-max-boxes=20000", "-p", "no:cacheprovider")


def _spec(pytester, name: str, text: str, folder: str = "systems") -> Path:
    path = pytester.path / folder / f"{name}.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def _unicycle(**changes) -> str:
    text = (ROOT / "systems" / "unicycle.toml").read_text()
    for old, new in changes.items():
        text = text.replace(old, new)
    return text


@pytest.fixture(autouse=True, scope="module")
def _engines_loaded(tmp_path_factory):
    """Import every engine the pipeline loads lazily, once, before the in-process runs.

    pytester restores sys.modules after each inline run; extension modules (python-flint)
    cannot be imported a second time in one process, so they must be loaded before.
    """
    from certify.pipeline import RunOptions, run_system
    from certify.system import load_system

    run_system(load_system(ROOT / "systems" / "unicycle.toml"),
               RunOptions(samples=64, seconds=0.5, max_boxes=2000, write=False, proofs=tmp_path_factory.mktemp("p")))


GAMMA_BAD = {"k = 4": 'k = 4\ngamma = "(x - 3.5)^2 + y^2 - 1"', 'name = "unicycle"': 'name = "gamma_bad"'}


def test_each_spec_under_systems_yields_one_item_per_obligation(pytester):
    _spec(pytester, "unicycle", _unicycle())
    _spec(pytester, "beads", (ROOT / "systems" / "beads.toml").read_text(), "systems/paper")
    _spec(pytester, "ignored", _unicycle(), "elsewhere")
    result = pytester.runpytest("--collect-only", "-q", *FAST)
    lines = [l for l in result.outlines if "::" in l]
    assert len(lines) == 2 * len(IDS)
    for oid in IDS:
        assert f"systems/unicycle.toml::{oid}" in lines
        assert f"systems/paper/beads.toml::{oid}" in lines
    assert not any("elsewhere" in l for l in lines)


def test_a_refuted_spec_fails_its_item_with_the_witness(pytester):
    _spec(pytester, "bad", _unicycle(**GAMMA_BAD))
    # In a fresh process: the plugin is found through its pytest11 entry point.
    result = pytester.runpytest_subprocess("-k", "navigation.boundary or navigation.destination", *FAST)
    result.assert_outcomes(passed=1, failed=1)
    out = result.stdout.str()
    assert "navigation.boundary REFUTED: gamma = " in out
    assert "witness gamma_negative: (x = " in out
    assert "replay: certify run systems/bad.toml --only navigation.boundary" in out


# A box budget of 20 leaves navigation.morse UNKNOWN (the budget runs out) on the unicycle.
STARVED = (*FAST, "--certify-max-boxes=20")


def test_unknown_fails_unless_xfail_is_asked_for(pytester):
    _spec(pytester, "unicycle", _unicycle())
    plain = pytester.runpytest("-k", "morse or decoupled_obstacles", *STARVED)
    plain.assert_outcomes(passed=1, failed=1)
    assert "navigation.morse UNKNOWN: " in plain.stdout.str()
    soft = pytester.runpytest("-k", "morse or decoupled_obstacles", "--certify-unknown=xfail", *STARVED)
    soft.assert_outcomes(passed=1, xfailed=1)


def test_xfail_can_be_set_in_the_ini_file(pytester):
    _spec(pytester, "unicycle", _unicycle())
    pytester.makeini("[pytest]\ncertify_unknown = xfail\n")
    result = pytester.runpytest("-k", "morse", *STARVED)
    result.assert_outcomes(xfailed=1)


def test_a_spec_error_fails_collection_with_its_one_line_message(pytester):
    _spec(pytester, "broken", _unicycle(**{"k = 4": "k = 0"}))
    result = pytester.runpytest(*FAST)
    assert result.ret != 0
    out = result.stdout.str()
    assert "systems/broken.toml:" in out and "[navigation] k=0" in out
    assert "Traceback" not in out and "SpecCollectionError" not in out
    result.assert_outcomes(errors=1)


def test_pipeline_runs_once_per_file(pytester, monkeypatch):
    _spec(pytester, "unicycle", _unicycle())
    import certify.pipeline

    calls = []
    real = certify.pipeline.run_system

    def counting(system, options):
        calls.append(options.only)
        return real(system, options)

    monkeypatch.setattr(certify.pipeline, "run_system", counting)
    result = pytester.runpytest("-k", "inputs", *FAST)
    result.assert_outcomes(passed=3)
    assert calls == [("inputs.decoupled", "inputs.full_steering_range", "inputs.full_driving_range")]


def test_junitxml_records_each_obligation(pytester):
    _spec(pytester, "bad", _unicycle(**GAMMA_BAD))
    result = pytester.runpytest("-k", "navigation.boundary or navigation.destination",
                                f"--junitxml={pytester.path / 'out.xml'}", *FAST)
    result.assert_outcomes(passed=1, failed=1)
    xml = (pytester.path / "out.xml").read_text()
    assert 'name="navigation.boundary"' in xml and "REFUTED" in xml
    assert 'name="verdict" value="PROVED"' in xml


@pytest.mark.parametrize("folder", ["tests", "tests/specs", "tests/fixtures/systems"])
def test_toml_files_outside_the_systems_folder_are_not_collected(pytester, folder):
    _spec(pytester, "x", _unicycle(), folder)
    result = pytester.runpytest("--collect-only", "-q", *FAST)
    assert "::" not in result.stdout.str()


def test_a_deeper_systems_folder_is_collected_when_named(pytester):
    _spec(pytester, "x", _unicycle(), "tests/fixtures/systems")
    (pytester.path / "tests" / "test_something.py").write_text("def test_one():\n    pass\n")
    for arg in ("tests/fixtures/systems", "tests/fixtures/systems/x.toml"):
        result = pytester.runpytest("--collect-only", "-q", arg, *FAST)
        assert sum("x.toml::" in l for l in result.outlines) == len(IDS)
    # Naming a folder of Python tests above it does not reach in.
    result = pytester.runpytest("--collect-only", "-q", "tests", *FAST)
    assert "x.toml" not in result.stdout.str() and "test_something.py::test_one" in result.stdout.str()


@pytest.mark.parametrize("arg", ["specs", "specs/", "specs/lab.toml", "specs/lab.toml::navigation.morse"])
def test_a_spec_or_a_folder_of_specs_named_on_the_command_line_is_collected(pytester, arg):
    _spec(pytester, "lab", _unicycle(), "specs")
    result = pytester.runpytest("--collect-only", "-q", arg, *FAST)
    lines = [l for l in result.outlines if "lab.toml::" in l]
    assert len(lines) == (1 if "::" in arg else len(IDS)), result.outlines


def test_a_toml_file_named_anywhere_is_collected(pytester):
    _spec(pytester, "lab", _unicycle(), "tests/fixtures")
    (pytester.path / "tests" / "test_something.py").write_text("def test_one():\n    pass\n")
    result = pytester.runpytest("--collect-only", "-q", "tests/fixtures/lab.toml", *FAST)
    assert sum("lab.toml::" in l for l in result.outlines) == len(IDS)


def test_the_spec_folders_are_an_ini_option(pytester):
    _spec(pytester, "lab", _unicycle(), "specs/lab")
    _spec(pytester, "other", _unicycle(), "systems")
    pytester.makeini("[pytest]\ncertify_specs =\n    specs\n")
    result = pytester.runpytest("--collect-only", "-q", *FAST)
    assert sum("specs/lab/lab.toml::" in l for l in result.outlines) == len(IDS)
    assert not any("other.toml" in l for l in result.outlines)  # the default folder is replaced, not added to


@pytest.mark.parametrize("args", [(), ("systems/",)], ids=["no-args", "systems"])
def test_a_known_false_spec_is_an_expected_failure_with_its_witness(pytester, args):
    # with "systems/" and no ini file, pytest's rootdir is systems/ itself
    _spec(pytester, "bad", _unicycle(**GAMMA_BAD), "systems/failing")
    result = pytester.runpytest(*args, "-rx", "-k", "navigation.boundary or navigation.destination or refuted", *FAST)
    result.assert_outcomes(passed=2, xfailed=1)
    out = result.stdout.str()
    assert "navigation.boundary REFUTED: gamma = " in out and "witness gamma_negative: (x = " in out
    assert not (pytester.path / "proofs").exists()  # a known-false spec's certificates are not kept


def test_a_known_false_spec_that_is_not_refuted_fails(pytester):
    _spec(pytester, "good", _unicycle(), "systems/failing")
    result = pytester.runpytest("-k", "inputs or refuted", *FAST)
    result.assert_outcomes(passed=3, failed=1)
    out = result.stdout.str()
    assert "must be REFUTED" in out and "inputs.decoupled PROVED" in out


def test_the_known_false_folders_are_an_ini_option(pytester):
    _spec(pytester, "bad", _unicycle(**GAMMA_BAD), "systems/wrong")
    pytester.makeini("[pytest]\ncertify_refuted =\n    systems/wrong\n")
    result = pytester.runpytest("-k", "navigation.boundary", *FAST)
    result.assert_outcomes(xfailed=1)
