"""brockett.obstruction: the witness velocity's distance to the image, checked by the kernel."""

from __future__ import annotations

from pathlib import Path

from certify import certificates
from certify.kernel import check_certificate
from certify.obligations import brockett

ROOT = Path(__file__).resolve().parents[2]


def kernel(system, evidence):
    cert = certificates.envelope(system, "brockett.obstruction", "PROVED", "interval", evidence, ROOT)
    return check_certificate(cert, Path(system.spec_path).read_bytes())


def test_unicycle_sideways_velocity(unicycle):
    ev = brockett.search_obstruction(unicycle)
    assert ev.claim == "PROVED", ev.reason
    assert ev.certificate["v"] == ["0", "1"]  # (-sin n, cos n) at n = 0
    assert ev.detail["velocity"][0] == 0.0 and ev.detail["distance_bound"] > 0
    assert kernel(unicycle, ev.certificate).status == "ACCEPTED"


def test_beads_opposite_bead_velocities(beads):
    ev = brockett.search_obstruction(beads)
    assert ev.claim == "PROVED", ev.reason
    assert ev.certificate["v"] == ["1", "-1"]  # (0, eps, -eps): the arm is far from both beads
    assert kernel(beads, ev.certificate).status == "ACCEPTED"


def test_rejects_a_velocity_along_the_contact(unicycle):
    ev = brockett.search_obstruction(unicycle)
    bad = dict(ev.certificate, v=["1", "0"])  # c(n, d) itself is in the image
    verdict = kernel(unicycle, bad)
    assert verdict.status == "REJECTED" and "not certified" in verdict.reason


def test_rejects_a_too_large_neighbourhood_or_margin(unicycle):
    ev = brockett.search_obstruction(unicycle)
    assert kernel(unicycle, dict(ev.certificate, radius="1", tree=["d"])).status == "REJECTED"
    assert kernel(unicycle, dict(ev.certificate, mu="2")).status == "REJECTED"
    assert kernel(unicycle, dict(ev.certificate, mu="0")).status == "REJECTED"
