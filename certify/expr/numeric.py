"""The float backend: runs a Program on numpy arrays (vectorised over points).

Floats prove nothing; this backend serves sampling, local search and simulation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from certify.expr.functions import bump_poly
from certify.expr.program import Program


def _bump(x: np.ndarray, n: int) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    out = np.zeros(np.broadcast(x).shape)
    inside = x < 1
    if np.any(inside):
        u = 1.0 / (1.0 - x[inside]) if x.ndim else 1.0 / (1.0 - x)
        poly = np.zeros_like(u)
        for c in reversed(bump_poly(n)):
            poly = poly * u + c
        val = np.exp(1.0 - u) * poly
        if x.ndim:
            out[inside] = val
        else:
            out = np.asarray(val)
    return out


def _qpow(a, q):
    return np.power(a, float(q))


_OPS = {
    "neg": lambda a: -a,
    "inv": lambda a: 1.0 / a,
    "sqrt": np.sqrt,
    "exp": np.exp,
    "log": np.log,
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "abs": np.abs,
    "sign": np.sign,
}


def run(program: Program, values: Sequence[np.ndarray], readonly: bool = True) -> list[np.ndarray]:
    """Evaluate every output of `program` at the points given per input (broadcasting)."""
    regs: list = []
    with np.errstate(all="ignore"):
        for ins in program.code:
            op, args = ins.op, ins.args
            if op == "var":
                r = np.asarray(values[ins.param], dtype=float)
            elif op == "rat":
                r = float(ins.param)
            elif op == "pi":
                r = math.pi
            elif op == "e":
                r = math.e
            elif op == "add":
                r = regs[args[0]]
                for a in args[1:]:
                    r = r + regs[a]
            elif op == "mul":
                r = regs[args[0]]
                for a in args[1:]:
                    r = r * regs[a]
            elif op == "ipow":
                r = regs[args[0]] ** ins.param
            elif op == "qpow":
                r = _qpow(regs[args[0]], ins.param)
            elif op == "pow":
                r = np.power(regs[args[0]], regs[args[1]])
            elif op == "atan2":
                r = np.arctan2(regs[args[0]], regs[args[1]])
            elif op == "bump":
                r = _bump(regs[args[0]], ins.param)
            else:
                r = _OPS[op](regs[args[0]])
            regs.append(r)
    shape = np.broadcast_shapes(*[np.shape(v) for v in values]) if values else ()
    out = [np.asarray(regs[o], dtype=float) for o in program.outputs]
    # read-only views; readonly=False (for callers that copy) passes an output that already has the shape as it is
    return [r if r.shape == shape and not readonly else np.broadcast_to(r, shape) for r in out]


class Compiled:
    """A Program with a convenient call: f(*arrays) -> array of shape (outputs, ...)."""

    def __init__(self, program: Program):
        self.program = program

    def __call__(self, *values) -> np.ndarray:
        return np.stack(run(self.program, values, readonly=False)) if self.program.outputs else np.zeros((0,))
