"""`[body] component = "destination"`: B is the component of the free space that holds d.

The navigation.morse certificate of a free space in two components (the halves of a disk cut by a strip) has
leaves of B and "c" leaves of the other half; every test changes one thing and the kernel must refuse it.  A
certificate over the whole free space (no "c" leaf) stays valid when the spec asks for the component, and a
spurious minimum in the component of d is refuted with a chain of free boxes joining it to d.
"""

from __future__ import annotations

import copy
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest

from certify.engines.interval.bnb import Budget
from certify.kernel import check_certificate
from certify.kernel.boxes import leaves, tag
from certify.kernel.domain import point_in_box
from certify.kernel.spec import SpecError, read_spec
from certify.obligations.declaration import SearchContext
from certify.obligations.navigation import search_boundary, search_morse
from certify.system import load_system

sys.path.insert(0, str(Path(__file__).resolve().parent / "adversarial"))
import craft  # noqa: E402

SPECS = Path(__file__).resolve().parent / "specs" / "component"
CTX = SearchContext(budget=Budget(200_000, 300.0))


def _certificate(name: str, obligation: str, search) -> tuple[dict, bytes, object]:
    path = SPECS / f"{name}.toml"
    evidence = search(load_system(path), CTX)
    data = path.read_bytes()
    cert = craft.envelope(data, name, obligation, evidence.claim or "UNKNOWN", "interval", evidence.certificate)
    return cert, data, evidence


@pytest.fixture(scope="module")
def morse():
    cert, data, evidence = _certificate("halves_component", "navigation.morse", search_morse)
    assert evidence.claim == "PROVED", evidence.reason
    return cert, data


def _rejected(cert, data, rule: str | None = None):
    v = check_certificate(cert, data)
    assert v.status == "REJECTED", v
    if rule is not None:
        assert rule in v.reason, v.reason
    return v


def _leaves(cert, data):
    spec = read_spec(data)
    ev = cert["evidence"]
    root = tuple(zip(map(Fraction, ev["domain"]["lo"]), map(Fraction, ev["domain"]["hi"])))
    return spec, [(b, tag(t, "leaf")[0]) for b, t in leaves(ev["tree"], root)], root


def _meets(a, b) -> bool:
    return all(alo <= bhi and blo <= ahi for (alo, ahi), (blo, bhi) in zip(a, b))


def _relabel(cert, positions, text):
    out = copy.deepcopy(cert)
    tree, seen = out["evidence"]["tree"], -1
    for i, item in enumerate(tree):
        if isinstance(item, str):
            seen += 1
            if seen in positions:
                tree[i] = text
    return out


def test_the_component_certificate_is_accepted_and_has_both_classes(morse):
    cert, data = morse
    v = check_certificate(cert, data)
    assert v.status == "ACCEPTED" and v.verdict == "PROVED", v
    kinds = {kind for _, kind in _leaves(cert, data)[1]}
    assert "c" in kinds and "z" in kinds


def test_a_leaf_of_b_relabelled_other_is_rejected(morse):
    cert, data = morse
    _, found, _ = _leaves(cert, data)
    ours = [i for i, (_, kind) in enumerate(found) if kind == "x"]
    # an x leaf that meets another leaf of B: as "c" it meets B
    pos = next(i for i in ours if any(_meets(found[i][0], found[j][0]) for j in ours if j != i))
    _rejected(_relabel(cert, {pos}, "c"), data, "component")


def test_an_other_leaf_touching_b_is_rejected(morse):
    cert, data = morse
    _, found, _ = _leaves(cert, data)
    ours = [b for b, kind in found if kind not in ("o", "c")]
    pos = next(i for i, (b, kind) in enumerate(found) if kind == "o" and any(_meets(b, o) for o in ours))
    _rejected(_relabel(cert, {pos}, "c"), data, "component")


def test_d_in_an_other_leaf_is_rejected(morse):
    cert, data = morse
    spec, found, _ = _leaves(cert, data)
    at_d = {i for i, (b, kind) in enumerate(found) if point_in_box(spec, b, spec.destination) != "no"}
    assert at_d
    _rejected(_relabel(cert, at_d, "c"), data)


def test_a_dropped_leaf_is_rejected(morse):
    cert, data = morse
    out = copy.deepcopy(cert)
    tree = out["evidence"]["tree"]
    del tree[max(i for i, item in enumerate(tree) if item == "c")]
    _rejected(out, data, "tree")


def test_other_leaves_need_the_key(morse):
    cert, _ = morse
    data = (SPECS / "halves_component.toml").read_bytes().replace(b'component = "destination"\n', b"")
    _rejected(craft.resealed(cert, data), data, "not allowed")


def test_a_slope_leaf_with_no_direction_is_rejected(morse):
    cert, data = morse
    out = copy.deepcopy(cert)
    tree = out["evidence"]["tree"]
    pos = next(i for i, item in enumerate(tree) if isinstance(item, str) and item.startswith("g:"))
    tree[pos] = "g:12"  # v = (0, 0) in base 5
    _rejected(out, data, "direction")


def test_without_the_key_the_minimum_of_the_other_half_refutes_and_the_key_is_suggested():
    cert, data, evidence = _certificate("halves", "navigation.morse", search_morse)
    assert evidence.claim == "REFUTED"
    assert evidence.witness.point[0] < -1  # the minimum of the other half
    assert "no path in the free space joins it to d" in evidence.reason
    assert '[body] component = "destination"' in evidence.reason
    assert check_certificate(cert, data).verdict == "REFUTED"


def test_a_certificate_over_the_whole_free_space_is_accepted_with_the_key():
    cert, data, evidence = _certificate("halves_component", "navigation.boundary", search_boundary)
    assert evidence.claim == "PROVED"
    assert "c" not in {t for t in cert["evidence"]["tree"] if isinstance(t, str)}
    assert check_certificate(cert, data).verdict == "PROVED"


@pytest.mark.parametrize("obligation", ["contact.complete", "contact.smooth_cover", "brockett.obstruction",
                                        "navigation.boundary"])
def test_other_certificates_stay_valid_when_the_spec_asks_for_the_component(obligation):
    cert, data = craft.fixture("beads", obligation, craft.REPO)
    keyed = data.replace(b'space = "torus"\n', b'space = "torus"\ncomponent = "destination"\n', 1)
    assert keyed != data
    assert check_certificate(craft.resealed(cert, keyed), keyed).status == "ACCEPTED"


@pytest.fixture(scope="module")
def refuted():
    cert, data, evidence = _certificate("small_k_component", "navigation.morse", search_morse)
    assert evidence.claim == "REFUTED", evidence.reason
    return cert, data


def test_a_spurious_minimum_in_the_component_of_d_is_refuted_with_a_path(refuted):
    cert, data = refuted
    assert len(cert["evidence"]["path"]) >= 2
    assert check_certificate(cert, data).verdict == "REFUTED"


def test_a_broken_path_is_rejected(refuted):
    cert, data = refuted
    out = copy.deepcopy(cert)
    del out["evidence"]["path"][1:-1]
    _rejected(out, data, "component")
    out = copy.deepcopy(cert)
    del out["evidence"]["path"]
    _rejected(out, data, "format")


def test_the_key_is_checked_by_the_loader_and_the_kernel(tmp_path):
    bad = (SPECS / "halves_component.toml").read_text().replace('component = "destination"', 'component = "mine"')
    (tmp_path / "systems").mkdir()
    path = tmp_path / "systems" / "bad.toml"
    path.write_text(bad)
    run = subprocess.run([sys.executable, "-m", "certify.cli", "run", str(path), "--proofs", str(tmp_path / "proofs")],
                         capture_output=True, text=True)
    assert run.returncode == 2
    assert "bad.toml" in run.stderr and "component" in run.stderr and "mine" in run.stderr
    assert "Traceback" not in run.stderr and not (tmp_path / "proofs").exists()
    with pytest.raises(SpecError, match="component"):
        read_spec(bad.encode())


def test_a_segment_with_a_hole_has_chi_1_on_the_component_of_d():
    """In R^1 a sphere world with M holes is M + 1 intervals (chi = M + 1); with `[body] component` B is the one
    holding d, chi(B) = 1, in the loader and in the kernel alike, and the certified Morse count agrees."""
    path = SPECS / "segment_component.toml"
    data = path.read_bytes()
    assert read_spec(data).chi == 1
    system = load_system(path)
    assert system.spec.values["navigation"]["euler_characteristic"] == 1
    cert, data, evidence = _certificate("segment_component", "navigation.morse", search_morse)
    assert evidence.claim == "PROVED", evidence.reason
    verdict = check_certificate(cert, data)
    assert (verdict.status, verdict.verdict) == ("ACCEPTED", "PROVED"), verdict
    assert "WARNING" not in verdict.reason
    without = data.replace(b'component = "destination"\n', b"")
    assert read_spec(without).chi == 2
