"""Rigorous evaluation of expression trees: exact rationals, exact-endpoint intervals, arb for functions.

A `Tape` is the trees lowered once to a straight-line program with shared
sub-expressions.  Running it on an environment (variable -> point or range) gives,
for every output, a value containing the true value at every point of the ranges: an
fmpq when the result is exactly known (so "N(d) = 0" is decided exactly), else an
`Iv`, an interval with exact rational endpoints.  + - * / and integer powers are exact
interval arithmetic; sin, cos, exp, log, ... use arb at the endpoints (with the extrema
of sin and cos located rigorously) and round outward.  Anything outside a function's
domain over the ranges (division by a range containing 0, log of a range not > 0, atan2
at the origin, ...) raises DomainError, which makes the enclosing check fail.

Modes: ENCLOSE asks only for enclosures; CONTINUOUS also rejects atan2's branch cut
(x <= 0, y = 0); SMOOTH asks for a C^1 expression (sqrt, abs, fractional powers away
from 0), which is what Krawczyk's mean-value argument needs.
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

from flint import arb, fmpq

from certify.kernel.calculus import simplify

ENCLOSE, CONTINUOUS, SMOOTH = 0, 1, 2
EXACT_BITS = 1024  # past this an endpoint is rounded outward to a dyadic, to bound the work
PI_LO, PI_HI = fmpq(314159, 100000), fmpq(314160, 100000)  # 3.14159 < pi < 3.14160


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


class Iv:
    """The interval [lo, hi] (fmpq endpoints, lo < hi); comparisons hold for every point."""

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
        return iv_add(self, _lift(other))

    def __sub__(self, other):
        return iv_add(self, -_lift(other))

    def __mul__(self, other):
        return iv_mul(self, _lift(other))

    def __truediv__(self, other):
        return iv_div(self, _lift(other))

    __radd__ = __add__
    __rmul__ = __mul__

    def __rsub__(self, other):
        return (-self) + other

    def __rtruediv__(self, other):
        return iv_div(_lift(other), self)


def bounds(value) -> tuple[fmpq, fmpq]:
    """Exact rational lower and upper bounds of a point, an Iv or an arb ball."""
    if isinstance(value, Iv):
        return value.lo, value.hi
    if isinstance(value, arb):
        if not value.is_finite():
            raise DomainError("a non-finite value")
        return _arf(value.lower()), _arf(value.upper())
    value = to_fmpq(value)
    return value, value


endpoints = bounds


def _lift(value):
    return value if isinstance(value, (fmpq, Iv)) else make(*bounds(value))


def _round(v: fmpq, up: bool) -> fmpq:
    if v.height_bits() <= EXACT_BITS:
        return v
    b = arb(v)
    return _arf(b.upper() if up else b.lower())


def make(lo: fmpq, hi: fmpq):
    """The value for [lo, hi]: a point when lo = hi."""
    if lo == hi:
        return lo if lo.height_bits() <= EXACT_BITS else Iv(_round(lo, False), _round(hi, True))
    return Iv(_round(lo, False), _round(hi, True))


def box_value(lo, hi):
    """The value of a variable ranging over [lo, hi] (rationals)."""
    return make(to_fmpq(lo), to_fmpq(hi))


def nonzero(v) -> bool:
    return v > 0 or v < 0


def iv_add(a, b):
    if isinstance(a, fmpq) and isinstance(b, fmpq):
        return make(a + b, a + b)
    alo, ahi = bounds(a)
    blo, bhi = bounds(b)
    return make(alo + blo, ahi + bhi)


def iv_sub(a, b):
    return iv_add(a, -b)


def iv_mul(a, b):
    if (isinstance(a, fmpq) and a == 0) or (isinstance(b, fmpq) and b == 0):
        return fmpq(0)
    if isinstance(a, fmpq) and isinstance(b, fmpq):
        return make(a * b, a * b)
    alo, ahi = bounds(a)
    blo, bhi = bounds(b)
    # the sign cases of interval multiplication: two products, four only when both straddle 0
    if alo >= 0:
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
    if not (lower.is_finite() and upper.is_finite()):
        raise DomainError("a non-finite value")
    return make(_arf(lower.lower()), _arf(upper.upper()))


def _monotone(a, fn, increasing: bool = True):
    lo, hi = bounds(a)
    f_lo, f_hi = fn(arb(lo)), fn(arb(hi))
    return _from_arb(f_lo, f_hi) if increasing else _from_arb(f_hi, f_lo)


def _may_hit(lo: fmpq, hi: fmpq, c: fmpq, step: int) -> bool:
    """Whether [lo, hi] may contain (c + step k) pi for an integer k (certain when False)."""
    t_lo = lo / (PI_HI if lo >= 0 else PI_LO)
    t_hi = hi / (PI_LO if hi >= 0 else PI_HI)
    k_lo, k_hi = _ceil((t_lo - c) / step), _floor((t_hi - c) / step)
    for k in range(k_lo, k_hi + 1):
        point = arb(c + step * k) * arb.pi()
        if not (point < lo or point > hi):
            return True
    return False


def _floor(v: fmpq) -> int:
    return int(v.p) // int(v.q)


def _ceil(v: fmpq) -> int:
    return -(int(-v.p) // int(v.q))


def _trig(a, name: str):
    lo, hi = bounds(a)
    top, bottom = (fmpq(0), fmpq(1)) if name == "cos" else (fmpq(1, 2), fmpq(-1, 2))
    if hi - lo >= 6:
        return Iv(fmpq(-1), fmpq(1))
    f_lo, f_hi = getattr(arb(lo), name)(), getattr(arb(hi), name)()
    low = min(bounds(f_lo)[0], bounds(f_hi)[0])
    high = max(bounds(f_lo)[1], bounds(f_hi)[1])
    if _may_hit(lo, hi, top, 2):
        high = fmpq(1)
    if _may_hit(lo, hi, bottom, 2):
        low = fmpq(-1)
    return make(max(low, fmpq(-1)), min(high, fmpq(1)))


@lru_cache(maxsize=None)
def bump_poly(n: int) -> tuple[int, ...]:
    """P_n with bump^(n)(x) = exp(1 - u) P_n(u), u = 1/(1 - x): P_0 = 1, P_{n+1} = u^2 (P_n' - P_n)."""
    poly = [1]
    for _ in range(n):
        deriv = [i * c for i, c in enumerate(poly)][1:]
        width = max(len(deriv), len(poly))
        diff = [(deriv[i] if i < len(deriv) else 0) - (poly[i] if i < len(poly) else 0) for i in range(width)]
        poly = [0, 0] + diff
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
    degree = len(coeffs) - 1
    u_lo = 1 / (1 - lower)
    # Past u* = max(u_lo, degree + 1) >= 1, |exp(1-u) P_n(u)| <= C u*^degree exp(1-u*),
    # C = sum |c_i|, because u^degree exp(1-u) decreases there.
    u_star = u_lo.upper() if u_lo.upper() > degree + 1 else arb(degree + 1)
    reaches_flat = not (upper < 1)
    u_hi = None if reaches_flat else (1 / (1 - upper)).upper()
    if u_hi is not None and u_hi <= u_star:
        return _poly_exp(u_lo.union(u_hi), coeffs)
    out = _poly_exp(u_lo.union(u_star), coeffs)
    tail = sum(abs(c) for c in coeffs) * u_star ** degree * (1 - u_star).exp()
    out = out.union(tail).union(-tail)
    return out.union(arb(0)) if reaches_flat else out


def _bump(n: int, a):
    if isinstance(a, fmpq):
        if a >= 1:
            return fmpq(0)
        if a == 0 and n == 0:
            return fmpq(1)
        value = _poly_exp(1 / (1 - arb(a)), bump_poly(n))
        return _from_arb(value, value)
    if a.lo >= 1:
        return fmpq(0)
    if n == 0:  # bump decreases on (-inf, 1) and vanishes after
        return make(bounds(_bump(0, a.hi))[0], bounds(_bump(0, a.lo))[1])
    value = bump_ball(n, a.lo, a.hi)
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
    if hi <= 0:
        return make(hi ** n, lo ** n)
    return make(fmpq(0), max(-lo, hi) ** n)


class Tape:
    """Trees lowered to shared straight-line code; `run` evaluates chosen outputs rigorously."""

    def __init__(self, outputs, variables):
        self.variables = tuple(variables)
        self.code: list[tuple] = []
        self._index: dict = {}
        memo: dict = {}
        self.outputs = tuple(self._lower(node, memo) for node in outputs)
        self._slices: dict = {}

    def _emit(self, instr: tuple) -> int:
        slot = self._index.get(instr)
        if slot is None:
            slot = self._index[instr] = len(self.code)
            self.code.append(instr)
        return slot

    def _lower(self, node, memo) -> int:
        key = id(node)
        if key in memo:
            return memo[key][1]
        op = node[0]
        if op == "num":
            slot = self._emit(("num", to_fmpq(node[1])))
        elif op == "pi":
            slot = self._emit(("pi",))
        elif op == "var":
            if node[1] not in self.variables:
                raise DomainError(f"the expression mentions {node[1]!r}, not one of {list(self.variables)}")
            slot = self._emit(("var", node[1]))
        elif op == "pow" and simplify(node[2])[0] == "num":
            q = simplify(node[2])[1]
            base = self._lower(node[1], memo)
            slot = self._emit(("ipow", base, int(q)) if q.denominator == 1 else ("qpow", base, to_fmpq(q)))
        elif op == "call":
            slot = self._emit((node[1],) + tuple(self._lower(a, memo) for a in node[2]))
        elif op == "bumpd":
            slot = self._emit(("bumpd", self._lower(node[2], memo), node[1]))
        else:
            slot = self._emit((op,) + tuple(self._lower(a, memo) for a in node[1:]))
        memo[key] = (node, slot)
        return slot

    def _slice(self, which: tuple[int, ...]) -> list[int]:
        if which not in self._slices:
            need, stack = set(), [self.outputs[i] for i in which]
            while stack:
                slot = stack.pop()
                if slot in need:
                    continue
                need.add(slot)
                instr = self.code[slot]
                if instr[0] not in ("num", "pi", "var"):
                    stack.extend(a for a in _operands(instr))
            self._slices[which] = sorted(need)
        return self._slices[which]

    def run(self, env: dict, mode: int = ENCLOSE, which: tuple[int, ...] | None = None) -> list:
        """Values of the outputs `which` (default all) over env (name -> fmpq or arb)."""
        which = tuple(range(len(self.outputs))) if which is None else tuple(which)
        vals: dict[int, object] = {}
        for slot in self._slice(which):
            vals[slot] = _step(self.code[slot], vals, env, mode)
        return [vals[self.outputs[i]] for i in which]


def _operands(instr: tuple):
    op = instr[0]
    if op in ("ipow", "qpow", "bumpd"):
        return (instr[1],)
    return instr[1:]


def _step(instr: tuple, vals: dict, env: dict, mode: int):
    op = instr[0]
    if op == "num":
        return instr[1]
    if op == "var":
        return _lift(env[instr[1]])
    if op == "pi":
        return _from_arb(arb.pi(), arb.pi())
    return _apply(op, instr, vals[instr[1]], vals, mode)


def _apply(op: str, instr: tuple, a, vals: dict, mode: int):
    exact = isinstance(a, fmpq)
    if op == "neg":
        return -a
    if op == "add":
        return iv_add(a, vals[instr[2]])
    if op == "sub":
        return iv_add(a, -vals[instr[2]])
    if op == "mul":
        return iv_mul(a, vals[instr[2]])
    if op == "div":
        return iv_div(a, vals[instr[2]])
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
        return _apply("exp", ("exp",), iv_mul(vals[instr[2]], _apply("log", ("log",), a, vals, mode)), vals, mode)
    if op == "sign":
        if not nonzero(a):
            raise DomainError("abs is not differentiable where its argument may be 0")
        return fmpq(1) if a > 0 else fmpq(-1)
    if op == "abs":
        if mode >= SMOOTH and not nonzero(a):
            raise DomainError("abs is not differentiable where its argument may be 0")
        lo, hi = bounds(a)
        return make(max(lo, -hi, fmpq(0)), max(-lo, hi))
    if op == "atan2":
        return _atan2(a, vals[instr[2]], mode)
    if op == "bumpd":
        return _bump(instr[2], a)
    if op == "bump":
        return _bump(0, a)
    if exact and a == 0 and op in ("sin", "tan", "DIST", "sqrt"):
        if op == "sqrt" and mode >= SMOOTH:
            raise DomainError("sqrt is not differentiable at 0")
        return fmpq(0)
    if exact and a == 0 and op in ("cos", "exp"):
        return fmpq(1)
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
        if hi - lo >= 3 or _may_hit(lo, hi, fmpq(1, 2), 1):
            raise DomainError("tan over a range that may contain a pole")
        return _monotone(a, arb.tan)
    raise DomainError(f"unknown operation {op!r}")


def _atan2(y, x, mode: int):
    """atan2 over a box: atan(y/x) for x > 0, pi/2 - atan(x/y) for y > 0, -pi/2 - atan(x/y) for y < 0."""
    if not (nonzero(y) or nonzero(x)):
        raise DomainError("atan2 at a box that may contain the origin")
    if isinstance(y, fmpq) and y == 0 and x > 0:
        return fmpq(0)
    if x > 0:
        return _monotone(iv_div(y, x), arb.atan)
    if nonzero(y):
        sign = 1 if y > 0 else -1
        inner = _monotone(iv_div(x, y), arb.atan)
        half = _from_arb(arb.pi() / 2, arb.pi() / 2)
        return iv_add(half, -inner) if sign > 0 else iv_add(-half, -inner)
    if mode >= CONTINUOUS:
        raise DomainError("atan2 over a box that meets its branch cut (x <= 0, y = 0)")
    return _from_arb(-arb.pi(), arb.pi())
