"""Rigorous point evaluation of a Program with python-flint arb balls.

Used to re-evaluate witnesses before a REFUTED verdict: the inputs are exact rationals
(the floats of a sampled point, taken exactly), every op is arb's rigorous enclosure, so
a result ball that excludes 0 proves the sign.  Balls wider than the point's ball mean
the evaluation was undecided, never wrong.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

from flint import arb, ctx, fmpq

from certify.expr.constants import bump_ball
from certify.expr.program import Program


class ArbDomainError(ValueError):
    """An op left its domain (log of a non-positive ball, division by a ball holding 0...)."""


def to_arb(q) -> arb:
    q = Fraction(q)
    return arb(fmpq(q.numerator, q.denominator))


def _ipow(x: arb, n: int) -> arb:
    result, base = arb(1), x
    while n:
        if n & 1:
            result = result * base
        base = base * base
        n >>= 1
    return result


def _bump(x: arb, n: int) -> arb:
    r = bump_ball(x, n)
    if r is None:
        raise ArbDomainError("bump argument straddles 1")
    return r


def run_arb(program: Program, point: Sequence, prec: int = 200) -> list[arb]:
    """Evaluate every output at an exact point (rationals or floats taken exactly)."""
    old = ctx.prec
    ctx.prec = prec
    try:
        return execute(program, [to_arb(Fraction(p)) for p in point])
    finally:
        ctx.prec = old


def execute(program: Program, vals: Sequence[arb]) -> list[arb]:
    """Run the program on arb balls at the current precision (inputs may be wide balls)."""
    regs: list[arb] = []
    for ins in program.code:
        op, a = ins.op, ins.args
        if op == "var":
            r = vals[ins.param]
        elif op == "rat":
            r = to_arb(ins.param)
        elif op == "pi":
            r = arb.pi()
        elif op == "e":
            r = arb(1).exp()
        elif op == "add":
            r = regs[a[0]]
            for i in a[1:]:
                r = r + regs[i]
        elif op == "mul":
            r = regs[a[0]]
            for i in a[1:]:
                r = r * regs[i]
        elif op == "neg":
            r = -regs[a[0]]
        elif op == "inv":
            x = regs[a[0]]
            if not (x > 0 or x < 0):
                raise ArbDomainError("division by a ball that may be 0")
            r = 1 / x
        elif op == "ipow":
            r = _ipow(regs[a[0]], ins.param)
        elif op in ("qpow", "pow", "sqrt", "log"):
            x = regs[a[0]]
            if op == "sqrt":
                if x < 0 or not x >= 0:
                    raise ArbDomainError("sqrt of a ball that may be negative")
                r = x.sqrt()
            elif not x > 0:
                raise ArbDomainError(f"{op} of a ball that may be non-positive")
            elif op == "log":
                r = x.log()
            elif op == "qpow":
                q = ins.param
                r = (to_arb(q) * x.log()).exp()
            else:
                r = (regs[a[1]] * x.log()).exp()
        elif op == "exp":
            r = regs[a[0]].exp()
        elif op == "sin":
            r = regs[a[0]].sin()
        elif op == "cos":
            r = regs[a[0]].cos()
        elif op == "tan":
            r = regs[a[0]].tan()
        elif op == "abs":
            r = abs(regs[a[0]])
        elif op == "sign":
            x = regs[a[0]]
            r = arb(1) if x > 0 else arb(-1) if x < 0 else arb(0) if x == 0 else arb(0, 1)
        elif op == "atan2":
            y, x = regs[a[0]], regs[a[1]]
            if not (x > 0 or y > 0 or y < 0):
                raise ArbDomainError("atan2 at or across its branch cut")
            r = arb.atan2(y, x)
        elif op == "bump":
            r = _bump(regs[a[0]], ins.param)
        else:
            raise ArbDomainError(f"unknown op {op}")
        regs.append(r)
    return [regs[o] for o in program.outputs]


def sign_of(ball: arb) -> int | None:
    """+1 or -1 when the ball excludes 0, 0 when it is exactly 0, None when undecided."""
    if ball > 0:
        return 1
    if ball < 0:
        return -1
    if ball == 0:
        return 0
    return None


def arb_float(ball: arb) -> float:
    return float(ball.mid())
