"""What a REFUTED Result shows: the witness the kernel checked, never the search's.

The kernel returns, with an accepted REFUTED certificate, the witness its checker established (exact rationals,
certify.kernel.witness).  The Result's witness is that one, as floats; the search's own text (its reason and
facts) is shown only when the search's witness agrees with it (every certified coordinate within the certified
radius, plus rounding), otherwise the kernel's summary stands in its place and says the two differed.
"""

from __future__ import annotations

from fractions import Fraction

from certify.verdict import Evidence, Witness

ROUNDING = 1e-9  # relative: a float of the search against the certificate's exact rational


def certified(witnessed) -> Witness:
    """The Result's Witness of a kernel witness (certify.kernel.Witnessed): its point as floats."""
    return Witness(tuple(float(Fraction(x)) for x in witnessed.point), tuple(witnessed.coords), witnessed.kind,
                   dict(witnessed.values))


def agrees(searched: Witness | None, witnessed) -> bool:
    """The search's witness names every certified coordinate, each within the certified radius (plus rounding)."""
    if searched is None:
        return False
    where = dict(zip(searched.coords, searched.point))
    radius = float(Fraction(witnessed.radius))
    for name, text in zip(witnessed.coords, witnessed.point):
        x = float(Fraction(text))
        if name not in where or not abs(float(where[name]) - x) <= radius + ROUNDING * (1 + abs(x)):
            return False
    return True


def shown(ev: Evidence, witnessed, summary: str) -> tuple[Witness, str, dict]:
    """(witness, detail, facts) of the REFUTED Result: the kernel's witness; the search's reason and facts if its
    witness agrees, else the kernel's summary (naming the search's differing witness, if it gave one)."""
    witness = certified(witnessed)
    if agrees(ev.witness, witnessed):
        return witness, ev.reason, dict(ev.detail)
    if ev.witness is None:
        return witness, summary, {}
    said = ", ".join(f"{c} = {float(x):.6g}" for c, x in zip(ev.witness.coords, ev.witness.point))
    return witness, (f"{summary} (the search's witness {ev.witness.kind} at ({said}) is not the certificate's; "
                     "shown: the certificate's)"), {}
