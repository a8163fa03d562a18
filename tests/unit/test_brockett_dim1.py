"""brockett.obstruction with dim B = 1: the half-space witness v . c delta <= 0 on N x U, checked by the kernel.

Two specs the search was not written around: a body on a line pushed one way only (a witness exists), the same
body pushed both ways (none of this form exists: the image holds (0, +-eps) exactly), and a bead on a circle out
of the gripper's reach (c = 0 near (n, d)).  Verdicts are checked against a direct minimisation of the distance
from the witness velocity to f(N x U) with scipy, and the certificates against tampering.
"""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize

from certify import certificates
from certify.kernel import check_certificate
from certify.obligations import brockett
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
SPECS = ROOT / "tests" / "specs" / "brockett"
LINE, BEAD = SPECS / "line_pusher.toml", SPECS / "circle_bead.toml"


def kernel(system, evidence):
    cert = certificates.envelope(system, "brockett.obstruction", "PROVED", "interval", evidence, ROOT)
    return check_certificate(cert, Path(system.spec_path).read_bytes())


def _variant(tmp_path, old: str, new: str) -> Path:
    text = LINE.read_text()
    assert old in text
    path = tmp_path / "variant.toml"
    path.write_text(text.replace(old, new, 1))
    return path


def _closest(f, w, lo, hi, starts: int = 40) -> float:
    """min over the box [lo, hi] of |w - f(z)|, multi-start L-BFGS-B (an independent estimate, from above)."""
    rng = np.random.default_rng(7)
    best = math.inf
    for z0 in rng.uniform(lo, hi, size=(starts, len(lo))):
        res = minimize(lambda z: float(np.sum((w - f(z)) ** 2)), z0, bounds=list(zip(lo, hi)), method="L-BFGS-B")
        best = min(best, math.sqrt(res.fun))
    return best


def test_a_body_pushed_one_way_on_a_line_has_a_certified_witness():
    system = load_system(LINE)
    ev = brockett.search_obstruction(system)
    assert ev.claim == "PROVED", ev.reason
    assert ev.certificate["v"] == ["-1"] and "halfspace_tree" in ev.certificate  # it can push, not pull
    assert kernel(system, ev.certificate).status == "ACCEPTED"
    # independent: the closest point of f(N x U) to (0, -eps) is at distance >= eps (s' = u1, x' = cos(s) u0)
    r = float(Fraction(ev.certificate["radius"]))
    lo, hi = [0.3 - r, 0.5 - r, 0.0, -1.0], [0.3 + r, 0.5 + r, 1.0, 1.0]
    for eps in (0.1, 0.01):
        gap = _closest(lambda z: np.array([z[3], math.cos(z[0]) * z[2]]), np.array([0.0, -eps]), lo, hi)
        assert gap >= eps - 1e-9 and gap <= eps + 1e-6  # attained at u = 0


def test_two_steering_coordinates_and_a_body_on_a_line(tmp_path):
    """dim S = 2 (yaw, pitch), dim B = 1: the witness has two zero steering entries and the tree covers U1 x U1."""
    path = tmp_path / "variant.toml"
    path.write_text(LINE.read_text().replace('coords = ["s"]\nspace = "circle"', 'coords = ["yaw", "pitch"]\nspace = "torus"')
                    .replace("u1 = [-1.0, 1.0]", "u1 = [[-1.0, 1.0], [-0.5, 0.5]]")
                    .replace('c = ["cos(s)"]', 'c = ["cos(yaw) * cos(pitch)"]').replace("nest = [0.3]", "nest = [0.3, 0.2]")
                    .replace('u1 = "0"', 'u1 = ["0", "0"]'))
    system = load_system(path)
    ev = brockett.search_obstruction(system)
    assert ev.claim == "PROVED", ev.reason
    assert ev.certificate["v"] == ["-1"] and ev.detail["velocity"] == [0.0, 0.0, -0.1]
    assert kernel(system, ev.certificate).status == "ACCEPTED"


def test_a_body_pushed_both_ways_has_no_witness_of_this_form(tmp_path):
    system = load_system(_variant(tmp_path, "u0 = [0.0, 1.0]", "u0 = [-1.0, 1.0]"))
    ev = brockett.search_obstruction(system)
    assert ev.claim is None and ev.certificate is None
    assert "no half-space witness" in ev.reason and "both signs" in ev.reason
    # independent: (0, +-eps) is f((n, d), (+-eps / cos n, 0)) exactly, so no velocity (0, eps v) is a witness
    for v in (1.0, -1.0):
        u0 = 0.1 * v / math.cos(0.3)
        assert abs(u0) <= 1 and math.cos(0.3) * u0 == pytest.approx(0.1 * v)


def test_a_bead_on_a_circle_out_of_reach_has_a_certified_witness():
    system = load_system(BEAD)
    ev = brockett.search_obstruction(system)
    assert ev.claim == "PROVED", ev.reason
    assert kernel(system, ev.certificate).status == "ACCEPTED"
    # independent: c = bump(DIST(r - t) / eps) is 0 on the box (DIST > eps there), so t' = 0 and (0, eps v) is at eps
    r = float(Fraction(ev.certificate["radius"]))
    grid = np.linspace(-r, r, 41)
    dist = np.array([[2 - 2 * math.cos(math.pi / 2 + a - b) for a in grid] for b in grid])
    assert dist.min() > 0.05


def test_the_half_space_certificate_is_rejected_when_tampered(tmp_path):
    system = load_system(LINE)
    good = brockett.search_obstruction(system).certificate
    wrong_way = dict(good, v=["1"])                     # x' = cos(s) u0 > 0 is in the image
    zero = dict(good, v=["0"])
    wide = dict(good, radius="2")
    no_leaf = dict(good, halfspace_tree=[])
    extra = dict(good, mu="1/2")
    split_wrong = dict(good, halfspace_tree=[9, "d", "d"])  # coordinate 9 does not exist
    for bad in (wrong_way, zero, wide, no_leaf, extra, split_wrong):
        assert kernel(system, bad).status == "REJECTED", bad
    # the spec read by the kernel, not the certificate: a spec that lets the pusher pull rejects the same evidence
    both = load_system(_variant(tmp_path, "u0 = [0.0, 1.0]", "u0 = [-1.0, 1.0]"))
    assert kernel(both, good).status == "REJECTED"
