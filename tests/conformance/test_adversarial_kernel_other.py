"""Contact, plan and Brockett certificates pushed past what they certify: the kernel must refuse them.

Starting points are the unicycle's stored, accepted certificates (proofs/unicycle/).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "adversarial"))
import craft  # noqa: E402


def _unicycle(obligation):
    return craft.fixture("unicycle", obligation, craft.REPO)


def _status(cert, spec):
    return craft.verdict(cert, spec).status


@pytest.mark.parametrize("change", [
    {"radius": "1"},            # sin^2(1) > 1/2: the sideways velocity is reached
    {"radius": "2"},            # radius > 1 is outside the form
    {"mu": "1"},                # mu = |v|^2 leaves -(v . c)^2 < 0
    {"mu": "2"},                # mu > |v|^2
    {"mu": "0"},
    {"v": ["1", "0"]},          # the driving direction itself is reached
    {"v": ["0", "0"]},
    {"tree": ["p"]},
    {"tree": [0, "d"]},
])
def test_a_brockett_witness_that_does_not_hold_is_rejected(change):
    cert, spec = _unicycle("brockett.obstruction")
    cert["evidence"].update(change)
    assert _status(cert, spec) == "REJECTED"


@pytest.mark.parametrize("change", [
    {"kappa2": "3"},                                     # more than sum c c^T = 2 I gives
    {"kappa2": "0"},
    {"probes": [{"s": "0"}]},                            # one heading: sum c c^T is singular
    {"probes": [{"s": "0"}, {"s": "3217/1024"}]},        # opposite headings: still rank one
    {"probes": [{"branch": 0}]},                         # the unicycle has no [contact] branches
    {"tree": ["o:0"]},
])
def test_complete_contact_beyond_its_probes_is_rejected(change):
    cert, spec = _unicycle("contact.complete")
    cert["evidence"].update(change)
    assert _status(cert, spec) == "REJECTED"


@pytest.mark.parametrize("pieces", [0, -1, 4097, "1", True, 1.0])
def test_drive_realizes_needs_a_sane_piece_count(pieces):
    cert, spec = _unicycle("plan.drive.realizes")
    cert["evidence"]["pieces"] = pieces
    assert _status(cert, spec) == "REJECTED"


def test_drive_realizes_is_rejected_once_the_plan_no_longer_realises_delta():
    cert, spec = _unicycle("plan.drive.realizes")
    for old, new in ((b'u0 = "v"', b'u0 = "2*v"'), (b'u0 = "v"', b'u0 = "v + v^3 - v^3 + 0*v"'),
                     (b"drive_gain = 1.0", b"drive_gain = 1.5")):
        edited = spec.replace(old, new, 1)
        assert edited != spec
        v = craft.verdict(craft.resealed(cert, edited), edited)
        if old == b'u0 = "v"' and new.startswith(b'u0 = "v +'):
            assert v.status == "ACCEPTED"  # the same polynomial, written differently
        else:
            assert v.status == "REJECTED", (new, v)


@pytest.mark.parametrize("evidence", [{"v": "1", "kind": "identity"}, {"v": "1/2", "kind": "u0"},
                                      {"v": "1", "kind": "u1"}, {"v": "2", "kind": "u0"}])
def test_drive_realizes_is_not_refuted_where_it_holds(evidence):
    cert, spec = _unicycle("plan.drive.realizes")
    cert["verdict"] = "REFUTED"
    cert["evidence"] = evidence
    assert _status(cert, spec) == "REJECTED"


@pytest.mark.parametrize("change", [{"projection": "phi"}, {"projection": "grad"}, {"pieces": 0}])
def test_drive_decrease_must_match_the_spec(change):
    cert, spec = _unicycle("plan.drive.decrease")
    cert["evidence"].update(change)
    assert _status(cert, spec) == "REJECTED"


@pytest.mark.parametrize("obligation, gain", [("plan.steer.decrease", b"steer_gain = 4.0"),
                                              ("plan.done.decrease", b"nest_gain = 4.0")])
def test_plan_decrease_is_rejected_for_a_non_positive_gain(obligation, gain):
    cert, spec = _unicycle(obligation)
    for bad in (b"0.0", b"-1.0"):
        edited = spec.replace(gain, gain.split(b"=")[0] + b"= " + bad)
        assert edited != spec
        assert _status(craft.resealed(cert, edited), edited) == "REJECTED"


def test_steer_decrease_needs_steering_that_leaves_the_body_fixed():
    cert, spec = _unicycle("plan.steer.decrease")
    edited = spec.replace(b'delta = "u0"', b'delta = "u0 + u1 / 100"')
    assert edited != spec
    assert _status(craft.resealed(cert, edited), edited) == "REJECTED"
