"""What an accepted REFUTED certificate shows, in plain form: the witness the kernel checked.

A refutation checker returns `Refuted(summary, Witnessed)` built from the evidence it has just checked, so the
point shown with a REFUTED verdict is the certificate's (or, for a claim about the spec's own data, the spec's),
never the engine's.  Claim: for every accepted REFUTED certificate, `point` (values for `coords`, exact rationals
in their canonical spelling) is the point at which the checker established the failure, or, when it established
it at some unknown point of a box or segment, a point of that box with all of the box within `radius` of it in
each coordinate; `values` are short facts about it (names, indices, float approximations of enclosures the
checker computed), for display only.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from fractions import Fraction

from flint import fmpq

from certify.kernel.balls import bounds


@dataclass(frozen=True)
class Witnessed:
    """kind: what fails; coords: names of the point's coordinates; point: exact rationals ("p/q" or "p")."""

    kind: str
    coords: tuple[str, ...]
    point: tuple[str, ...]
    values: tuple[tuple[str, object], ...] = ()
    radius: str = "0"  # the failure holds within this distance of `point` in each coordinate; "0": at the point


@dataclass(frozen=True)
class Refuted:
    """A refutation checker's return: its summary and the witness it checked."""

    summary: str
    witness: Witnessed


def exact(x) -> str:
    """The canonical spelling str(Fraction) of a rational (Fraction, int or fmpq)."""
    if isinstance(x, fmpq):
        return str(Fraction(int(x.p), int(x.q)))
    return str(Fraction(x))


def approx(value) -> float:
    """A float near an enclosure (the midpoint of its exact bounds): a displayed value, never a checked one."""
    lo, hi = bounds(value)
    mid = (lo + hi) / 2
    return int(mid.p) / int(mid.q)


def refutation(summary: str, kind: str, coords: Iterable[str], point: Iterable, radius=0, **values) -> Refuted:
    """The Refuted for a point of the named coordinates (`radius`: see Witnessed)."""
    coords, point = tuple(coords), tuple(exact(x) for x in point)
    if len(coords) != len(point):
        raise ValueError(f"a witness of {len(point)} values for {len(coords)} coordinates")
    return Refuted(summary, Witnessed(kind, coords, point, tuple(values.items()), exact(radius)))


def centre(region) -> tuple[Fraction, ...]:
    """The centre of a box of (lo, hi) pairs."""
    return tuple((Fraction(lo) + Fraction(hi)) / 2 for lo, hi in region)


def reach(region, point) -> Fraction:
    """The largest distance, coordinate by coordinate, from a point of the box to the box's points."""
    return max(max(Fraction(p) - Fraction(lo), Fraction(hi) - Fraction(p)) for (lo, hi), p in zip(region, point))
