"""The tables and keys of a spec: type, default and range of each (SPEC_FORMAT.md).

A `Field` checks one value and returns it normalised (numbers as exact Fractions of
their decimal text); `TABLES` lists every allowed key, so anything else is an error.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

NAME = re.compile(r"[A-Za-z_][A-Za-z_0-9]*\Z")  # with re.match: the whole string (\Z, not $: no trailing newline)
SYSTEM_NAME = re.compile(r"[a-z0-9_-]+\Z")


class FieldError(ValueError):
    """A value of the wrong type or range; the loader adds file, key and line."""


def kind(value) -> str:
    """The TOML kind of a value as a message names it (a float keeps its text in ExactFloat, still a float)."""
    return "float" if isinstance(value, float) else type(value).__name__


def exact(value) -> Fraction:
    """The exact rational a TOML number stands for: its shortest decimal text."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FieldError(f"expected a number, got {kind(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise FieldError("numbers must be finite")
    q = Fraction(getattr(value, "text", None) or repr(value)) if isinstance(value, float) else Fraction(value)
    if abs(q) > MAX_MAGNITUDE:
        raise FieldError(f"number is out of range (|x| <= {MAX_MAGNITUDE:.0e})")
    return q


MAX_MAGNITUDE = 10**12  # every number of a spec: coordinates, radii, gains, tolerances, times


class ExactFloat(float):
    """A TOML float that keeps its text, so the loader reads the exact decimal the kernel reads (not the double)."""

    text: str

    def __new__(cls, text: str):
        from certify.kernel.spec import number_text_problem  # the kernel's rule, so both read the same numbers

        problem = number_text_problem(text)
        if problem:
            raise ValueError(problem)
        self = super().__new__(cls, text.replace("_", ""))
        self.text = text.replace("_", "")
        return self

    def __reduce__(self):  # pickle and deepcopy rebuild it from its text
        return ExactFloat, (self.text,)


def number(lo=None, hi=None, lo_open=False, hi_open=False) -> Callable[[Any], Fraction]:
    def check(value):
        q = exact(value)
        if lo is not None and (q < lo or (lo_open and q == lo)):
            raise FieldError(f"must be {'>' if lo_open else '>='} {lo}")
        if hi is not None and (q > hi or (hi_open and q == hi)):
            raise FieldError(f"must be {'<' if hi_open else '<='} {hi}")
        return q
    return check


def integer(lo=None, hi=None) -> Callable[[Any], int]:
    def check(value):
        if isinstance(value, bool) or not isinstance(value, int):
            raise FieldError(f"must be an integer{'' if lo is None else f' >= {lo}'}, got {kind(value)}")
        if lo is not None and value < lo:
            raise FieldError(f"must be an integer >= {lo}")
        if hi is not None and value > hi:
            raise FieldError(f"must be an integer <= {hi}")
        if abs(value) > 10**9:
            raise FieldError("integer is out of range")
        return value
    return check


def string(value) -> str:
    if not isinstance(value, str):
        raise FieldError(f"expected a string, got {kind(value)}")
    return value


def choice(*options: str) -> Callable[[Any], str]:
    def check(value):
        if value not in options:
            raise FieldError("must be one of " + ", ".join(repr(o) for o in options))
        return value
    return check


def names(value) -> tuple[str, ...]:
    if not isinstance(value, list) or not value:
        raise FieldError("expected a non-empty list of names")
    for v in value:
        if not isinstance(v, str) or not NAME.match(v):
            raise FieldError(f"{v!r} is not a valid name (letters, digits, underscore)")
    if len(set(value)) != len(value):
        raise FieldError("names must be distinct")
    if len(value) > 8:
        raise FieldError("at most 8 coordinates are supported")
    return tuple(value)


def strings(value) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise FieldError("expected a list of expression strings")
    if len(value) > 64:
        raise FieldError("at most 64 entries are supported")
    return tuple(value)


def numbers(value) -> tuple[Fraction, ...]:
    if not isinstance(value, list) or not value:
        raise FieldError("expected a non-empty list of numbers")
    return tuple(exact(v) for v in value)


def interval(value) -> tuple[Fraction, Fraction]:
    if not isinstance(value, list) or len(value) != 2:
        raise FieldError("expected [lo, hi]")
    lo, hi = exact(value[0]), exact(value[1])
    if lo > hi:
        raise FieldError(f"empty interval: lo={value[0]} > hi={value[1]}")
    return lo, hi


def _entry(value, i: int) -> tuple[Fraction, Fraction]:
    """Entry i of a list of intervals: two finite numbers lo < hi (the message names the entry and its value)."""
    if not isinstance(value, list) or len(value) != 2 or any(isinstance(v, (list, dict)) for v in value):
        raise FieldError(f"entry {i} = {_shown(value)}: expected [lo, hi] (two numbers)")
    try:
        lo, hi = exact(value[0]), exact(value[1])
    except FieldError as exc:
        raise FieldError(f"entry {i} = {_shown(value)}: {exc}") from None
    if lo > hi:
        raise FieldError(f"empty interval: lo={value[0]} > hi={value[1]} (entry {i})")
    if lo == hi:
        raise FieldError(f"entry {i} = {_shown(value)} needs lo < hi")
    return lo, hi


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def intervals(value) -> tuple[tuple[Fraction, Fraction], ...]:
    if not isinstance(value, list) or not value or not all(isinstance(v, list) for v in value):
        raise FieldError("expected a list of [lo, hi] pairs, one per coordinate")
    if len(value) > 8:
        raise FieldError("at most 8 coordinates are supported")
    return tuple(_entry(v, i) for i, v in enumerate(value))


def input_box(value) -> tuple:
    """`[lo, hi]` (one steering coordinate) or `[[lo, hi], ...]` (one interval per steering coordinate), lo < hi.

    A flat pair stays a pair (lo, hi); a list of pairs becomes a tuple of pairs (the loader checks its length).
    A list holding any list is the second form, so `[[lo, hi], "x"]` is refused as entry 1, not read as a pair.
    """
    if isinstance(value, list) and value and any(isinstance(v, list) for v in value):
        if len(value) > 8:
            raise FieldError("at most 8 steering coordinates are supported")
        return tuple(_entry(v, i) for i, v in enumerate(value))
    lo, hi = interval(value)
    if lo == hi:
        raise FieldError("needs lo < hi (U1 is an interval around 0, not a point)")
    return lo, hi


def expressions(value) -> str | tuple[str, ...]:
    """One expression string, or a non-empty list of them (one per steering coordinate)."""
    if isinstance(value, str):
        return value
    if isinstance(value, list) and value and all(isinstance(v, str) for v in value) and len(value) <= 8:
        return tuple(value)
    raise FieldError("expected an expression string or a list of them (one per steering coordinate)")


def branch_list(value) -> tuple:
    """`[contact] branches`: expressions z_i(b) (dim S = 1) or lists of expressions, one per steering coordinate."""
    if isinstance(value, list) and value and all(isinstance(v, list) for v in value):
        if len(value) > 64:
            raise FieldError("at most 64 entries are supported")
        for v in value:
            if not v or not all(isinstance(t, str) for t in v):
                raise FieldError("expected a list of lists of expression strings (one per steering coordinate)")
        return tuple(tuple(v) for v in value)
    return strings(value)


@dataclass(frozen=True)
class Field:
    check: Callable[[Any], Any]
    required: bool = False
    default: Any = None


TABLES: dict[str, dict[str, Field]] = {
    "system": {"name": Field(string, True), "description": Field(string, False, "")},
    "steering": {
        "coords": Field(names, True),
        "space": Field(choice("circle", "torus", "interval"), True),
        "bounds": Field(intervals),
    },
    "body": {
        "coords": Field(names, True),
        "space": Field(choice("plane", "torus"), True),
        "obstacles": Field(strings),
        "bounds": Field(intervals),
        "component": Field(choice("destination")),
    },
    "inputs": {"u0": Field(interval, True), "u1": Field(input_box, True)},
    "dynamics": {"c": Field(strings, True), "delta": Field(string, True)},
    "task": {"destination": Field(numbers, True), "nest": Field(numbers, True)},
    "navigation": {
        "k": Field(integer(1), True),
        "gamma": Field(string),
        "euler_characteristic": Field(integer()),
    },
    "contact": {"branches": Field(branch_list)},
    "plans": {
        "drive_gain": Field(number(0, lo_open=True), False, Fraction(1)),
        "projection": Field(choice("log", "phi"), False, "log"),
        "steer_gain": Field(number(0, lo_open=True), False, Fraction(1)),
        "nest_gain": Field(number(0, lo_open=True), False, Fraction(1)),
    },
    "plans.drive": {"u0": Field(string, True), "u1": Field(expressions, True)},
    "automaton": {
        "align_enter": Field(number(0, 1, lo_open=True), False, Fraction(99, 100)),
        "align_leave": Field(number(0, 1, lo_open=True, hi_open=True), False, Fraction(9, 10)),
        "done_phi": Field(number(0, 1, lo_open=True, hi_open=True), False, Fraction(1, 1000)),
        "nest_tol": Field(number(0, 1, lo_open=True, hi_open=True), False, Fraction(1, 10000)),
    },
    "simulation": {
        "runs": Field(integer(1, 10_000_000), False, 1000),  # the bound of certify simulate --runs
        "horizon": Field(number(0, lo_open=True), False, Fraction(400)),
        "seed": Field(integer(0), False, 0),
    },
}

REQUIRED_TABLES = ("system", "steering", "body", "inputs", "dynamics", "task", "navigation", "plans.drive")
FREE_TABLES = ("constants", "functions")  # name = value tables, checked by the loader
SPHERE_WORLD_KEYS = ("workspace", "disks", "robot_radius")
