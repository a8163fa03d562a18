"""Adversarial values of the keys with one entry per steering coordinate, and the same spec read by both readers.

[inputs] u1, [plans.drive] u1, [contact] branches and [steering] space on a dim S = 2 spec: every malformed
value is one spec error naming the key (exit 2, nothing written), and the kernel's own reader refuses it too
(an unreadable spec, or a CertError when the key is read for a claim): no certificate rests on a misread.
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

# case: (old, new, key printed, message fragment)
CASES = {
    "u1_nested_too_deep": (U1, "u1 = [[[-1.0, 1.0]], [-0.5, 0.5]]", "[inputs] u1", "expected [lo, hi]"),
    "u1_pair_and_number": (U1, "u1 = [[-1.0, 1.0], 0.5]", "[inputs] u1", "expected a number"),
    "u1_strings": (U1, 'u1 = [["a", "b"], [-0.5, 0.5]]', "[inputs] u1", "expected a number, got str"),
    "u1_bool": (U1, "u1 = [[true, 1.0], [-0.5, 0.5]]", "[inputs] u1", "got bool"),
    "u1_empty": (U1, "u1 = []", "[inputs] u1", "expected [lo, hi]"),
    "u1_nine": (U1, "u1 = [" + ", ".join(["[-1.0, 1.0]"] * 9) + "]", "[inputs] u1", "at most 8"),
    "u1_infinite": (U1, "u1 = [[-1.0, 1.0], [-inf, 0.5]]", "[inputs] u1", "finite"),
    "u1_three": (U1, "u1 = [[-1.0, 1.0], [-0.5, 0.5], [-1.0, 1.0]]", "[inputs] u1", "got 3"),
    "drive_empty": (DRIVE, "u1 = []", "[plans.drive] u1", "expected an expression string or a list"),
    "drive_number": (DRIVE, 'u1 = ["0", 0]', "[plans.drive] u1", "expected an expression string or a list"),
    "drive_nested": (DRIVE, 'u1 = [["0"], "0"]', "[plans.drive] u1", "expected an expression string or a list"),
    "drive_three": (DRIVE, 'u1 = ["0", "0", "0"]', "[plans.drive] u1", "needs 2 expressions"),
    "branches_mixed": (PLANS, '[contact]\nbranches = [["0", "0"], "0"]\n\n[plans]\n', "[contact] branches",
                       "expected a list of expression strings"),
    "branches_empty_inner": (PLANS, '[contact]\nbranches = [[], ["0", "0"]]\n\n[plans]\n', "[contact] branches",
                             "lists of expression strings"),
    "branches_number": (PLANS, '[contact]\nbranches = [["0", 1]]\n\n[plans]\n', "[contact] branches",
                        "lists of expression strings"),
    "branches_steering_name": (PLANS, '[contact]\nbranches = [["0", "yaw"]]\n\n[plans]\n',
                               "[contact] branches[0][1]", "unknown name 'yaw'"),
    "space_per_coordinate": ('space = "torus"', 'space = ["circle", "interval"]', "[steering] space",
                             "must be one of"),
    "interval_without_bounds": ('space = "torus"', 'space = "interval"', "[steering] bounds", "needs bounds"),
    "bounds_one_for_two": ('space = "torus"', 'space = "interval"\nbounds = [[-1.0, 1.0]]', "[steering] bounds",
                           "one [lo, hi] per coordinate"),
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
    _, _, key, fragment = CASES[case]
    assert len(lines) == 1 and str(path) in lines[0] and key in lines[0] and fragment in lines[0], lines
    assert not proofs.exists() or list(proofs.iterdir()) == []


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_kernel_reader_refuses_it_too(case):
    data = _text(case).encode()
    with pytest.raises((KernelSpecError, CertError)):
        spec = read_spec(data)
        spec.drive_inputs()
        spec.branch_vectors()


def test_the_good_spec_reads_the_same_in_both_readers():
    from certify.system import load_system

    system, spec = load_system(ROOM), read_spec(ROOM.read_bytes())
    assert spec.u1_box == system.U1_box and spec.nest == system.nest
    assert spec.inputs == ("u0",) + tuple(s.name for s in system.u1_syms)
    assert spec.steering_space == system.steering_space == "circle"
