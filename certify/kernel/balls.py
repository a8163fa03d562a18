"""Rigorous evaluation of expression trees: exact rationals where possible, arb balls elsewhere.

A `Tape` is the trees lowered once to a straight-line program with shared
sub-expressions.  Running it on an environment (variable -> fmpq point or arb ball)
gives, for every output, a value that contains the true value at every point of the
environment's boxes: an fmpq when the result is exactly known (so "N(d) = 0" can be
decided exactly), else an arb ball.  Anything outside a function's domain over the
balls (division by a ball containing 0, log of a ball not > 0, atan2 at the origin,
a non-finite result, ...) raises DomainError, which makes the enclosing check fail.

Modes: ENCLOSE asks only for enclosures; CONTINUOUS also rejects atan2's branch cut
(x <= 0, y = 0); SMOOTH asks for a C^1 expression (sqrt, abs, fractional powers away
from 0), which is what Krawczyk's mean-value argument needs.
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

from flint import arb, fmpq

ENCLOSE, CONTINUOUS, SMOOTH = 0, 1, 2
EXACT_BITS = 4096  # past this an exact intermediate is rounded to a ball, to bound the work


class DomainError(ArithmeticError):
    """An operation was applied outside its domain over the given balls."""


def to_fmpq(value: Fraction | int) -> fmpq:
    value = Fraction(value)
    return fmpq(value.numerator, value.denominator)


def ball(value) -> arb:
    return value if isinstance(value, arb) else arb(value)


def interval(lo: Fraction, hi: Fraction):
    """The value for a variable ranging over [lo, hi]: a point when lo = hi."""
    if lo == hi:
        return to_fmpq(lo)
    return arb(to_fmpq(lo)).union(arb(to_fmpq(hi)))


def endpoints(value) -> tuple[fmpq, fmpq]:
    """Exact rational lower and upper bounds of a value."""
    if isinstance(value, fmpq):
        return value, value
    mid, rad = _arf(value.mid()), _arf(value.rad())
    return mid - rad, mid + rad


def _arf(exact: arb) -> fmpq:
    man, exp = exact.man_exp()
    return fmpq(man) * fmpq(2) ** int(exp)


def nonzero(v) -> bool:
    return v > 0 or v < 0


def _big(v: fmpq) -> bool:
    return v.p.bit_length() + v.q.bit_length() > EXACT_BITS


def _exact_or_ball(v: fmpq):
    return arb(v) if _big(v) else v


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
    return (1 - ball(u)).exp() * acc


def bump_ball(n: int, x):
    """bump^(n) over x, a finite enclosure even where x reaches 1 (the flat end of the bump)."""
    if isinstance(x, fmpq):
        if x >= 1:
            return fmpq(0)
        if x == 0 and n == 0:
            return fmpq(1)
        return _poly_exp(1 / (1 - x), bump_poly(n))
    lower, upper = x.lower(), x.upper()
    if lower >= 1:
        return fmpq(0)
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


def _pow_int(a, n: int):
    if isinstance(a, fmpq):
        if a == 0 and n < 0:
            raise DomainError("0 raised to a negative power")
        if abs(n) * (a.p.bit_length() + a.q.bit_length()) <= EXACT_BITS:
            return a ** n
        a = arb(a)
    if n < 0:
        if not nonzero(a):
            raise DomainError("negative power of a ball containing 0")
        return 1 / _pow_int(a, -n)
    if n % 2 == 0:
        return (a.abs_lower() ** n).union(a.abs_upper() ** n)
    return (a.lower() ** n).union(a.upper() ** n)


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
        elif op == "pow" and node[2][0] == "num":
            q = node[2][1]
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
        return env[instr[1]]
    if op == "pi":
        return arb.pi()
    a = vals[instr[1]]
    out = _apply(op, instr, a, vals, mode)
    if isinstance(out, arb) and not out.is_finite():
        raise DomainError(f"{op} is not finite over the box")
    return out


def _apply(op: str, instr: tuple, a, vals: dict, mode: int):
    exact = isinstance(a, fmpq)
    if op == "neg":
        return -a
    if op in ("add", "sub", "mul", "div"):
        b = vals[instr[2]]
        both = exact and isinstance(b, fmpq)
        if op == "div":
            if not nonzero(b):
                raise DomainError("division by a value that may be 0")
            return _exact_or_ball(a / b) if both else (fmpq(0) if exact and a == 0 else ball(a) / b)
        if op == "mul" and ((exact and a == 0) or (isinstance(b, fmpq) and b == 0)):
            return fmpq(0)
        if both:
            return _exact_or_ball(a + b if op == "add" else a - b if op == "sub" else a * b)
        return ball(a) + b if op == "add" else ball(a) - b if op == "sub" else ball(a) * b
    if op == "ipow":
        return _pow_int(a, instr[2])
    if op == "qpow":
        q = instr[2]
        if exact and a == 1:
            return fmpq(1)
        if exact and a == 0 and q > 0 and mode < SMOOTH:
            return fmpq(0)
        if not (a > 0):
            raise DomainError("fractional power of a value that may be <= 0")
        return ball(a) ** q
    if op == "pow":
        b = vals[instr[2]]
        if not (a > 0):
            raise DomainError("power with a variable exponent of a base that may be <= 0")
        return (ball(b) * ball(a).log()).exp()
    if op == "sign":
        if not nonzero(a):
            raise DomainError("abs is not differentiable where its argument may be 0")
        return fmpq(1) if a > 0 else fmpq(-1)
    if op == "atan2":
        x = vals[instr[2]]
        if not (nonzero(a) or nonzero(x)):
            raise DomainError("atan2 at a box that may contain the origin")
        if mode >= CONTINUOUS and not (nonzero(a) or x > 0):
            raise DomainError("atan2 over a box that meets its branch cut (x <= 0, y = 0)")
        if exact and a == 0 and x > 0:
            return fmpq(0)
        return arb.atan2(ball(a), ball(x))
    if op == "bumpd":
        return bump_ball(instr[2], a)
    if op == "abs":
        if mode >= SMOOTH and not nonzero(a):
            raise DomainError("abs is not differentiable where its argument may be 0")
        return abs(a) if exact else a.abs_lower().union(a.abs_upper())
    if exact and a == 0 and op in ("sin", "tan", "DIST", "sqrt"):
        if op == "sqrt" and mode >= SMOOTH:
            raise DomainError("sqrt is not differentiable at 0")
        return fmpq(0)
    if exact and a == 0 and op in ("cos", "exp"):
        return fmpq(1)
    if op == "log":
        if not (a > 0):
            raise DomainError("log of a value that may be <= 0")
        return fmpq(0) if exact and a == 1 else ball(a).log()
    if op == "sqrt":
        if not (a > 0 if mode >= SMOOTH else a >= 0):
            raise DomainError("sqrt of a value that may be negative" if mode < SMOOTH else
                              "sqrt of a value that may be 0 is not differentiable")
        if exact and a.p.is_square() and a.q.is_square():
            return fmpq(a.p.isqrt(), a.q.isqrt())
        return ball(a).sqrt()
    if op == "bump":
        return bump_ball(0, a)
    if op == "DIST":
        return (1 - ball(a).cos()) / 2
    if op in ("sin", "cos", "tan", "exp"):
        return getattr(ball(a), op)()
    raise DomainError(f"unknown operation {op!r}")
