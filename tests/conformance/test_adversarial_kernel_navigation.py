"""Hand-crafted navigation.morse / navigation.boundary certificates for false claims: the kernel must refuse them.

Starting points are accepted certificates (the disk1 sphere world with a minimum at d
and one saddle; the beads torus with the minimum at d and one saddle); every test
changes one thing that makes the claim false or unfounded and asserts REJECTED.
"""

from __future__ import annotations

import copy
import sys
from fractions import Fraction
from pathlib import Path

import pytest

from certify.kernel.boxes import leaves

sys.path.insert(0, str(Path(__file__).resolve().parent / "adversarial"))
import craft  # noqa: E402

# 2*pi to 39 decimals: a translate by it moves a Krawczyk box onto a copy of the same zero
TWO_PI = Fraction("6.283185307179586476925286766559005768394")


def _rejected(cert, spec, rule: str | None = None):
    v = craft.verdict(cert, spec)
    assert v.status == "REJECTED", v
    if rule is not None:
        assert v.reason.startswith(rule), v.reason
    return v


def _disk1(obligation="navigation.morse"):
    return craft.fixture("disk1", obligation)


def _beads():
    return craft.fixture("beads", "navigation.morse", craft.REPO)


def _shifted(zero: dict, shift) -> dict:
    out = copy.deepcopy(zero)
    for key in ("lo", "hi"):
        out["box"][key] = [craft.q(Fraction(v) + s) for v, s in zip(zero["box"][key], shift)]
    out["m"] = [craft.q(Fraction(v) + s) for v, s in zip(zero["m"], shift)]
    return out


def _saddle(cert) -> int:
    return next(i for i, z in enumerate(cert["evidence"]["zeros"]) if z["index"] == 1)


# -- spurious minima and indices ---------------------------------------------------------------


def test_the_fixtures_are_accepted_as_they_are():
    for cert, spec in (_disk1(), _beads(), _disk1("navigation.boundary")):
        assert craft.verdict(cert, spec).verdict == "PROVED"


def test_a_saddle_relabelled_as_a_minimum_does_not_refute():
    cert, spec = _disk1()
    saddle = cert["evidence"]["zeros"][_saddle(cert)]
    cert["verdict"] = "REFUTED"
    cert["evidence"].update(reason="spurious_minimum", tree=[], zeros=[dict(saddle, index=0)])
    _rejected(cert, spec, "inertia")


def test_a_saddle_relabelled_as_a_maximum_is_rejected():
    cert, spec = _disk1()
    cert["evidence"]["zeros"][_saddle(cert)]["index"] = 2
    _rejected(cert, spec, "inertia")


def test_a_count_is_never_a_refutation_of_phi():
    # with the list complete, Poincare-Hopf makes the count chi(B): a mismatch refutes a declared chi, not phi
    cert, spec = _disk1()
    cert["verdict"] = "REFUTED"
    cert["evidence"]["reason"] = "count"
    _rejected(cert, spec, "format")


def test_the_destination_is_not_a_spurious_minimum():
    cert, spec = _disk1()
    minimum = next(z for z in cert["evidence"]["zeros"] if z["index"] == 0)
    cert["verdict"] = "REFUTED"
    cert["evidence"].update(reason="spurious_minimum", tree=[], zeros=[minimum])
    _rejected(cert, spec, "morse")


def test_the_destination_translated_by_two_pi_is_not_a_spurious_minimum():
    cert, spec = _beads()
    minimum = next(z for z in cert["evidence"]["zeros"] if z["index"] == 0)
    cert["verdict"] = "REFUTED"
    cert["evidence"].update(reason="spurious_minimum", tree=[], zeros=[_shifted(minimum, (TWO_PI, 0))])
    _rejected(cert, spec)


def test_two_minima_are_not_proved():
    cert, spec = _disk1()
    cert["evidence"]["zeros"][_saddle(cert)]["index"] = 0
    _rejected(cert, spec)


# -- Krawczyk boxes ---------------------------------------------------------------------------


@pytest.mark.parametrize("change", ["zero", "triple", "negated", "transposed_identity"])
def test_a_wrong_Y_is_rejected(change):
    cert, spec = _disk1()
    z = cert["evidence"]["zeros"][_saddle(cert)]
    y = [[Fraction(v) for v in row] for row in z["Y"]]
    new = {"zero": [[0, 0], [0, 0]], "triple": [[3 * v for v in row] for row in y],
           "negated": [[-v for v in row] for row in y], "transposed_identity": [[0, 1], [1, 0]]}[change]
    z["Y"] = [[craft.q(v) for v in row] for row in new]
    _rejected(cert, spec, "krawczyk")


def test_m_outside_its_box_is_rejected():
    cert, spec = _disk1()
    z = cert["evidence"]["zeros"][_saddle(cert)]
    z["m"][0] = craft.q(Fraction(z["box"]["hi"][0]) + Fraction(1, 1000))
    _rejected(cert, spec, "krawczyk")


def test_a_box_shrunk_away_from_its_zero_is_rejected():
    cert, spec = _disk1()
    z = cert["evidence"]["zeros"][_saddle(cert)]
    lo, hi = Fraction(z["box"]["lo"][0]), Fraction(z["box"]["hi"][0])
    z["box"]["lo"][0] = craft.q(lo + (hi - lo) * Fraction(3, 4))
    z["m"][0] = craft.q(lo + (hi - lo) * Fraction(7, 8))
    _rejected(cert, spec, "krawczyk")


def test_a_box_reaching_outside_B_is_rejected():
    cert, spec = _disk1()
    z = cert["evidence"]["zeros"][0]
    z["box"]["lo"][0] = "-2"
    _rejected(cert, spec)


# -- one zero listed twice --------------------------------------------------------------------


def test_a_duplicated_zero_is_rejected():
    cert, spec = _disk1()
    saddle = cert["evidence"]["zeros"][_saddle(cert)]
    cert["evidence"]["zeros"].append(copy.deepcopy(saddle))  # 1 - 1 - 1 = -1 != 0
    _rejected(cert, spec, "disjoint")


def test_overlapping_boxes_of_one_zero_do_not_refute_the_count():
    cert, spec = _disk1()
    saddle = cert["evidence"]["zeros"][_saddle(cert)]
    width = Fraction(saddle["box"]["hi"][0]) - Fraction(saddle["box"]["lo"][0])
    cert["evidence"]["zeros"].append(_shifted(saddle, (width / 8, 0)))
    _rejected(cert, spec, "disjoint")


@pytest.mark.parametrize("shift", [(1, 0), (0, -1), (1, 1), (7, 0), (-1000, 3)])
def test_a_zero_repeated_modulo_two_pi_is_rejected(shift):
    cert, spec = _beads()
    saddle = cert["evidence"]["zeros"][_saddle(cert)]
    cert["evidence"]["zeros"].append(_shifted(saddle, tuple(k * TWO_PI for k in shift)))
    _rejected(cert, spec, "disjoint")


def test_the_translated_box_is_itself_a_valid_krawczyk_box():
    # the attack above fails only at "disjoint": the copy alone passes Krawczyk and inertia
    cert, spec = _beads()
    saddle = cert["evidence"]["zeros"][_saddle(cert)]
    cert["verdict"] = "REFUTED"
    cert["evidence"].update(reason="spurious_minimum", tree=[], zeros=[_shifted(saddle, (TWO_PI, 0))])
    v = _rejected(cert, spec, "morse")  # index 1: no spurious minimum, but no krawczyk or inertia failure
    assert "index 0" in v.reason


def test_a_zero_box_longer_than_two_pi_is_rejected():
    cert, spec = _beads()
    z = cert["evidence"]["zeros"][_saddle(cert)]
    z["box"]["hi"][1] = craft.q(Fraction(z["box"]["lo"][1]) + 7)
    _rejected(cert, spec)


# -- coverage of B ----------------------------------------------------------------------------


def test_a_root_box_missing_a_strip_of_B_is_rejected():
    cert, spec = _disk1()
    cert["evidence"]["domain"]["hi"][1] = "63/64"  # the same tree over a smaller root
    _rejected(cert, spec, "domain")


def test_a_tree_with_a_leaf_removed_is_rejected():
    cert, spec = _disk1()
    cert["evidence"]["tree"].pop()
    _rejected(cert, spec, "tree")


def test_a_tree_with_a_trailing_leaf_is_rejected():
    cert, spec = _disk1()
    cert["evidence"]["tree"].append("o:0")
    _rejected(cert, spec, "tree")


def test_a_workspace_larger_than_the_root_box_is_rejected():
    cert, spec = _disk1()
    bigger = spec.replace(b"workspace = { center = [0.0, 0.0], radius = 1.0 }",
                          b"workspace = { center = [0.0, 0.0], radius = 1.25 }")
    assert bigger != spec
    _rejected(craft.resealed(cert, bigger), bigger, "domain")


def test_a_torus_root_box_shorter_than_two_pi_is_rejected():
    cert, spec = _beads()
    lo = Fraction(cert["evidence"]["domain"]["lo"][0])
    cert["evidence"]["domain"]["hi"][0] = craft.q(lo + TWO_PI - Fraction(1, 10 ** 6))
    _rejected(cert, spec, "domain")


def test_a_torus_obstacle_that_is_not_periodic_is_rejected():
    cert, spec = _beads()
    edited = spec.replace(b'obstacles = ["DIST(t1 - t2) - rho^2"]',
                          b'obstacles = ["DIST(t1 - t2) - rho^2 + t1 / 10^9"]')
    assert edited != spec
    _rejected(craft.resealed(cert, edited), edited, "domain")


# -- leaf tags --------------------------------------------------------------------------------


def test_a_single_leaf_true_only_at_the_midpoint_is_rejected():
    cert, spec = _disk1("navigation.boundary")
    cert["evidence"]["tree"] = ["n"]  # (0, 0) is inside B with gamma > 0; the root is not
    _rejected(cert, spec, "tree")
    cert["evidence"]["tree"] = [0, "o:0", "o:0"]
    _rejected(cert, spec, "tree")


@pytest.mark.parametrize("tag", ["x:0", "x:1"])
def test_zero_leaves_retagged_as_excluding_a_component_are_rejected(tag):
    cert, spec = _disk1()
    tree = cert["evidence"]["tree"]
    assert any(t == "z:1" for t in tree)
    cert["evidence"]["tree"] = [tag if t == "z:1" else t for t in tree]
    _rejected(cert, spec, "tree")


def _e(b):
    x, y = b
    return (1 - x * x - y * y, (x - Fraction(3, 10)) ** 2 + (y - Fraction(1, 10)) ** 2 - Fraction(1, 16))


def _corners(leaf):
    (a, b), (c, d) = leaf
    return [(a, c), (a, d), (b, c), (b, d)]


def test_an_n_leaf_touching_the_boundary_is_rejected():
    cert, spec = _disk1("navigation.boundary")
    ev = cert["evidence"]
    root = tuple((Fraction(lo), Fraction(hi)) for lo, hi in zip(ev["domain"]["lo"], ev["domain"]["hi"]))
    leaf_items = [i for i, t in enumerate(ev["tree"]) if isinstance(t, str)]
    rebuilt = leaves(ev["tree"], root)
    touching = [pos for (leaf, t), pos in zip(rebuilt, leaf_items)
                if t.startswith("b") and any(min(_e(p)) <= 0 for p in _corners(leaf))]
    assert len(touching) >= 5
    for pos in touching[:12]:
        bad = copy.deepcopy(cert)
        bad["evidence"]["tree"][pos] = "n"
        _rejected(bad, spec, "tree")


def test_an_o_leaf_with_a_corner_in_B_is_rejected():
    cert, spec = _disk1()
    ev = cert["evidence"]
    root = tuple((Fraction(lo), Fraction(hi)) for lo, hi in zip(ev["domain"]["lo"], ev["domain"]["hi"]))
    leaf_items = [i for i, t in enumerate(ev["tree"]) if isinstance(t, str)]
    inside = [pos for (leaf, t), pos in zip(leaves(ev["tree"], root), leaf_items)
              if t.startswith("x") and any(min(_e(p)) >= 0 for p in _corners(leaf))]
    assert len(inside) >= 5
    for pos in inside[:12]:
        bad = copy.deepcopy(cert)
        bad["evidence"]["tree"][pos] = "o:0"
        _rejected(bad, spec, "tree")


def test_an_index_past_the_lists_is_rejected():
    cert, spec = _disk1()
    tree = cert["evidence"]["tree"]
    for wrong in ("z:2", "x:2", "o:1", "n", "b:0", "z", "x:01", "Z:0", "x:-1"):
        bad = copy.deepcopy(cert)
        bad["evidence"]["tree"] = [wrong if t == "x:0" else t for t in tree]
        _rejected(bad, spec)


# -- the Euler characteristic -----------------------------------------------------------------


@pytest.mark.parametrize("chi", [None, 1, -1, "0", 0.0, True])
def test_a_wrong_euler_characteristic_is_rejected(chi):
    cert, spec = _disk1()
    cert["evidence"]["euler_characteristic"] = chi
    _rejected(cert, spec)


def test_a_disk_outside_the_workspace_does_not_turn_a_true_claim_into_a_refutation():
    spec = craft.spec_bytes("far_disk.toml")
    zero = craft.zero_at(spec, [0, 0], Fraction(1, 16))
    root = [(-1, 1), (-1, 1)]
    tree = craft.bisection_tree(spec, root, [zero], "oxz")
    ev = {"domain": craft.box_json(root), "tree": tree, "zeros": [zero], "euler_characteristic": 0,
          "reason": "count"}
    cert = craft.envelope(spec, "far_disk", "navigation.morse", "REFUTED", "interval", ev)
    _rejected(cert, spec)


def test_the_far_disk_spec_is_refused_by_the_loader():
    from certify.spec import load_spec
    from certify.spec.errors import SpecError

    with pytest.raises(SpecError, match="leaves the workspace"):
        load_spec(craft.HERE / "far_disk.toml")


# -- swapped envelope fields ------------------------------------------------------------------


def test_a_boundary_certificate_relabelled_as_morse_is_rejected():
    cert, spec = _disk1("navigation.boundary")
    cert["obligation"] = "navigation.morse"
    _rejected(cert, spec)


def test_a_morse_certificate_relabelled_as_boundary_is_rejected():
    cert, spec = _disk1()
    cert["obligation"] = "navigation.boundary"
    del cert["evidence"]["zeros"], cert["evidence"]["euler_characteristic"]
    _rejected(cert, spec, "tree")  # z leaves are not boundary tags


@pytest.mark.parametrize("method", ["exact", "sos", "sampling", "Interval"])
def test_a_swapped_method_is_rejected(method):
    cert, spec = _disk1()
    cert["method"] = method
    _rejected(cert, spec)


def test_a_boundary_refutation_has_no_form():
    cert, spec = _disk1("navigation.boundary")
    cert["verdict"] = "REFUTED"
    _rejected(cert, spec)


def test_a_certificate_for_another_system_is_rejected():
    cert, spec = _disk1()
    trap = (craft.FIXTURES / "systems" / "trap.toml").read_bytes()
    assert craft.verdict(cert, trap).status == "STALE"
    _rejected(craft.resealed(cert, trap), trap, "envelope")  # the names differ
    renamed = trap.replace(b'name = "trap"', b'name = "disk1"')
    _rejected(craft.resealed(cert, renamed), renamed)  # same name, other world: the leaves fail


# -- a gamma that jumps inside B ----------------------------------------------------------------

# N is built from the derivative formula, which does not see a jump: with atan2 enclosed by [-pi, pi]
# across its cut, a gamma discontinuous inside B (along y = 0, x <= 2) would pass every leaf; the kernel
# requires gamma and every e_j smooth (balls.SMOOTH) on each leaf that may meet B.


def _cut_certificates():
    import certify.kernel.navigation as nav

    spec = craft.spec_bytes("cut_gamma.toml")
    zero = craft.zero_at(spec, [0, Fraction(1, 2)], Fraction(1, 32))
    root = [(-1, 1), (-1, 1)]
    # the trees are built under the leaf rule of the finding (levels enclosed, not required smooth),
    # as a forger would build them; the kernel must still refuse them
    smooth, nav.SMOOTH = nav.SMOOTH, nav.ENCLOSE
    try:
        morse = {"domain": craft.box_json(root), "tree": craft.bisection_tree(spec, root, [zero], "oxz"),
                 "zeros": [zero], "euler_characteristic": 1}
        boundary = {"domain": craft.box_json(root), "tree": craft.bisection_tree(spec, root, [], "obn")}
    finally:
        nav.SMOOTH = smooth
    return spec, [craft.envelope(spec, "cut_gamma", oid, "PROVED", "interval", ev)
                  for oid, ev in (("navigation.morse", morse), ("navigation.boundary", boundary))]


def test_the_cut_gamma_really_jumps_inside_B():
    from certify.kernel.balls import Tape, to_fmpq
    from certify.kernel.spec import read_spec

    spec = read_spec(craft.spec_bytes("cut_gamma.toml"))
    tape = Tape([spec.gamma] + list(spec.entries), spec.body)
    tiny = Fraction(1, 10 ** 12)
    above = tape.run({"x": to_fmpq(0), "y": to_fmpq(tiny)})
    below = tape.run({"x": to_fmpq(0), "y": to_fmpq(-tiny)})
    assert above[1] > 0 and below[1] > 0  # both points inside B
    assert above[0] - below[0] > Fraction(1, 100)  # gamma jumps by about pi / 200


def test_a_gamma_discontinuous_inside_B_is_not_a_navigation_function_for_the_kernel():
    spec, certs = _cut_certificates()
    assert [craft.verdict(c, spec).status for c in certs] != ["ACCEPTED", "ACCEPTED"]


def test_a_gamma_discontinuous_inside_B_is_not_proved_by_the_pipeline(tmp_path):
    from certify import pipeline
    from certify.system import load_system
    from certify.verdict import Verdict

    system = load_system(craft.HERE / "cut_gamma.toml")
    options = pipeline.RunOptions(only=("navigation.morse", "navigation.boundary"), write=False,
                                  proofs=tmp_path / "proofs", seconds=3600.0)
    verdicts = [r.verdict for r in pipeline.run_system(system, options)]
    assert verdicts != [Verdict.PROVED, Verdict.PROVED]
