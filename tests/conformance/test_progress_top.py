"""automaton.progress with an exception at the top of phi: the claim holds from every start with phi <= phi_top.

phi never rises along a run, so {phi <= phi_top} is invariant and leaves with phi > phi_top ("h") need no bound.
The one-disk world of test_progress, searched with phi_top = 7/8 forced, gives a small certificate with "h" leaves;
each tamper must be REJECTED: phi_top raised (with its band edge), an "h" leaf that is not above phi_top, bands
that do not end at phi_top.  The simulator counts only the runs that start with phi <= phi_top.
"""

from __future__ import annotations

import copy
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import certify.obligations.progress as progress
from certify.api import load_spec
from certify.certificates import envelope
from certify.kernel import check_certificate
from certify.kernel.progress import top_text
from tests.conformance.test_progress import ONE_DISK
from tests.conftest import coarse_progress

ROOT = Path(__file__).resolve().parents[2]
TOP = Fraction(7, 8)


def _one_disk(tmp_path_factory, phi_top: Fraction):
    """(certificate, spec bytes, evidence) of the one-disk world searched with phi_top tried first."""
    folder = tmp_path_factory.mktemp("progress_top")
    spec = folder / "one_disk.toml"
    spec.write_text(ONE_DISK)
    system = load_spec(spec)
    saved, progress.PHI_TOP = progress.PHI_TOP, phi_top
    try:
        ev = coarse_progress(system)
    finally:
        progress.PHI_TOP = saved
    assert ev.claim == "PROVED", ev.reason
    return envelope(system, "automaton.progress", "PROVED", "interval", ev.certificate, folder), spec.read_bytes(), ev


@pytest.fixture(scope="module")
def topped(tmp_path_factory):
    return _one_disk(tmp_path_factory, TOP)


@pytest.fixture(scope="module")
def small_untopped(tmp_path_factory):
    return _one_disk(tmp_path_factory, Fraction(1))


def _tags(ev, tag):
    return [i for i, item in enumerate(ev["tree"]) if item == tag]


def test_the_topped_certificate_states_phi_top(topped):
    cert, spec, ev = topped
    verdict = check_certificate(cert, spec)
    assert verdict.status == "ACCEPTED", verdict.reason
    assert "from every start with phi <= 0.875 outside E" in verdict.reason
    assert "with phi <= 0.875" in ev.reason and ev.detail["phi_top"] == 0.875
    assert cert["evidence"]["phi_top"] == "7/8" and cert["evidence"]["bands"][-1] == "7/8"
    assert _tags(cert["evidence"], "h"), "the forced phi_top gives no leaf above it"


def _raise_top(ev):
    ev["phi_top"] = ev["bands"][-1] = "1"
    ev["coords"][-1] = "phi"  # a log band may not reach phi = 1: this tamper is for the "h" leaves to reject


def _h_on_a_low_leaf(ev):
    ev["tree"][_tags(ev, "g")[0]] = "h"  # phi <= done_phi there: not above phi_top


def _bands_to_one(ev):
    ev["bands"][-1] = "1"


def _top_below_done(ev):
    ev["phi_top"] = ev["bands"][-1] = str(Fraction(ev["bands"][0]) / 2)


@pytest.mark.parametrize("change, rule", [(_raise_top, "tree"), (_h_on_a_low_leaf, "tree"), (_bands_to_one, "progress"),
                                          (_top_below_done, "progress")])
def test_a_tampered_top_is_rejected(topped, change, rule):
    cert, spec, _ = topped
    bad = copy.deepcopy(cert)
    change(bad["evidence"])
    verdict = check_certificate(bad, spec)
    assert verdict.status == "REJECTED", (change.__name__, verdict.reason)
    assert f"{rule}:" in verdict.reason, (change.__name__, verdict.reason)


def test_an_h_leaf_without_phi_top_below_one_is_rejected(small_untopped):
    """With phi_top = 1 no leaf is above phi_top: an "h" tag in place of a drive leaf is rejected."""
    cert, spec, ev = small_untopped
    assert ev.certificate["phi_top"] == "1" and "phi <=" not in ev.reason
    bad = copy.deepcopy(cert)
    drive = [i for i, item in enumerate(bad["evidence"]["tree"]) if isinstance(item, str) and item.startswith("d:")]
    bad["evidence"]["tree"][drive[0]] = "h"
    verdict = check_certificate(bad, spec)
    assert verdict.status == "REJECTED" and "phi > phi_top = 1" in verdict.reason, verdict.reason


def test_top_text_is_exact():
    assert top_text(Fraction(1)) == ""
    assert top_text(Fraction(1023, 1024)) == "with phi <= 0.9990234375 "
    assert top_text(1 - Fraction(1, 2 ** 60)) == f"with phi <= {1 - Fraction(1, 2 ** 60)} "


def test_band_edges_end_at_phi_top():
    done = Fraction(1, 1000)
    full = progress._band_edges(done)
    assert full[-1] == 1 and progress._band_edges(done, Fraction(1)) == full
    cut = progress._band_edges(done, TOP)
    assert cut[-1] == TOP and cut[:-1] == [e for e in full if e < TOP]


def test_the_simulator_counts_only_starts_below_phi_top():
    """On necklace3 a start near a double contact (phi close to 1) is not counted; one near d is."""
    from types import SimpleNamespace

    from certify.automaton.plans import Plans
    from certify.automaton.progress import compare
    from certify.automaton.simulator import Outcome

    system = load_spec(ROOT / "systems" / "necklace3.toml")
    near_d = [0.0, 0.0, 2.0, 4.2]
    corner = [0.0, 2.0, 2.0 + 1.06, 2.0 + 2.12]  # gaps just above pi / 3 (DIST = rho^2): beads 1-2, 2-3 almost touch
    starts = np.array([near_d, corner])
    phi = np.exp(Plans.from_system(system).body(starts[:, 1:].T).log_phi)
    assert phi[0] < 0.99 < 0.9999 < phi[1] < 1
    runs = SimpleNamespace(switches=np.array([999, 999]), time=np.array([1e9, 1e9]),
                           outcome=np.array([int(Outcome.REACHED)] * 2), starts=starts)
    bounds = {"N": 10, "T": 50.0, "eta": 0.1, "E": [], "phi_top": 0.99}
    out = compare(system, runs, bounds, horizon=100.0)
    assert out["starts_outside_E"] == 2 and out["starts_counted"] == 1
    assert [v["run"] for v in out["violations"]] == [0]
    assert [v["run"] for v in compare(system, runs, dict(bounds, phi_top=1.0), 100.0)["violations"]] == [0, 1]


def test_the_search_lowers_phi_top_to_the_first_step_below_the_leaf():
    """lower_top: the first 1 - 2^-j (j in TOP_STEPS order) below the failing leaf's lower bound of phi, kept above
    done_phi; the finding is the first failure; no step below the leaf: False, phi_top unchanged."""
    from types import SimpleNamespace

    tree = object.__new__(progress._Tree)
    tree.spec, tree.powers = SimpleNamespace(k=2), [Fraction(1, 1000) ** 2]
    tree.phi_top, tree.steps, tree.corner = Fraction(1), [10, 9, 8, 7, 1], ""
    leaf = SimpleNamespace(phik=(Fraction(999, 1000) ** 2, Fraction(1), None))
    assert tree.lower_top(leaf, "corner A")
    assert tree.phi_top == Fraction(511, 512) and tree.steps == [8, 7, 1] and tree.corner == "corner A"
    low = SimpleNamespace(phik=(Fraction(3, 10) ** 2, Fraction(1), None))
    assert not tree.lower_top(low, "corner B")
    assert tree.phi_top == Fraction(511, 512) and tree.corner == "corner A"
    assert not tree.lower_top(SimpleNamespace(phik=None), "no bounds")
