"""`certify simulate`: the certification gate, --force labelling, exit codes and stable output."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from certify import certificates
from certify.automaton import gate
from certify.obligations import IDS
from tests.conftest import INVALID, PAPER


@pytest.fixture
def workspace(tmp_path):
    """A folder with systems/ (copies of the paper's specs) and an empty proofs/."""
    (tmp_path / "systems").mkdir()
    for name, path in PAPER.items():
        shutil.copy(path, tmp_path / "systems" / f"{name}.toml")
    (tmp_path / "proofs").mkdir()
    return tmp_path


def _write_certificates(root: Path, name: str, claim: dict | None = None, sha: str | None = None):
    from certify.system import load_system

    system = load_system(root / "systems" / f"{name}.toml")
    for oid in IDS:
        cert = certificates.envelope(system, oid, (claim or {}).get(oid, "PROVED"), "exact", {}, root)
        if sha is not None:
            cert["spec_sha256"] = sha
        certificates.write(certificates.certificate_path(root / "proofs", name, oid), cert)
    return system


class FakeKernel:
    """Accepts every certificate file with the claim written in it; records what it was asked."""

    def __init__(self):
        self.seen = []

    def __call__(self, path, root=None):
        from certify.kernel import KernelVerdict

        cert = json.loads(Path(path).read_text())
        self.seen.append(Path(path).name)
        return KernelVerdict(str(path), cert["system"], cert["obligation"], "ACCEPTED", cert["verdict"], "ok")


@pytest.fixture
def fake_kernel(monkeypatch):
    import certify.kernel as kernel
    fake = FakeKernel()
    monkeypatch.setattr(kernel, "check_file", fake)
    return fake


def _simulate(cli, root, name="unicycle", *extra):
    return cli("simulate", root / "systems" / f"{name}.toml", "--proofs", root / "proofs", "--runs", "3",
               "--no-figures", *extra)


def test_refuses_without_certificates(cli, workspace):
    run = _simulate(cli, workspace)
    assert run.exit_code == 1 and run.exception is None
    assert run.stdout == ""
    assert f"simulate refused: unicycle: {len(IDS)} of {len(IDS)} obligations" in run.stderr
    assert "navigation.morse (missing" in run.stderr and "--force" in run.stderr
    assert run.stderr.count("\n") == 1  # one message


def test_runs_when_every_obligation_is_certified(cli, workspace, fake_kernel):
    _write_certificates(workspace, "unicycle")
    run = _simulate(cli, workspace, "unicycle", "--json")
    assert run.exit_code == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["certified"] is True and out["label"] == "CERTIFIED" and out["runs"] == 3
    assert sorted(fake_kernel.seen) == sorted(f"{oid}.json" for oid in IDS)
    for key in ("success_rate", "left_free_space", "median_time", "p95_time", "max_switches", "zero_length_modes",
                "phi_increase_in_drive", "failures"):
        assert key in out


def test_a_refuted_obligation_refuses(cli, workspace, fake_kernel):
    _write_certificates(workspace, "unicycle", claim={"contact.complete": "REFUTED"})
    run = _simulate(cli, workspace)
    assert run.exit_code == 1
    assert f"1 of {len(IDS)}" in run.stderr and "contact.complete (the kernel accepted the claim REFUTED" in run.stderr


def test_a_stale_certificate_refuses(cli, workspace, fake_kernel):
    _write_certificates(workspace, "unicycle", sha="0" * 64)
    run = _simulate(cli, workspace)
    assert run.exit_code == 1 and "stale" in run.stderr
    assert fake_kernel.seen == []  # stale files never reach the kernel


def test_an_edited_spec_makes_certificates_stale(cli, workspace, fake_kernel):
    _write_certificates(workspace, "unicycle")
    spec = workspace / "systems" / "unicycle.toml"
    spec.write_text(spec.read_text().replace("steer_gain = 4.0", "steer_gain = 3.0"))
    run = _simulate(cli, workspace)
    assert run.exit_code == 1 and f"{len(IDS)} of {len(IDS)}" in run.stderr and "stale" in run.stderr


def test_certificates_for_another_system_do_not_count(workspace, fake_kernel):
    from certify.system import load_system

    _write_certificates(workspace, "beads")
    beads = load_system(workspace / "systems" / "beads.toml")
    for oid in IDS:  # move beads' certificates under the unicycle's name
        src = certificates.certificate_path(workspace / "proofs", "beads", oid)
        dst = certificates.certificate_path(workspace / "proofs", "unicycle", oid)
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(src, dst)
    unicycle = load_system(workspace / "systems" / "unicycle.toml")
    statuses = gate.certificate_statuses(unicycle, workspace / "proofs")
    assert not any(s.accepted for s in statuses)
    assert all("made for 'beads'" in s.reason for s in statuses)
    assert all(s.accepted for s in gate.certificate_statuses(beads, workspace / "proofs"))


def test_the_real_kernel_rejects_a_tampered_certificate(cli, workspace):
    from certify.system import load_system

    assert cli("run", workspace / "systems" / "unicycle.toml", "--proofs", workspace / "proofs",
               "--only", "inputs.full_steering_range").exit_code in (0, 3)
    system = load_system(workspace / "systems" / "unicycle.toml")
    path = certificates.certificate_path(workspace / "proofs", "unicycle", "inputs.full_steering_range")
    assert path.exists(), "the pipeline wrote no certificate for inputs.full_steering_range"
    ok = {s.obligation: s for s in gate.certificate_statuses(system, workspace / "proofs")}
    assert ok["inputs.full_steering_range"].accepted
    cert = json.loads(path.read_text())
    cert["verdict"] = "REFUTED" if cert["verdict"] == "PROVED" else "PROVED"
    path.write_bytes(certificates.canonical_bytes(cert))
    bad = {s.obligation: s for s in gate.certificate_statuses(system, workspace / "proofs")}
    assert not bad["inputs.full_steering_range"].accepted


def test_a_system_with_a_refuted_obligation_is_refused(cli, workspace):
    """U1 = [0, 1] refutes Full Steering Range; simulate must refuse and name it."""
    spec = workspace / "systems" / "norange.toml"
    spec.write_text(PAPER["unicycle"].read_text().replace("u1 = [-1.0, 1.0]", "u1 = [0.0, 1.0]")
                    .replace('name = "unicycle"', 'name = "norange"'))
    cli("run", spec, "--proofs", workspace / "proofs", "--only", "inputs.full_steering_range")
    run = cli("simulate", spec, "--proofs", workspace / "proofs", "--runs", "2", "--no-figures")
    assert run.exit_code == 1 and "inputs.full_steering_range (" in run.stderr


def test_force_runs_and_labels_everything_uncertified(cli, workspace):
    out = workspace / "pictures"
    run = cli("simulate", workspace / "systems" / "beads.toml", "--proofs", workspace / "proofs", "--runs", "2",
              "--horizon", "100", "--force", "--json", "--out", out)
    assert run.exit_code == 0, run.stderr
    summary = json.loads(run.stdout)
    assert summary["certified"] is False and summary["label"] == "UNCERTIFIED"
    assert len(summary["uncertified_obligations"]) == len(IDS)
    assert "UNCERTIFIED" in run.stderr
    svgs = sorted(out.glob("simulation-*.svg"))
    assert len(svgs) == 3 and all("UNCERTIFIED" in p.read_text() for p in svgs)
    assert all(Path(p).exists() for p in summary["figures"])


def test_below_the_bar_exits_one(cli, workspace):
    run = _simulate(cli, workspace, "unicycle", "--force", "--horizon", "0.01", "--json")
    assert run.exit_code == 1
    out = json.loads(run.stdout)
    assert out["success_rate"] == 0.0 and {f["reason"] for f in out["failures"]} == {"horizon reached"}
    assert all(len(f["start"]) == 3 for f in out["failures"])


def test_same_seed_same_bytes(cli, workspace):
    a = _simulate(cli, workspace, "beads", "--force", "--json", "--seed", "4", "--horizon", "60")
    b = _simulate(cli, workspace, "beads", "--force", "--json", "--seed", "4", "--horizon", "60")
    c = _simulate(cli, workspace, "beads", "--force", "--json", "--seed", "5", "--horizon", "60")
    assert a.exit_code == b.exit_code and a.stdout == b.stdout
    assert json.loads(a.stdout)["seed"] == 4 and a.stdout != c.stdout


def test_spec_errors_exit_two(cli, workspace):
    bad = sorted(INVALID.glob("*.toml"))
    assert bad, "no invalid specs"
    run = cli("simulate", bad[0], "--force", "--no-figures")
    assert run.exit_code == 2 and run.exception is None
    assert run.stdout == "" and run.stderr.startswith("certify: ")


def test_human_output(cli, workspace):
    run = _simulate(cli, workspace, "unicycle", "--force")
    assert run.exit_code == 0
    assert "unicycle [UNCERTIFIED]: 3/3 runs reached (n, d)" in run.stdout
