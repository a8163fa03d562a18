"""The report for dim B >= 3: slices of phi through d with the critical points, beads on the circle for a torus."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import root

from certify.pipeline import RunOptions
from certify.report import html, slices
from certify.report.facts import CriticalPoint
from certify.system import load_system
from certify.verdict import Result, Verdict

SPECS = Path(__file__).resolve().parents[1] / "specs"
# The critical points of phi in the component of d of the 3-bead necklace, found independently below:
# d itself (the minimum) and the evenly spaced beads turned by pi (a saddle); chi = 1 - 1 = 0.
NECKLACE3_CRITICAL = [((0.0, 2 * math.pi / 3, 4 * math.pi / 3), 0), ((math.pi, 5 * math.pi / 3, math.pi / 3), 1)]


@pytest.fixture(scope="module")
def necklace3():
    return load_system(SPECS / "necklace" / "necklace3.toml")


def _morse(points) -> list[Result]:
    crit = [{"point": list(p), "index": i, "phi": 0.0} for p, i in points]
    return [Result("navigation.morse", Verdict.PROVED, "interval", f"{len(crit)} critical points", 0.0,
                   facts={"critical_points": crit})]


def _render(system, results, tmp_path) -> str:
    options = RunOptions(samples=64, seed=0, proofs=tmp_path / "proofs")
    return html.render(system, results, options, tmp_path / "reports", reproducible=True)


def test_the_listed_critical_points_are_critical(necklace3):
    """Cross-check of the list the tests use: multi-start root finding on grad log(gamma^k / beta) in the
    component of d (beads in d's cyclic order) finds exactly the saddle, with one negative Hessian eigenvalue."""
    ns = necklace3.numeric
    rng = np.random.default_rng(0)
    found = []
    for _ in range(200):
        x0 = rng.random(3) * 2 * math.pi
        gaps = np.mod(x0[1:] - x0[0], 2 * math.pi)
        if not (ns.inside(x0[:, None])[0] and gaps[0] < gaps[1]):
            continue
        sol = root(lambda x: ns.g(x[:, None])[:, 0], x0, method="hybr")
        x = np.mod(sol.x, 2 * math.pi)
        gaps = np.mod(x[1:] - x[0], 2 * math.pi)
        if sol.success and ns.inside(x[:, None])[0] and gaps[0] < gaps[1] and np.linalg.norm(ns.g(x[:, None])) < 1e-9:
            if not any(np.max(np.abs(np.angle(np.exp(1j * (x - f))))) < 1e-6 for f in found):
                found.append(x)
    assert len(found) == 1
    assert np.allclose(found[0], NECKLACE3_CRITICAL[1][0], atol=1e-7)
    x, h = found[0], 1e-5
    H = np.column_stack([(ns.g((x + h * e)[:, None]) - ns.g((x - h * e)[:, None]))[:, 0] / (2 * h) for e in np.eye(3)])
    assert int(np.sum(np.linalg.eigvalsh((H + H.T) / 2) < 0)) == 1


def test_report_for_dim_3_has_the_slices_with_the_critical_points(necklace3, tmp_path):
    text = _render(necklace3, _morse(NECKLACE3_CRITICAL), tmp_path)
    assert 'id="figure-phi-slices"' in text or 'phi-slices' in text
    assert "slices through d, with its critical points" in text
    assert "2 critical points (certified by navigation.morse)" in text
    assert "beads-circle" in text and "Beads on the circle" in text
    # one legend entry per Morse index present, in words
    assert "index 0: minimum" in text and "index 1: saddle" in text
    assert text == _render(necklace3, _morse(NECKLACE3_CRITICAL), tmp_path)  # same inputs, same bytes


def test_slices_mark_points_on_and_off_the_slice(necklace3):
    pts = [CriticalPoint(p, i, "", None) for p, i in NECKLACE3_CRITICAL]
    pic = slices.phi_slices(necklace3, pts, True)
    # every panel draws each critical point: d lies on every slice through d (filled), the saddle on none
    # (hollow: fill none); three pairs of coordinates in dim 3
    assert pic.svg.count("slice t") == 3
    assert "2 critical points" in pic.caption and "(1 of them lie on at least one slice)" in pic.caption
    moved = slices.phi_slices(necklace3, [CriticalPoint((0.0, 2 * math.pi / 3, 4.0), 0, "", None)], True)
    assert "(1 of them lie on at least one slice)" in moved.caption  # on the slice t3 free, off the others
    off = slices.phi_slices(necklace3, [CriticalPoint((0.5, 2.5, 4.0), 0, "", None)], True)
    assert "(0 of them lie on at least one slice)" in off.caption
    without = slices.phi_slices(necklace3, [], False)
    assert "No critical points are marked" in without.caption and without.svg != pic.svg


def test_sphere_world_in_3d_has_slices_but_no_beads(tmp_path):
    system = load_system(SPECS / "steering" / "room3d.toml")
    text = _render(system, _morse([((3.5, 0.0, 0.0), 0)]), tmp_path)
    assert "slices through d, with its critical points" in text
    assert "Beads on the circle" not in text


def test_necklace4_slices_every_pair(tmp_path):
    system = load_system(SPECS / "necklace" / "necklace4.toml")
    pic = slices.phi_slices(system, [], True, grid=31)
    assert len(re.findall(r"slice t\d = ", pic.svg)) == 6


def test_a_refuted_witness_in_dim_3_is_located_on_the_slices(necklace3, tmp_path):
    """The issue's spurious minimum of the 3-bead necklace (the other cyclic order) as a REFUTED witness."""
    from certify.verdict import Witness

    witness = Witness((1.9387, 0.1557, 4.1888), ("t1", "t2", "t3"), "spurious minimum")
    results = [Result("navigation.morse", Verdict.REFUTED, "interval", "local minimum other than d", 0.0,
                      witness=witness)]
    text = _render(necklace3, results, tmp_path)
    assert 'Located on the figure <a href="#fig-phi-slices">' in text
    assert "Red crosses: the 1 witness of refuted claims, projected on every slice." in text


def test_report_for_dim_1_draws_phi_as_a_curve(tmp_path):
    system = load_system(SPECS / "necklace" / "necklace1.toml")
    text = _render(system, _morse([((0.0,), 0)]), tmp_path)
    assert 'id="fig-phi"' in text and "phi over B on 801 points" in text
    assert "1 critical points (certified by navigation.morse)" in text
