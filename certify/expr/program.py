"""Straight-line programs: sympy expressions lowered to SSA instructions for the backends.

A `Program` has inputs (symbols, in order), a list of `Instr` and output registers.
Leaves are exact: rationals (as fractions.Fraction), pi, E, and inputs; every other
node is one of the ops below.  Each backend (float, interval, arb) gives every op its
own meaning, so the same lowering serves sampling, branch and bound and witnesses.

    op      args        param
    rat     ()          Fraction
    pi, e   ()          -
    var     ()          input index
    add     (a, b, ...)
    mul     (a, b, ...)
    neg     (a,)
    inv     (a,)        1 / a
    ipow    (a,)        int n (n >= 2; negative n lowered to inv(ipow))
    qpow    (a,)        Fraction p/q, non-integer (a >= 0 required, a^(p/q))
    pow     (a, b)      a^b = exp(b log a)
    sqrt exp log sin cos tan abs sign   (a,)
    atan2   (y, x)
    bump    (a,)        int n: the n-th derivative of bump
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import sympy

from certify.expr.functions import bump, bump_derivative

UNARY = {
    sympy.exp: "exp",
    sympy.log: "log",
    sympy.sin: "sin",
    sympy.cos: "cos",
    sympy.tan: "tan",
    sympy.Abs: "abs",
    sympy.sign: "sign",
}


def as_sympy(value) -> sympy.Basic:
    """The sympy object for a value that already is an expression (or an int or Fraction).

    Never parses text: expressions reach sympy only through the whitelisted parser.
    """
    if isinstance(value, sympy.Basic):
        return value
    if isinstance(value, bool) or isinstance(value, str):
        raise TypeError(f"not an expression object: {value!r:.40}")
    if isinstance(value, int):
        return sympy.Integer(value)
    if isinstance(value, float):
        value = Fraction(value)  # exactly the binary value
    if isinstance(value, Fraction):
        return sympy.Rational(value.numerator, value.denominator)
    raise TypeError(f"not an expression object: {type(value).__name__}")


class LoweringError(ValueError):
    """An expression uses a construct no backend supports (for instance DiracDelta)."""


@dataclass(frozen=True)
class Instr:
    op: str
    args: tuple[int, ...] = ()
    param: object = None


@dataclass(frozen=True)
class Program:
    inputs: tuple[sympy.Symbol, ...]
    code: tuple[Instr, ...]
    outputs: tuple[int, ...]

    @staticmethod
    def from_sympy(exprs: Sequence[sympy.Expr], inputs: Sequence[sympy.Symbol], cse: bool = True) -> Program:
        """Lower `exprs` (functions of `inputs`) to one program, sharing common subexpressions."""
        exprs = [as_sympy(e) for e in exprs]
        builder = _Builder(tuple(inputs))
        if cse and exprs:
            replacements, reduced = sympy.cse(exprs, symbols=sympy.numbered_symbols("_cse"), order="canonical")
            for sym, sub in replacements:
                builder.alias[sym] = builder.lower(sub)
            outs = tuple(builder.lower(e) for e in reduced)
        else:
            outs = tuple(builder.lower(e) for e in exprs)
        return Program(tuple(inputs), tuple(builder.code), outs)

    @staticmethod
    def from_definitions(defs: Sequence[tuple[sympy.Symbol, sympy.Expr]], exprs: Sequence[sympy.Expr],
                         inputs: Sequence[sympy.Symbol]) -> Program:
        """Lower `exprs` after `defs`, (symbol, expression) pairs in order, each a function of the inputs and of
        the symbols defined before it: a symbol stays one register however often it is used, so a chain of
        shared products (prefix products, say) stays linear in size, which sympy's flattening would lose."""
        exprs = [as_sympy(e) for e in exprs]
        needed: set = set().union(*(e.free_symbols for e in exprs))
        used = []
        for sym, e in reversed(defs):  # only the definitions the outputs use
            if sym in needed:
                e = as_sympy(e)
                needed |= e.free_symbols
                used.append((sym, e))
        builder = _Builder(tuple(inputs))
        for sym, e in reversed(used):
            builder.alias[sym] = builder.lower(e)
        outs = tuple(builder.lower(e) for e in exprs)
        return Program(tuple(inputs), tuple(builder.code), outs)

    def __len__(self) -> int:
        return len(self.code)


class _Builder:
    def __init__(self, inputs: tuple[sympy.Symbol, ...]):
        self.inputs = inputs
        self.index = {s: i for i, s in enumerate(inputs)}
        self.code: list[Instr] = []
        self.memo: dict[Instr, int] = {}
        self.alias: dict[sympy.Symbol, int] = {}
        self.cache: dict[sympy.Expr, int] = {}

    def emit(self, op: str, args: tuple[int, ...] = (), param=None) -> int:
        ins = Instr(op, args, param)
        if ins in self.memo:
            return self.memo[ins]
        self.code.append(ins)
        self.memo[ins] = len(self.code) - 1
        return len(self.code) - 1

    def lower(self, e: sympy.Expr) -> int:
        if e in self.cache:
            return self.cache[e]
        reg = self._lower(e)
        self.cache[e] = reg
        return reg

    def _lower(self, e):
        if e.is_Symbol:
            if e in self.alias:
                return self.alias[e]
            if e in self.index:
                return self.emit("var", (), self.index[e])
            raise LoweringError(f"free symbol {e} is not an input")
        if e.is_Rational:
            return self.emit("rat", (), Fraction(int(e.p), int(e.q)))
        if e is sympy.pi:
            return self.emit("pi")
        if e is sympy.E:
            return self.emit("e")
        if e.is_Float:
            return self.emit("rat", (), Fraction(str(e)))
        if e.is_Add:
            return self.emit("add", tuple(self.lower(a) for a in e.args))
        if e.is_Mul:
            coeff, rest = e.as_coeff_mul()
            if coeff == -1:
                inner = self.lower(sympy.Mul(*rest))
                return self.emit("neg", (inner,))
            return self.emit("mul", tuple(self.lower(a) for a in e.args))
        if e.is_Pow:
            base, expo = e.args
            if expo.is_Integer:
                n = int(expo)
                b = self.lower(base)
                if n == 1:
                    return b
                if n == -1:
                    return self.emit("inv", (b,))
                if n < 0:
                    return self.emit("inv", (self.emit("ipow", (b,), -n),))
                if n == 0:
                    return self.emit("rat", (), Fraction(1))
                return self.emit("ipow", (b,), n)
            if expo == sympy.Rational(1, 2):
                return self.emit("sqrt", (self.lower(base),))
            if expo == sympy.Rational(-1, 2):
                return self.emit("inv", (self.emit("sqrt", (self.lower(base),)),))
            if expo.is_Rational:
                return self.emit("qpow", (self.lower(base),), Fraction(int(expo.p), int(expo.q)))
            if base is sympy.E:
                return self.emit("exp", (self.lower(expo),))
            return self.emit("pow", (self.lower(base), self.lower(expo)))
        if isinstance(e, bump):
            return self.emit("bump", (self.lower(e.args[0]),), 0)
        if isinstance(e, bump_derivative):
            return self.emit("bump", (self.lower(e.args[1]),), int(e.args[0]))
        if isinstance(e, sympy.atan):  # sympy rewrites atan2(y, x) as atan(y/x) when x > 0
            return self.emit("atan2", (self.lower(e.args[0]), self.emit("rat", (), Fraction(1))))
        if isinstance(e, sympy.cot):  # sympy rewrites tan(t + pi/2) as -cot(t)
            a = self.lower(e.args[0])
            return self.emit("mul", (self.emit("cos", (a,)), self.emit("inv", (self.emit("sin", (a,)),))))
        if isinstance(e, sympy.atan2):
            return self.emit("atan2", (self.lower(e.args[0]), self.lower(e.args[1])))
        for cls, name in UNARY.items():
            if isinstance(e, cls):
                return self.emit(name, (self.lower(e.args[0]),))
        raise LoweringError(f"no backend supports {type(e).__name__} (in {str(e)[:60]})")
