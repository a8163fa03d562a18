"""A refutation's witness must lie in B, not merely in the free space.

On a plane with [body] bounds B is the free space inside them; with [body] component it is the component of d.  The
world: obstacles 1 - y^2 and -(x^2 - 1)((x - 5)^2 - 1), so the free space is [-1, 1]^2 and [4, 6] x [-1, 1], and c =
(cos s, sin(s) bump(x - 3)), whose second entry vanishes exactly for x >= 4.  With bounds [-2, 2]^2 B is the first
square, where Complete Contact holds (the kernel accepts a PROVED certificate); the "stuck" refutation on a segment in
the second square (c_2 = 0 there and D_x phi changes sign) refutes nothing about B and is REJECTED.  With bounds
[-2, 7] x [-2, 2] both squares are B and the same refutation is ACCEPTED; with `component = "destination"` it is
REJECTED (the segment is not in d's component).
"""

from __future__ import annotations

import hashlib

import pytest

from certify.kernel import check_certificate
from certify.kernel.boxes import CertError
from certify.kernel.domain import witness_in_b
from certify.kernel.spec import read_spec
from tests.conformance.test_progress import ONE_DISK

SPHERE = """[body.sphere_world]
workspace = { center = [0.0, 0.0], radius = 2.0 }
robot_radius = 0.0
disks = [{ center = [-0.6, 0.0], radius = 0.4 }]
"""
WORLD = (ONE_DISK.replace(SPHERE, 'obstacles = ["1 - y^2", "-(x^2 - 1)*((x - 5)^2 - 1)"]\nbounds = BOUNDS\nCOMPONENT\n')
         .replace('c = ["cos(s)", "sin(s)"]', 'c = ["cos(s)", "sin(s)*bump(x - 3)"]')
         .replace("destination = [1.0, 0.0]", "destination = [0.0, 0.0]"))
assert "BOUNDS" in WORLD and "bump" in WORLD and "destination = [0.0, 0.0]" in WORLD
STUCK = {"moving": 0, "segment": {"lo": ["41/10", "1/2"], "hi": ["59/10", "1/2"]}}


def _spec(bounds: str, component: bool = False) -> bytes:
    return WORLD.replace("BOUNDS", bounds).replace("COMPONENT", 'component = "destination"' if component else "").encode()


def _check(spec: bytes, verdict: str, evidence: dict):
    cert = {"format": 1, "certify_version": "0.1.0", "system": "one_disk", "spec_path": "systems/outside.toml",
            "spec_sha256": hashlib.sha256(spec).hexdigest(), "obligation": "contact.complete", "method": "interval",
            "verdict": verdict, "evidence": evidence}
    return check_certificate(cert, spec)


def test_a_stuck_segment_past_the_bounds_refutes_nothing():
    spec = _spec("[[-2, 2], [-2, 2]]")
    proved = {"probes": [{"s": "0"}, {"s": "157/100"}], "kappa2": "1/2",
              "domain": {"lo": ["-2", "-2"], "hi": ["2", "2"]}, "tree": ["p"]}
    assert _check(spec, "PROVED", proved).status == "ACCEPTED"
    verdict = _check(spec, "REFUTED", STUCK)
    assert verdict.status == "REJECTED" and "not inside [body] bounds" in verdict.reason, verdict.reason


def test_the_same_segment_inside_the_bounds_refutes():
    verdict = _check(_spec("[[-2, 7], [-2, 2]]"), "REFUTED", STUCK)
    assert verdict.status == "ACCEPTED", verdict.reason


def test_with_component_the_segment_is_not_known_to_be_in_b():
    verdict = _check(_spec("[[-3, 8], [-2, 2]]", component=True), "REFUTED", STUCK)
    assert verdict.status == "REJECTED" and "component" in verdict.reason, verdict.reason


@pytest.mark.parametrize("bounds,component,region,ok", [
    ("[[-2, 2], [-2, 2]]", False, ((0, 0), (0, 0)), True),
    ("[[-2, 2], [-2, 2]]", False, ((5, 5), (0, 0)), False),
    ("[[-2, 2], [-2, 2]]", False, ((1, 3), (0, 0)), False),   # a box reaching past a face
    ("[[-2, 7], [-2, 2]]", False, ((5, 5), (0, 0)), True),
    ("[[-3, 8], [-2, 2]]", True, ((0, 0), (0, 0)), False),    # every witness, with component
])
def test_witness_in_b(bounds, component, region, ok):
    from fractions import Fraction

    spec = read_spec(_spec(bounds, component))
    box = tuple((Fraction(lo), Fraction(hi)) for lo, hi in region)
    if ok:
        witness_in_b(spec, box, "flat")
    else:
        with pytest.raises(CertError):
            witness_in_b(spec, box, "flat")


def test_a_heading_probe_needs_c_periodic_in_the_heading():
    """contact.complete takes a probe heading (a branch value, any rational) as a point of S: that holds modulo 2 pi
    only when c is 2 pi-periodic in s.  The unicycle's committed certificate is accepted, and rejected (rule domain)
    for the same spec with c = (cos(s), sin(s)) + s / 1000 (not a function on the circle)."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    cert = json.loads((root / "proofs" / "unicycle" / "contact.complete.json").read_bytes())
    text = (root / "systems" / "unicycle.toml").read_text()
    assert check_certificate(cert, text.encode()).status == "ACCEPTED"
    bent = text.replace('c = ["cos(s)", "sin(s)"]', 'c = ["cos(s) + s / 1000", "sin(s)"]').encode()
    moved = dict(cert, spec_sha256=hashlib.sha256(bent).hexdigest())
    verdict = check_certificate(moved, bent)
    assert verdict.status == "REJECTED" and verdict.reason.startswith("domain") and "periodic in s" in verdict.reason
