"""automaton.progress with `[body] component = "destination"`: the claim is over B, the component of d.

Two ovals of free space: the left one holds a spurious minimum of phi, where |f| > 0 cannot hold, so the progress
tree leaves it to "c" leaves.  The kernel must accept that only when the spec asks for the component, and only when
no leaf of B meets a "c" leaf.
"""

from __future__ import annotations

import copy
import sys
from pathlib import Path

import pytest

from certify.kernel import check_certificate
from certify.kernel.boxes import box, leaves
from certify.system import load_system
from tests.conftest import coarse_progress

sys.path.insert(0, str(Path(__file__).resolve().parent / "adversarial"))
import craft  # noqa: E402

SPEC = Path(__file__).resolve().parent / "specs" / "component" / "ovals_component.toml"


@pytest.fixture(scope="module")
def ovals():
    """(certificate, spec bytes, evidence), searched with a coarse tree (no refinement rounds)."""
    ev = coarse_progress(load_system(SPEC))
    assert ev.claim == "PROVED", ev.reason
    data = SPEC.read_bytes()
    return craft.envelope(data, "ovals_component", "automaton.progress", "PROVED", "interval", ev.certificate), data, ev


def _kinds(cert) -> list[str]:
    root = box(cert["evidence"]["domain"], 2, "domain")
    return [text for _, text in leaves(cert["evidence"]["tree"], root)]


def test_the_other_oval_is_left_to_c_leaves_and_the_certificate_is_accepted(ovals):
    cert, data, ev = ovals
    verdict = check_certificate(cert, data)
    assert verdict.status == "ACCEPTED", verdict.reason
    kinds = _kinds(cert)
    assert "c" in kinds and any(k.startswith("d:") for k in kinds)
    assert ev.detail["N"] == cert["evidence"]["N"] > 0


def _relabel(cert, prefix: str, new: str) -> dict:
    bad = copy.deepcopy(cert)
    tree = bad["evidence"]["tree"]
    tree[next(i for i, item in enumerate(tree) if isinstance(item, str) and item.startswith(prefix))] = new
    return bad


def test_a_leaf_of_B_relabelled_c_is_rejected(ovals):
    """A drive leaf of B marked as another component meets its neighbours in B."""
    cert, data, _ = ovals
    verdict = check_certificate(_relabel(cert, "d:", "c"), data)
    assert verdict.status == "REJECTED" and "component:" in verdict.reason, verdict.reason


def test_d_in_a_c_leaf_is_rejected(ovals):
    """Every leaf with phi <= done_phi marked "c": d lies in no leaf of B."""
    cert, data, _ = ovals
    bad = copy.deepcopy(cert)
    bad["evidence"]["tree"] = ["c" if item == "g" else item for item in bad["evidence"]["tree"]]
    verdict = check_certificate(bad, data)
    assert verdict.status == "REJECTED" and "component:" in verdict.reason, verdict.reason


def test_c_leaves_without_the_component_key_are_rejected(ovals):
    """Over the whole free space (no `[body] component`) a "c" leaf is no tag the progress tree may hold."""
    cert, data, _ = ovals
    whole = data.replace(b'component = "destination"\n', b"")
    assert whole != data
    bad = craft.envelope(whole, "ovals_component", "automaton.progress", "PROVED", "interval",
                         copy.deepcopy(cert["evidence"]))
    verdict = check_certificate(bad, whole)
    assert verdict.status == "REJECTED" and "tree:" in verdict.reason and "not allowed" in verdict.reason, \
        verdict.reason
