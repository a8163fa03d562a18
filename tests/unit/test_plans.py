"""The plan obligations: exact identities re-derived by the kernel; known-false plans are refuted."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from certify import certificates
from certify.kernel import check_certificate
from certify.kernel import plans as kp
from certify.obligations import plans
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
IDS = {"plan.drive.realizes": (plans.search_drive_realizes, kp.check_drive_realizes),
       "plan.drive.decrease": (plans.search_drive_decrease, kp.check_drive_decrease),
       "plan.steer.decrease": (plans.search_steer_decrease, kp.check_steer_decrease),
       "plan.done.decrease": (plans.search_done_decrease, kp.check_done_decrease)}


def kernel(system, oid, ev):
    cert = certificates.envelope(system, oid, ev.claim, ev.method, ev.certificate, ROOT)
    return check_certificate(cert, Path(system.spec_path).read_bytes())


def variant(tmp_path, old: str, new: str, base: str = "unicycle"):
    text = (ROOT / "systems" / f"{base}.toml").read_text()
    assert old in text
    path = tmp_path / f"{base}_variant.toml"
    path.write_text(text.replace(old, new))
    return load_system(path)


@pytest.mark.parametrize("oid", sorted(IDS))
def test_paper_plans_are_proved_through_the_kernel(paper_systems, oid):
    for system in paper_systems.values():
        ev = IDS[oid][0](system)
        assert ev.claim == "PROVED", ev.reason
        verdict = kernel(system, oid, ev)
        assert verdict.status == "ACCEPTED" and verdict.verdict == "PROVED", verdict.reason


def test_drive_identity_failure_is_refuted(tmp_path):
    system = variant(tmp_path, 'u0 = "v"', 'u0 = "2*v"')  # delta = u0 = 2 v, not v
    ev = plans.search_drive_realizes(system)
    assert ev.claim == "REFUTED" and ev.certificate["kind"] == "identity"
    assert kernel(system, "plan.drive.realizes", ev).verdict == "REFUTED"


def test_drive_input_leaving_U_is_refuted(tmp_path):
    system = variant(tmp_path, 'drive_gain = 1.0', 'drive_gain = 2.0', base="beads")  # u1 = v leaves [-1, 1]
    ev = plans.search_drive_realizes(system)
    assert ev.claim == "REFUTED" and ev.certificate["kind"] == "u1"
    verdict = kernel(system, "plan.drive.realizes", ev)
    assert verdict.status == "ACCEPTED" and verdict.verdict == "REFUTED"
    # the PROVED form of the same claim is rejected
    bad = type(ev)("exact", "PROVED", "", certificate={"pieces": 1})
    assert kernel(system, "plan.drive.realizes", bad).status == "REJECTED"
    assert kernel(system, "plan.drive.decrease", type(ev)("exact", "PROVED", "", certificate={
        "projection": "log", "pieces": 1})).status == "REJECTED"


def test_decrease_rejects_the_wrong_projection(unicycle):
    ev = plans.search_drive_decrease(unicycle)
    bad = type(ev)("exact", "PROVED", "", certificate=dict(ev.certificate, projection="phi"))
    assert kernel(unicycle, "plan.drive.decrease", bad).status == "REJECTED"


def test_steer_needs_decoupled_inputs():
    system = load_system(ROOT / "systems" / "failing" / "coupled_inputs.toml")
    assert plans.search_steer_decrease(system).claim is None
    forged = plans.search_steer_decrease(load_system(ROOT / "systems" / "unicycle.toml"))
    verdict = kernel(system, "plan.steer.decrease", forged)
    assert verdict.status == "REJECTED" and "decoupled" in verdict.reason


def test_steer_rejects_the_wrong_plan(unicycle):
    ev = plans.search_steer_decrease(unicycle)
    bad = type(ev)("exact", "PROVED", "", certificate={"plan": "done"})
    assert kernel(unicycle, "plan.steer.decrease", bad).status == "REJECTED"


@settings(max_examples=80, deadline=None)
@given(st.lists(st.fractions(-5, 5, max_denominator=20), min_size=1, max_size=5),
       st.fractions(-2, 2, max_denominator=16), st.fractions(0, 2, max_denominator=16))
def test_poly_range_encloses_sampled_values(coeffs, lo, width):
    p = {(e,): c for e, c in enumerate(coeffs) if c}
    hi = lo + width
    r_lo, r_hi = kp.poly_range(p, lo, hi)
    for j in range(9):
        v = lo + width * Fraction(j, 8)
        value = sum(c * v ** e for (e,), c in p.items())
        assert r_lo <= value <= r_hi
