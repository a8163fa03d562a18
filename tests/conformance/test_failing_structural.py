"""The structural failing specs end REFUTED through the command line, with the witness in the JSON.

`certify run SPEC --json --only ID` exits 1 and reports the witness; a REFUTED verdict
passes through the kernel when the engine hands it a certificate, so these tests cover
the engines, the kernel and the pipeline together.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.conftest import in_project

ROOT = Path(__file__).resolve().parents[2]
FAILING = ROOT / "systems" / "failing"

CASES = [
    pytest.param("heading_obstacle", "structure.decoupled_obstacles", ["s", "x", "y"], "steering_dependence"),
    pytest.param("delta_squared", "inputs.full_driving_range", ["u0_lo", "u0_hi", "u1_lo", "u1_hi"], "driving_range"),
    pytest.param("coupled_inputs", "inputs.decoupled", ["u0", "u1"], "coupled_inputs"),
    pytest.param("steering_excludes_zero", "inputs.full_steering_range", ["u1_lo", "u1_hi"], "steering_range"),
]


@pytest.mark.parametrize("name, oid, coords, kind", CASES)
def test_structural_spec_is_refuted_with_its_witness(name, oid, coords, kind, cli, tmp_path):
    proofs = tmp_path / "proofs"
    run = cli("run", in_project(tmp_path, FAILING / f"{name}.toml"), "--json", "--only", oid, "--proofs", proofs, "--samples", "256",
              "--reproducible")
    assert run.exception is None, run.exception
    assert "Traceback" not in run.stderr
    obj = json.loads(run.stdout)["systems"][0]
    assert [o["id"] for o in obj["obligations"]] == [oid]
    item = obj["obligations"][0]
    assert item["verdict"] == "REFUTED", item["detail"]
    assert run.exit_code == 1 and obj["exit_code"] == 1
    witness = item["witness"]
    assert witness is not None and witness["coords"] == coords and witness["kind"] == kind
    assert len(witness["point"]) == len(coords)


@pytest.mark.parametrize("name", ["heading_obstacle", "delta_squared", "coupled_inputs", "steering_excludes_zero"])
def test_structural_specs_are_otherwise_valid(name, cli, tmp_path):
    """Each spec loads and runs: its refutation is about the system, not the file."""
    run = cli("run", in_project(tmp_path, FAILING / f"{name}.toml"), "--json", "--only", "plan.done.decrease", "--proofs",
              tmp_path / "proofs", "--samples", "64")
    assert run.exit_code in (0, 1, 3), run.stderr
    assert json.loads(run.stdout)["systems"][0]["system"] == name.replace("_", "-")
