"""load_spec on valid specs: exact numbers, defaults, identity (sha256), and error rendering."""

from __future__ import annotations

import hashlib
from fractions import Fraction
from pathlib import Path

import pytest

from certify.spec import SpecError, load_spec
from certify.spec.errors import locate

ROOT = Path(__file__).resolve().parents[2]
UNICYCLE = ROOT / "systems" / "unicycle.toml"
BEADS = ROOT / "systems" / "beads.toml"


def test_paper_specs_load_with_exact_numbers():
    spec = load_spec(UNICYCLE)
    assert spec["system"]["name"] == "unicycle"
    assert spec["inputs"]["u0"] == (Fraction(-1), Fraction(1))
    assert spec["task"]["destination"] == (Fraction(7, 2), Fraction(0))
    radii = [d.radius for d in spec.sphere_world.disks]
    assert radii == [Fraction(1), Fraction(7, 10), Fraction(4, 5)]  # decimal text, not binary floats
    assert spec["automaton"]["done_phi"] == Fraction(1, 1000)
    assert spec["navigation"]["euler_characteristic"] == 1 - 3


def test_beads_spec_keeps_constants_and_functions_as_written():
    spec = load_spec(BEADS)
    assert spec.constants == {"rho": Fraction(1, 2), "eps": Fraction(1, 20)}
    assert spec.functions == {"xi": "bump(x / eps)"}
    assert spec["navigation"]["euler_characteristic"] == 0
    assert spec["body"]["obstacles"] == ("DIST(t1 - t2) - rho^2",)
    assert spec["task"]["nest"] == (Fraction("1.5707963267948966"),)


def test_defaults_are_filled_in(tmp_path):
    text = UNICYCLE.read_text()
    for block in ("[automaton]\nalign_enter = 0.99\nalign_leave = 0.90\ndone_phi = 1e-3\nnest_tol = 1e-4\n",
                  "[simulation]\nruns = 1000\nhorizon = 400.0\nseed = 0\n"):
        assert block in text
        text = text.replace(block, "")
    path = tmp_path / "defaults.toml"
    path.write_text(text)
    spec = load_spec(path)
    assert spec["automaton"] == {"align_enter": Fraction(99, 100), "align_leave": Fraction(9, 10),
                                 "done_phi": Fraction(1, 1000), "nest_tol": Fraction(1, 10000)}
    assert spec["simulation"] == {"runs": 1000, "horizon": Fraction(400), "seed": 0}
    assert spec["plans"]["projection"] == "log"


def test_sha256_is_of_the_file_bytes_and_any_edit_changes_it(tmp_path):
    data = UNICYCLE.read_bytes()
    assert load_spec(UNICYCLE).sha256 == hashlib.sha256(data).hexdigest()
    edited = tmp_path / "edited.toml"
    edited.write_bytes(data + b"\n# a comment changes the bytes\n")
    assert load_spec(edited).sha256 != load_spec(UNICYCLE).sha256


def test_boundary_values_are_accepted(tmp_path):
    text = UNICYCLE.read_text().replace("k = 4", "k = 1").replace("align_leave = 0.90", "align_leave = 0.98")
    path = tmp_path / "edge.toml"
    path.write_text(text)
    spec = load_spec(path)
    assert spec["navigation"]["k"] == 1 and spec["automaton"]["align_leave"] == Fraction(49, 50)


def test_huge_toml_integer_is_out_of_range(tmp_path):
    path = tmp_path / "big.toml"
    path.write_text(UNICYCLE.read_text().replace("seed = 0", "seed = 1" + "0" * 301))
    with pytest.raises(SpecError, match="out of range"):
        load_spec(path)


def test_oversized_file_is_refused_before_parsing(tmp_path):
    path = tmp_path / "large.toml"
    path.write_bytes(UNICYCLE.read_bytes() + b"#" * 1_000_001)
    with pytest.raises(SpecError, match="larger than"):
        load_spec(path)


def test_render_names_file_line_key_and_value():
    err = SpecError("a.toml", "[plans] drive_gain", "must be > 0", -1.0, 7)
    assert str(err) == "a.toml:7: [plans] drive_gain=-1.0: must be > 0"
    assert str(SpecError("a.toml", "", "no such file")) == "a.toml: no such file"
    long = SpecError("a.toml", "[dynamics] delta", "bad", "u" * 200)
    assert len(str(long)) < 140 and "..." in str(long)


def test_locate_finds_keys_within_their_own_table():
    text = "[a]\nk = 1\n\n[b]\nk = 2\n  j = 3\n[c.d]\nm = 1\n"
    assert locate(text, "a", "k") == 2
    assert locate(text, "b", "k") == 5
    assert locate(text, "b", "j") == 6
    assert locate(text, "b", "absent") == 4  # falls back to the header
    assert locate(text, "c.d", "m") == 8
    assert locate(text, "nowhere", None) is None
