"""navigation.* beyond dim B = 2: a 3-D ball world (fast) and the 3-bead necklace on its component (slow).

A ball of radius 5 in R^3 with one ball removed has chi = 1 + (-1)^(3-1) 1 = 2 (the loader and the kernel compute
it); the certified complete list (the minimum at d and one critical point of index 2 behind the ball) gives the
same count by Poincare-Hopf, so the kernel accepts PROVED with no warning.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from certify.engines.interval.bnb import Budget
from certify.kernel import check_certificate
from certify.kernel.spec import read_spec
from certify.obligations.declaration import SearchContext
from certify.obligations.navigation import search_boundary, search_morse
from certify.system import load_system

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(HERE / "adversarial"))
import craft  # noqa: E402
from dims_specs import ball_world  # noqa: E402


@pytest.fixture(scope="module")
def ball3(tmp_path_factory):
    path = tmp_path_factory.mktemp("ball3") / "ball3.toml"
    path.write_text(ball_world(3, [((1.0, 0.5, 0.0), 1.0)], [-3.0, 0.0, 0.0], k=3, name="ball3"))
    return path


def test_a_ball_world_in_r3_has_chi_two(ball3):
    assert load_system(ball3).euler_characteristic == 2
    assert read_spec(ball3.read_bytes()).chi == 2


@pytest.mark.parametrize("obligation", ["navigation.boundary", "navigation.morse"])
def test_a_ball_world_in_r3_certifies_navigation(ball3, obligation):
    search = search_morse if obligation == "navigation.morse" else search_boundary
    evidence = search(load_system(ball3), SearchContext(budget=Budget(400_000, 300.0)))
    assert evidence.claim == "PROVED", evidence.reason
    data = ball3.read_bytes()
    cert = craft.envelope(data, "ball3", obligation, "PROVED", "interval", evidence.certificate)
    v = check_certificate(cert, data)
    assert v.status == "ACCEPTED" and v.verdict == "PROVED" and "WARNING" not in v.reason, v.reason
    if obligation == "navigation.morse":
        assert sorted(c["index"] for c in evidence.detail["critical_points"]) == [0, 2]


@pytest.mark.slow
def test_the_three_bead_necklace_certifies_navigation_on_its_component(tmp_path):
    (tmp_path / "systems").mkdir()
    spec = tmp_path / "systems" / "necklace3.toml"
    spec.write_bytes((ROOT / "systems" / "necklace3.toml").read_bytes())
    run = subprocess.run([sys.executable, "-m", "certify.cli", "run", str(spec), "--json", "--proofs",
                          str(tmp_path / "proofs"), "--only", "navigation.boundary", "--only", "navigation.morse"],
                         capture_output=True, text=True)
    out = json.loads(run.stdout)
    verdicts = {o["id"]: o["verdict"] for o in out["obligations"]}
    assert verdicts == {"navigation.boundary": "PROVED", "navigation.morse": "PROVED"}, run.stdout[-2000:]
    tags = json.loads((tmp_path / "proofs" / "necklace3" / "navigation.morse.json").read_text())["evidence"]["tree"]
    assert "c" in tags  # the other cyclic order is another component
