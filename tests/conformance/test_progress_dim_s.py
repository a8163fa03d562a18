"""automaton.progress with dim S = 2 (a heading and a gear angle), against an independent computation.

The world is the one-disk world of test_progress with c = (2 + cos gear)(cos heading, sin heading) and DRIVE turning
both angles (u1 = (40 v, -30 v), U1 = [-40, 40] x [-30, 30]), so every term of the drift is exercised.  Computed in numpy
from the disk geometry alone (central differences of y = log(beta / gamma^k) and phi): on sampled (s, b) of every
other drive leaf with alignment a >= align_leave, d/dt y >= r_y, -d/dt phi >= r and |d/dt a| <= L along
(s', b') = (u1(v), c v); and about the maximiser z of |g . c(., b)| (heading along +-g, gear 0) 1 - a(z + w) <=
K |w|^2 / 2 for the leaf's K (the curvature the STEER entry radius rests on), and a(z + w) >= align_enter for every w
with each |w_a| <= w_enter.  Then tampers that only the dim S rules catch, and the bundled geared unicycle: its
committed certificate is accepted, and simulated runs from outside E stay within its N and T.
"""

from __future__ import annotations

import copy
import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from certify.api import load_spec
from certify.certificates import envelope
from certify.kernel import check_certificate
from certify.kernel.boxes import box, leaves
from certify.kernel.progress import Leaves, steer_done_times, thresholds
from certify.kernel.spec import read_spec
from tests.conformance.test_progress import ONE_DISK
from tests.conformance.test_progress_rates_independent import _grads
from tests.conftest import coarse_progress

ROOT = Path(__file__).resolve().parents[2]
TURN = (40, -30)  # s' = TURN v under DRIVE


def _geared(turn=TURN) -> str:
    return (ONE_DISK.replace('coords = ["s"]\nspace = "circle"', 'coords = ["h", "g"]\nspace = "torus"')
            .replace('u1 = [-1.0, 1.0]', f'u1 = [[-{abs(turn[0])}.0, {abs(turn[0])}.0], [-{abs(turn[1])}.0, {abs(turn[1])}.0]]')
            .replace('c = ["cos(s)", "sin(s)"]', 'c = ["(2 + cos(g)) * cos(h)", "(2 + cos(g)) * sin(h)"]')
            .replace('nest = [0.0]', 'nest = [0.0, 0.0]')
            .replace('u1 = "0"', f'u1 = ["{turn[0]} * v", "{turn[1]} * v"]'))


def _world(folder: Path, turn=TURN):
    path = folder / "geared.toml"
    path.write_text(_geared(turn))
    system = load_spec(path)
    ev = coarse_progress(system)
    assert ev.claim == "PROVED", ev.reason
    return system, ev, path.read_bytes(), folder


def _c(s):
    return (2 + math.cos(s[1])) * np.array([math.cos(s[0]), math.sin(s[0])])


def _align(s, q):
    gy = _grads(q)[0]
    return abs(gy @ _c(s)) / (3 * np.linalg.norm(gy))  # max over S of |g . c| = 3 |g| (gear 0, heading along g)


@pytest.fixture(scope="module")
def geared(tmp_path_factory):
    return _world(tmp_path_factory.mktemp("geared"))


def test_the_dim_s_two_certificate_is_accepted(geared):
    system, ev, spec_bytes, folder = geared
    cert = envelope(system, "automaton.progress", "PROVED", "interval", ev.certificate, folder)
    verdict = check_certificate(cert, spec_bytes)
    assert verdict.status == "ACCEPTED", verdict.reason
    assert all(isinstance(p, list) and len(p) == 2 for p in ev.certificate["probes"])
    assert "with a coordinate" in verdict.reason


def test_rates_drift_and_curvature_hold_against_finite_differences(geared):
    system, ev, spec_bytes, _ = geared
    cert, spec = ev.certificate, read_spec(spec_bytes)
    th = thresholds(spec)
    lam, enter, tool = float(th["align_leave"]), float(th["align_enter"]), Leaves(spec, th["align_leave"])
    w_enter = float(Fraction(cert["w_enter"]))
    probes = [tuple(Fraction(x) for x in p) for p in cert["probes"]]
    drive = [(leaf, idx) for leaf, kind, idx in leaves(cert["tree"], box(cert["domain"], 2, "domain"), "oed|gh")
             if kind == "d"]
    assert len(drive) > 10
    rng = np.random.default_rng(7)
    grid = [np.array([a, b]) for a in np.linspace(0, 2 * math.pi, 48, endpoint=False)
            for b in np.linspace(0, 2 * math.pi, 12, endpoint=False)]
    checked = drifts = bends = 0
    worst = 0.0
    for leaf, idx in drive[::2]:
        rate_phi, drift, k_leaf, _, _, _, _, rate_y = (float(x) for x in tool.drive(leaf, probes[idx]))
        lo = np.array([float(a) for a, _ in leaf])
        hi = np.array([float(b) for _, b in leaf])
        for q in lo + (hi - lo) * rng.random((3, 2)):
            if np.sum(q ** 2) >= 4.0 - 1e-2 or np.sum((q - np.array([-0.6, 0.0])) ** 2) <= 0.16 + 1e-2:
                continue  # keep the finite differences inside the free space
            gy, gp = _grads(q)
            # the curvature: about the maximiser z of |g . c| (gear 0, heading along -g: pi_log = -g . c > 0)
            z = np.array([math.atan2(-gy[1], -gy[0]), 0.0])
            for w in rng.uniform(-0.6, 0.6, (8, 2)):
                assert 1 - _align(z + w, q) <= k_leaf * (w @ w) / 2 * (1 + 1e-6) + 1e-9, (q, w, k_leaf)
            for w in rng.uniform(-w_enter, w_enter, (4, 2)):
                assert _align(z + w, q) >= enter - 1e-9, (q, w, w_enter)
            bends += 1
            for s in grid:
                c = _c(s)
                if abs(gy @ c) / (3 * np.linalg.norm(gy)) < lam + 1e-6:
                    continue
                p = -(gy @ c)  # the projection "log": p = pi_log
                v = -p / (1 + abs(p))
                assert gy @ (c * v) >= rate_y * (1 - 1e-5) - 1e-9, (q, s, rate_y)
                assert -(gp @ (c * v)) >= rate_phi * (1 - 1e-5) - 1e-12, (q, s, rate_phi)
                checked += 1
                if checked % 8:
                    continue
                h = 1e-5 / max(abs(v), 1e-12)  # a time step along (s', b') = (TURN v, c v)
                turn = np.array(TURN, dtype=float)
                da = (_align(s + turn * v * h, q + c * v * h) - _align(s - turn * v * h, q - c * v * h)) / (2 * h)
                assert abs(da) <= drift * (1 + 1e-4) + 1e-6, (q, s, da, drift)
                worst, drifts = max(worst, abs(da) / drift), drifts + 1
    assert checked > 1000 and drifts > 100 and bends > 20, (checked, drifts, bends)
    assert worst > 0.05, worst  # the drift check meets rates of the order of L


def _dc(s):
    """(D_heading c, D_gear c)."""
    r, h, g = 2 + math.cos(s[1]), s[0], s[1]
    return r * np.array([-math.sin(h), math.cos(h)]), -math.sin(g) * np.array([math.cos(h), math.sin(h)])


@pytest.mark.parametrize("turn", [(60, -5), (5, -120)], ids=["heading", "gear"])
def test_the_drift_holds_every_steering_term(tmp_path, turn):
    """A lower bound of what the drift must be, sampled: L P_lo >= sum_a max |f_sa| |u1_a|max over S x leaf, and at
    one b |f_sa(s, b)| / |f(probe, b)| is the same for every positive multiple of f (the kernel's form and g . c
    alike) while P_lo <= |f(probe, b)|; |u1_a| reaches |turn_a| max |v|.  So on every drive leaf L >= sum_a
    max_(s, b) (|g . D_sa c(s)| / |g . c(probe)|) |turn_a| max_(s, b) |v| (g = grad y at b).  The finite-difference
    test above cannot see a missing coordinate (its bounds are over all of S); this one does, for the coordinate
    that dominates (each in turn: the kernel's bound is within a factor of about 3-5 of this one on the coarse tree)."""
    system, ev, spec_bytes, _ = _world(tmp_path, turn)
    cert, spec = ev.certificate, read_spec(spec_bytes)
    tool = Leaves(spec, thresholds(spec)["align_leave"])
    probes = [tuple(Fraction(x) for x in p) for p in cert["probes"]]
    drive = [(leaf, idx) for leaf, kind, idx in leaves(cert["tree"], box(cert["domain"], 2, "domain"), "oed|gh")
             if kind == "d"]
    rng = np.random.default_rng(3)
    grid = [np.array([a, b]) for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)
            for b in np.linspace(0, 2 * math.pi, 24, endpoint=False)]
    tight = 0
    for leaf, idx in drive[::3]:
        drift = float(tool.drive(leaf, probes[idx])[1])
        probe = np.array([float(x) for x in probes[idx]])
        lo = np.array([float(a) for a, _ in leaf])
        hi = np.array([float(b) for _, b in leaf])
        terms, v_max = np.zeros(2), 0.0
        for q in lo + (hi - lo) * rng.random((3, 2)):
            if np.sum(q ** 2) >= 4.0 - 1e-2 or np.sum((q - np.array([-0.6, 0.0])) ** 2) <= 0.16 + 1e-2:
                continue
            gy = _grads(q)[0]
            at_probe = abs(gy @ _c(probe))
            for s in grid:
                terms = np.maximum(terms, [abs(gy @ d) / at_probe for d in _dc(s)])
                p = -(gy @ _c(s))
                v_max = max(v_max, abs(p) / (1 + abs(p)))
        need = float(terms @ np.abs(np.array(turn, dtype=float))) * v_max
        assert drift >= need * (1 - 1e-6), (leaf, drift, need)
        tight += need > drift / 5
    assert tight > 5, tight  # the bound is of the order of L on many leaves (the steering terms dominate)


def _tampered(geared, change):
    system, ev, spec_bytes, folder = geared
    cert = envelope(system, "automaton.progress", "PROVED", "interval", copy.deepcopy(ev.certificate), folder)
    change(cert["evidence"], read_spec(spec_bytes))
    return check_certificate(cert, spec_bytes)


def _one_coordinate_w_enter(ev, spec):
    """w_enter as for m = 1: K w^2 <= 2 (1 - align_enter) only (the m = 2 rule needs K 2 w^2)."""
    ev["w_enter"] = str(Fraction(ev["w_enter"]) * Fraction(139, 100))  # just under sqrt(2)


def _one_coordinate_done_time(ev, spec):
    """done_time from nest_tol instead of nest_tol / m (each sin^2(w_a / 2) <= nest_tol / 2)."""
    th = thresholds(spec)
    one = dict(th, nest_tol=th["nest_tol"] * 2)  # nest_tol / m with m = 2 is then the spec's nest_tol
    ev["done_time"] = str(steer_done_times(spec, one, Fraction(ev["w_enter"]), Fraction(ev["theta"]))[1])


def _fastest_cap_steer_time(ev, spec):
    """steer_time with the greater cap (40, of the heading) instead of the least (30, of the gear)."""
    wider = copy.copy(spec)
    object.__setattr__(wider, "u1_box", ((Fraction(-40), Fraction(40)),) * 2)
    ev["steer_time"] = str(steer_done_times(wider, thresholds(spec), Fraction(ev["w_enter"]),
                                            Fraction(ev["theta"]))[0])


@pytest.mark.parametrize("change,rule", [
    (_one_coordinate_w_enter, "progress"),
    (_one_coordinate_done_time, "progress"),
    (_fastest_cap_steer_time, "progress"),
    (lambda ev, spec: ev.__setitem__("probes", [p[0] for p in ev["probes"]]), "format"),
    (lambda ev, spec: ev.__setitem__("probes", [p + p[:1] for p in ev["probes"]]), "format"),
])
def test_the_dim_s_rules_reject(geared, change, rule):
    verdict = _tampered(geared, change)
    assert verdict.status == "REJECTED" and verdict.reason.startswith(rule), verdict.reason


def test_the_untampered_copy_is_accepted(geared):
    assert _tampered(geared, lambda ev, spec: None).status == "ACCEPTED"


def test_the_geared_unicycle_certificate_is_accepted_and_simulated_runs_keep_to_it():
    from certify.automaton.progress import compare, load_bounds
    from certify.automaton.simulator import sample_starts, simulate

    path = ROOT / "proofs" / "geared_unicycle" / "automaton.progress.json"
    cert = json.loads(path.read_bytes())
    verdict = check_certificate(cert, (ROOT / cert["spec_path"]).read_bytes())
    assert verdict.status == "ACCEPTED", verdict.reason
    system = load_spec(ROOT / "systems" / "geared_unicycle.toml")
    bounds = load_bounds(ROOT / "proofs", "geared_unicycle")
    runs = simulate(system, sample_starts(system, 24, seed=3))
    out = compare(system, runs, bounds, horizon=400.0)
    assert out["reached_outside_E"] > 10 and not out["violations"], out
