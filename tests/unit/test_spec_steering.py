"""Vector steering (dim S >= 2) and balls in R^n: the loader, the System fields and the kernel's own reader.

[inputs] u1 is [lo, hi] (dim S = 1) or [[lo, hi], ...] (one per steering coordinate), [plans.drive] u1 an
expression or a list of them, [contact] branches a list of expressions or of lists; delta names the steering
inputs u1 (dim S = 1) or u1_1, ..., u1_m; [steering] space = "torus" makes every coordinate an angle.
"""

from fractions import Fraction as F
from pathlib import Path

import pytest
import sympy

from certify.kernel.boxes import CertError
from certify.kernel.spec import SpecError as KernelSpecError
from certify.kernel.spec import read_spec
from certify.spec import SpecError
from certify.spec.loader import _validate
from certify.system import build_system, load_system

ROOT = Path(__file__).resolve().parents[2]
ROOM = ROOT / "tests" / "specs" / "steering" / "room3d.toml"


def _system(text: str, name: str = "spec.toml"):
    import hashlib
    import tomllib

    return build_system(_validate(name, text, hashlib.sha256(text.encode()).hexdigest(), tomllib.loads(text)))


def test_room3d_fields_one_per_steering_coordinate():
    system = load_system(ROOM)
    assert system.steering_space == "circle" and system.steer_periodic == (True, True)
    assert [s.name for s in system.u1_syms] == ["u1_1", "u1_2"]
    assert system.U1_box == ((F(-1), F(1)), (F(-1, 2), F(1, 2)))
    assert system.plans.drive_u1s == (sympy.Integer(0), sympy.Integer(0))
    assert system.U1 == system.U1_box[0] and system.u1 == system.u1_syms[0]  # the first coordinate's view
    assert system.branches is None and system.branch_vectors is None
    assert system.euler_characteristic == 3  # a ball in R^3 with two ball holes: 1 + 2
    assert system.body_box == ((F(-5), F(5)),) * 3
    assert len(system.obstacles) == 3 and system.obstacles[0].free_symbols == set(system.body_syms)


def test_dim_one_fields_unchanged_and_one_tuples():
    uni = load_system(ROOT / "systems" / "unicycle.toml")
    assert uni.U1 == (F(-1), F(1)) and uni.U1_box == (uni.U1,)
    assert uni.u1.name == "u1" and uni.u1_syms == (uni.u1,)
    assert uni.plans.drive_u1s == (uni.plans.drive_u1,) == (sympy.Integer(0),)
    beads = load_system(ROOT / "systems" / "beads.toml")
    assert beads.branch_vectors == tuple((z,) for z in beads.branches) and len(beads.branches) == 2


def test_dim_one_accepts_the_list_spellings_too():
    text = (ROOT / "systems" / "beads.toml").read_text()
    nested = (text.replace("u1 = [-1.0, 1.0]", "u1 = [[-1.0, 1.0]]").replace('u1 = "v"', 'u1 = ["v"]')
              .replace('branches = ["t1", "t2"]', 'branches = [["t1"], ["t2"]]'))
    assert nested != text
    a, b = _system(text), _system(nested)
    assert (a.U1, a.U1_box, a.plans.drive_u1, a.branches) == (b.U1, b.U1_box, b.plans.drive_u1, b.branches)
    ka, kb = read_spec(text.encode()), read_spec(nested.encode())
    assert ka.u1 == kb.u1 == (F(-1), F(1)) and ka.drive_inputs() == kb.drive_inputs()
    assert ka.branches() == kb.branches() and len(ka.branch_vectors()) == 2


def test_branches_as_vectors_and_delta_in_every_steering_input():
    text = ROOM.read_text().replace('delta = "u0"', 'delta = "u0 * (2 + u1_1 * u1_2)"').replace(
        "[plans]\n", '[contact]\nbranches = [["atan2(y, x)", "0"], ["0", "z"]]\n\n[plans]\n')
    system = _system(text)
    assert system.delta.free_symbols == {system.u0, *system.u1_syms}
    assert [[str(e) for e in z] for z in system.branch_vectors] == [["atan2(y, x)", "0"], ["0", "z"]]
    spec = read_spec(text.encode())
    assert spec.inputs == ("u0", "u1_1", "u1_2") and len(spec.branch_vectors()) == 2
    with pytest.raises(CertError):
        spec.branches()  # the dim-1 reading refuses dim S = 2
    with pytest.raises(CertError):
        spec.u1  # noqa: B018


def test_interval_steering_in_two_coordinates():
    text = ROOM.read_text().replace('space = "torus"', 'space = "interval"\nbounds = [[-3.0, 3.0], [-1.0, 1.0]]')
    system = _system(text)
    assert system.steering_space == "interval" and system.steer_box == ((F(-3), F(3)), (F(-1), F(1)))
    spec = read_spec(text.encode())
    assert spec.steering_bounds == ((F(-3), F(3)), (F(-1), F(1))) and spec.in_steering((F(2), F(1, 2)))
    assert not spec.in_steering((F(2), F(3, 2)))
    outside = text.replace("nest = [0.0, 0.0]", "nest = [0.0, 1.5]")
    with pytest.raises(SpecError, match="nest coordinate 1 lies outside"):
        _system(outside)
    with pytest.raises(KernelSpecError, match="nest"):
        read_spec(outside.encode())


@pytest.mark.parametrize("old, new, match", [
    ("u1 = [[-1.0, 1.0], [-0.5, 0.5]]", "u1 = [[-1.0, 1.0]]", "one \\[lo, hi\\] per steering coordinate"),
    ("u1 = [[-1.0, 1.0], [-0.5, 0.5]]", "u1 = [-1.0, 1.0]", "one per steering coordinate"),
    ("u1 = [[-1.0, 1.0], [-0.5, 0.5]]", "u1 = [[-1.0, 1.0], [0.5, -0.5]]", "empty interval"),
    ('delta = "u0"', 'delta = "u0 * u1"', "delta"),
    ('space = "torus"', 'space = "sphere"', "steering"),
])
def test_the_kernel_reader_refuses_what_the_loader_refuses(old, new, match):
    text = ROOM.read_text().replace(old, new)
    assert text != ROOM.read_text()
    with pytest.raises(SpecError):
        _system(text)
    with pytest.raises(KernelSpecError, match=match):
        read_spec(text.encode())


@pytest.mark.parametrize("drive", ['u1 = ["0"]', 'u1 = "0"', 'u1 = ["0", 1]'])
def test_the_kernel_refuses_a_drive_u1_of_the_wrong_shape(drive):
    spec = read_spec(ROOM.read_text().replace('u1 = ["0", "0"]', drive).encode())
    with pytest.raises(CertError, match="one per steering coordinate"):
        spec.drive_inputs()


def test_balls_in_r3_and_r4():
    system = load_system(ROOM)
    spec = read_spec(ROOM.read_bytes())
    assert spec.sphere_world is not None and len(spec.sphere_world.center) == 3 and spec.chi == 3
    assert len(spec.entries) == len(system.obstacles) == 3
    four = ROOM.read_text().replace('coords = ["x", "y", "z"]', 'coords = ["x", "y", "z", "w"]').replace(
        "[0.0, 0.0, 0.0]", "[0.0, 0.0, 0.0, 0.0]").replace("[2.0, 0.0, 0.0]", "[2.0, 0.0, 0.0, 0.0]").replace(
        "[-2.0, 1.0, 0.5]", "[-2.0, 1.0, 0.5, 0.0]").replace("destination = [3.5, 0.0, 0.0]",
                                                           "destination = [3.5, 0.0, 0.0, 0.0]").replace(
        '"sin(pitch)"]', '"sin(pitch)", "0"]')
    s4 = _system(four)
    assert s4.euler_characteristic == 1 - 2 and read_spec(four.encode()).chi == -1  # R^4: 1 + (-1)^3 M
    short = ROOM.read_text().replace("workspace = { center = [0.0, 0.0, 0.0]", "workspace = { center = [0.0, 0.0]")
    with pytest.raises(SpecError, match=r"center=.*needs 3 numbers"):
        _system(short)
    with pytest.raises(KernelSpecError, match="workspace.center"):
        read_spec(short.encode())
    overlap = ROOM.read_text().replace("[-2.0, 1.0, 0.5]", "[2.5, 0.0, 1.0]")
    with pytest.raises(SpecError, match="overlaps disks\\[0\\]"):
        _system(overlap)
    assert read_spec(overlap.encode()).chi is None  # the kernel computes chi only for disjoint balls
