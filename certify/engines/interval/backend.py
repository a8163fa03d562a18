"""The interval backend: runs a certify.expr Program on arrays of boxes.

Claim: for every box (the i-th entries of lo_list and hi_list, one pair per input) and
every point x of it, each output value of the program at x lies in the returned
[lo, hi] (NaN: no information, for instance outside the domain of a sqrt or log).
Derivatives are formed symbolically (sympy objects, never strings) and lowered with
Program.from_sympy, so gradients and Jacobians get the same guarantee.

Each register is an exact real function of the inputs (SSA), so an operation whose
arguments are one register twice, x * x, is the square of one value and is enclosed
as X^2 (>= 0, tighter and cheaper than the product of two independent intervals).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import sympy

from certify.engines.interval import arith as A
from certify.engines.interval import elementary as T
from certify.engines.interval.bump import bump_n
from certify.expr.program import Program

# boxes per chunk: with registers freed after their last use, a chunk's live arrays
# stay in the caches (measured with benchmarks/bench_interval.py)
CHUNK = 16384

_UNARY: dict[str, Callable] = {
    "neg": A.neg,
    "inv": A.inv,
    "sqrt": A.sqrt,
    "abs": A.abs_,
    "sign": A.sign,
    "exp": T.exp,
    "log": T.log,
    "sin": T.sin,
    "cos": T.cos,
    "tan": T.tan,
}


def _mul_args(regs, args):
    """The product of the registers `args`; a register met twice is squared."""
    out = None
    rest = list(args)
    while rest:
        a = rest.pop(0)
        if a in rest:
            rest.remove(a)
            term = A.sqr(regs[a])
        else:
            term = regs[a]
        out = term if out is None else A.mul(out, term)
    return out


def _step(ins) -> Callable:
    """The interval meaning of one instruction, as a function of the register list."""
    op, args = ins.op, ins.args
    if op == "rat":
        value = A.rational(ins.param)
        return lambda regs, lo, hi: value
    if op == "pi":
        return lambda regs, lo, hi: A.PI
    if op == "e":
        return lambda regs, lo, hi: A.E
    if op == "var":
        i = ins.param
        return lambda regs, lo, hi: (lo[i], hi[i])
    if op == "add":
        first, *others = args
        return lambda regs, lo, hi: _add_args(regs, first, others)
    if op == "mul":
        return lambda regs, lo, hi: _mul_args(regs, args)
    if op == "ipow":
        n = int(ins.param)
        a = args[0]
        return lambda regs, lo, hi: A.ipow(regs[a], n)
    if op == "qpow":
        q = ins.param
        a = args[0]
        return lambda regs, lo, hi: T.qpow(regs[a], q)
    if op == "pow":
        a, b = args
        return lambda regs, lo, hi: T.pow_(regs[a], regs[b])
    if op == "atan2":
        a, b = args
        return lambda regs, lo, hi: T.atan2(regs[a], regs[b])
    if op == "bump":
        n = int(ins.param)
        a = args[0]
        return lambda regs, lo, hi: bump_n(regs[a], n)
    fn = _UNARY[op]
    a = args[0]
    return lambda regs, lo, hi: fn(regs[a])


def _add_args(regs, first, others):
    out = regs[first]
    for b in others:
        out = A.add(out, regs[b])
    return out


# compiled programs by identity (hashing a Program compares every instruction; the
# same Program object is run chunk after chunk); bounded, oldest entries dropped first
_COMPILED: dict[int, tuple[Program, tuple]] = {}
_COMPILED_MAX = 256


def _compiled(program: Program) -> tuple[tuple[Callable, tuple[int, ...]], ...]:
    """Each instruction's step, with the registers whose last use it is (freed after it,
    so that numpy reuses their memory while it is still in cache)."""
    hit = _COMPILED.get(id(program))
    if hit is not None and hit[0] is program:
        return hit[1]
    last: dict[int, int] = {}
    for i, ins in enumerate(program.code):
        for a in ins.args:
            last[a] = i
    keep = set(program.outputs)
    dead: list[list[int]] = [[] for _ in program.code]
    for reg, i in last.items():
        if reg not in keep:
            dead[i].append(reg)
    steps = tuple((_step(ins), tuple(sorted(dead[i]))) for i, ins in enumerate(program.code))
    if len(_COMPILED) >= _COMPILED_MAX:
        del _COMPILED[next(iter(_COMPILED))]
    _COMPILED[id(program)] = (program, steps)
    return steps


def run_interval(program: Program, lo_list: Sequence, hi_list: Sequence) -> list[tuple[np.ndarray, np.ndarray]]:
    """Enclose every output of `program` over the boxes [lo_list[i], hi_list[i]] (broadcasting)."""
    lo_in = [np.asarray(v, dtype=float) for v in lo_list]
    hi_in = [np.asarray(v, dtype=float) for v in hi_list]
    regs: list = []
    with np.errstate(all="ignore"):
        for step, dead in _compiled(program):
            regs.append(step(regs, lo_in, hi_in))
            for d in dead:
                regs[d] = None
    shapes = [np.shape(v) for v in lo_list] + [np.shape(v) for v in hi_list]
    shape = np.broadcast_shapes(*shapes) if shapes else ()
    out = []
    for o in program.outputs:
        lo, hi = regs[o]
        out.append((np.broadcast_to(np.asarray(lo, dtype=float), shape),
                    np.broadcast_to(np.asarray(hi, dtype=float), shape)))
    return out


def jacobian_exprs(exprs: Sequence[sympy.Expr], syms: Sequence[sympy.Symbol]) -> list[list[sympy.Expr]]:
    """The symbolic Jacobian d exprs_i / d syms_j (sympy objects)."""
    return [[sympy.diff(e, s) for s in syms] for e in exprs]


class IntervalFunction:
    """A vector function compiled once: f(lo, hi) with lo, hi of shape (boxes, dim) returns
    (lo, hi) of shape (boxes, outputs)."""

    def __init__(self, exprs: Sequence[sympy.Expr], syms: Sequence[sympy.Symbol], program: Program | None = None):
        """exprs lowered with common subexpressions shared, or `program` when given (its outputs, over syms)."""
        self.syms = tuple(syms)
        self.program = Program.from_sympy(list(exprs), self.syms) if program is None else program
        self.n_out = len(self.program.outputs)

    def __call__(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lo = np.atleast_2d(np.asarray(lo, dtype=float))
        hi = np.atleast_2d(np.asarray(hi, dtype=float))
        n = lo.shape[0]
        out_lo = np.empty((n, self.n_out))
        out_hi = np.empty((n, self.n_out))
        # columns as contiguous arrays: every operation then streams unit-stride memory
        lo_cols = np.ascontiguousarray(lo.T)
        hi_cols = np.ascontiguousarray(hi.T)
        for start in range(0, n, CHUNK):
            stop = min(n, start + CHUNK)
            outs = run_interval(self.program, list(lo_cols[:, start:stop]), list(hi_cols[:, start:stop]))
            for j, (olo, ohi) in enumerate(outs):
                out_lo[start:stop, j] = olo
                out_hi[start:stop, j] = ohi
        return out_lo, out_hi
