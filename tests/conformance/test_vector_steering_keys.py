"""Adversarial values of the keys with one entry per steering coordinate, and the same spec read by both readers.

[inputs] u1, [plans.drive] u1, [contact] branches, [steering] space and bounds, and the sphere world's centers and
radii on a dim S = 2, dim B = 3 spec: every malformed value (wrong length or shape, nested too deep, not a number,
lo >= hi, nan or inf) is one spec error naming the file, the key and the value (exit 2, nothing written), and the
kernel's own reader refuses it too, naming the key and the value (an unreadable spec, or a CertError when the key is
read for a claim): no certificate rests on a misread.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from certify.kernel.boxes import CertError
from certify.kernel.spec import SpecError as KernelSpecError
from certify.kernel.spec import read_spec

ROOM = Path(__file__).resolve().parents[1] / "specs" / "steering" / "room3d.toml"
U1 = "u1 = [[-1.0, 1.0], [-0.5, 0.5]]"
DRIVE = 'u1 = ["0", "0"]'
PLANS = "[plans]\n"
SPACE = 'space = "torus"'
WS = "workspace = { center = [0.0, 0.0, 0.0], radius = 5.0 }"
DISK = "{ center = [2.0, 0.0, 0.0], radius = 1.0 }"


def _branches(value: str) -> tuple[str, str]:
    return PLANS, f"[contact]\nbranches = {value}\n\n[plans]\n"


def _bounds(value: str) -> tuple[str, str]:
    return SPACE, f'space = "interval"\nbounds = {value}'


# case: (old, new, what the loader's line holds besides file and line, what the kernel's message holds): each
# fragment names the key and shows the offending value (the loader as written, the kernel as exact rationals)
CASES = {
    "u1_nested_too_deep": (U1, "u1 = [[[-1.0, 1.0]], [-0.5, 0.5]]", "[inputs] u1=[[[-1.0, 1.0]], [-0.5, 0.5]]: entry 0",
                           "[inputs] u1[0] = [[-1, 1]]"),
    "u1_pair_and_number": (U1, "u1 = [[-1.0, 1.0], 0.5]", "[inputs] u1=[[-1.0, 1.0], 0.5]: entry 1 = 0.5",
                           "[inputs] u1[1] = 1/2"),
    "u1_pair_and_string": (U1, 'u1 = [[-1.0, 1.0], "x"]', "[inputs] u1=[[-1.0, 1.0], 'x']: entry 1 = 'x'",
                           "[inputs] u1[1] = 'x'"),
    "u1_strings": (U1, 'u1 = [["a", "b"], [-0.5, 0.5]]', "entry 0 = ['a', 'b']: expected a number, got str",
                   "[inputs] u1[0][0] = 'a'"),
    "u1_bool": (U1, "u1 = [[true, 1.0], [-0.5, 0.5]]", "[inputs] u1=[[True, 1.0], [-0.5, 0.5]]: entry 0 = [True, 1.0]",
                "[inputs] u1[0][0] = True"),
    "u1_three_numbers": (U1, "u1 = [[-1.0, 1.0, 2.0], [-0.5, 0.5]]", "entry 0 = [-1.0, 1.0, 2.0]: expected [lo, hi]",
                         "[inputs] u1[0] = [-1, 1, 2]"),
    # nested beyond what tomllib parses: no key can be named, the message says why
    "u1_nested_900_deep": (U1, "u1 = " + "[" * 900 + "1.0" + "]" * 900, "values nest too deeply", "nest too deeply"),
    "u1_empty": (U1, "u1 = []", "[inputs] u1=[]: expected [lo, hi]", "[inputs] u1 = []"),
    "u1_nine": (U1, "u1 = [" + ", ".join(["[-1.0, 1.0]"] * 9) + "]", "[inputs] u1=[[-1.0, 1.0], [-1.0, 1.0]",
                "[inputs] u1 = [[-1, 1], [-1, 1]"),
    "u1_lo_equals_hi": (U1, "u1 = [[-1.0, 1.0], [0.5, 0.5]]", "entry 1 = [0.5, 0.5] needs lo < hi",
                        "[inputs] u1[1] = [1/2, 1/2]: needs lo < hi"),
    "u1_lo_above_hi": (U1, "u1 = [[-1.0, 1.0], [0.5, -0.5]]", "[inputs] u1=[[-1.0, 1.0], [0.5, -0.5]]: empty interval",
                       "[inputs] u1[1] = [1/2, -1/2]: empty interval"),
    "u1_infinite": (U1, "u1 = [[-1.0, 1.0], [-inf, 0.5]]", "entry 1 = [-inf, 0.5]: numbers must be finite",
                    "[inputs] u1[1][0] = -inf: non-finite"),
    "u1_nan": (U1, "u1 = [[-1.0, 1.0], [nan, 0.5]]", "entry 1 = [nan, 0.5]: numbers must be finite",
               "[inputs] u1[1][0] = nan: non-finite"),
    "u1_one": (U1, "u1 = [[-1.0, 1.0]]", "[inputs] u1=[[-1.0, 1.0]]: needs one [lo, hi] per steering coordinate (2), "
               "got 1", "[inputs] u1 = [[-1, 1]]: expected one [lo, hi] per steering coordinate (2), got 1"),
    "u1_three": (U1, "u1 = [[-1.0, 1.0], [-0.5, 0.5], [-1.0, 1.0]]", "[inputs] u1=[[-1.0, 1.0], [-0.5, 0.5], [-1.0, "
                 "1.0]]: needs one [lo, hi] per steering coordinate (2), got 3", "[inputs] u1 = [[-1, 1], [-1/2, 1/2], "),
    "u1_one_flat_pair": (U1, "u1 = [-1.0, 1.0]", "[inputs] u1=[-1.0, 1.0]: needs [[lo, hi], ...]",
                         "[inputs] u1 = [-1, 1]: expected [[lo, hi], ...]"),
    "drive_empty": (DRIVE, "u1 = []", "[plans.drive] u1=[]: expected an expression string or a list",
                    "[plans.drive] u1 = []"),
    "drive_number": (DRIVE, 'u1 = ["0", 0]', "[plans.drive] u1=['0', 0]: expected an expression string or a list",
                     "[plans.drive] u1 = ['0', 0]"),
    "drive_nested": (DRIVE, 'u1 = [["0"], "0"]', "[plans.drive] u1=[['0'], '0']: expected an expression string",
                     "[plans.drive] u1 = [['0'], '0']"),
    "drive_one": (DRIVE, 'u1 = ["0"]', "[plans.drive] u1=['0']: needs 2 expressions", "[plans.drive] u1 = ['0'] is "
                  "not 2"),
    "drive_three": (DRIVE, 'u1 = ["0", "0", "0"]', "[plans.drive] u1=['0', '0', '0']: needs 2 expressions",
                    "[plans.drive] u1 = ['0', '0', '0'] is not 2"),
    "drive_one_string": (DRIVE, 'u1 = "0"', "[plans.drive] u1='0': needs a list of expressions",
                         "[plans.drive] u1 = '0' is not 2"),
    "branches_mixed": (*_branches('[["0", "0"], "0"]'), "[contact] branches=[['0', '0'], '0']: expected a list",
                       "[contact] branches[1] = '0' is not 2"),
    "branches_empty_inner": (*_branches('[[], ["0", "0"]]'), "[contact] branches=[[], ['0', '0']]: expected a list "
                             "of lists of expression strings", "[contact] branches[0] = [] is not 2"),
    "branches_number": (*_branches('[["0", 1]]'), "[contact] branches=[['0', 1]]: expected a list of lists",
                        "[contact] branches[0] = ['0', 1] is not 2"),
    "branches_nested": (*_branches('[[["0"], "0"]]'), "[contact] branches=[[['0'], '0']]: expected a list of lists",
                        "[contact] branches[0] = [['0'], '0'] is not 2"),
    "branches_short": (*_branches('[["0"]]'), "[contact] branches=['0']: branches[0] needs 2 expressions",
                       "[contact] branches[0] = ['0'] is not 2"),
    "branches_long": (*_branches('[["0", "0", "0"]]'), "[contact] branches=['0', '0', '0']: branches[0] needs 2",
                      "[contact] branches[0] = ['0', '0', '0'] is not 2"),
    "branches_flat": (*_branches('["0", "0"]'), "[contact] branches='0': branches[0] needs a list of expressions",
                      "[contact] branches[0] = '0' is not 2"),
    "branches_string": (*_branches('"0"'), "[contact] branches='0': expected a list", "[contact] branches = '0' is not "
                        "a list"),
    "branches_steering_name": (*_branches('[["0", "yaw"]]'), "[contact] branches[0][1]='yaw': unknown name 'yaw'",
                               "[contact] branches"),
    "space_per_coordinate": (SPACE, 'space = ["circle", "interval"]', "[steering] space=['circle', 'interval']: must "
                             "be one of", "[steering] space"),
    "interval_without_bounds": (SPACE, 'space = "interval"', "[steering] bounds: an interval steering space needs "
                                "bounds", "[steering] space"),
    "bounds_fewer": (*_bounds("[[-1.0, 1.0]]"), "[steering] bounds=[[-1.0, 1.0]]: needs one [lo, hi] per steering "
                     "coordinate (2), got 1", "[steering] bounds = [[-1, 1]]: expected one [lo, hi] per steering "
                     "coordinate (2)"),
    "bounds_more": (*_bounds("[[-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0]]"), "[steering] bounds=[[-1.0, 1.0], [-1.0, 1.0], "
                    "[-1.0, 1.0]]: needs one [lo, hi] per steering coordinate (2), got 3",
                    "[steering] bounds = [[-1, 1], [-1, 1], [-1, 1]]"),
    "bounds_flat": (*_bounds("[-1.0, 1.0]"), "[steering] bounds=[-1.0, 1.0]: expected a list of [lo, hi] pairs",
                    "[steering] bounds"),
    "bounds_lo_equals_hi": (*_bounds("[[-1.0, 1.0], [1.0, 1.0]]"), "entry 1 = [1.0, 1.0] needs lo < hi",
                            "[steering] bounds[1] = [1, 1]: needs lo < hi"),
    "bounds_lo_above_hi": (*_bounds("[[-1.0, 1.0], [1.0, -1.0]]"), "[steering] bounds=[[-1.0, 1.0], [1.0, -1.0]]: "
                           "empty interval", "[steering] bounds[1] = [1, -1]: empty interval"),
    "bounds_string": (*_bounds('[[-1.0, 1.0], ["a", 1.0]]'), "entry 1 = ['a', 1.0]: expected a number, got str",
                      "[steering] bounds[1][0] = 'a'"),
    "bounds_nested": (*_bounds("[[-1.0, 1.0], [[-1.0], 1.0]]"), "entry 1 = [[-1.0], 1.0]: expected [lo, hi]",
                      "[steering] bounds[1][0] = [-1]"),
    "bounds_nan": (*_bounds("[[-1.0, 1.0], [nan, 1.0]]"), "entry 1 = [nan, 1.0]: numbers must be finite",
                   "[steering] bounds[1][0] = nan: non-finite"),
    "workspace_center_short": (WS, "workspace = { center = [0.0, 0.0], radius = 5.0 }",
                               "[body.sphere_world] workspace.center=[0.0, 0.0]: needs 3 numbers",
                               "[body.sphere_world] workspace.center = [0, 0]: expected a list of 3 numbers"),
    "workspace_center_long": (WS, "workspace = { center = [0.0, 0.0, 0.0, 0.0], radius = 5.0 }",
                              "[body.sphere_world] workspace.center=[0.0, 0.0, 0.0, 0.0]: needs 3 numbers",
                              "[body.sphere_world] workspace.center = [0, 0, 0, 0]"),
    "workspace_center_string": (WS, 'workspace = { center = [0.0, "a", 0.0], radius = 5.0 }',
                                "[body.sphere_world] workspace.center=[0.0, 'a', 0.0]: expected a number, got str",
                                "[body.sphere_world] workspace.center[1] = 'a'"),
    "workspace_center_nested": (WS, "workspace = { center = [0.0, [0.0], 0.0], radius = 5.0 }",
                                "[body.sphere_world] workspace.center=[0.0, [0.0], 0.0]: expected a number",
                                "[body.sphere_world] workspace.center[1] = [0]"),
    "workspace_center_nan": (WS, "workspace = { center = [0.0, nan, 0.0], radius = 5.0 }",
                             "[body.sphere_world] workspace.center=[0.0, nan, 0.0]: numbers must be finite",
                             "sphere_world.workspace.center[1] = nan: non-finite"),
    "workspace_radius_inf": (WS, "workspace = { center = [0.0, 0.0, 0.0], radius = inf }",
                             "[body.sphere_world] workspace.radius=inf: numbers must be finite",
                             "sphere_world.workspace.radius = inf: non-finite"),
    "disk_center_short": (DISK, "{ center = [2.0, 0.0], radius = 1.0 }",
                          "[body.sphere_world] disks[0].center=[2.0, 0.0]: needs 3 numbers",
                          "[body.sphere_world] disks[0].center = [2, 0]: expected a list of 3 numbers"),
    "disk_radius_string": (DISK, '{ center = [2.0, 0.0, 0.0], radius = "1" }',
                           "[body.sphere_world] disks[0].radius='1': expected a number",
                           "[body.sphere_world] disks[0].radius = '1': expected a number"),
    "disk_radius_negative": (DISK, "{ center = [2.0, 0.0, 0.0], radius = -1.0 }",
                             "[body.sphere_world] disks[0].radius=-1.0: must be > 0", "disks ['-1', '7/10']"),
    "nest_short": ("nest = [0.0, 0.0]", "nest = [0.0]", "[task] nest=[0.0]: needs 2 numbers",
                   "[task] nest = [0]: expected a list of 2 numbers"),
}


def _text(case: str) -> str:
    old, new, _, _ = CASES[case]
    text = ROOM.read_text()
    assert old in text
    return text.replace(old, new, 1)


@pytest.mark.parametrize("case", sorted(CASES))
def test_one_spec_error_exit_2_nothing_written(case, cli, tmp_path):
    path = tmp_path / f"{case}.toml"
    path.write_text(_text(case))
    proofs = tmp_path / "proofs"
    run = cli("run", path, "--proofs", proofs, "--samples", "256", "--json")
    assert run.exit_code == 2, (run.stdout, run.stderr)
    assert run.stdout == "" and "Traceback" not in run.stderr
    lines = run.stderr.strip().splitlines()
    fragment = CASES[case][2]
    assert len(lines) == 1 and lines[0].startswith(f"certify: {path}:") and fragment in lines[0], lines
    assert list(tmp_path.iterdir()) == [path]


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_kernel_reader_refuses_it_too(case):
    data = _text(case).encode()
    with pytest.raises((KernelSpecError, CertError)) as caught:
        spec = read_spec(data)
        spec.drive_inputs()
        spec.branch_vectors()
    assert CASES[case][3] in str(caught.value), str(caught.value)


def test_the_good_spec_reads_the_same_in_both_readers():
    from certify.system import load_system

    system, spec = load_system(ROOM), read_spec(ROOM.read_bytes())
    assert spec.u1_box == system.U1_box and spec.nest == system.nest
    assert spec.inputs == ("u0",) + tuple(s.name for s in system.u1_syms)
    assert spec.steering_space == system.steering_space == "circle"
