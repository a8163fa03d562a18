"""The pipeline on the paper's systems and on the flat gripper: contact, plan and Brockett obligations.

Every PROVED passes through the kernel; the flat gripper's Smooth Contact Cover is REFUTED
with a witness the kernel re-checked.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from certify.kernel import CHECKERS, check_certificate
from certify.kernel import brockett as kb
from certify.kernel import complete as kcomplete
from certify.kernel import contact as kc
from certify.kernel import plans as kp
from certify.pipeline import RunOptions, run_system
from certify.system import load_system
from certify.verdict import Verdict

ROOT = Path(__file__).resolve().parents[2]
CHEAP = ("contact.complete", "plan.drive.realizes", "plan.drive.decrease", "plan.steer.decrease",
         "plan.done.decrease", "brockett.obstruction")
MINE = CHEAP + ("contact.smooth_cover",)
TABLE = {"contact.complete": ("interval", kcomplete.check_complete),
         "contact.smooth_cover": ("interval", kc.check_smooth_cover),
         "plan.drive.realizes": ("exact", kp.check_drive_realizes),
         "plan.drive.decrease": ("exact", kp.check_drive_decrease),
         "plan.steer.decrease": ("exact", kp.check_steer_decrease),
         "plan.done.decrease": ("exact", kp.check_done_decrease),
         "brockett.obstruction": ("interval", kb.check_obstruction)}


def test_the_kernel_table_holds_these_checkers():
    assert all(CHECKERS[oid, method] is fn for oid, (method, fn) in TABLE.items())


def run(path, only, tmp_path):
    system = load_system(path)
    options = RunOptions(only=only, proofs=tmp_path / "proofs", samples=2000)
    return system, {r.id: r for r in run_system(system, options)}


def test_unicycle_obligations_are_proved_through_the_kernel(tmp_path):
    system, results = run(ROOT / "systems" / "unicycle.toml", MINE, tmp_path)
    for oid in MINE:
        assert results[oid].verdict is Verdict.PROVED, (oid, results[oid].detail)
        assert "re-checked by the kernel" in results[oid].detail
        cert = json.loads((tmp_path / "proofs" / system.name / f"{oid}.json").read_bytes())
        assert cert["obligation"] == oid and cert["verdict"] == "PROVED"
        again = check_certificate(cert, Path(system.spec_path).read_bytes())
        assert again.status == "ACCEPTED", again.reason


@pytest.mark.parametrize("oid", CHEAP)
def test_beads_cheap_obligations_are_proved(tmp_path, oid):
    _, results = run(ROOT / "systems" / "beads.toml", (oid,), tmp_path)
    assert results[oid].verdict is Verdict.PROVED, results[oid].detail


@pytest.mark.slow
def test_beads_smooth_cover_is_proved(tmp_path):
    _, results = run(ROOT / "systems" / "beads.toml", ("contact.smooth_cover",), tmp_path)
    assert results["contact.smooth_cover"].verdict is Verdict.PROVED, results["contact.smooth_cover"].detail


def test_flat_gripper_is_refuted(tmp_path):
    _, results = run(ROOT / "systems" / "failing" / "beads_flat_gripper.toml", ("contact.smooth_cover",), tmp_path)
    r = results["contact.smooth_cover"]
    assert r.verdict is Verdict.REFUTED, r.detail
    assert r.witness is not None and r.witness.kind == "flat_contact"
    assert r.witness.coords == ("r", "t1", "t2")
    assert r.certificate is not None  # the kernel accepted the refutation certificate


def test_a_short_time_budget_leaves_the_cover_unknown(tmp_path):
    """--seconds bounds the engine: UNKNOWN naming the budget and the undecided boxes, no certificate.
    A budget of 0 s has run out at the engine's first look at the clock, however fast the machine."""
    system = load_system(ROOT / "systems" / "beads.toml")
    options = RunOptions(only=("contact.smooth_cover",), proofs=tmp_path / "proofs", samples=200, seconds=0.0)
    r = run_system(system, options)[0]
    assert r.verdict is Verdict.UNKNOWN, r.detail
    assert "CPU-time safety cap of 0 s" in r.detail and "undecided" in r.detail
    assert not (tmp_path / "proofs" / system.name / "contact.smooth_cover.json").exists()


def test_same_input_same_certificate_bytes(tmp_path):
    """Determinism: two runs write byte-identical certificates (contact.smooth_cover's bytes are
    compared in tests/unit/test_contact_budget.py::test_certificate_bytes_do_not_depend_on_the_chunk)."""
    system, _ = run(ROOT / "systems" / "unicycle.toml", ("brockett.obstruction",), tmp_path / "a")
    run(ROOT / "systems" / "unicycle.toml", ("brockett.obstruction",), tmp_path / "b")
    for oid in ("brockett.obstruction",):
        a = (tmp_path / "a" / "proofs" / system.name / f"{oid}.json").read_bytes()
        b = (tmp_path / "b" / "proofs" / system.name / f"{oid}.json").read_bytes()
        assert a == b
