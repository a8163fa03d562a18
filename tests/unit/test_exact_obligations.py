"""The five exactly decided obligations on the paper's systems and on the structural failing specs.

On unicycle and beads every one of them gives Evidence claim "PROVED"; each failing spec
gives claim "REFUTED" with a witness on its own id and leaves the other four unrefuted.
Known-false claims handed to the kernel are rejected.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from certify import certificates
from certify.obligations import inputs, structure
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
FAILING = ROOT / "systems" / "failing"

CHECKS = {
    "structure.decoupled_obstacles": lambda s: structure.search_decoupled_obstacles(s),
    "inputs.decoupled": inputs.search_decoupled,
    "inputs.full_steering_range": inputs.search_full_steering_range,
    "inputs.full_driving_range": inputs.search_full_driving_range,
    "navigation.destination": structure.search_destination,
}

# failing spec -> (refuted id, witness coords, witness kind)
STRUCTURAL = {
    "heading_obstacle": ("structure.decoupled_obstacles", ("s", "x", "y"), "steering_dependence"),
    "delta_squared": ("inputs.full_driving_range", ("u0_lo", "u0_hi", "u1_lo", "u1_hi"), "driving_range"),
    "coupled_inputs": ("inputs.decoupled", ("u0", "u1"), "coupled_inputs"),
    "steering_excludes_zero": ("inputs.full_steering_range", ("u1_lo", "u1_hi"), "steering_range"),
}


@pytest.fixture(scope="module")
def failing():
    return {name: load_system(FAILING / f"{name}.toml") for name in STRUCTURAL}


@pytest.mark.parametrize("oid", sorted(CHECKS))
@pytest.mark.parametrize("name", ["unicycle", "beads"])
def test_paper_systems_are_proved(paper_systems, name, oid):
    ev = CHECKS[oid](paper_systems[name])
    assert ev.claim == "PROVED", ev.reason
    assert ev.method == "exact"
    assert ev.certificate is not None and ev.witness is None


def test_the_driving_floor_is_the_one_the_paper_systems_allow(paper_systems):
    """delta = u0 on [-1, 1]^2 and delta = u0 u1 on [0, 1] x [-1, 1] both reach [-1, 1]."""
    for name in ("unicycle", "beads"):
        ev = inputs.search_full_driving_range(paper_systems[name])
        assert ev.detail["driving_floor"] == 1.0
        assert ev.certificate["floor"] == "1"


def test_destination_margins_are_the_obstacle_entries_at_d(paper_systems):
    # unicycle: d = (3.5, 0); entries 25 - |d|^2 = 12.75, |d - (2, 0)|^2 - 1 = 1.25, ...
    margins = structure.search_destination(paper_systems["unicycle"]).detail["margins"]
    assert margins[:2] == pytest.approx([12.75, 1.25])
    # beads: DIST(0 - pi) - rho^2 = 1 - 1/4
    assert structure.search_destination(paper_systems["beads"]).detail["margins"] == pytest.approx([0.75])


@pytest.mark.parametrize("name", sorted(STRUCTURAL))
def test_failing_specs_are_refuted_on_their_own_id(failing, name):
    oid, coords, kind = STRUCTURAL[name]
    system = failing[name]
    ev = CHECKS[oid](system)
    assert ev.claim == "REFUTED", ev.reason
    assert ev.witness is not None
    assert ev.witness.coords == coords and ev.witness.kind == kind
    assert len(ev.witness.point) == len(coords)
    for other, check in CHECKS.items():
        if other != oid:
            assert check(system).claim != "REFUTED", (name, other)


def test_heading_witness_shows_two_values_at_one_body_point(failing):
    system = failing["heading_obstacle"]
    ev = structure.search_decoupled_obstacles(system)
    assert ev.certificate["entry"] == "obstacles[3]" and ev.certificate["coordinate"] == "s"
    a, b = ev.witness.values["values"]
    assert a != b
    # the two values are the entry at (s1, b) and (s2, b): recompute them in floats
    from certify.expr.numeric import run
    from certify.expr.program import Program

    program = Program.from_sympy([system.obstacles[3]], system.steer_syms + system.body_syms)
    s1, x, y = ev.witness.point
    s2 = ev.witness.values["other_steering"][0]
    va = run(program, [[s1], [x], [y]])[0][0]
    vb = run(program, [[s2], [x], [y]])[0][0]
    assert va == pytest.approx(a, rel=1e-9) and vb == pytest.approx(b, rel=1e-9)


def test_coupled_inputs_witness_has_delta_nonzero(failing):
    ev = inputs.search_decoupled(failing["coupled_inputs"])
    u0, u1 = ev.witness.point
    assert u0 == 0.0 and u1 != 0.0
    assert ev.witness.values["delta"] == pytest.approx(u1)  # delta(0, u1) = u1


def test_steering_witness_is_the_box_itself(failing):
    ev = inputs.search_full_steering_range(failing["steering_excludes_zero"])
    assert ev.witness.point == (0.1, 1.0)


def _variant(tmp_path, name, old, new):
    text = (ROOT / "systems" / "unicycle.toml").read_text()
    assert old in text
    path = tmp_path / f"{name}.toml"
    path.write_text(text.replace(old, new))
    return load_system(path)


def test_a_steering_box_touching_zero_is_refuted(tmp_path):
    system = _variant(tmp_path, "touch", "u1 = [-1.0, 1.0]", "u1 = [0.0, 1.0]")
    assert inputs.search_full_steering_range(system).claim == "REFUTED"


def test_an_obstacle_mentioning_s_with_zero_weight_is_not_refuted(tmp_path):
    """0 * sin(s) is no dependence: sympy drops it, and no witness may be invented."""
    path = tmp_path / "zero_weight.toml"
    text = (ROOT / "systems" / "failing" / "heading_obstacle.toml").read_text()
    path.write_text(text.replace("(0.8 + 0.2 * sin(s))^2", "(0.8 + 0 * sin(s))^2"))
    system = load_system(path)
    assert structure.search_decoupled_obstacles(system).claim == "PROVED"


def test_a_one_signed_delta_over_the_box_is_refuted(tmp_path):
    system = _variant(tmp_path, "onesided", "u0 = [-1.0, 1.0]   # drive speed", "u0 = [0.0, 1.0]")
    assert inputs.search_full_driving_range(system).claim == "REFUTED"


def test_the_kernel_rejects_a_proof_copied_onto_a_failing_spec(paper_systems, failing, tmp_path):
    """A known-false claim: unicycle's PROVED evidence, presented as the failing spec's."""
    import certify.kernel as kernel
    for name, (oid, _, _) in STRUCTURAL.items():
        ev = CHECKS[oid](paper_systems["unicycle"])
        system = failing[name]
        cert = certificates.envelope(system, oid, "PROVED", ev.method, ev.certificate, ROOT)
        verdict = kernel.check_certificate(cert, Path(system.spec_path).read_bytes())
        assert verdict.status != "ACCEPTED", (name, verdict)


def test_the_kernel_accepts_the_paper_proofs_and_refuses_them_on_tampered_bytes(paper_systems):
    import certify.kernel as kernel
    system = paper_systems["unicycle"]
    for oid, check in CHECKS.items():
        ev = check(system)
        cert = certificates.envelope(system, oid, ev.claim, ev.method, ev.certificate, ROOT)
        data = Path(system.spec_path).read_bytes()
        assert kernel.check_certificate(cert, data).status == "ACCEPTED", oid
        tampered = data.replace(b"u1 = [-1.0, 1.0]", b"u1 = [0.5, 1.0]")
        assert tampered != data
        assert kernel.check_certificate(cert, tampered).status != "ACCEPTED", oid
