"""certify.spec.writer: canonical TOML that tomllib reads back to the same dict, numbers exact as written."""

from __future__ import annotations

import math
import tomllib
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from certify.kernel.spec import read_spec
from certify.spec.writer import TomlValueError, key_path, to_toml

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "systems").rglob("*.toml"))

keys = st.text(min_size=0, max_size=8)
scalars = st.one_of(st.booleans(), st.integers(min_value=-10**30, max_value=10**30),
                    st.floats(allow_nan=False), st.text(max_size=12), st.datetimes(), st.dates(), st.times())
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(keys, inner, max_size=3)), max_leaves=12)
documents = st.dictionaries(keys, st.one_of(values, st.dictionaries(keys, st.one_of(
    values, st.dictionaries(keys, values, max_size=3)), max_size=4)), max_size=5)


@settings(max_examples=60, deadline=None)
@given(documents)
def test_tomllib_reads_back_the_same_dict(doc):
    text = to_toml(doc)
    assert tomllib.loads(text) == doc
    assert to_toml(tomllib.loads(text)) == text  # canonical: writing what was read gives the same bytes


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_a_float_is_written_as_the_decimal_the_loader_and_the_kernel_take_it_for(x):
    text = to_toml({"t": {"x": x}})
    assert tomllib.loads(text)["t"]["x"] == x and math.copysign(1, tomllib.loads(text)["t"]["x"]) == math.copysign(1, x)
    # the kernel reads the decimal text itself; the loader takes Fraction(repr(x)): the same rational
    kernel = tomllib.loads(text, parse_float=Fraction)["t"]["x"]
    assert kernel == Fraction(repr(x))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_specs_round_trip_and_the_kernel_reads_the_same_spec(path):
    doc = tomllib.loads(path.read_text())
    text = to_toml(doc)
    assert tomllib.loads(text) == doc
    original, written = read_spec(path.read_bytes()), read_spec(text.encode())
    assert (original.name, original.k, original.destination, original.u0, original.u1_box, original.chi) == \
        (written.name, written.k, written.destination, written.u0, written.u1_box, written.chi)
    assert original.entries == written.entries and original.c == written.c and original.delta == written.delta


def test_strings_are_escaped_and_keys_quoted_when_not_bare():
    doc = {"t": {"a b": 'quote " backslash \\ newline \n tab \t bell \x07 del \x7f é', "": 1}}
    text = to_toml(doc)
    assert '"a b" = ' in text and '"" = 1' in text and "\\u0007" in text and "\\u007F" in text
    assert tomllib.loads(text) == doc


def test_offset_datetimes_round_trip():
    import datetime

    doc = {"t": {"when": datetime.datetime(1979, 5, 27, 7, 32, 0, 999, tzinfo=datetime.timezone(
        datetime.timedelta(hours=-7)))}}
    assert tomllib.loads(to_toml(doc)) == doc


def test_tuples_are_written_as_arrays():
    assert tomllib.loads(to_toml({"task": {"destination": (3.5, 0.0)}})) == {"task": {"destination": [3.5, 0.0]}}


def test_non_finite_floats_are_written_for_the_loader_to_refuse():
    assert tomllib.loads(to_toml({"t": {"x": [math.inf, -math.inf]}}))["t"]["x"] == [math.inf, -math.inf]
    assert math.isnan(tomllib.loads(to_toml({"t": {"x": math.nan}}))["t"]["x"])


@pytest.mark.parametrize("doc, path, fragment", [
    ({"navigation": {"gamma": None}}, ("navigation", "gamma"), "TOML has no null"),
    ({"task": {"destination": [Fraction(1, 3), 0.0]}}, ("task", "destination", 0), "Fraction cannot be written"),
    ({"body": {"sphere_world": {"disks": [{"radius": None}]}}}, ("body", "sphere_world", "disks", 0, "radius"),
     "no null"),
    ({"system": {1: "x"}}, ("system", "1"), "keys must be strings"),
    ({"system": {"name": "\ud800"}}, ("system", "name"), "lone surrogate"),
    ({"system": {"name": {1, 2}}}, ("system", "name"), "set cannot be written"),
])
def test_values_toml_cannot_hold_name_their_key(doc, path, fragment):
    with pytest.raises(TomlValueError) as info:
        to_toml(doc)
    assert info.value.path == path
    assert fragment in info.value.message


@pytest.mark.parametrize("path, shown", [
    (("navigation", "k"), "[navigation] k"),
    (("dynamics", "c", 1), "[dynamics] c[1]"),
    (("plans", "drive", "u0"), "[plans.drive] u0"),
    (("body", "sphere_world", "disks", 0, "radius"), "[body.sphere_world] disks[0].radius"),
    (("navigation",), "[navigation]"),
])
def test_key_paths_read_as_the_loader_writes_them(path, shown):
    assert key_path(path) == shown
