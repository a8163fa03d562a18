"""contact.complete and contact.smooth_cover: engines propose, the kernel accepts, tampering is rejected."""

from __future__ import annotations

import copy
from fractions import Fraction
from pathlib import Path

import pytest
from flint import fmpq
from hypothesis import given, settings
from hypothesis import strategies as st

from certify import certificates
from certify.kernel import check_certificate
from certify.kernel import contact as kc
from certify.kernel.balls import ENCLOSE, Tape, bounds
from certify.obligations import contact
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
FLAT = ROOT / "systems" / "failing" / "beads_flat_gripper.toml"


def kernel(system, oid, claim, evidence, spec_path=None):
    cert = certificates.envelope(system, oid, claim, "interval", evidence, ROOT)
    return check_certificate(cert, Path(spec_path or system.spec_path).read_bytes())


@pytest.fixture(scope="module")
def unicycle_cover():
    system = load_system(ROOT / "systems" / "unicycle.toml")
    return system, contact.search_smooth_cover(system)


@pytest.fixture(scope="module")
def flat():
    system = load_system(FLAT)
    return system, contact.search_smooth_cover(system)


# -- contact.complete --------------------------------------------------------------------------


def test_complete_unicycle_is_proved_for_every_b(unicycle):
    ev = contact.search_complete(unicycle)
    assert ev.claim == "PROVED" and ev.certificate["domain"] is None
    verdict = kernel(unicycle, "contact.complete", "PROVED", ev.certificate)
    assert verdict.status == "ACCEPTED", verdict.reason
    assert ev.detail["excluded"] == []


def test_complete_rejects_a_kappa_above_the_gramian(unicycle):
    ev = contact.search_complete(unicycle)
    bad = dict(ev.certificate, kappa2="3")  # four unit headings: the Gramian is about 2 I
    assert kernel(unicycle, "contact.complete", "PROVED", bad).status == "REJECTED"


def test_complete_rejects_parallel_probes(unicycle):
    bad = {"probes": [{"s": "0"}, {"s": "0"}], "kappa2": "1/100", "domain": None, "tree": ["p"]}
    verdict = kernel(unicycle, "contact.complete", "PROVED", bad)
    assert verdict.status == "REJECTED" and "positive definite" in verdict.reason


def test_complete_beads_uses_the_branch_probes(beads):
    ev = contact.search_complete(beads)
    assert ev.claim == "PROVED" and ev.certificate["probes"] == [{"branch": 0}, {"branch": 1}]
    assert kernel(beads, "contact.complete", "PROVED", ev.certificate).status == "ACCEPTED"
    tree = list(ev.certificate["tree"])
    i = tree.index("p")
    tree[i] = "o:0"  # a leaf inside B claimed to lie outside it
    bad = dict(ev.certificate, tree=tree)
    assert kernel(beads, "contact.complete", "PROVED", bad).status == "REJECTED"


# -- contact.smooth_cover ---------------------------------------------------------------------


def test_cover_unicycle_is_proved_and_accepted(unicycle_cover):
    system, ev = unicycle_cover
    assert ev.claim == "PROVED", ev.reason
    assert ev.detail["excluded"] == [] and ev.detail["cells"] > 0
    verdict = kernel(system, "contact.smooth_cover", "PROVED", ev.certificate)
    assert verdict.status == "ACCEPTED", verdict.reason


def _tampered(ev, edit):
    cert = copy.deepcopy(ev.certificate)
    edit(cert)
    return cert


def test_cover_rejects_a_piece_over_the_maximiser(unicycle_cover):
    system, ev = unicycle_cover

    def edit(cert):
        cell = cert["cells"][0]
        a, lo, hi, m, y, parts = cell["branches"][0]
        cell["pieces"].append([a, lo, hi])  # |P| is not below its own maximum there

    verdict = kernel(system, "contact.smooth_cover", "PROVED", _tampered(ev, edit))
    assert verdict.status == "REJECTED" and "piece" in verdict.reason


def test_cover_rejects_a_missing_piece(unicycle_cover):
    system, ev = unicycle_cover
    verdict = kernel(system, "contact.smooth_cover", "PROVED",
                     _tampered(ev, lambda cert: cert["cells"][0]["pieces"].clear()))
    assert verdict.status == "REJECTED" and "cover" in verdict.reason


def test_cover_rejects_a_bad_krawczyk_matrix(unicycle_cover):
    system, ev = unicycle_cover

    def edit(cert):
        cert["cells"][0]["branches"][0][4] = "0"  # Y = 0: K = [lo, hi] is not inside its interior

    verdict = kernel(system, "contact.smooth_cover", "PROVED", _tampered(ev, edit))
    assert verdict.status == "REJECTED" and "krawczyk" in verdict.reason


def test_cover_rejects_a_short_direction_domain(unicycle_cover):
    system, ev = unicycle_cover
    verdict = kernel(system, "contact.smooth_cover", "PROVED",
                     _tampered(ev, lambda cert: cert["domain"]["hi"].__setitem__(0, "6")))
    assert verdict.status == "REJECTED" and "2*pi" in verdict.reason


@pytest.mark.slow
def test_cover_beads_is_proved_and_accepted(beads):
    ev = contact.search_smooth_cover(beads)
    assert ev.claim == "PROVED", ev.reason
    assert ev.certificate["transform"] is not None
    assert kernel(beads, "contact.smooth_cover", "PROVED", ev.certificate).status == "ACCEPTED"


# -- the flat gripper: a certified refutation ----------------------------------------------------


def test_flat_gripper_is_refuted_with_a_rigorous_witness(flat):
    system, ev = flat
    assert ev.claim == "REFUTED", ev.reason
    assert ev.certificate["order"] == 4 and ev.witness.kind == "flat_contact"
    verdict = kernel(system, "contact.smooth_cover", "REFUTED", ev.certificate)
    assert verdict.status == "ACCEPTED" and verdict.verdict == "REFUTED", verdict.reason


def test_flat_refutation_does_not_transfer_to_the_paper_beads(flat, beads):
    """The same evidence against the true beads (xi'(0) != 0) must fail: D_s^2 c(s0) is not 0."""
    _, ev = flat
    verdict = kernel(beads, "contact.smooth_cover", "REFUTED", ev.certificate)
    assert verdict.status == "REJECTED" and "exactly 0" in verdict.reason


def test_flat_refutation_rejects_tampering(flat):
    system, ev = flat
    for edit in (lambda c: c.__setitem__("order", 2),
                 lambda c: c.__setitem__("anchor", 1),          # s0 = t2 is not the maximiser
                 lambda c: c["pieces"].pop(),
                 lambda c: c.__setitem__("radius", "1/2")):
        verdict = kernel(system, "contact.smooth_cover", "REFUTED", _tampered(ev, edit))
        assert verdict.status == "REJECTED"


# -- kernel helpers ----------------------------------------------------------------------------


def test_covers_period_knows_a_gap():
    q = lambda x: fmpq(Fraction(x).numerator, Fraction(x).denominator)  # noqa: E731
    full = [(q(0), q(2)), (q(Fraction(19, 10)), q(4)), (q(4), q(Fraction(63, 10)))]
    assert kc.covers_period(full)
    assert not kc.covers_period(full[:2] + [(q(Fraction(41, 10)), q(Fraction(63, 10)))])
    assert not kc.covers_period([(q(0), q(6))])  # 6 < 2 pi
    assert kc.covers_period([(q(-1), q(Fraction(53, 10)))])  # 6.3 > 2 pi


@settings(max_examples=60, deadline=None)
@given(st.fractions(-3, 3, max_denominator=50), st.fractions(-3, 3, max_denominator=50),
       st.fractions(-3, 3, max_denominator=50))
def test_collapse_keeps_the_value(a, b, c):
    """collapse rewrites affine parts only: the tree's value at a point is unchanged."""
    x, y = ("var", "x"), ("var", "y")
    node = ("call", "sin", (("sub", ("add", ("mul", ("num", a), x), y), ("sub", y, ("mul", ("num", b), x))),))
    node = ("mul", node, ("add", ("call", "cos", (x,)), ("div", ("sub", x, x), ("num", Fraction(3)))))
    env = {"x": fmpq(c.numerator, c.denominator), "y": fmpq(1, 3)}
    before = bounds(Tape([node], ("x", "y")).run(env, ENCLOSE)[0])
    after = bounds(Tape([kc.collapse(node)], ("x", "y")).run(env, ENCLOSE)[0])
    assert after[0] <= before[1] and before[0] <= after[1]
    assert kc.collapse(("sub", ("add", x, y), x)) == y
