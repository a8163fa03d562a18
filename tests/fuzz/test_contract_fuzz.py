"""The error contract under fuzzing: spec mutants and certificate mutants (issue 16).

Spec mutants go through the real loader in-process: each either builds a System or
raises one SpecError whose single line names the file; nothing else may escape, and no
payload is ever executed.  A few valid mutants then run through `certify run`
(in-process): exit 0-3, or a clean 2 that writes nothing, never a traceback, and files
only under --proofs.  Certificate mutants go through the kernel's check_file: it never
raises and never accepts a changed claim.

The default suite runs a small, derandomised sample; the campaign (`-m slow`, any
`--hypothesis-seed`) runs thousands, with `certify` in real processes.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from certify.kernel import canonical_bytes, check_file
from certify.spec import SpecError
from certify.system import load_system
from tests.fuzz.strategies import CANARY, ROOT, certificate_mutants, spec_mutants
from tests.unit.test_reliability_expr import hang_guard

QUICK = dict(deadline=None, database=None, derandomize=True, suppress_health_check=list(HealthCheck))
CAMPAIGN = dict(deadline=None, database=None, suppress_health_check=list(HealthCheck))
ONLY = ("--only", "structure.decoupled_obstacles")
# certificates the kernel checks in milliseconds (the shipped contact.smooth_cover and unicycle morse take seconds)
CERTIFICATES = ["beads/navigation.morse", "beads/navigation.boundary", "beads/contact.complete",
                "beads/brockett.obstruction", "beads/plan.drive.decrease", "beads/inputs.full_driving_range",
                "unicycle/navigation.boundary", "unicycle/navigation.destination", "unicycle/plan.steer.decrease",
                "torus_interior_maximum/navigation.morse"]


def _files(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*") if p.is_file()}


def _write(tmp: Path, text: str) -> Path:
    path = tmp / "systems" / "mutant.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    return path


def assert_loader_contract(tmp: Path, text: str, description: str):
    """Load one mutant: a System or one clean SpecError. Returns the System or None."""
    path = _write(tmp, text)
    try:
        with hang_guard():
            return load_system(path)
    except SpecError as err:
        message = str(err)
        assert message.startswith(str(path)), (description, message)
        assert "\n" not in message and "Traceback" not in message, (description, message)
        return None
    except Exception as exc:  # noqa: BLE001 - anything else breaks the contract
        raise AssertionError(f"{type(exc).__name__}: {exc} (replay: {description})") from exc
    finally:
        assert not any(Path(p).exists() for p in (CANARY, tmp / CANARY, ROOT / CANARY)), description


@settings(max_examples=120, **QUICK)
@given(mutant=spec_mutants())
def test_spec_mutants_load_or_fail_cleanly(mutant, tmp_path_factory):
    name, text, description = mutant
    assert_loader_contract(tmp_path_factory.mktemp("spec"), text, description)


def assert_run_contract(cli, tmp: Path, text: str, description: str):
    path = _write(tmp, text)
    before = _files(tmp)
    with hang_guard():
        run = cli("run", path, *ONLY, "--proofs", tmp / "proofs", "--json")
    assert run.exception is None, f"{type(run.exception).__name__}: {run.exception} (replay: {description})"
    assert run.exit_code in (0, 1, 2, 3), (run.exit_code, run.stderr, description)
    assert "Traceback" not in run.stderr + run.stdout, description
    written = _files(tmp) - before
    assert all(p.is_relative_to(tmp / "proofs") for p in written), (written, description)
    if run.exit_code == 2:
        assert not written and run.stderr.count("\n") == 1, (run.stderr, description)
    else:
        verdicts = {o["verdict"] for o in json.loads(run.stdout)["obligations"]}
        assert verdicts <= {"PROVED", "REFUTED", "UNKNOWN", "NOT_APPLICABLE"}, description


@settings(max_examples=25, **QUICK)
@given(mutant=spec_mutants())
def test_spec_mutants_through_certify_run(mutant, tmp_path_factory, cli):
    name, text, description = mutant
    assert_run_contract(cli, tmp_path_factory.mktemp("run"), text, description)


@pytest.fixture(scope="module")
def shipped_project(tmp_path_factory) -> tuple[Path, dict]:
    """A copy of systems/ and of the quick certificates of proofs/, and the certificates as objects."""
    project = tmp_path_factory.mktemp("project")
    shutil.copytree(ROOT / "systems", project / "systems")
    certs = {}
    for name in CERTIFICATES:
        source = ROOT / "proofs" / f"{name}.json"
        certs[name] = json.loads(source.read_bytes())
        assert check_file(source).status == "ACCEPTED", name  # the mutants start from accepted certificates
    return project, certs


def assert_kernel_contract(project: Path, name: str, cert, original: dict, description: str, raw: bytes | None = None):
    path = project / "proofs" / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        data = raw if raw is not None else canonical_bytes(cert)
    except (TypeError, ValueError):
        return
    path.write_bytes(data)
    with hang_guard():
        verdict = check_file(path)
    assert verdict.status in ("ACCEPTED", "REJECTED", "STALE"), description
    if verdict.status == "ACCEPTED":
        assert isinstance(cert, dict), description
        for key in ("system", "obligation", "verdict", "spec_sha256"):
            assert cert.get(key) == original[key], f"accepted a changed {key} (replay: {description})"


@settings(max_examples=80, **QUICK)
@given(data=st.data())
def test_certificate_mutants_never_change_an_accepted_claim(shipped_project, data):
    certificate_case(shipped_project, data)


def certificate_case(shipped_project, data):
    project, certs = shipped_project
    name, cert, description = data.draw(certificate_mutants(certs))
    assert_kernel_contract(project, name, cert, certs[name], description)


@settings(max_examples=30, **QUICK)
@given(data=st.data())
def test_damaged_certificate_bytes_are_rejected(shipped_project, data):
    project, certs = shipped_project
    name = data.draw(st.sampled_from(sorted(certs)))
    raw = canonical_bytes(certs[name])
    pos = data.draw(st.integers(min_value=0, max_value=len(raw) - 1))
    how = data.draw(st.sampled_from(["truncate", "flip", "insert"]))
    damaged = (raw[:pos] if how == "truncate" else raw[:pos] + bytes([raw[pos] ^ 0x01]) + raw[pos + 1:]
               if how == "flip" else raw[:pos] + b" " + raw[pos:])
    description = f"{name}: {how} at byte {pos}"
    assert_kernel_contract(project, name, None, certs[name], description, raw=damaged)
    verdict = check_file(project / "proofs" / f"{name}.json")
    if damaged != raw:
        changed_claim = True
        try:
            obj = json.loads(damaged)
            changed_claim = any(obj.get(k) != certs[name][k] for k in ("system", "obligation", "verdict"))
        except (ValueError, AttributeError, UnicodeDecodeError):
            pass
        assert verdict.status != "ACCEPTED" or not changed_claim, description


# the campaign: many more mutants, and `certify` in real processes -------------------------------
@pytest.mark.slow
@settings(max_examples=2000, **CAMPAIGN)
@given(mutant=spec_mutants())
def test_campaign_spec_mutants_load_or_fail_cleanly(mutant, tmp_path_factory):
    name, text, description = mutant
    assert_loader_contract(tmp_path_factory.mktemp("spec"), text, description)


@pytest.mark.slow
@settings(max_examples=150, **CAMPAIGN)
@given(mutant=spec_mutants())
def test_campaign_spec_mutants_through_a_real_process(mutant, tmp_path_factory):
    name, text, description = mutant
    tmp = tmp_path_factory.mktemp("proc")
    path = _write(tmp, text)
    before = _files(tmp)
    done = subprocess.run([sys.executable, "-m", "certify.cli", "run", str(path), *ONLY, "--only", "inputs.decoupled",
                           "--proofs", str(tmp / "proofs"), "--json"], capture_output=True, text=True,
                          cwd=tmp, timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode in (0, 1, 2, 3), (done.returncode, done.stderr[-2000:], description)
    assert "Traceback" not in done.stderr, (done.stderr[-2000:], description)
    written = _files(tmp) - before
    assert all(p.is_relative_to(tmp / "proofs") for p in written), (written, description)
    if done.returncode == 2:
        assert not written, description
    assert not (tmp / CANARY).exists(), description


@pytest.mark.slow
@settings(max_examples=1500, **CAMPAIGN)
@given(data=st.data())
def test_campaign_certificate_mutants(shipped_project, data):
    certificate_case(shipped_project, data)
