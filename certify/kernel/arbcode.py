"""Compiled ball evaluation: a slice of a Tape as a flat program of arb calls at a fixed precision.

Claim.  Every output is an arb ball (python-flint: each operation's result encloses every exact result over its
arguments' balls) that contains the value of its expression at every point of the input balls.  An operation
outside its domain over the balls raises DomainError: a division or negative power of a ball that may contain 0,
log, a fractional or variable power of a ball that may be <= 0, sqrt of a ball that may be < 0 (that may be <= 0
in SMOOTH), abs or sign where not allowed (intervals.py's rules), atan2 at the origin or (CONTINUOUS) at its
cut, tan over a ball that meets a pole, and every output that is not finite.  So a domain is never taken for
granted; a ball is only wider than intervals.py's enclosure, never narrower than the truth.  The checkers that use
balls first (navigation leaves) re-check a leaf that fails here with the exact evaluation of intervals.py, so the
extra width of balls costs time, never an acceptance; a leaf is accepted when either evaluation proves its tag.

A program is built once per (slice, mode) from the Tape's instructions: constants enclosed once, every
instruction a (slot, function, argument slots) row run in order over a preallocated list; nothing is generated as
source.  bump and bump^(n) go through intervals.py's exact rules at the ball's rational bounds.
"""

from __future__ import annotations

import operator
from collections.abc import Callable
from fractions import Fraction

from flint import arb, ctx, fmpq

from certify.kernel.intervals import CONTINUOUS, SMOOTH, DomainError, bounds, bump_value, make

BITS = 128  # working precision of every ball operation (arb is rigorous at any precision)


def _q(value) -> fmpq:
    if type(value) is Fraction:  # the common case first (leaf coordinates, level bounds)
        return fmpq(value.numerator, value.denominator)
    if isinstance(value, fmpq):
        return value
    if not isinstance(value, Fraction):
        value = Fraction(value)
    return fmpq(value.numerator, value.denominator)


def ball(lo, hi) -> arb:
    """A ball containing the rational interval [lo, hi] (midpoint rounded into the radius by arb)."""
    a, b = _q(lo), _q(hi)
    if a == b:
        return arb(a)
    return arb((a + b) / 2, (b - a) / 2)


def ball_env(names, values) -> dict:
    """name -> ball over a box ((lo, hi) per name) or at a point (one rational per name), like intervals.env."""
    return {n: ball(*v) if isinstance(v, tuple) else ball(v, v) for n, v in zip(names, values)}


def box_balls(names, box) -> tuple[dict, dict, list[arb]]:
    """For a box of rationals: (name -> ball over the box, name -> ball at its midpoint, ball [-r_i, r_i] per
    coordinate, r_i its half side): the leaf, its centre and its offsets from the centre."""
    whole, centre, offsets = {}, {}, []
    for name, (lo, hi) in zip(names, box):
        a, b = _q(lo), _q(hi)
        mid, rad = (a + b) / 2, (b - a) / 2
        whole[name], centre[name] = arb(mid, rad), arb(mid)
        offsets.append(arb(0, rad))
    return whole, centre, offsets


def to_ball(value) -> arb:
    """A ball containing an exact value of intervals.py (fmpq or Iv) or an arb ball."""
    if isinstance(value, arb):
        return value
    return ball(*bounds(value))


_ORIGIN = arb(0)


def _nonzero(a: arb) -> bool:
    """a > 0 or a < 0 (one call: a ball that does not contain 0; a NaN ball contains every number)."""
    return not a.contains(_ORIGIN)


WIDE = 3  # a ball whose radius exceeds 2^-WIDE of its midpoint's magnitude is multiplied by its endpoints
EXACT = arb(1).rel_accuracy_bits()  # the relative accuracy arb reports for an exact ball


def _mul(a: arb, b: arb) -> arb:
    """a b: the ball product, which adds r_a r_b to the radius; for two inexact factors one of them wide, the
    hull of the endpoint products instead (the interval product)."""
    bits_a, bits_b = a.rel_accuracy_bits(), b.rel_accuracy_bits()
    if (bits_a > WIDE and bits_b > WIDE) or bits_a == EXACT or bits_b == EXACT:
        return a * b
    al, ah, bl, bh = a.lower(), a.upper(), b.lower(), b.upper()
    return (al * bl).union(al * bh).union(ah * bl).union(ah * bh)


def _div(a: arb, b: arb) -> arb:
    if not _nonzero(b):
        raise DomainError("division by a value that may be 0")
    return a / b


ONE, ZERO = arb(1), arb(0)


def _mul_pow(a: arb, n: int) -> arb:
    out, base = arb(1), a
    while n:
        if n & 1:
            out = out * base
        n >>= 1
        if n:
            base = base * base
    return out


def _square(a: arb) -> arb:
    """a^2 over the ball a = m +- r: the hull of (|m| - r)^2 (0 where a may contain 0: abs_lower) and the upper end
    of the ball product a a, m^2 + 2 |m| r + r^2 = (|m| + r)^2: the tight range (the ball product alone reaches 2 r^2
    lower, which cancellation in a sum of squares can magnify)."""
    low = a.abs_lower()
    return (low * low).union((a * a).upper())


def _ipow(n: int) -> Callable:
    if n == 2:
        return _square

    def power(a: arb) -> arb:
        if n < 0:
            if not _nonzero(a):
                raise DomainError("negative power of a value that may be 0")
            return 1 / power_pos(a, -n)
        return power_pos(a, n)
    return power


def power_pos(a: arb, n: int) -> arb:
    """a^n, n >= 0, from the endpoints (x^n is monotone on each side of 0): [lo^n, hi^n] or [hi^n, lo^n], and an
    even power of a ball that straddles 0 as [0, max(lo^n, hi^n)] (tighter than the ball product)."""
    if n < 2:
        return a if n else arb(1)
    if n == 2:
        return _square(a)
    lo, hi = a.lower(), a.upper()
    ends = _mul_pow(lo, n).union(_mul_pow(hi, n))
    return ends.union(arb(0)) if n % 2 == 0 and not _nonzero(a) else ends


def _positive_log(a: arb, what: str) -> arb:
    if not a > 0:
        raise DomainError(f"{what} of a value that may be <= 0")
    return a.log()


def _qpow(q: fmpq) -> Callable:
    exponent = arb(q)
    return lambda a: (_positive_log(a, "fractional power") * exponent).exp()


def _pow(a: arb, b: arb) -> arb:
    return (b * _positive_log(a, "power with a variable exponent")).exp()


def _sqrt(mode: int) -> Callable:
    def sqrt(a: arb) -> arb:
        if not (a > 0 if mode >= SMOOTH else a >= 0):
            raise DomainError("sqrt of a value that may be negative" if mode < SMOOTH else
                              "sqrt of a value that may be 0 is not differentiable")
        return a.sqrt()
    return sqrt


def _abs(mode: int) -> Callable:
    def absolute(a: arb) -> arb:
        if a > 0 or a < 0:
            return a if a > 0 else -a
        if mode >= SMOOTH:
            raise DomainError("abs is not differentiable where its argument may be 0")
        top = a.abs_upper()
        return arb(top / 2, top / 2)
    return absolute


def _sign(a: arb) -> arb:
    if not _nonzero(a):
        raise DomainError("abs is not differentiable where its argument may be 0")
    return arb(1) if a > 0 else arb(-1)


def _tan(a: arb) -> arb:
    out = a.tan()
    if not out.is_finite():
        raise DomainError("tan over a range that may contain a pole")
    return out


HALF = arb(fmpq(1, 2))


def _dist(a: arb) -> arb:
    """DIST(a) = (1 - cos a) / 2 (arb's cos of a ball is tight near its extrema)."""
    return (1 - a.cos()) * HALF


def _atan2(mode: int, pi: arb) -> Callable:
    half_pi = pi * HALF

    def atan2(y: arb, x: arb) -> arb:
        """atan(y/x) for x > 0, pi/2 - atan(x/y) for y > 0, -pi/2 - atan(x/y) for y < 0 (as intervals.py)."""
        if not (_nonzero(y) or _nonzero(x)):
            raise DomainError("atan2 at a box that may contain the origin")
        if x > 0:
            return (y / x).atan()
        if _nonzero(y):
            return (half_pi if y > 0 else -half_pi) - (x / y).atan()
        if mode >= CONTINUOUS:
            raise DomainError("atan2 over a box that meets its branch cut (x <= 0, y = 0)")
        return arb(0, pi.upper())
    return atan2


def _bump(n: int) -> Callable:
    return lambda a: to_ball(bump_value(n, make(*bounds(a))))


def _exp(a: arb) -> arb:
    return a.exp()


def _log(a: arb) -> arb:
    return _positive_log(a, "log")


UNARY: dict[str, Callable] = {"neg": operator.neg, "sin": arb.sin, "cos": arb.cos, "exp": _exp, "log": _log,
                              "tan": _tan, "DIST": _dist, "sign": _sign}
BINARY: dict[str, Callable] = {"add": operator.add, "sub": operator.sub, "mul": operator.mul, "div": _div,
                               "pow": _pow}


def _function(instr: tuple, mode: int, pi: arb, tight: bool) -> tuple[Callable, bool]:
    """(function, binary) for one instruction that is not a leaf; tight: products of wide balls by endpoints."""
    op = instr[0]
    if op == "mul" and tight:
        return _mul, True
    if op in BINARY:
        return BINARY[op], True
    if op in UNARY:
        return UNARY[op], False
    made = {"ipow": lambda: _ipow(instr[2]), "qpow": lambda: _qpow(instr[2]), "sqrt": lambda: _sqrt(mode),
            "abs": lambda: _abs(mode), "bump": lambda: _bump(0), "bumpd": lambda: _bump(instr[2]),
            "atan2": lambda: _atan2(mode, pi)}
    if op not in made:
        raise DomainError(f"unknown operation {op!r}")
    return made[op](), op == "atan2"


class Program:
    """The straight-line ball program of one slice of a Tape, for one mode; tight: every product of two wide
    balls as the hull of its endpoint products (slower; the ball product is the default)."""

    __slots__ = ("template", "variables", "rows", "outputs")

    def __init__(self, code: list, slots: list[int], outputs: list[int], mode: int, tight: bool = False):
        with ctx.workprec(BITS):
            pi = arb.pi()
            self.template: list = [None] * len(code)
            self.variables: list[tuple[int, str]] = []
            self.rows: list[tuple] = []
            for slot in slots:
                instr = code[slot]
                if instr[0] == "num":
                    self.template[slot] = arb(_q(instr[1]))
                elif instr[0] == "pi":
                    self.template[slot] = pi
                elif instr[0] == "var":
                    self.variables.append((slot, instr[1]))
                else:
                    fn, binary = _function(instr, mode, pi, tight)
                    self.rows.append((slot, fn, instr[1], instr[2] if binary else -1))
        self.outputs = outputs

    def run(self, values: dict) -> list[arb]:
        """The output balls over values (name -> arb ball)."""
        old = ctx.prec
        ctx.prec = BITS
        try:
            vals = self.template.copy()
            for slot, name in self.variables:
                v = values[name]
                vals[slot] = v if isinstance(v, arb) else to_ball(v)
            for slot, fn, a, b in self.rows:
                vals[slot] = fn(vals[a]) if b < 0 else fn(vals[a], vals[b])
        finally:
            ctx.prec = old
        out = [vals[s] for s in self.outputs]
        for v in out:
            if not v.is_finite():
                raise DomainError("a value that is not finite")
        return out
