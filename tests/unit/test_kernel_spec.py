"""The kernel's reading of specs: the derived e_j, gamma, chi and the exact numbers."""

from fractions import Fraction as F
from pathlib import Path

import pytest
from flint import fmpq

from certify.kernel.balls import Tape
from certify.kernel.spec import SpecError, read_spec
from tests.generated_specs import plane_spec

ROOT = Path(__file__).resolve().parents[2]


def test_unicycle_sphere_world_entries_and_defaults():
    spec = read_spec((ROOT / "systems/unicycle.toml").read_bytes())
    assert spec.name == "unicycle" and spec.chi == -2 and spec.k == 4 and len(spec.entries) == 4
    assert spec.destination == (F(7, 2), F(0)) and spec.u0 == (F(-1), F(1))
    x, y = fmpq(1, 3), fmpq(-1, 7)
    values = Tape(list(spec.entries) + [spec.gamma], spec.body).run({"x": x, "y": y})
    expected = [25 - x**2 - y**2, (x - 2)**2 + y**2 - 1, (x + 2)**2 + (y - 1)**2 - fmpq(49, 100),
                x**2 + (y + fmpq(5, 2))**2 - fmpq(64, 100), (x - fmpq(7, 2))**2 + y**2]
    assert values == expected


def test_beads_torus_functions_and_declared_chi():
    spec = read_spec((ROOT / "systems/beads.toml").read_bytes())
    assert spec.periodic and spec.chi == 0 and spec.constants["eps"] == F(1, 20)
    assert spec.destination[1] == F("3.141592653589793")  # the decimal as written, not the double
    assert spec.gamma[0] == "add" and spec.gamma[1][1] == "DIST"


def test_robot_radius_dilates_disks():
    text = (ROOT / "tests/conformance/fixtures/systems/disk1.toml").read_text().replace(
        "robot_radius = 0.0", "robot_radius = 0.125")
    spec = read_spec(text.encode())
    e = Tape(list(spec.entries), spec.body).run({"x": fmpq(0), "y": fmpq(0)})
    assert e == [fmpq(49, 64), fmpq(9, 100) + fmpq(1, 100) - fmpq(3, 8) ** 2]


@pytest.mark.parametrize("edit", [
    ("\nk = 5", "\nk = 0"), ("\nk = 5", "\nk = 2.5"), ("\nk = 5", "\nk = true"), ('space = "plane"', 'space = "sphere"'),
    ('delta = "u0"', 'delta = "u0 +"'), ('delta = "u0"', 'delta = "__import__(1)"'), ("[0.0, 0.0], radius = 1.0", "[0.0], radius = 1.0"),
    ('c = ["cos(s)", "sin(s)"]', 'c = ["cos(s)"]'), ("u0 = [-1.0, 1.0]", "u0 = [1.0, -1.0]"), ('name = "disk1"', 'name = "Disk 1"'),
    ("u0 = [-1.0, 1.0]", "u0 = [-inf, 1.0]"), ("radius = 0.25", "radius = -2.0"),
])
def test_bad_specs_are_refused(edit):
    text = (ROOT / "tests/conformance/fixtures/systems/disk1.toml").read_text()
    assert edit[0] in text
    with pytest.raises(SpecError):
        read_spec(text.replace(edit[0], edit[1], 1).encode())
    with pytest.raises(SpecError):
        read_spec(b"\xff\xfe not toml")


@pytest.mark.parametrize("disks, chi", [
    ("{ center = [0.5, 0.0], radius = 0.25 }", 0),
    ("{ center = [0.5, 0.0], radius = 0.25 }, { center = [-0.5, 0.0], radius = 0.25 }", -1),
    ("{ center = [3.0, 0.0], radius = 0.25 }", None),                                         # outside
    ("{ center = [0.75, 0.0], radius = 0.25 }", None),                                        # touches the rim
    ("{ center = [0.5, 0.0], radius = 0.25 }, { center = [0.0, 0.0], radius = 0.25 }", None),  # touch each other
    ("{ center = [0.5, 0.0], radius = 0.25 }, { center = [0.1, 0.0], radius = 0.25 }", None),  # overlap
])
def test_chi_of_a_sphere_world_needs_disjoint_disks_inside_the_workspace(disks, chi):
    from certify.kernel.spec import read_spec

    text = _SPHERE.replace("DISKS", disks)
    assert read_spec(text.encode()).chi == chi
    # the robot radius dilates the disks and shrinks the workspace: a small one is enough to touch
    if chi is not None:
        assert read_spec(text.replace("robot_radius = 0.0", "robot_radius = 0.25").encode()).chi is None


_SPHERE = plane_spec("w", """
[body.sphere_world]
workspace = { center = [0.0, 0.0], radius = 1.0 }
robot_radius = 0.0
disks = [DISKS]
""", "0.0, 0.5")
