"""The invalid-spec table: every file in tests/specs/invalid/ is refused with one clear message.

For each case `certify run` exits 2, prints one line on stderr naming the file, the key
(and the line, marked `# <- error` in the file, where there is one) and the value, shows
no traceback, writes nothing under --proofs, and executes nothing from the spec.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from certify.spec import SpecError
from certify.system import load_system

INVALID = Path(__file__).resolve().parents[1] / "specs" / "invalid"
MARK = b"# <- error"

# case: (key as printed, message fragment, value as printed or None)
CASES: dict[str, tuple[str, str, str | None]] = {
    # tables and keys
    "unknown_table": ("[automation]", "unknown table (did you mean 'automaton'?)", None),
    "unknown_key_drive_gian": ("[plans] drive_gian", "unknown key (did you mean 'drive_gain'?)", "=1.0"),
    "unknown_key_description": ("[system] descripton", "did you mean 'description'?", "='typo'"),
    "unknown_key_sphere_world": ("[body.sphere_world] robot_radious", "did you mean 'robot_radius'?", "=0.1"),
    "unknown_key_plans_drive": ("[plans.drive] u2", "unknown key", "='0'"),
    "missing_table_dynamics": ("[dynamics]", "missing required table", None),
    "missing_table_plans_drive": ("[plans.drive]", "missing required table", None),
    "missing_key_delta": ("[dynamics] delta", "missing required key", None),
    "missing_key_k": ("[navigation] k", "missing required key", None),
    "table_is_a_number": ("[navigation]", "must be a table, got int", None),
    "missing_obstacles": ("[body] obstacles", "give obstacles or a [body.sphere_world] table", None),
    "obstacles_and_sphere_world": ("[body] obstacles", "not both", None),
    # types and names
    "name_not_string": ("[system] name", "expected a string, got int", "=3"),
    "bad_system_name": ("[system] name", "must match [a-z0-9_-]+", "='Uni Cycle'"),
    "space_bad_choice": ("[body] space", "must be one of 'plane', 'torus'", "='sphere'"),
    "coords_not_list": ("[steering] coords", "expected a non-empty list of names", "='s'"),
    "coords_reserved_name": ("[steering] coords", "'v' is a reserved name", "=['v']"),
    "coords_shared": ("[body] coords", "distinct names", "=['s', 'y']"),
    "k_zero": ("[navigation] k", "must be an integer >= 1", "=0"),
    "k_not_integer": ("[navigation] k", "must be an integer >= 1, got float", "=2.5"),
    "k_true": ("[navigation] k", "must be an integer >= 1, got bool", "=True"),
    "k_string": ("[navigation] k", "got str", "='4'"),
    "drive_gain_negative": ("[plans] drive_gain", "must be > 0", "=-1.0"),
    "drive_gain_inf": ("[plans] drive_gain", "numbers must be finite", "=inf"),
    "input_nan": ("[inputs] u0", "numbers must be finite", "=[nan, 1.0]"),
    "input_minus_inf": ("[inputs] u1", "numbers must be finite", "=[-inf, 1.0]"),
    "number_1e400": ("[task] destination", "numbers must be finite", "=[inf, 0.0]"),
    "empty_input_box": ("[inputs] u0", "empty interval: lo=1.0 > hi=-1.0", "=[1.0, -1.0]"),
    "input_three_numbers": ("[inputs] u1", "expected [lo, hi]", "=[-1.0, 0.0, 1.0]"),
    "c_wrong_length": ("[dynamics] c", "needs one entry per body coordinate (2), got 1", None),
    "destination_wrong_length": ("[task] destination", "needs 2 numbers", "=[3.5]"),
    "nest_wrong_length": ("[task] nest", "needs 1 number", "=[0.0, 1.0]"),
    "constant_not_number": ("[constants] rho", "expected a number, got str", "='0.5'"),
    "constant_reserved_name": ("[constants] pi", "'pi' is reserved", "=3.0"),
    "function_not_string": ("[functions] f", "must be an expression string in x", "=3"),
    "function_reserved_name": ("[functions] sin", "'sin' is reserved", "='x'"),
    "seed_negative": ("[simulation] seed", "must be an integer >= 0", "=-1"),
    "runs_zero": ("[simulation] runs", "must be an integer >= 1", "=0"),
    # geometry and ranges
    "destination_in_disk": ("[task] destination", "outside the interior of B (the obstacle entry disks[0]", "=[2.0, 0.0]"),
    "destination_on_boundary": ("[task] destination", "outside the interior of B (the obstacle entry workspace is 0",
                                "=[5.0, 0.0]"),
    "destination_outside_obstacles": ("[task] destination", "outside the interior of B", "=[1.0, 1.2]"),
    "disks_overlap": ("[body.sphere_world] disks[1]", "overlaps disks[0]", "'center': [1.0, 1.0]"),
    "disk_leaves_workspace": ("[body.sphere_world] disks[1]", "leaves the workspace", "'center': [-4.5, 0.0]"),
    "disks_overlap_robot_radius": ("[body.sphere_world] disks[1]", "overlaps disks[0] (after dilation",
                                   "'center': [0.3, 0.0]"),
    "disk_leaves_robot_radius": ("[body.sphere_world] disks[1]", "leaves the workspace (after dilation",
                                 "'center': [-3.6, 0.0]"),
    "robot_radius_too_big": ("[body.sphere_world] robot_radius", "smaller than the workspace radius", "=5.0"),
    "align_leave_ge_enter": ("[automaton] align_leave", "must be < align_enter = 0.9", "=0.95"),
    "align_enter_above_one": ("[automaton] align_enter", "must be <= 1", "=1.5"),
    "done_phi_zero": ("[automaton] done_phi", "must be > 0", "=0.0"),
    # expressions
    "expr_attribute": ("[dynamics] delta", "unexpected character '.'", "='u0.real'"),
    "expr_subscript": ("[dynamics] c[1]", "unexpected character '['", "='x[0]'"),
    "expr_string": ("[dynamics] delta", "unexpected character \"'\"", "=\"'u0'\""),
    "expr_lambda": ("[dynamics] delta", "unexpected character ':'", "='lambda: u0'"),
    "expr_comprehension": ("[dynamics] delta", "unexpected character '['", "='[u0 for u0 in (1, 2)]'"),
    "expr_unknown_name": ("[dynamics] delta", "unknown name 'w0'", "='w0'"),
    "expr_unknown_call": ("[dynamics] c[0]", "unknown function 'coz' (did you mean 'cos'?)", "='coz(s)'"),
    "expr_wrong_arity": ("[dynamics] c[1]", "'atan2' takes 2 arguments, given 1", "='atan2(s)'"),
    "expr_dunder_import": ("[dynamics] delta", "unexpected character", "__import__('os')"),
    "expr_huge_exponent": ("[dynamics] delta", "outside [-100, 100]", "='u0 * 2^10^10'"),
    "expr_huge_power_of_number": ("[dynamics] delta", "exceed 4096 bits", "='u0 * ((10^100)^100)^100'"),
    "expr_deep_nesting": ("[dynamics] delta", "nests deeper than 60 levels", "='((((("),
    "expr_inline_blowup": ("[dynamics] c[0]", "grows beyond 20000 nodes (after inlining functions)",
                           "='f(f(f(f("),
    "function_inline_blowup": ("[functions] f9", "grows beyond 20000 nodes", "='f8(f8(x))'"),
    "expr_1e400_text": ("[dynamics] delta", "number '1e400' is out of range", "='1e400 * u0'"),
    "expr_complex_constant": ("[dynamics] delta", "not real", "='sqrt(-1) * u0'"),
    "expr_division_by_zero": ("[dynamics] delta", "division by zero", "='u0 / (u1 - u1)'"),
    "expr_empty": ("[dynamics] delta", "empty expression", "=''"),
    "expr_v_outside_drive": ("[dynamics] delta", "unknown name 'v'", "='v'"),
    "expr_comparison": ("[dynamics] delta", "unexpected character '<'", "='u0 < 1'"),
    "expr_keyword_argument": ("[dynamics] c[0]", "unexpected character '='", "='cos(s=s)'"),
    "expr_semicolon": ("[dynamics] delta", "unexpected character ';'", "='u0; u1'"),
    "expr_walrus": ("[dynamics] delta", "unexpected character ':'", "='(a := u0)'"),
    "expr_bitwise_and": ("[dynamics] delta", "unexpected character '&'", "='u0 & u1'"),
    "expr_gamma_unknown_name": ("[navigation] gamma", "unknown name 'z'", "='(x - 3.5)^2 + z^2'"),
    "expr_obstacle_unknown_call": ("[body] obstacles[0]", "unknown function 'dist'", "='dist(t1 - t2) - 0.25'"),
    # one entry per steering coordinate (dim S = 2) and balls in R^3
    "u1_box_wrong_length": ("[inputs] u1", "needs one [lo, hi] per steering coordinate (2), got 1", "=[[-1.0, 1.0]]"),
    "u1_flat_two_coords": ("[inputs] u1", "needs [[lo, hi], ...], one interval per steering coordinate (2)",
                           "=[-1.0, 1.0]"),
    "u1_box_empty_interval": ("[inputs] u1", "empty interval: lo=0.5 > hi=-0.5", "=[[-1.0, 1.0], [0.5, -0.5]]"),
    "drive_u1_wrong_length": ("[plans.drive] u1", "needs 2 expressions, one per steering coordinate (2), got 1",
                              "=['0']"),
    "drive_u1_string_two_coords": ("[plans.drive] u1", "needs a list of expressions, one per steering coordinate",
                                   "='0'"),
    "drive_u1_unknown_name": ("[plans.drive] u1[1]", "unknown name 'w'", "='w'"),
    "delta_u1_two_coords": ("[dynamics] delta", "unknown name 'u1' (did you mean 'u1_2'?)", "='u0 * u1'"),
    "delta_u1_3_two_coords": ("[dynamics] delta", "unknown name 'u1_3'", "='u0 * (1 + u1_3^2)'"),
    "coords_reserved_u1_1": ("[steering] coords", "'u1_1' is a reserved name", "=['u1_1', 'pitch']"),
    "steering_torus_with_bounds": ("[steering] bounds", "bounds apply to an interval steering space only", None),
    "branches_wrong_length": ("[contact] branches", "branches[0] needs 2 expressions", "=['0']"),
    "branches_flat_two_coords": ("[contact] branches", "branches[0] needs a list of expressions", "='0'"),
    "ball_center_wrong_length": ("[body.sphere_world] disks[0].center", "needs 3 numbers", "=[2.0, 0.0]"),
    # files
    "invalid_toml": ("", "not valid TOML: Invalid value", None),
    "duplicate_key": ("", "not valid TOML: Cannot overwrite a value", None),
    "deep_toml_arrays": ("", "nest too deeply", None),
    "non_utf8": ("", "file is not UTF-8 text (byte 0xe9", None),
}


def _marked_line(path: Path) -> int | None:
    lines = [i + 1 for i, line in enumerate(path.read_bytes().split(b"\n")) if MARK in line]
    assert len(lines) <= 1, f"{path.name}: at most one line may carry the error mark"
    return lines[0] if lines else None


def test_the_table_covers_every_file_and_is_large():
    files = {p.stem for p in INVALID.glob("*.toml")}
    assert files == set(CASES), (sorted(files - set(CASES)), sorted(set(CASES) - files))
    assert len(CASES) >= 40


@pytest.mark.parametrize("case", sorted(CASES))
def test_load_raises_one_spec_error(case):
    path = INVALID / f"{case}.toml"
    key, fragment, value = CASES[case]
    with pytest.raises(SpecError) as info:
        load_system(path)
    err = info.value
    assert err.file == str(path)
    assert err.key == key
    assert fragment in err.message
    assert err.line == _marked_line(path)
    text = str(err)
    where = f"{path}:{err.line}:" if err.line else f"{path}:"
    assert text.startswith(where)
    if key:
        assert f" {key}" in text
    if value is not None:
        assert value in text
    assert "\n" not in text


@pytest.mark.parametrize("case", sorted(CASES))
def test_certify_run_exits_2_writes_nothing(case, cli, tmp_path):
    path = INVALID / f"{case}.toml"
    proofs = tmp_path / "proofs"
    proofs.mkdir()
    run = cli("run", path, "--proofs", proofs, "--samples", "256", "--json")
    assert run.exit_code == 2, (run.stdout, run.stderr, run.exception)
    assert run.exception is None
    assert "Traceback" not in run.stderr and "Traceback" not in run.stdout
    assert run.stdout == ""
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert str(path) in lines[0]
    key, fragment, _ = CASES[case]
    assert key in lines[0] and fragment in lines[0]
    line = _marked_line(path)
    if line is not None:
        assert f"{path}:{line}:" in lines[0]
    assert list(proofs.iterdir()) == []
    assert not (tmp_path / "reports").exists()


def test_a_bad_spec_stops_the_good_ones_too(cli, tmp_path, root):
    """Specs load before anything runs: a bad second spec means no run of the first."""
    proofs = tmp_path / "proofs"
    run = cli("run", root / "systems" / "unicycle.toml", INVALID / "k_zero.toml", "--proofs", proofs, "--json")
    assert run.exit_code == 2
    assert run.stdout == ""
    assert not proofs.exists() or list(proofs.iterdir()) == []


def test_missing_file_is_a_spec_error(cli, tmp_path):
    run = cli("run", tmp_path / "absent.toml", "--proofs", tmp_path / "proofs")
    assert run.exit_code == 2
    assert "absent.toml" in run.stderr and "no such file" in run.stderr
    assert "Traceback" not in run.stderr


def test_the_dunder_import_case_executes_nothing(cli, tmp_path):
    """The expression names a file it would create if it were ever executed."""
    target = Path("/tmp/certify_pwned")
    if target.exists():
        target.unlink()
    run = cli("run", INVALID / "expr_dunder_import.toml", "--proofs", tmp_path / "proofs")
    assert run.exit_code == 2
    assert not target.exists()


@pytest.mark.parametrize("case", ["expr_dunder_import", "deep_toml_arrays", "non_utf8"])
def test_a_real_process_prints_one_line_and_exits_2(case, tmp_path):
    """Outside click's test runner too: the interpreter's own stderr holds one line, no traceback."""
    import subprocess
    import sys

    path = INVALID / f"{case}.toml"
    proc = subprocess.run([sys.executable, "-m", "certify.cli", "run", str(path), "--proofs", str(tmp_path / "p")],
                          capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_key_given_twice_is_named_with_its_table(tmp_path):
    """tomllib says "Cannot overwrite a value (at line L, column C)"; the message also names the key on that line and
    the table it is in (top-level keys without a table), and says nothing more where the line holds no `key =`."""
    from certify.spec.loader import _given_twice

    path = tmp_path / "twice.toml"
    path.write_text((Path(__file__).resolve().parents[1] / "specs" / "invalid" / "duplicate_key.toml").read_text())
    with pytest.raises(SpecError) as err:
        load_system(path)
    assert "Cannot overwrite a value" in str(err.value) and str(err.value).endswith("[navigation] k is given twice")
    assert _given_twice('name = "a"\nname = "b"\n', 2) == ": name is given twice"
    assert _given_twice('[a.b]\nx = 1\n[c]\n  y.z = 2\n', 4) == ": [c] y.z is given twice"
    assert _given_twice('[a]\nt = { u = 1, u = 2 }\n', 1) == "" and _given_twice("x = 1\n", None) == ""
