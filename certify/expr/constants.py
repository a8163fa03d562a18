"""Rigorous enclosures of constant subexpressions, so that the parser decides with bounded work.

sympy folds constant subexpressions eagerly, and its folding asks questions (is this an
integer? a multiple of pi? positive?) that it answers with evalf at growing precision:
`cos(exp(1e300))` recurses until Python gives up, `bump(tan(abs(exp(pi^100))))` never
returns, and a tower `0.05^0.05^...` takes time exponential in its height.  The parser
therefore computes an arb ball of every constant *before* it hands the operation to
sympy, and refuses (a spec error naming the text) a constant that

- is not finite, or whose magnitude exceeds 2^MAX_MAGNITUDE_BITS (beyond the floats);
- leaves the reals (log or a fractional power of a negative number);
- sits on a domain boundary that PREC bits cannot decide (log of a ball holding 0,
  tan at a pole, bump at 1, atan2 on its branch cut);
- nests more than MAX_CONSTANT_DEPTH non-rational operations (write its value instead).

Each ball costs a fixed number of arb operations at PREC bits, so the whole check is
linear in the size of the expression.
"""

from __future__ import annotations

from flint import arb, ctx, fmpq

from certify.expr.functions import bump_poly

PREC = 256
MAX_MAGNITUDE_BITS = 1000
MAX_CONSTANT_DEPTH = 8
MAX_INTEGER_POWER = 10_000
_LIMIT = arb(2) ** MAX_MAGNITUDE_BITS


class ConstantError(ValueError):
    """A constant that is not a finite real number, or one that PREC bits cannot decide."""


def rational(p: int, q: int) -> arb:
    with ctx.workprec(PREC):
        return arb(fmpq(p, q))


def named(name: str) -> arb:
    """pi or E."""
    with ctx.workprec(PREC):
        return arb.pi() if name == "pi" else arb(1).exp()


def _exact_zero(x: arb) -> bool:
    return x.is_exact() and x.is_zero()


def _finite(r: arb, what: str) -> arb:
    if not r.is_finite():
        raise ConstantError(f"{what} is not a finite real number")
    if not abs(r) < _LIMIT:
        raise ConstantError(f"{what} is too large (beyond 2^{MAX_MAGNITUDE_BITS})")
    return r


def _ipow(x: arb, n: int) -> arb:
    result, base = arb(1), x
    for _ in range(n.bit_length()):
        if n & 1:
            result = result * base
        n >>= 1
        if n:
            base = base * base
            if not base.is_finite() or not abs(base) < _LIMIT * _LIMIT:
                raise ConstantError("a constant power is too large")
    return result


def bump_ball(x: arb, n: int) -> arb | None:
    """The n-th derivative of bump on the ball x; None when x straddles 1 (undecided)."""
    if x >= 1:
        return arb(0)
    if x < 1:
        u = 1 / (1 - x)
        poly = arb(0)
        for c in reversed(bump_poly(n)):
            poly = poly * u + c
        return (1 - u).exp() * poly
    return None


def power(b: arb, e: arb) -> arb:
    """b^e for real b, e; an exact integer e allows any base."""
    if e.is_exact() and e.is_integer():
        n = int(e.unique_fmpz())
        if abs(n) > MAX_INTEGER_POWER:
            raise ConstantError(f"a constant integer power {n} is too large")
        if n < 0:
            if b.contains(0):
                raise ConstantError("cannot decide whether a constant raised to a negative power is non-zero")
            return 1 / _ipow(b, -n)
        return _ipow(b, n)
    if b > 0:
        return (e * b.log()).exp()
    if _exact_zero(b):
        if e > 0:
            return arb(0)
        raise ConstantError("0 raised to a power that is not decidedly positive")
    if b < 0:
        raise ConstantError("a negative constant raised to a non-integer power is not real")
    raise ConstantError("cannot decide the sign of a constant raised to a non-integer power")


def apply(op: str, args: tuple[arb, ...], param: int = 0) -> arb:
    """The ball of op(args); ConstantError if it is not a decided, finite real number."""
    with ctx.workprec(PREC):
        return _finite(_apply(op, args, param), f"the constant {op}(...)")


def _apply(op: str, args: tuple[arb, ...], param: int) -> arb:
    x = args[0]
    if op == "add":
        r = arb(0)
        for a in args:
            r = r + a
        return r
    if op == "mul":
        r = arb(1)
        for a in args:
            r = r * a
        return r
    if op == "pow":
        return power(x, args[1])
    if op == "inv":
        if x.contains(0):
            raise ConstantError("cannot decide whether a constant divisor is non-zero")
        return 1 / x
    if op in ("sin", "cos", "tan", "cot", "exp", "atan"):
        if op == "tan" and x.cos().contains(0):
            raise ConstantError("a constant tan(...) is not finite (its argument is at, or too close to, a pole)")
        if op == "cot" and x.sin().contains(0):
            raise ConstantError("a constant cot(...) is not finite (its argument is at, or too close to, a pole)")
        if op == "exp" and not x < MAX_MAGNITUDE_BITS:
            raise ConstantError("a constant exp(...) is too large")
        if op == "cot":
            return x.cos() / x.sin()
        return getattr(x, op)()
    if op == "log":
        if x > 0:
            return x.log()
        if _exact_zero(x):
            raise ConstantError("log(0) is not finite")
        if x <= 0:
            raise ConstantError("the log of a non-positive constant is not real")
        raise ConstantError("cannot decide whether a constant log argument is positive")
    if op == "sqrt":
        if x > 0:
            return x.sqrt()
        if _exact_zero(x):
            return arb(0)
        if x < 0:
            raise ConstantError("the square root of a negative constant is not real")
        raise ConstantError("cannot decide whether a constant square root argument is non-negative")
    if op == "abs":
        return abs(x)
    if op == "sign":
        if x > 0:
            return arb(1)
        if x < 0:
            return arb(-1)
        if _exact_zero(x):
            return arb(0)
        raise ConstantError("cannot decide the sign of a constant")
    if op == "atan2":
        y, xx = args
        if xx > 0 or not y.contains(0):
            return arb.atan2(y, xx)
        if _exact_zero(y) and xx < 0:
            return arb.pi()
        if _exact_zero(y) and _exact_zero(xx):
            raise ConstantError("atan2(0, 0) is undefined")
        raise ConstantError("cannot decide on which side of atan2's branch cut a constant lies")
    if op == "bump":
        r = bump_ball(x, param)
        if r is None:
            raise ConstantError("cannot decide whether a constant bump argument is below 1")
        return r
    raise ConstantError(f"no rigorous evaluation of the constant function {op}")
