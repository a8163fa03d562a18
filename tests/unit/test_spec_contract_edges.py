"""Inputs at the edges of the error contract: each is one SpecError naming its key (exit code 2), never a traceback,
a hang, or a spec the loader accepts and the kernel then refuses.  Numbers are read as the decimals they are
written as (as the kernel reads them), bounded in magnitude; names are whole-string matches; tables nest boundedly."""

import json
import math
from fractions import Fraction
from pathlib import Path

import pytest
from click.testing import CliRunner

from certify.cli import main
from certify.spec.errors import SpecError
from certify.spec.schema import ExactFloat, exact
from certify.system import load_system
from certify.verdict import finite

ROOT = Path(__file__).resolve().parents[2]
UNICYCLE = (ROOT / "systems" / "unicycle.toml").read_text()


def _spec(tmp_path: Path, old: str, new: str) -> Path:
    assert old in UNICYCLE, old
    path = tmp_path / "systems" / "unicycle.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(UNICYCLE.replace(old, new, 1))
    return path


CASES = [
    ("radius = 5.0 }", "radius = 1e308 }", "workspace.radius"),              # beyond every float computation
    ("robot_radius = 0.0", "robot_radius = 1e-401", ""),                      # the kernel's exponent limit
    ('c = ["cos(s)"', 'c = ["cos(s) + 1e300*1e300"', "[dynamics] c[0]"),      # a folded constant with no float
    ("nest_tol = 1e-4", "nest_tol = 1.5", "[automaton] nest_tol"),
    ("runs = 1000", "runs = 1000000000", "[simulation] runs"),
    ('name = "unicycle"', 'name = "unicycle\\n"', "[system] name"),           # $ would match before a newline
    ("[navigation]\n", "[navigation]\n" + ".".join(["a"] * 1000) + " = 1\n", ""),  # tables 1000 deep
]


@pytest.mark.parametrize("old,new,key", CASES)
def test_edge_inputs_are_one_spec_error(tmp_path, old, new, key):
    path = _spec(tmp_path, old, new)
    with pytest.raises(SpecError) as err:
        load_system(path)
    assert key in err.value.render()


def test_floats_are_read_as_their_decimal_text_like_the_kernel():
    assert exact(ExactFloat("1.5000000000000003")) == Fraction("1.5000000000000003")
    assert exact(ExactFloat("1.5000000000000003")) != Fraction(repr(1.5000000000000003))  # the double differs
    assert exact(ExactFloat("0.1")) == Fraction(1, 10) and exact(ExactFloat("1_000.5")) == Fraction(2001, 2)


def test_a_destination_on_a_disk_when_read_exactly_is_a_spec_error(tmp_path):
    # disk (2, 0) of radius 1.5000000000000003 and d = (3.5000000000000003, 0): exactly, d is on the disk (e = 0),
    # while the doubles nearest the two decimals are not the same distance apart: the loader sees what the kernel sees
    text = UNICYCLE
    assert "{ center = [2.0, 0.0], radius = 1.0 }" in text and "destination = [3.5, 0.0]" in text
    path = _spec(tmp_path, "{ center = [2.0, 0.0], radius = 1.0 }", "{ center = [2.0, 0.0], radius = 1.5000000000000003 }")
    path.write_text(path.read_text().replace("destination = [3.5, 0.0]", "destination = [3.5000000000000003, 0.0]"))
    with pytest.raises(SpecError) as err:
        load_system(path)
    assert "destination" in err.value.render()


def test_non_finite_cli_numbers_are_usage_errors():
    for args in (["run", "systems/unicycle.toml", "--seconds", "nan"], ["simulate", "x.toml", "--horizon", "inf"]):
        res = CliRunner().invoke(main, args)
        assert res.exit_code == 2 and "not a finite number" in res.output


def test_json_facts_hold_no_nan_or_infinity():
    value = finite({"a": float("nan"), "b": [1.0, float("inf")], "c": (2, -math.inf), "d": "x"})
    assert value == {"a": None, "b": [1.0, None], "c": [2, None], "d": "x"}
    json.dumps(value, allow_nan=False)


def test_the_kernel_refuses_tables_nested_by_a_thousand_dotted_keys(tmp_path):
    from certify.kernel.spec import SpecError as KernelSpecError
    from certify.kernel.spec import read_spec

    path = _spec(tmp_path, "[navigation]\n", "[navigation]\n" + ".".join(["a"] * 1000) + " = 1\n")
    with pytest.raises(KernelSpecError, match="nest too deeply"):
        read_spec(path.read_bytes())
