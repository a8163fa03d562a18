"""Expression trees lowered to shared straight-line code (Tape), evaluated exactly or with compiled balls.

`Tape.run` interprets the code over exact values (intervals.py: rationals and exact-endpoint intervals), so a
point evaluation such as N(d) = 0 is decided exactly.  `Tape.balls` runs the same code as a compiled arb program
(arbcode.py), for the leaves of the trees, where only enclosures matter.  Both raise DomainError outside an
operation's domain.  The names of intervals.py are re-exported: checkers import the evaluation from here.
"""

from __future__ import annotations

import time
from contextvars import ContextVar

from certify.kernel.arbcode import BITS, Program, ball, ball_env, box_balls, to_ball  # noqa: F401
from certify.kernel.calculus import simplify
from certify.kernel.intervals import (  # noqa: F401
    COARSE_PI,
    CONTINUOUS,
    ENCLOSE,
    EXACT_BITS,
    PI,
    SMOOTH,
    DomainError,
    Iv,
    apply_op,
    bounds,
    box_value,
    bump_ball,
    bump_poly,
    bump_value,
    env,
    iv_add,
    iv_div,
    iv_mul,
    iv_sum,
    lift,
    lower_abs,
    make,
    may_hit,
    nonzero,
    to_fmpq,
)

# The CPU time (time.process_time) past which a re-check stops, set only by a caller that bounds a whole
# obligation (the pipeline); `certify check` sets none, so its verdicts depend on the certificate alone.
CPU_DEADLINE: ContextVar[float | None] = ContextVar("cpu_deadline", default=None)

# Whether the checkers that can (navigation leaves) try the compiled balls before the exact evaluation.  Off only
# to time or compare the exact evaluation alone (benchmarks, tests): a verdict does not depend on it.
BALLS: ContextVar[bool] = ContextVar("balls", default=True)


class OutOfTime(Exception):
    """The caller's CPU-time cap ran out during the re-check: no verdict (never an acceptance)."""


def _check_deadline() -> None:
    deadline = CPU_DEADLINE.get()
    if deadline is not None and time.process_time() > deadline:
        raise OutOfTime("the CPU-time cap ran out during the kernel re-check")


class Tape:
    """Trees lowered once to shared straight-line code; `run` evaluates chosen outputs rigorously."""

    def __init__(self, outputs, variables):
        self.variables, self.code, self._index, self._slices = tuple(variables), [], {}, {}
        self._programs: dict = {}
        memo: dict = {}
        self.outputs = tuple(self._lower(node, memo) for node in outputs)

    def _emit(self, instr: tuple) -> int:
        if instr not in self._index:
            self._index[instr] = len(self.code)
            self.code.append(instr)
        return self._index[instr]

    def _lower(self, node, memo) -> int:
        if id(node) in memo:
            return memo[id(node)][1]
        op = node[0]
        if op == "var" and node[1] not in self.variables:
            raise DomainError(f"the expression mentions {node[1]!r}, not one of {list(self.variables)}")
        if op in ("num", "pi", "var"):
            slot = self._emit((op, to_fmpq(node[1])) if op == "num" else node)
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
        memo[id(node)] = (node, slot)
        return slot

    def _slice(self, which: tuple[int, ...]) -> list[int]:
        if which not in self._slices:
            need, stack = set(), [self.outputs[i] for i in which]
            while stack:
                slot = stack.pop()
                if slot not in need:
                    need.add(slot)
                    instr = self.code[slot]
                    if instr[0] not in ("num", "pi", "var"):
                        stack.extend(instr[1:2] if instr[0] in ("ipow", "qpow", "bumpd") else instr[1:])
            self._slices[which] = sorted(need)
        return self._slices[which]

    def run(self, values: dict, mode: int = ENCLOSE, which=None) -> list:
        """Values of the outputs `which` (default all) over values (name -> fmpq or Iv)."""
        _check_deadline()
        which = tuple(range(len(self.outputs))) if which is None else tuple(which)
        vals: dict = {}
        for slot in self._slice(which):
            instr = self.code[slot]
            op = instr[0]
            if op == "num":
                vals[slot] = instr[1]
            elif op == "var":
                vals[slot] = lift(values[instr[1]])
            elif op == "pi":
                vals[slot] = make(*PI)
            else:
                vals[slot] = apply_op(op, instr, vals[instr[1]], vals, mode)
        return [vals[self.outputs[i]] for i in which]

    def balls(self, values: dict, mode: int = ENCLOSE, which=None, tight: bool = False) -> list:
        """Ball enclosures (arb) of the outputs `which` over values (name -> arb ball, see arbcode.ball_env): the
        compiled program of arbcode.py (tight: products of wide balls by their endpoints); DomainError wherever
        `run` raises it, and also where a ball is too wide to decide a domain or a result is not finite."""
        _check_deadline()
        which = tuple(range(len(self.outputs))) if which is None else tuple(which)
        program = self._programs.get((which, mode, tight))
        if program is None:
            program = Program(self.code, self._slice(which), [self.outputs[i] for i in which], mode, tight)
            self._programs[(which, mode, tight)] = program
        return program.run(values)
