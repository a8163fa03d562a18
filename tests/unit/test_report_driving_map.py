"""The report's driving map for every dim S: delta over U0 x U1 (dim S = 1) or over U0 x U1_1 with the other
steering inputs held at the middle of their intervals (dim S >= 2), witnesses drawn at their (u0, u1_1)."""

from pathlib import Path

import pytest

from certify.report import figures
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name,witness", [("unicycle", (1.0, 0.0)), ("geared_unicycle", (1.0, 0.0, 0.0))])
def test_the_driving_map_draws_every_dim_s_with_its_witnesses(name, witness):
    system = load_system(ROOT / "systems" / f"{name}.toml")
    picture = figures.driving_map(system, [], {"u+": witness})
    assert picture.key == "delta" and "<svg" in picture.svg
    sliced = "the slice u1_2" in picture.caption
    assert sliced == (len(system.U1_box) > 1)
