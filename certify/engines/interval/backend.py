"""The interval backend: runs a certify.expr Program on arrays of boxes.

Claim: for every box (the i-th entries of lo_list and hi_list, one pair per input) and
every point x of it, each output value of the program at x lies in the returned
[lo, hi] (NaN: no information, for instance outside the domain of a sqrt or log).
Derivatives are formed symbolically (sympy objects, never strings) and lowered with
Program.from_sympy, so gradients and Jacobians get the same guarantee.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
import sympy

from certify.engines.interval import arith as A
from certify.engines.interval import elementary as T
from certify.engines.interval.bump import bump_n
from certify.expr.program import Program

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


def run_interval(program: Program, lo_list: Sequence, hi_list: Sequence) -> list[tuple[np.ndarray, np.ndarray]]:
    """Enclose every output of `program` over the boxes [lo_list[i], hi_list[i]] (broadcasting)."""
    regs: list = []
    with np.errstate(all="ignore"):
        for ins in program.code:
            op, args = ins.op, ins.args
            if op == "var":
                r = (np.asarray(lo_list[ins.param], dtype=float), np.asarray(hi_list[ins.param], dtype=float))
            elif op == "rat":
                r = A.rational(ins.param)
            elif op == "pi":
                r = A.PI
            elif op == "e":
                r = A.E
            elif op == "add":
                r = A.add_many(regs[a] for a in args)
            elif op == "mul":
                r = A.mul_many(regs[a] for a in args)
            elif op == "ipow":
                r = A.ipow(regs[args[0]], int(ins.param))
            elif op == "qpow":
                r = T.qpow(regs[args[0]], ins.param)
            elif op == "pow":
                r = T.pow_(regs[args[0]], regs[args[1]])
            elif op == "atan2":
                r = T.atan2(regs[args[0]], regs[args[1]])
            elif op == "bump":
                r = bump_n(regs[args[0]], int(ins.param))
            else:
                r = _UNARY[op](regs[args[0]])
            regs.append(r)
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

    def __init__(self, exprs: Sequence[sympy.Expr], syms: Sequence[sympy.Symbol]):
        self.syms = tuple(syms)
        self.program = Program.from_sympy(list(exprs), self.syms)
        self.n_out = len(exprs)

    def __call__(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lo = np.atleast_2d(np.asarray(lo, dtype=float))
        hi = np.atleast_2d(np.asarray(hi, dtype=float))
        n = lo.shape[0]
        out_lo = np.empty((n, self.n_out))
        out_hi = np.empty((n, self.n_out))
        # chunks that stay in cache: numpy temporaries of a few hundred kB are reused,
        # where megabyte temporaries cost a fresh mapping (and page faults) per operation
        for start in range(0, n, CHUNK):
            stop = min(n, start + CHUNK)
            outs = run_interval(self.program, list(lo[start:stop].T), list(hi[start:stop].T))
            for j, (olo, ohi) in enumerate(outs):
                out_lo[start:stop, j] = olo
                out_hi[start:stop, j] = ohi
        return out_lo, out_hi
