"""certify.check_system, check_certificates and simulate give what `certify run | check | simulate` give.

The comparisons run the command line in-process and the API on the same spec, seed and
budgets, each in its own folder, and compare the reproducible JSON object and the bytes of
the certificates; the obligations are the exact and sampled ones, so the runs stay short.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

import certify
from certify.obligations import IDS
from tests.conftest import in_project

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "systems").rglob("*.toml"))
CHEAP = ("structure.decoupled_obstacles", "inputs.decoupled", "inputs.full_steering_range",
         "inputs.full_driving_range", "navigation.destination", "plan.drive.realizes")
SAMPLES = 256


def _cli_json(cli, spec: Path, folder: Path, monkeypatch) -> dict:
    monkeypatch.chdir(folder)
    args = ["run", in_project(folder, spec), "--json", "--reproducible", "--samples", str(SAMPLES), "--seed", "1"]
    for oid in CHEAP:
        args += ["--only", oid]
    run = cli(*args)
    assert run.exception is None and run.exit_code in (0, 1, 3), run.stderr
    obj = json.loads(run.stdout)
    assert obj["exit_code"] == run.exit_code
    one = {k: v for k, v in obj.pop("systems")[0].items()}
    assert one == obj  # one spec: the contract's keys at the top level, the same object under "systems"
    return obj


def _certificates(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted((folder / "proofs").rglob("*"))
            if p.is_file()}


@pytest.mark.parametrize("spec", SHIPPED, ids=lambda p: p.stem)
def test_the_api_and_the_cli_give_the_same_json_and_certificates(spec, cli, tmp_path, monkeypatch):
    (tmp_path / "cli").mkdir()
    (tmp_path / "api").mkdir()
    expected = _cli_json(cli, spec, tmp_path / "cli", monkeypatch)
    monkeypatch.chdir(tmp_path / "api")
    report = certify.check_system(certify.load_spec(in_project(tmp_path / "api", spec)), only=list(CHEAP), seed=1,
                                  samples=SAMPLES)
    assert report.to_json(reproducible=True) == expected
    assert report.exit_code == expected["exit_code"]
    assert [r.id for r in report.results] == list(CHEAP)
    assert _certificates(tmp_path / "api") == _certificates(tmp_path / "cli")
    assert _certificates(tmp_path / "api")  # something was certified


def test_a_dict_gives_the_verdicts_of_its_file(cli, tmp_path, monkeypatch):
    """Same verdicts, methods, details, witnesses and facts; only the spec's hash (and file) differ."""
    spec = ROOT / "systems" / "failing" / "coupled_inputs.toml"
    (tmp_path / "cli").mkdir()
    (tmp_path / "api").mkdir()
    expected = _cli_json(cli, spec, tmp_path / "cli", monkeypatch)
    monkeypatch.chdir(tmp_path / "api")
    system = certify.spec_from_dict(tomllib.loads(spec.read_text()))
    got = certify.check_system(system, only=CHEAP, seed=1, samples=SAMPLES).to_json(reproducible=True)
    assert got["spec_sha256"] == system.spec_sha256 != expected["spec_sha256"]
    assert {k: v for k, v in got.items() if k != "spec_sha256"} == \
        {k: v for k, v in expected.items() if k != "spec_sha256"}
    assert "REFUTED" in {o["verdict"] for o in got["obligations"]}
    written = tmp_path / "api" / "proofs" / system.name / "spec.toml"
    assert tomllib.loads(written.read_text()) == tomllib.loads(spec.read_text())
    monkeypatch.chdir(tmp_path)
    run = cli("check", "api/proofs")
    assert run.exit_code == 0, run.stdout
    verdicts = certify.check_certificates(tmp_path / "api" / "proofs")
    assert verdicts and {v.status for v in verdicts} == {"ACCEPTED"}
    assert len(verdicts) == sum(o["verdict"] in ("PROVED", "REFUTED") for o in got["obligations"])


def test_check_certificates_is_certify_check(cli, tmp_path, monkeypatch):
    proofs = ROOT / "tests" / "conformance" / "fixtures" / "proofs"
    some = sorted(proofs.rglob("*.json"))[:3] if proofs.is_dir() else []
    target = some[0] if some else ROOT / "proofs" / "unicycle" / "inputs.decoupled.json"
    run = cli("check", "--json", target)
    listed = json.loads(run.stdout)["certificates"]
    # the JSON of `certify check` lists each verdict's fields but the witness (the run's JSON shows it)
    assert [{k: x for k, x in v.__dict__.items() if k != "witness"} for v in certify.check_certificates(target)] == listed
    with pytest.raises(FileNotFoundError, match="no such file or folder"):
        certify.check_certificates(tmp_path / "absent")
    with pytest.raises(FileNotFoundError, match="no certificate files found"):
        certify.check_certificates(tmp_path)


@pytest.fixture(scope="module")
def unicycle():
    return certify.load_spec(ROOT / "systems" / "unicycle.toml")


def test_a_spec_outside_the_project_is_refused_like_the_cli(unicycle, tmp_path):
    with pytest.raises(ValueError, match="outside"):
        certify.check_system(unicycle, only="inputs.decoupled", proofs=tmp_path / "proofs")
    assert not (tmp_path / "proofs").exists()


def test_arguments_are_checked_with_one_clear_message(unicycle, tmp_path):
    with pytest.raises(ValueError, match=r"only='navigation\.mores': unknown obligation id \(did you mean "
                                         r"'navigation\.morse'\?\)"):
        certify.check_system(unicycle, only="navigation.mores", proofs=tmp_path / "proofs")
    with pytest.raises(ValueError, match="samples=8: must be an integer between 16 and 10000000"):
        certify.check_system(unicycle, samples=8, proofs=tmp_path / "proofs")
    with pytest.raises(ValueError, match="seed=-1"):
        certify.check_system(unicycle, seed=-1, proofs=tmp_path / "proofs")
    with pytest.raises(TypeError, match="needs a System .* got str"):
        certify.check_system("systems/unicycle.toml")
    assert not (tmp_path / "proofs").exists()  # nothing ran, nothing was written


def test_a_report_is_indexed_by_obligation_id(tmp_path):
    unicycle = certify.load_spec(in_project(tmp_path, ROOT / "systems" / "unicycle.toml"))
    report = certify.check_system(unicycle, only="inputs.decoupled", proofs=tmp_path / "proofs")
    assert report["inputs.decoupled"] is report.results[0]
    assert list(report) == list(report.results) and len(report) == 1
    with pytest.raises(KeyError, match="was not checked in this run"):
        report["navigation.morse"]
    with pytest.raises(KeyError, match="did you mean 'navigation.morse'"):
        report["navigation.mors"]
    assert "inputs.decoupled: PROVED" in repr(report)


def test_simulate_refuses_an_uncertified_system_with_the_cli_message(unicycle, cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = cli("simulate", ROOT / "systems" / "unicycle.toml", "--runs", "5", "--no-figures")
    assert run.exit_code == 1
    (line,) = run.stderr.strip().splitlines()
    with pytest.raises(RuntimeError) as info:
        certify.simulate(unicycle, runs=5, seed=0)
    assert str(info.value) == line.removeprefix("certify: ")
    assert f"simulate refused: unicycle: {len(IDS)} of {len(IDS)} obligations" in str(info.value)


def test_forced_simulation_is_the_cli_s_labelled_uncertified(unicycle, cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = cli("simulate", ROOT / "systems" / "unicycle.toml", "--runs", "4", "--seed", "2", "--horizon", "20",
              "--force", "--json", "--no-figures")
    expected = json.loads(run.stdout)
    summary = certify.simulate(unicycle, runs=4, seed=2, horizon=20, force=True)
    assert summary == expected
    assert summary["label"] == "UNCERTIFIED" and summary["runs"] == 4
    assert not (tmp_path / "reports").exists()  # pictures only where `figures` says


@pytest.mark.slow
def test_a_certified_system_simulates_as_the_cli_does(unicycle, cli, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    run = cli("simulate", "systems/unicycle.toml", "--runs", "20", "--json", "--no-figures")
    assert run.exit_code == 0, run.stderr
    assert certify.simulate(certify.load_spec("systems/unicycle.toml"), runs=20, seed=0) == json.loads(run.stdout)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["unicycle", "beads"])
def test_every_obligation_gives_the_cli_json(name, cli, tmp_path, monkeypatch):
    """Every obligation, with box budgets (not time) deciding, as the CLI's own full reproducibility test runs them."""
    spec = ROOT / "systems" / f"{name}.toml"
    for side in ("cli", "api"):
        (tmp_path / side).mkdir()
    monkeypatch.chdir(tmp_path / "cli")
    run = cli("run", spec, "--json", "--reproducible", "--seed", "3", "--max-boxes", "20000", "--seconds", "1000")
    expected = json.loads(run.stdout)
    monkeypatch.chdir(tmp_path / "api")
    report = certify.check_system(certify.load_spec(spec), seed=3, seconds=1000, max_boxes=20000)
    assert report.to_json(reproducible=True) == expected
    assert _certificates(tmp_path / "api") == _certificates(tmp_path / "cli")
