"""Certificate numbers chosen from floats: short dyadic rationals and the room left for the kernel.

A dyadic chosen from a float is only a proposal; the kernel checks every claim made with
it exactly, so rounding here can cost a certificate but never make a false one.
"""

from __future__ import annotations

from fractions import Fraction

DYADIC = 2 ** 24
SAFETY = 1e-6  # relative room left for the kernel's (different) enclosures


def dyadic(x: float, den: int = DYADIC) -> Fraction:
    """The multiple of 1/den nearest to x."""
    return Fraction(round(x * den), den)


def rational_strings(values) -> list[str]:
    """Exact rationals of floats (or rationals), spelled as the certificates spell them."""
    return [str(Fraction(v)) for v in values]
