"""The inputs, plan and Brockett obligations with dim S = 2 (a 3-D sphere world steered by yaw and pitch).

Each verdict is the kernel's: the engine's evidence is wrapped in a certificate and re-checked from the spec
bytes.  PROVED and REFUTED cases, the changed certificate forms tampered with (-> REJECTED), independent float
recomputations of every witness, and the dim S = 1 certificates unchanged.
"""

from __future__ import annotations

import copy
import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from certify import certificates
from certify.kernel import check_certificate
from certify.obligations import brockett, falsify, inputs, plan_sos, plans
from certify.obligations.declaration import SearchContext
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
ROOM = ROOT / "tests" / "specs" / "steering" / "room3d.toml"

SEARCHES = {
    "inputs.decoupled": inputs.search_decoupled,
    "inputs.full_steering_range": inputs.search_full_steering_range,
    "inputs.full_driving_range": inputs.search_full_driving_range,
    "plan.drive.realizes": plans.search_drive_realizes,
    "plan.steer.decrease": plans.search_steer_decrease,
    "plan.done.decrease": plans.search_done_decrease,
}


def _variant(tmp_path, *changes, name="room3d"):
    text = ROOM.read_text()
    for old, new in changes:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return load_system(path)


def _cert(system, oid, ev):
    return certificates.envelope(system, oid, ev.claim, ev.method, ev.certificate, ROOT)


def _kernel(system, cert) -> tuple[str, str | None, str]:
    verdict = check_certificate(cert, Path(system.spec_path).read_bytes())
    return verdict.status, verdict.verdict, verdict.reason


def _tampered(cert, **evidence):
    bad = copy.deepcopy(cert)
    for key, value in evidence.items():
        if value is None:
            bad["evidence"].pop(key)
        else:
            bad["evidence"][key] = value
    return bad


@pytest.fixture(scope="module")
def room():
    return load_system(ROOM)


@pytest.mark.parametrize("oid", sorted(SEARCHES))
def test_room3d_is_proved_and_accepted(room, oid):
    ev = SEARCHES[oid](room)
    assert ev.claim == "PROVED", ev.reason
    status, verdict, reason = _kernel(room, _cert(room, oid, ev))
    assert (status, verdict) == ("ACCEPTED", "PROVED"), reason


def test_room3d_drive_decrease_and_brockett_are_accepted(room):
    ev = plans.search_drive_decrease(room)
    assert _kernel(room, _cert(room, "plan.drive.decrease", ev))[:2] == ("ACCEPTED", "PROVED")
    ev = brockett.search_obstruction(room)
    assert ev.claim == "PROVED", ev.reason
    cert = _cert(room, "brockett.obstruction", ev)
    assert _kernel(room, cert)[:2] == ("ACCEPTED", "PROVED")
    assert len(ev.detail["velocity"]) == 5 and ev.detail["velocity"][:2] == [0.0, 0.0]  # in R^(dim S + dim B)
    # independent: v is orthogonal to c(n, d) = (1, 0, 0), and |v| > 0
    v = np.array([float(Fraction(x)) for x in ev.certificate["v"]])
    assert abs(v @ np.array([1.0, 0.0, 0.0])) < 1e-12 and np.linalg.norm(v) > 0.5
    parallel = _tampered(cert, v=["1", "0", "0"])          # v along c(n, d): no distance at all
    wide = _tampered(cert, radius="2")
    short = _tampered(cert, v=["0", "1"])                  # dim B components needed
    no_leaf = _tampered(cert, tree=[])                     # the box about (n, d) not covered
    for bad in (parallel, wide, short, no_leaf):
        assert _kernel(room, bad)[0] == "REJECTED"


def test_room3d_sos_plans_are_accepted_per_coordinate(room):
    for oid, search in (("plan.steer.decrease", plan_sos.search_steer_decrease_sos),
                        ("plan.done.decrease", plan_sos.search_done_decrease_sos)):
        ev = search(room)
        assert ev.claim == "PROVED", ev.reason
        cert = _cert(room, oid, ev)
        status, verdict, reason = _kernel(room, cert)
        assert (status, verdict) == ("ACCEPTED", "PROVED") and "summed over them" in reason


def test_coupled_steering_input_refutes_decoupled(tmp_path):
    system = _variant(tmp_path, ('delta = "u0"', 'delta = "u0 + u1_2 * (1 - u0^2)"'))
    ev = inputs.search_decoupled(system)
    assert ev.claim == "REFUTED" and len(ev.certificate["u1"]) == 2
    cert = _cert(system, "inputs.decoupled", ev)
    assert _kernel(system, cert)[:2] == ("ACCEPTED", "REFUTED")
    u0, u1, u2 = ev.witness.point
    assert ev.witness.coords == ("u0", "u1_1", "u1_2")
    assert u0 == 0.0 and abs(ev.witness.values["delta"] - (u0 + u2 * (1 - u0 ** 2))) < 1e-12 and u2 != 0
    for bad in (_tampered(cert, u1=["1/2", "0"]),         # delta(0, u1) = 0 there
                _tampered(cert, u1=["0", "1"]),           # outside U1[1] = [-1/2, 1/2]
                _tampered(cert, u1="1/2"),                 # the dim-1 form
                _tampered(cert, u1=["0", "1/2", "0"])):    # one entry too many
        assert _kernel(system, bad)[0] == "REJECTED"
    # the plans need u0 = 0 to fix b: the PROVED form of the steady system is rejected here
    steady = load_system(ROOM)
    for oid in ("plan.steer.decrease", "plan.done.decrease"):
        proved = _cert(system, oid, SEARCHES[oid](steady))
        assert _kernel(system, proved)[0] == "REJECTED"


def test_a_steering_interval_off_zero_refutes_range_and_plans(tmp_path):
    system = _variant(tmp_path, ("u1 = [[-1.0, 1.0], [-0.5, 0.5]]", "u1 = [[-1.0, 1.0], [0.1, 1.0]]"))
    ev = inputs.search_full_steering_range(system)
    assert ev.claim == "REFUTED" and ev.certificate == {"u1": ["1/10", "1"], "coordinate": 1}
    cert = _cert(system, "inputs.full_steering_range", ev)
    assert _kernel(system, cert)[:2] == ("ACCEPTED", "REFUTED")
    for bad in (_tampered(cert, coordinate=0), _tampered(cert, coordinate=None), _tampered(cert, coordinate=2),
                _tampered(cert, u1=["-1", "1"])):
        assert _kernel(system, bad)[0] == "REJECTED"
    proved = _cert(system, "inputs.full_steering_range", inputs.search_full_steering_range(load_system(ROOM)))
    assert _kernel(system, proved)[0] == "REJECTED"
    gain = 4.0
    for oid in ("plan.steer.decrease", "plan.done.decrease"):
        ev = SEARCHES[oid](system)
        assert ev.claim == "REFUTED", ev.reason
        cert = _cert(system, oid, ev)
        assert _kernel(system, cert)[:2] == ("ACCEPTED", "REFUTED")
        w = [float(Fraction(x)) for x in ev.certificate["w"]]
        # independent: d/dt sum DIST(w_i) = sum sin(w_i)/2 * clip(-gain sin(w_i)/2, U1[i]) is >= 0, w not critical
        rate = sum(0.5 * math.sin(x) * min(max(-gain * math.sin(x) / 2, lo), hi)
                   for x, (lo, hi) in zip(w, ((-1.0, 1.0), (0.1, 1.0))))
        assert rate >= 0 and any(abs(math.sin(x)) > 0.1 for x in w)
        for bad in (_tampered(cert, w=["0", "0"]),        # the critical point
                    _tampered(cert, w=["0", "-3/2"]),     # there the saturated input still decreases DIST
                    _tampered(cert, w=["3/2", "0"]),      # coordinate 0 saturates to [-1, 1]: decreases
                    _tampered(cert, w="3/2")):             # the dim-1 form
            assert _kernel(system, bad)[0] == "REJECTED", bad["evidence"]
        proved = _cert(system, oid, SEARCHES[oid](load_system(ROOM)))
        assert _kernel(system, proved)[0] == "REJECTED"  # saturation to U1[1] may stop the plan


def test_a_one_signed_delta_over_the_box_refutes_the_driving_range(tmp_path):
    system = _variant(tmp_path, ('delta = "u0"', 'delta = "u0^2 * (1 + u1_1^2)"'))
    ev = inputs.search_full_driving_range(system)
    assert ev.claim == "REFUTED" and ev.witness.coords == ("u0_lo", "u0_hi", "u1_1_lo", "u1_1_hi", "u1_2_lo", "u1_2_hi")
    cert = _cert(system, "inputs.full_driving_range", ev)
    assert _kernel(system, cert)[:2] == ("ACCEPTED", "REFUTED")
    assert _kernel(system, _tampered(cert, side="+" if cert["evidence"]["side"] == "-" else "-"))[0] == "REJECTED"
    good = _cert(system, "inputs.full_driving_range", inputs.search_full_driving_range(load_system(ROOM)))
    assert _kernel(system, good)[0] == "REJECTED"  # delta(u-) <= -floor fails here


def test_driving_witnesses_are_points_of_the_whole_box(room):
    ev = inputs.search_full_driving_range(room)
    cert = _cert(room, "inputs.full_driving_range", ev)
    assert len(ev.certificate["u_plus"]) == 3
    for bad in (_tampered(cert, u_plus=ev.certificate["u_plus"][:2]),
                _tampered(cert, u_plus=[ev.certificate["u_plus"][0], "0", "1"]),   # u1_2 = 1 is outside U1[1]
                _tampered(cert, floor="2")):
        assert _kernel(room, bad)[0] == "REJECTED"


def test_a_drive_input_outside_its_interval_refutes_realizes(tmp_path):
    system = _variant(tmp_path, ('u1 = ["0", "0"]', 'u1 = ["0", "v"]'))
    ev = plans.search_drive_realizes(system)
    assert ev.claim == "REFUTED" and ev.certificate["kind"] == "u1_2", ev.reason
    cert = _cert(system, "plan.drive.realizes", ev)
    assert _kernel(system, cert)[:2] == ("ACCEPTED", "REFUTED")
    v = float(Fraction(ev.certificate["v"]))
    assert abs(v) > 0.5  # independent: u1_2(v) = v leaves [-1/2, 1/2]
    for bad in (_tampered(cert, kind="u1_1"), _tampered(cert, kind="u1"), _tampered(cert, v="1/4")):
        assert _kernel(system, bad)[0] == "REJECTED"
    proved = _cert(system, "plan.drive.realizes", plans.search_drive_realizes(load_system(ROOM)))
    assert _kernel(system, proved)[0] == "REJECTED"


def test_saturating_a_steering_input_can_make_drive_raise_phi(tmp_path):
    # U1[1] = [3/4, 1] cannot apply the plan's u1_2 = 0: saturated to 3/4, delta = -u0 / 2 reverses DRIVE
    system = _variant(tmp_path, ('delta = "u0"', 'delta = "u0 * (1 - 2 * u1_2)"'),
                      ("u1 = [[-1.0, 1.0], [-0.5, 0.5]]", "u1 = [[-1.0, 1.0], [0.75, 1.0]]"))
    ev = falsify.falsify_drive_decrease(system, SearchContext(samples=512))
    assert ev.claim == "REFUTED", ev.reason
    cert = _cert(system, "plan.drive.decrease", ev)
    assert _kernel(system, cert)[:2] == ("ACCEPTED", "REFUTED")
    point = np.array([float(Fraction(x)) for x in ev.certificate["point"]])
    # independent: pi = grad phi . c(s) by central differences, DRIVE's applied rate pi * delta(sat u) > 0
    ns, (yaw, pitch), b = system.numeric, point[:2], point[2:]
    c = np.array([math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch), math.sin(pitch)])
    h = 1e-6
    grad = np.array([(ns.log_phi((b + h * e)[:, None])[0] - ns.log_phi((b - h * e)[:, None])[0]) / (2 * h)
                     for e in np.eye(3)])
    p = float(grad @ c)
    u0 = min(max(-p / (1 + abs(p)), -1.0), 1.0)
    assert p * (u0 * (1 - 2 * 0.75)) > 0
    # another point of Q: accepted exactly where pi != 0 there (the applied rate is 0.5 p^2 / (1 + |p|) * h > 0)
    status = _kernel(system, _tampered(cert, point=["0", "0", "1", "0", "0"]))[0]
    p_moved = float(np.array([(ns.log_phi((np.array([1.0, 0, 0]) + h * e)[:, None])[0]
                               - ns.log_phi((np.array([1.0, 0, 0]) - h * e)[:, None])[0]) / (2 * h)
                              for e in np.eye(3)]) @ np.array([1.0, 0.0, 0.0]))
    assert status == ("ACCEPTED" if abs(p_moved) > 1e-6 else "REJECTED")
    assert _kernel(system, _tampered(cert, point=ev.certificate["point"][:4]))[0] == "REJECTED"
    assert _kernel(system, _tampered(cert, point=["0", "0", "9", "0", "0"]))[0] == "REJECTED"  # outside B


def test_an_interval_steering_coordinate_wider_than_pi_is_not_proved(tmp_path):
    narrow = _variant(tmp_path, ('space = "torus"', 'space = "interval"\nbounds = [[-1.5, 1.5], [-1.0, 1.0]]'),
                      name="narrow")
    wide = _variant(tmp_path, ('space = "torus"', 'space = "interval"\nbounds = [[-1.5, 1.75], [-1.0, 1.0]]'),
                    name="wide")
    for oid in ("plan.steer.decrease", "plan.done.decrease"):
        ev = SEARCHES[oid](narrow)
        assert ev.claim == "PROVED", ev.reason
        assert _kernel(narrow, _cert(narrow, oid, ev))[:2] == ("ACCEPTED", "PROVED")
        ev_wide = SEARCHES[oid](wide)
        assert ev_wide.claim is None and "wider than pi" in ev_wide.reason
        status, _, reason = _kernel(wide, _cert(wide, oid, ev))
        assert status == "REJECTED" and "wider than pi" in reason
        sos = (plan_sos.search_steer_decrease_sos if oid == "plan.steer.decrease"
               else plan_sos.search_done_decrease_sos)(narrow)
        assert _kernel(wide, _cert(wide, oid, sos))[0] == "REJECTED"
    # independent: on the wide S, DONE from s = (-1.5, 0) towards n = (1.7, 0) leaves S (s' < 0 at the end lo)
    assert -4.0 * math.sin(-1.5 - 1.7) / 2 < 0


def test_an_interval_done_witness_must_lie_in_S(tmp_path):
    system = _variant(tmp_path, ('space = "torus"', 'space = "interval"\nbounds = [[-1.5, 1.5], [-1.0, 1.0]]'),
                      ("u1 = [[-1.0, 1.0], [-0.5, 0.5]]", "u1 = [[-1.0, 1.0], [0.1, 1.0]]"))
    ev = plans.search_done_decrease(system)
    assert ev.claim == "REFUTED", ev.reason
    cert = _cert(system, "plan.done.decrease", ev)
    assert _kernel(system, cert)[:2] == ("ACCEPTED", "REFUTED")
    w = [Fraction(x) for x in ev.certificate["w"]]
    assert -1 <= w[1] <= 1 and w[0] == 0  # s = n + w in S (n = 0)
    assert _kernel(system, _tampered(cert, w=["0", "3/2"]))[0] == "REJECTED"  # s_2 = 3/2 is outside [-1, 1]
    assert plans.search_steer_decrease(system).claim is None  # no target z(b) is certified on an interval S


@pytest.mark.parametrize("name", ["unicycle", "beads"])
def test_dim_one_certificates_are_the_committed_bytes(name):
    """The changed checkers keep the dim S = 1 forms: the engine's evidence is the committed certificate's."""
    system = load_system(ROOT / "systems" / f"{name}.toml")
    for oid, search in SEARCHES.items():
        committed = json.loads((ROOT / "proofs" / name / f"{oid}.json").read_text())
        ev = search(system)
        if committed["method"] == ev.method:
            assert ev.certificate == committed["evidence"], oid
        assert check_certificate(committed, Path(system.spec_path).read_bytes()).status == "ACCEPTED", oid


@pytest.mark.parametrize("seed", range(8))
def test_random_steering_boxes_against_a_simulated_flow(tmp_path, seed):
    """Held-out boxes U1 (two or three coordinates, endpoints on either side of 0): the kernel's verdicts on
    inputs.full_steering_range and plan.done.decrease agree with an independent Euler simulation of the
    saturated law s_i' = clip(-(gain/2) sin(s_i - n_i), U1[i]), which decreases sum_i DIST(s_i - n_i) from
    every start exactly when every interval holds 0 in its interior."""
    rng = np.random.default_rng(seed)
    m = 2 + seed % 2
    box = []
    for _ in range(m):
        if seed % 4 < 2:  # every interval around 0
            lo, hi = Fraction(-int(rng.integers(1, 7)), 4), Fraction(int(rng.integers(1, 7)), 4)
        else:
            lo, hi = sorted(Fraction(int(x), 4) for x in rng.integers(-6, 7, 2))
            hi = hi if hi > lo else lo + Fraction(1, 4)
        box.append((lo, hi))
    coords = ["yaw", "pitch", "roll"][:m]
    c = {2: ['"cos(yaw) * cos(pitch)"', '"sin(yaw) * cos(pitch)"', '"sin(pitch)"'],
         3: ['"cos(yaw) * cos(pitch)"', '"sin(yaw) * cos(pitch) + 0 * roll"', '"sin(pitch)"']}[m]
    u1 = "[" + ", ".join(f"[{float(lo)}, {float(hi)}]" for lo, hi in box) + "]"
    system = _variant(tmp_path, ('coords = ["yaw", "pitch"]', f"coords = {json.dumps(coords)}"),
                      ("u1 = [[-1.0, 1.0], [-0.5, 0.5]]", f"u1 = {u1}"),
                      ('c = ["cos(yaw) * cos(pitch)", "sin(yaw) * cos(pitch)", "sin(pitch)"]', f"c = [{', '.join(c)}]"),
                      ("nest = [0.0, 0.0]", f"nest = {[0.0] * m}"), ('u1 = ["0", "0"]', f"u1 = {json.dumps(['0'] * m)}"))
    truth = all(lo < 0 < hi for lo, hi in box)
    for oid in ("inputs.full_steering_range", "plan.done.decrease"):
        ev = (inputs.search_full_steering_range if oid.startswith("inputs") else plans.search_done_decrease)(system)
        status, verdict, reason = _kernel(system, _cert(system, oid, ev))
        assert status == "ACCEPTED" and verdict == ("PROVED" if truth else "REFUTED"), (box, oid, reason)
    # independent: Euler steps of the saturated DONE law from random starts
    lo = np.array([float(a) for a, _ in box])
    hi = np.array([float(b) for _, b in box])
    s = rng.uniform(-np.pi, np.pi, (m, 400))
    stuck = False
    for _ in range(50):
        v0 = np.sum((1 - np.cos(s)) / 2, axis=0)
        s = s + 1e-2 * np.clip(-2.0 * np.sin(s), lo[:, None], hi[:, None])
        v1 = np.sum((1 - np.cos(s)) / 2, axis=0)
        off = np.any(np.abs(np.sin(s)) > 1e-3, axis=0)
        stuck |= bool(np.any(off & (v1 >= v0 - 1e-12)))
    assert stuck == (not truth), box
