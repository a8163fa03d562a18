"""`certify run`: the JSON contract, exit codes, usage errors, and deterministic bytes.

Run in-process with click's CliRunner; one subprocess test checks that the bytes do not
depend on the interpreter's hash seed.  The content of the verdicts is not asserted here
(engines evolve); their consistency with the exit code and the certificates is.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import in_project

ROOT = Path(__file__).resolve().parents[2]
UNICYCLE = ROOT / "systems" / "unicycle.toml"
BEADS = ROOT / "systems" / "beads.toml"
# a seed-dependent sampling pass plus exact decisions; box budgets (not time) keep it short
SUBSET = ("--only", "inputs.full_driving_range", "--only", "navigation.destination", "--only", "navigation.morse",
          "--only", "contact.complete", "--max-boxes", "300", "--samples", "256")
QUICK = ("--only", "inputs.full_driving_range", "--only", "navigation.morse", "--only", "plan.drive.decrease",
         "--max-boxes", "300", "--samples", "256")
VERDICTS = {"PROVED", "REFUTED", "UNKNOWN", "NOT_APPLICABLE"}


def _expected_exit(obligations) -> int:
    verdicts = {o["verdict"] for o in obligations}
    return 1 if "REFUTED" in verdicts else 3 if "UNKNOWN" in verdicts else 0


def _check_object(obj, spec: Path, ids):
    import hashlib

    assert obj["spec_sha256"] == hashlib.sha256(spec.read_bytes()).hexdigest()
    assert [o["id"] for o in obj["obligations"]] == list(ids)
    for o in obj["obligations"]:
        assert {"id", "verdict", "method", "seconds", "detail", "witness", "certificate"} <= set(o)
        assert o["verdict"] in VERDICTS
        if o["verdict"] == "PROVED":
            assert o["certificate"] and Path(o["certificate"]).is_file()
        if o["verdict"] == "REFUTED":
            assert o["witness"] or o["certificate"]
        if o["witness"]:
            assert len(o["witness"]["point"]) == len(o["witness"]["coords"])
        if o["verdict"] == "UNKNOWN":
            assert o["detail"]  # the reason
    assert obj["exit_code"] == _expected_exit(obj["obligations"])


def _one(stdout: str) -> dict:
    """The one system of a `certify run --json` object (the same shape for one spec or many)."""
    obj = json.loads(stdout)
    assert {"systems", "exit_code", "system", "spec_sha256", "obligations"} == set(obj) and len(obj["systems"]) == 1
    assert obj["exit_code"] == obj["systems"][0]["exit_code"]
    # the contract of SPEC_FORMAT.md: one spec's keys at the top level
    assert {k: v for k, v in obj.items() if k != "systems"} == obj["systems"][0]
    return obj["systems"][0]


def _ids(args):
    return [args[i + 1] for i, a in enumerate(args) if a == "--only"]


@pytest.mark.parametrize("spec", [UNICYCLE, BEADS], ids=["unicycle", "beads"])
def test_json_follows_the_contract_and_the_exit_code_follows_the_verdicts(spec, cli, tmp_path):
    spec = in_project(tmp_path, spec)
    run = cli("run", spec, "--json", "--proofs", tmp_path / "proofs", *SUBSET)
    assert run.exception is None and "Traceback" not in run.stderr
    obj = _one(run.stdout)
    assert obj["system"] == spec.stem
    _check_object(obj, spec, _ids(SUBSET))
    assert run.exit_code == obj["exit_code"]


def test_reproducible_output_is_byte_identical_and_seed_dependent_only(cli, tmp_path):
    proofs, spec = tmp_path / "proofs", in_project(tmp_path, UNICYCLE)
    args = ("run", spec, "--json", "--reproducible", "--seed", "3", "--proofs", proofs, *SUBSET)
    first, second = cli(*args), cli(*args)
    assert first.stdout and first.stdout == second.stdout
    assert first.exit_code == second.exit_code
    assert all(o["seconds"] == 0.0 for o in _one(first.stdout)["obligations"])
    other = cli("run", spec, "--json", "--reproducible", "--seed", "4", "--proofs", proofs, *SUBSET)
    obj = _one(other.stdout)
    _check_object(obj, UNICYCLE, _ids(SUBSET))
    assert other.exit_code == obj["exit_code"]


def test_certificates_written_twice_are_byte_identical(cli, tmp_path):
    proofs, specs = tmp_path / "proofs", in_project(tmp_path, UNICYCLE, BEADS)
    only = ("--only", "structure.decoupled_obstacles", "--only", "inputs.full_driving_range",
            "--only", "navigation.destination", "--samples", "64")
    cli("run", *specs, "--json", "--proofs", proofs, *only)
    files = sorted(proofs.rglob("*.json"))
    assert files, "no certificate was written (the kernel accepted nothing)"
    before = {p: p.read_bytes() for p in files}
    for p in files:
        p.unlink()
    cli("run", *specs, "--json", "--proofs", proofs, *only)
    assert {p: p.read_bytes() for p in sorted(proofs.rglob("*.json"))} == before
    for data in before.values():
        obj = json.loads(data)
        canonical = (json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True) + "\n").encode()
        assert data == canonical


def test_two_specs_give_one_object_with_a_combined_exit_code(cli, tmp_path):
    run = cli("run", *in_project(tmp_path, UNICYCLE, BEADS), "--json", "--proofs", tmp_path / "proofs", "--only",
              "navigation.destination",
              "--samples", "64")
    obj = json.loads(run.stdout)
    one = json.loads(cli("run", in_project(tmp_path, UNICYCLE), "--json", "--proofs", tmp_path / "proofs", "--only",
                         "navigation.destination", "--samples", "64").stdout)
    assert set(obj) == {"systems", "exit_code"} and {"systems", "exit_code"} <= set(one)  # "systems" always

    def timeless(o):
        return {**o, "obligations": [{k: v for k, v in ob.items() if k != "seconds"} for ob in o["obligations"]]}

    assert timeless(one["systems"][0]) == timeless(obj["systems"][0])
    assert [s["system"] for s in obj["systems"]] == ["unicycle", "beads"]
    codes = [s["exit_code"] for s in obj["systems"]]
    expected = 1 if 1 in codes else 3 if 3 in codes else 0
    assert obj["exit_code"] == expected == run.exit_code


def test_table_output_names_every_obligation(cli, tmp_path):
    run = cli("run", in_project(tmp_path, BEADS), "--proofs", tmp_path / "proofs", "--only", "inputs.decoupled", "--only",
              "plan.done.decrease", "--samples", "64")
    assert "inputs.decoupled" in run.stdout and "plan.done.decrease" in run.stdout
    assert run.exit_code in (0, 1, 3)


@pytest.mark.parametrize("args, fragment", [
    (("--only", "navigation.morze"), "did you mean 'navigation.morse'"),
    (("--samples", "8"), "--samples"),
    (("--seed", "-1"), "--seed"),
    (("--seconds", "0"), "--seconds"),
])
def test_usage_errors_exit_2_without_running(args, fragment, cli, tmp_path):
    proofs = tmp_path / "proofs"
    run = cli("run", UNICYCLE, "--proofs", proofs, *args)
    assert run.exit_code == 2
    assert fragment in run.stderr and "Traceback" not in run.stderr
    assert not proofs.exists()


def test_two_specs_with_one_name_are_a_usage_error(cli, tmp_path):
    copy = tmp_path / "copy.toml"
    copy.write_bytes(UNICYCLE.read_bytes())
    run = cli("run", UNICYCLE, copy, "--proofs", tmp_path / "proofs")
    assert run.exit_code == 2 and "share the system name 'unicycle'" in run.stderr


def test_an_engine_crash_is_an_internal_error_exit_4(cli, tmp_path, monkeypatch):
    from certify import pipeline

    def boom(system, options):
        raise RuntimeError("simulated failure")

    monkeypatch.setattr(pipeline, "run_system", boom)
    run = cli("run", in_project(tmp_path, UNICYCLE), "--proofs", tmp_path / "proofs")
    assert run.exit_code == 4
    assert "internal error: RuntimeError: simulated failure" in run.stderr
    assert "Traceback" not in run.stderr


def test_an_engine_exception_inside_an_obligation_is_unknown_not_proved(cli, tmp_path, stub_search):
    def broken(system, ctx):
        raise ZeroDivisionError("engine bug")

    stub_search("inputs.full_driving_range", broken)
    run = cli("run", in_project(tmp_path, UNICYCLE), "--json", "--proofs", tmp_path / "proofs", "--only",
              "inputs.full_driving_range")
    item = _one(run.stdout)["obligations"][0]
    assert item["verdict"] == "UNKNOWN" and "engine error (ZeroDivisionError" in item["detail"]
    assert run.exit_code == 3
    assert not (tmp_path / "proofs" / "unicycle" / "inputs.full_driving_range.json").exists()


def _wall_clock_figures(obj, path="") -> list[str]:
    """Every nonzero "seconds" anywhere in a JSON object (what --reproducible must zero)."""
    found = []
    if isinstance(obj, dict):
        for key, value in obj.items():
            if key == "seconds" and value not in (0, 0.0):
                found.append(f"{path}/{key}")
            found += _wall_clock_figures(value, f"{path}/{key}")
    elif isinstance(obj, list):
        for i, value in enumerate(obj):
            found += _wall_clock_figures(value, f"{path}/{i}")
    return found


def _without_wall_clock(data: bytes) -> bytes:
    def scrub(obj):
        if isinstance(obj, dict):
            return {k: (0.0 if k == "seconds" else scrub(v)) for k, v in obj.items()}
        if isinstance(obj, list):
            return [scrub(v) for v in obj]
        return obj

    return json.dumps(scrub(json.loads(data)), indent=2).encode()


def test_reproducible_json_holds_no_wall_clock_figure(cli, tmp_path):
    run = cli("run", in_project(tmp_path, BEADS), "--json", "--reproducible", "--proofs", tmp_path / "proofs", *SUBSET)
    assert _wall_clock_figures(json.loads(run.stdout)) == []


def test_bytes_do_not_depend_on_the_hash_seed(tmp_path):
    """Two interpreters with different PYTHONHASHSEED print the same JSON (wall-clock figures aside)."""
    outputs = []
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        proc = subprocess.run([sys.executable, "-m", "certify.cli", "run", str(in_project(tmp_path, BEADS)), "--json",
                               "--reproducible",
                               "--seed", "3", "--proofs", str(tmp_path / "proofs"), *QUICK],
                              capture_output=True, env=env, cwd=tmp_path, timeout=1200)
        assert proc.returncode in (0, 1, 3), proc.stderr.decode()[-2000:]
        outputs.append(_without_wall_clock(proc.stdout))
    assert outputs[0] and outputs[0] == outputs[1]


@pytest.mark.slow
@pytest.mark.parametrize("spec", [UNICYCLE, BEADS], ids=["unicycle", "beads"])
def test_full_run_is_reproducible(spec, tmp_path):
    outputs = []
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        proc = subprocess.run([sys.executable, "-m", "certify.cli", "run", str(in_project(tmp_path, spec)), "--json",
                               "--reproducible",
                               "--seed", "3", "--max-boxes", "20000", "--seconds", "1000",
                               "--proofs", str(tmp_path / "proofs")], capture_output=True, env=env, timeout=3000)
        outputs.append(_without_wall_clock(proc.stdout))
    assert outputs[0] == outputs[1]
    from certify.obligations import IDS

    _check_object(_one(outputs[0]), spec, IDS)
