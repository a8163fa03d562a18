"""Exact-endpoint interval arithmetic: the kernel's reference evaluation of every operation.

A value is an fmpq when exactly known (so "N(d) = 0" is decided exactly), else an `Iv` with rational
endpoints containing every value over the ranges.  + - * / and integer powers are exact interval
arithmetic; sin, cos, exp, log, ... use arb at the endpoints and round outward.  An operation outside
its domain over the ranges raises DomainError.  Modes: ENCLOSE; CONTINUOUS also rejects atan2's branch
cut; SMOOTH asks for a C^1 expression (no sqrt, abs or fractional power at 0), as Krawczyk needs.
A comparison of values (fmpq, Iv or arb ball) holds for every point of both sides.
"""

from __future__ import annotations

from fractions import Fraction
from functools import cache, lru_cache

from flint import arb, ctx, fmpq

ENCLOSE, CONTINUOUS, SMOOTH = 0, 1, 2
EXACT_BITS = 1024  # past this an endpoint is rounded outward to a dyadic, to bound the work


class DomainError(ArithmeticError):
    """An operation was applied outside its domain over the given ranges."""


def to_fmpq(value) -> fmpq:
    if isinstance(value, fmpq):
        return value
    value = Fraction(value)
    return fmpq(value.numerator, value.denominator)


def _arf(exact: arb) -> fmpq:
    man, exp = exact.man_exp()
    return fmpq(man) * fmpq(2) ** int(exp)


def _arb_bounds(value: arb) -> tuple[fmpq, fmpq]:
    if not value.is_finite():
        raise DomainError("a non-finite value")
    return _arf(value.lower()), _arf(value.upper())


with ctx.workprec(160):
    PI = _arb_bounds(arb.pi())  # exact rational bounds: PI[0] < pi < PI[1]
COARSE_PI = (fmpq(314159, 100000), fmpq(314160, 100000))


class Iv:
    """The interval [lo, hi] (fmpq endpoints, lo < hi); a comparison holds for every point of both sides."""

    __slots__ = ("lo", "hi")

    def __init__(self, lo: fmpq, hi: fmpq):
        self.lo, self.hi = lo, hi

    def __repr__(self) -> str:
        return f"Iv({self.lo}, {self.hi})"

    def __gt__(self, other):
        return self.lo > bounds(other)[1]

    def __ge__(self, other):
        return self.lo >= bounds(other)[1]

    def __lt__(self, other):
        return self.hi < bounds(other)[0]

    def __le__(self, other):
        return self.hi <= bounds(other)[0]

    def __neg__(self):
        return Iv(-self.hi, -self.lo)

    def __add__(self, other):
        return iv_add(self, other)

    def __sub__(self, other):
        return iv_add(self, -lift(other))

    def __mul__(self, other):
        return iv_mul(self, other)

    def __truediv__(self, other):
        return iv_div(self, other)

    __radd__, __rmul__ = __add__, __mul__

    def __rsub__(self, other):
        return iv_add(-self, other)

    def __rtruediv__(self, other):
        return iv_div(other, self)


def bounds(value) -> tuple[fmpq, fmpq]:
    """Exact rational lower and upper bounds of a point, an Iv or an arb ball."""
    if isinstance(value, Iv):
        return value.lo, value.hi
    if isinstance(value, arb):
        return _arb_bounds(value)
    value = to_fmpq(value)
    return value, value


def _round(v: fmpq, up: bool) -> fmpq:
    if v.height_bits() <= EXACT_BITS:
        return v
    b = arb(v)
    return _arf(b.upper() if up else b.lower())


def make(lo: fmpq, hi: fmpq):
    """The value for [lo, hi]: a point when lo = hi."""
    if lo == hi and lo.height_bits() <= EXACT_BITS:
        return lo
    return Iv(_round(lo, False), _round(hi, True))


def box_value(lo, hi):
    """The value of a variable ranging over [lo, hi] (rationals)."""
    return make(to_fmpq(lo), to_fmpq(hi))


def env(names, values) -> dict:
    """name -> value over a box ((lo, hi) per name) or at a point (one rational per name)."""
    return {n: box_value(*v) if isinstance(v, tuple) else box_value(v, v) for n, v in zip(names, values)}


def lift(value):
    return value if isinstance(value, (fmpq, Iv)) else make(*bounds(value))


def nonzero(v) -> bool:
    return v > 0 or v < 0


def lower_abs(v) -> fmpq:
    """An exact lower bound of |v| (0 when v may vanish)."""
    lo, hi = bounds(v)
    return lo if lo > 0 else -hi if hi < 0 else fmpq(0)


def iv_add(a, b):
    (alo, ahi), (blo, bhi) = bounds(a), bounds(b)
    return make(alo + blo, ahi + bhi)


def iv_sum(items):
    """The sum of exact values or intervals (0 for none), in interval arithmetic."""
    total = fmpq(0)
    for item in items:
        total = iv_add(total, item)
    return total


def iv_mul(a, b):
    if (isinstance(a, fmpq) and a == 0) or (isinstance(b, fmpq) and b == 0):
        return fmpq(0)
    (alo, ahi), (blo, bhi) = bounds(a), bounds(b)
    if alo >= 0:  # the sign cases: two products, four only when both straddle 0
        lo, hi = (alo * blo, ahi * bhi) if blo >= 0 else (ahi * blo, alo * bhi) if bhi <= 0 else (ahi * blo, ahi * bhi)
    elif ahi <= 0:
        lo, hi = (alo * bhi, ahi * blo) if blo >= 0 else (ahi * bhi, alo * blo) if bhi <= 0 else (alo * bhi, alo * blo)
    elif blo >= 0:
        lo, hi = alo * bhi, ahi * bhi
    elif bhi <= 0:
        lo, hi = ahi * blo, alo * blo
    else:
        lo, hi = min(alo * bhi, ahi * blo), max(alo * blo, ahi * bhi)
    return make(lo, hi)


def iv_div(a, b):
    if not nonzero(b):
        raise DomainError("division by a value that may be 0")
    blo, bhi = bounds(b)
    return iv_mul(a, make(1 / bhi, 1 / blo))


def _from_arb(lower: arb, upper: arb):
    return make(_arb_bounds(lower)[0], _arb_bounds(upper)[1])


def _monotone(a, fn, increasing: bool = True):
    lo, hi = bounds(a)
    f_lo, f_hi = fn(arb(lo)), fn(arb(hi))
    return _from_arb(f_lo, f_hi) if increasing else _from_arb(f_hi, f_lo)


def may_hit(lo: fmpq, hi: fmpq, c, step: int) -> bool:
    """Whether [lo, hi] may contain (c + step k) pi for an integer k (certainly not when False)."""
    t_lo, t_hi = min(lo / COARSE_PI[0], lo / COARSE_PI[1]), max(hi / COARSE_PI[0], hi / COARSE_PI[1])
    for k in range(int(((t_lo - c) / step).floor()), int(((t_hi - c) / step).ceil()) + 1):
        t = c + step * k
        p_lo, p_hi = sorted((t * COARSE_PI[0], t * COARSE_PI[1]))
        if p_hi < lo or p_lo > hi:
            continue
        if lo <= p_lo and p_hi <= hi:
            return True
        p_lo, p_hi = sorted((t * PI[0], t * PI[1]))  # the tight bounds only where the cheap ones straddle an end
        if p_hi >= lo and p_lo <= hi:
            return True
    return False


def _trig(a, name: str):
    lo, hi = bounds(a)
    return _trig_range(lo, hi, name, ctx.prec)


@lru_cache(maxsize=1 << 16)
def _trig_range(lo: fmpq, hi: fmpq, name: str, prec: int):
    """sin or cos over [lo, hi] (at arb precision prec): a pure function of its arguments, so it is remembered
    (a contact check meets the same ranges of s many times: 75%-94% of its calls repeat one)."""
    if hi - lo >= 6:
        return Iv(fmpq(-1), fmpq(1))
    (l1, h1), (l2, h2) = (_arb_bounds(getattr(arb(x), name)()) for x in (lo, hi))
    top, bottom = (fmpq(0), fmpq(1)) if name == "cos" else (fmpq(1, 2), fmpq(-1, 2))
    high = fmpq(1) if may_hit(lo, hi, top, 2) else min(max(h1, h2), fmpq(1))
    low = fmpq(-1) if may_hit(lo, hi, bottom, 2) else max(min(l1, l2), fmpq(-1))
    return make(low, high)


@cache
def bump_poly(n: int) -> tuple[int, ...]:
    """P_n with bump^(n)(x) = exp(1 - u) P_n(u), u = 1/(1 - x): P_0 = 1, P_{n+1} = u^2 (P_n' - P_n)."""
    poly = [1]
    for _ in range(n):
        deriv = [i * c for i, c in enumerate(poly)][1:] + [0]
        poly = [0, 0] + [d - c for d, c in zip(deriv, poly)]
        while len(poly) > 1 and poly[-1] == 0:
            poly.pop()
    return tuple(poly)


def _poly_exp(u, coeffs) -> arb:
    acc = arb(0)
    for c in reversed(coeffs):
        acc = acc * u + c
    return (1 - u).exp() * acc


def bump_ball(n: int, lo: fmpq, hi: fmpq) -> arb:
    """An arb enclosure of bump^(n) over [lo, hi], finite even where the range reaches 1."""
    lower, upper = arb(lo).lower(), arb(hi).upper()
    if lower >= 1:
        return arb(0)
    coeffs = bump_poly(n)
    degree, u_lo = len(coeffs) - 1, 1 / (1 - lower)
    # past u* = max(u_lo, degree + 1), |exp(1-u) P_n(u)| <= sum|c_i| u*^degree exp(1-u*): u^d exp(1-u) decreases
    u_star = u_lo.upper() if u_lo.upper() > degree + 1 else arb(degree + 1)
    flat = not (upper < 1)
    u_hi = None if flat else (1 / (1 - upper)).upper()
    if u_hi is not None and u_hi <= u_star:
        return _poly_exp(u_lo.union(u_hi), coeffs)
    tail = sum(abs(c) for c in coeffs) * u_star ** degree * (1 - u_star).exp()
    out = _poly_exp(u_lo.union(u_star), coeffs).union(tail).union(-tail)
    return out.union(arb(0)) if flat else out


def bump_value(n: int, a):
    """bump^(n) over a value: exact 0 past 1, exact 1 at 0 (n = 0), else enclosed with arb."""
    lo, hi = bounds(a)
    if lo >= 1:
        return fmpq(0)
    if isinstance(a, fmpq):
        if a == 0 and n == 0:
            return fmpq(1)
        value = _poly_exp(1 / (1 - arb(a)), bump_poly(n))
    elif n == 0:  # bump decreases on (-inf, 1) and vanishes after
        return make(bounds(bump_value(0, hi))[0], bounds(bump_value(0, lo))[1])
    else:
        value = bump_ball(n, lo, hi)
    return _from_arb(value, value)


def _pow_int(a, n: int):
    if n < 0:
        if not nonzero(a):
            raise DomainError("negative power of a value that may be 0")
        return iv_div(fmpq(1), _pow_int(a, -n))
    if isinstance(a, fmpq):
        if n * a.height_bits() <= EXACT_BITS:
            return a ** n
        a = Iv(_round(a, False), _round(a, True))
    lo, hi = a.lo, a.hi
    if n % 2 == 1 or lo >= 0:
        return make(lo ** n, hi ** n)
    return make(hi ** n, lo ** n) if hi <= 0 else make(fmpq(0), max(-lo, hi) ** n)


def apply_op(op: str, instr: tuple, a, vals: dict, mode: int):
    exact = isinstance(a, fmpq)
    if op in ("add", "sub", "mul", "div"):
        b = vals[instr[2]]
        return iv_add(a, -b) if op == "sub" else {"add": iv_add, "mul": iv_mul, "div": iv_div}[op](a, b)
    if op == "neg":
        return -a
    if op == "ipow":
        return _pow_int(a, instr[2])
    if op == "qpow":
        q = instr[2]
        if exact and a == 1:
            return fmpq(1)
        lo, hi = bounds(a)
        if not (lo > 0 or (lo == 0 and q > 0 and mode < SMOOTH)):
            raise DomainError("fractional power of a value that may be <= 0")
        f_lo = arb(0) if lo == 0 else arb(lo) ** q
        return _from_arb(f_lo, arb(hi) ** q) if q > 0 else _from_arb(arb(hi) ** q, f_lo)
    if op == "pow":
        if not a > 0:
            raise DomainError("power with a variable exponent of a base that may be <= 0")
        return apply_op("exp", (), iv_mul(vals[instr[2]], apply_op("log", (), a, vals, mode)), vals, mode)
    if op in ("sign", "abs"):
        if (op == "sign" or mode >= SMOOTH) and not nonzero(a):
            raise DomainError("abs is not differentiable where its argument may be 0")
        lo, hi = bounds(a)
        return (fmpq(1) if a > 0 else fmpq(-1)) if op == "sign" else make(max(lo, -hi, fmpq(0)), max(-lo, hi))
    if op == "atan2":
        return _atan2(a, vals[instr[2]], mode)
    if op in ("bump", "bumpd"):
        return bump_value(instr[2] if op == "bumpd" else 0, a)
    if exact and a == 0 and op in ("sin", "tan", "DIST", "cos", "exp"):
        return fmpq(1) if op in ("cos", "exp") else fmpq(0)
    if op in ("sin", "cos"):
        return _trig(a, op)
    if op == "DIST":
        return iv_mul(iv_add(fmpq(1), -_trig(a, "cos")), fmpq(1, 2))
    if op == "exp":
        return _monotone(a, arb.exp)
    if op == "log":
        if not a > 0:
            raise DomainError("log of a value that may be <= 0")
        return fmpq(0) if exact and a == 1 else _monotone(a, arb.log)
    if op == "sqrt":
        if not (a > 0 if mode >= SMOOTH else a >= 0):
            raise DomainError("sqrt of a value that may be negative" if mode < SMOOTH else
                              "sqrt of a value that may be 0 is not differentiable")
        if exact and a.p.is_square() and a.q.is_square():
            return fmpq(a.p.isqrt(), a.q.isqrt())
        return _monotone(a, lambda x: arb(0) if x == 0 else x.sqrt())
    if op == "tan":
        lo, hi = bounds(a)
        if hi - lo >= 3 or may_hit(lo, hi, fmpq(1, 2), 1):
            raise DomainError("tan over a range that may contain a pole")
        return _monotone(a, arb.tan)
    raise DomainError(f"unknown operation {op!r}")


def _atan2(y, x, mode: int):
    """atan(y/x) for x > 0, pi/2 - atan(x/y) for y > 0, -pi/2 - atan(x/y) for y < 0."""
    if not (nonzero(y) or nonzero(x)):
        raise DomainError("atan2 at a box that may contain the origin")
    if isinstance(y, fmpq) and y == 0 and x > 0:
        return fmpq(0)
    if x > 0:
        return _monotone(iv_div(y, x), arb.atan)
    if nonzero(y):
        half = iv_mul(make(*PI), fmpq(1 if y > 0 else -1, 2))
        return iv_add(half, -_monotone(iv_div(x, y), arb.atan))
    if mode >= CONTINUOUS:
        raise DomainError("atan2 over a box that meets its branch cut (x <= 0, y = 0)")
    return make(-PI[1], PI[1])
