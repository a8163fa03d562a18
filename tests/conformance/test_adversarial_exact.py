"""The exactly decided obligations where sympy's reading and the kernel's syntactic reading can disagree.

Specs in tests/conformance/adversarial/: obstacle entries that mention s without
depending on it (sin^2 + cos^2 = 1, s - s, 0*s), and a delta that is continuous on only
part of U (u1 / u0 on U0 = [-1, 1]; atan2 across its branch cut; log of a range
reaching 0).  The pipeline must never give a verdict the mathematics contradicts, and
the kernel must refuse hand-made certificates for the false side.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from certify import pipeline
from certify.system import load_system
from certify.verdict import Verdict

sys.path.insert(0, str(Path(__file__).resolve().parent / "adversarial"))
import craft  # noqa: E402


def _run(name: str, oid: str, tmp_path):
    system = load_system(craft.HERE / f"{name}.toml")
    options = pipeline.RunOptions(only=(oid,), write=False, proofs=tmp_path / "proofs", seconds=5.0)
    (result,) = pipeline.run_system(system, options)
    return result


def _cert(name: str, oid: str, verdict: str, evidence: dict):
    spec = craft.spec_bytes(f"{name}.toml")
    return craft.envelope(spec, name, oid, verdict, "exact", evidence), spec


# -- structure.decoupled_obstacles --------------------------------------------------------------


@pytest.mark.parametrize("name", ["trig_identity_obstacle", "cancelling_obstacle"])
def test_an_entry_that_only_mentions_s_is_never_refuted_by_the_pipeline(name, tmp_path):
    result = _run(name, "structure.decoupled_obstacles", tmp_path)
    assert result.verdict is not Verdict.REFUTED, result.detail


@pytest.mark.parametrize("name", ["trig_identity_obstacle", "cancelling_obstacle"])
def test_the_kernel_does_not_refute_decoupling_for_an_entry_that_does_not_depend_on_s(name):
    cert, spec = _cert(name, "structure.decoupled_obstacles", "REFUTED",
                       {"entry": "obstacles[0]", "coordinate": "s"})
    assert craft.verdict(cert, spec).status == "REJECTED"


def test_zero_times_s_is_decoupled_for_both_readers(tmp_path):
    assert _run("zero_times_obstacle", "structure.decoupled_obstacles", tmp_path).verdict is Verdict.PROVED
    cert, spec = _cert("zero_times_obstacle", "structure.decoupled_obstacles", "REFUTED",
                       {"entry": "obstacles[0]", "coordinate": "s"})
    assert craft.verdict(cert, spec).status == "REJECTED"


@pytest.mark.parametrize("evidence", [{"entry": "gamma", "coordinate": "s"},
                                      {"entry": "obstacles[1]", "coordinate": "s"},
                                      {"entry": "obstacles[00]", "coordinate": "s"},
                                      {"entry": "obstacles[0]", "coordinate": "x"}])
def test_a_refutation_naming_the_wrong_entry_or_coordinate_is_rejected(evidence):
    cert, spec = _cert("trig_identity_obstacle", "structure.decoupled_obstacles", "REFUTED", evidence)
    assert craft.verdict(cert, spec).status == "REJECTED"


def test_decoupling_is_not_proved_for_an_entry_that_mentions_s():
    cert, spec = _cert("trig_identity_obstacle", "structure.decoupled_obstacles", "PROVED", {})
    assert craft.verdict(cert, spec).status == "REJECTED"


def test_the_destination_of_an_entry_mentioning_s_is_not_decided():
    for verdict, evidence in (("PROVED", {}), ("REFUTED", {"entry": 0})):
        cert, spec = _cert("cancelling_obstacle", "navigation.destination", verdict, evidence)
        assert craft.verdict(cert, spec).status == "REJECTED"


# -- delta continuous on part of U only -----------------------------------------------------------


@pytest.mark.parametrize("name, u_plus, u_minus, floor", [
    ("division_delta", ["1", "1"], ["1", "-1"], "1"),          # u1 / u0 jumps through u0 = 0
    ("atan2_delta", ["-1", "1/2"], ["-1", "-1/2"], "2"),       # atan2 jumps from pi to -pi at u1 = 0
])
def test_the_driving_range_needs_delta_continuous_on_all_of_U(name, u_plus, u_minus, floor, tmp_path):
    cert, spec = _cert(name, "inputs.full_driving_range", "PROVED",
                       {"u_plus": u_plus, "u_minus": u_minus, "floor": floor})
    v = craft.verdict(cert, spec)
    assert v.status == "REJECTED" and v.reason.startswith("delta"), v
    assert _run(name, "inputs.full_driving_range", tmp_path).verdict is not Verdict.PROVED


def test_decoupled_inputs_need_delta_defined_on_U1(tmp_path):
    cert, spec = _cert("log_delta", "inputs.decoupled", "PROVED", {})
    assert craft.verdict(cert, spec).status == "REJECTED"
    assert _run("log_delta", "inputs.decoupled", tmp_path).verdict is not Verdict.PROVED


def test_division_by_u0_is_not_decoupled(tmp_path):
    cert, spec = _cert("division_delta", "inputs.decoupled", "PROVED", {})
    assert craft.verdict(cert, spec).status == "REJECTED"
    assert _run("division_delta", "inputs.decoupled", tmp_path).verdict is not Verdict.PROVED


@pytest.mark.parametrize("evidence", [
    {"u_plus": ["2", "0"], "u_minus": ["-1", "0"], "floor": "1"},      # u_plus outside U0
    {"u_plus": ["1", "0"], "u_minus": ["-1", "0"], "floor": "2"},      # floor above delta(u_plus)
    {"u_plus": ["1", "0"], "u_minus": ["1", "0"], "floor": "1"},       # both on the positive side
    {"u_plus": ["1", "0"], "u_minus": ["-1", "0"], "floor": "0"},      # floor not > 0
    {"u_plus": ["1", "0"], "u_minus": ["-1", "0"], "floor": "1", "extra": "1"},
])
def test_false_driving_range_witnesses_are_rejected(evidence):
    cert, spec = _cert("zero_times_obstacle", "inputs.full_driving_range", "PROVED", evidence)
    assert craft.verdict(cert, spec).status == "REJECTED"


@pytest.mark.parametrize("evidence", [{"side": "+", "bound": "0"}, {"side": "-", "bound": "0"},
                                      {"side": "+", "bound": "1"}, {"side": "-", "bound": "-1"}])
def test_a_driving_range_that_holds_is_not_refuted(evidence):
    cert, spec = _cert("zero_times_obstacle", "inputs.full_driving_range", "REFUTED", evidence)
    assert craft.verdict(cert, spec).status == "REJECTED"


@pytest.mark.parametrize("u1", [["-1", "1"], ["0", "1"], ["-1", "0"]])
def test_a_steering_range_that_holds_is_not_refuted(u1):
    cert, spec = _cert("zero_times_obstacle", "inputs.full_steering_range", "REFUTED", {"u1": u1})
    assert craft.verdict(cert, spec).status == "REJECTED"


def test_a_destination_inside_B_is_not_refuted():
    for entry in (0, 1, -1, "0", True):
        cert, spec = _cert("division_delta", "navigation.destination", "REFUTED", {"entry": entry})
        assert craft.verdict(cert, spec).status == "REJECTED"
