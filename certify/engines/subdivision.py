"""Pre-order subdivision trees (docs/certificates.md) grown under a box budget and a CPU-time safety cap.

Claim of a finished tree: its leaves, rebuilt from the root box by exact midpoint
bisections, cover the root box, and every leaf carries the tag `classify` gave it.
When a budget runs out no tree is returned: BudgetExceeded names the budget and the
part of the root box left undecided, and the caller's verdict is UNKNOWN.

The box budget is the budget: the work it allows is the same on every machine, so the same
spec gives the same verdict and the same certificate bytes however loaded the machine is.
`seconds` is a safety cap on the CPU time of this process (time.process_time, which does
not count the time other jobs take from it); its expiry is reported as such, a property
of the machine and not of the spec.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

MAX_BOXES = 200_000
SECONDS = 60.0
CHUNK = 64  # boxes per batched classification: bounds the time between two deadline checks


class BudgetExceeded(Exception):
    """A budget (or the float resolution) ran out before the search was decided.

    kind: "time", "boxes" or "width"; undecided: boxes not yet classified; fraction:
    their share of the root box's volume (None when unknown)."""

    def __init__(self, message: str, kind: str = "time", undecided: int | None = None,
                 fraction: float | None = None):
        super().__init__(message)
        self.kind, self.undecided, self.fraction = kind, undecided, fraction


@dataclass(frozen=True)
class Deadline:
    """The CPU-time safety cap of one engine call: Budget.seconds of process time from `start`."""

    seconds: float = SECONDS
    max_boxes: int = MAX_BOXES
    start: float = field(default_factory=time.process_time)

    @classmethod
    def of(cls, budget) -> Deadline:
        """The deadline of `budget` (any object with seconds and max_boxes; None: the defaults)."""
        if isinstance(budget, Deadline):
            return budget
        return cls(float(getattr(budget, "seconds", SECONDS)), int(getattr(budget, "max_boxes", MAX_BOXES)))

    def elapsed(self) -> float:
        return time.process_time() - self.start

    def expired(self) -> bool:
        return self.elapsed() > self.seconds

    def check(self, undecided: str | None = None) -> None:
        """Raise BudgetExceeded once the time is up, naming `undecided` (a classifier inside a
        subdivision passes None: the subdivision names its undecided boxes itself)."""
        if self.expired():
            raise self.exceeded(undecided)

    def exceeded(self, undecided: str | None = None) -> BudgetExceeded:
        return BudgetExceeded(self.ran_out() + ("" if undecided is None else f"; undecided: {undecided}"), "time")

    def ran_out(self) -> str:
        return (f"the CPU-time safety cap of {self.seconds:g} s ran out ({self.elapsed():.2f} CPU-s used; a limit of "
                "this machine, not a property of the spec: raise --seconds)")


def _volume(lo, hi, dims) -> float:
    return float(np.prod([hi[d] - lo[d] for d in dims]))


def _stop(kind: str, head: str, nodes: int, undecided: int, fraction: float) -> BudgetExceeded:
    return BudgetExceeded(f"{head} after {_boxes(nodes)}; undecided: {_boxes(undecided)}, "
                          f"{100 * fraction:.3g}% of the root box", kind, undecided, fraction)


def _boxes(n: int) -> str:
    return "1 box" if n == 1 else f"{n} boxes"


def _split(lo, hi, split_dims):
    """The two halves of a box at the exact float midpoint of its widest coordinate (lowest on ties)."""
    d = max(split_dims, key=lambda i: (hi[i] - lo[i], -i))
    mid = (lo[d] + hi[d]) * 0.5
    if not lo[d] < mid < hi[d]:
        return d, None, None
    left_hi, right_lo = hi.copy(), lo.copy()
    left_hi[d], right_lo[d] = mid, mid
    return d, left_hi, right_lo


def subdivide(root_lo, root_hi, classify, split_dims, budget=None, progress=None, deadline=None):
    """Pre-order tree over the root box: classify(lo, hi) -> tag or None (split).

    Splits the widest coordinate among `split_dims` at its exact float midpoint (the
    kernel rebuilds the same boxes in rationals).  Box limit: budget.max_boxes; time:
    `deadline` (shared by a whole engine call), else budget.seconds from now.  Raises
    BudgetExceeded with the undecided boxes and their share of the root volume.
    """
    limit = Deadline.of(deadline if deadline is not None else budget)
    max_boxes = int(getattr(budget, "max_boxes", limit.max_boxes))
    tree, stack, nodes = [], [(np.array(root_lo, float), np.array(root_hi, float))], 0
    total = _volume(stack[0][0], stack[0][1], split_dims) or 1.0
    done = 0.0
    while stack:
        if nodes >= max_boxes:
            raise _stop("boxes", f"the box budget of {max_boxes} boxes ran out", nodes, len(stack), 1 - done / total)
        if limit.expired():
            raise _stop("time", limit.ran_out(), nodes, len(stack), 1 - done / total)
        lo, hi = stack.pop()
        nodes += 1
        try:
            tag = classify(lo, hi)
        except BudgetExceeded as exc:
            if exc.undecided is not None:
                raise
            raise _stop(exc.kind, str(exc), nodes, len(stack) + 1, 1 - done / total) from None
        if tag is not None:
            tree.append(tag)
            done += _volume(lo, hi, split_dims)
            if progress is not None and nodes % 64 == 0:
                progress(done / total, 1.0)
            continue
        d, left_hi, right_lo = _split(lo, hi, split_dims)
        if left_hi is None:
            raise _stop("width", "a box reached the smallest float width", nodes, len(stack) + 1, 1 - done / total)
        tree.append(int(d))
        stack.append((right_lo, hi))
        stack.append((lo, left_hi))
    if progress is not None:
        progress(1.0, 1.0)
    return tree, nodes


def subdivide_batched(root_lo, root_hi, classify, split_dims, budget=None, progress=None, deadline=None,
                      chunk: int | None = None):
    """Like `subdivide`, breadth first: classify(lo, hi) gets the boxes of a level in chunks
    of at most `chunk` (default CHUNK; arrays (N, dim)) and returns a tag or None per box.  The deadline is
    checked before every chunk, so a level never runs far past it; the tree does not depend
    on `chunk` as long as classify treats boxes independently.  Returns (pre-order tree, boxes).
    """
    limit = Deadline.of(deadline if deadline is not None else budget)
    max_boxes = int(getattr(budget, "max_boxes", limit.max_boxes))
    chunk = chunk or CHUNK
    los, his = [np.array(root_lo, float)], [np.array(root_hi, float)]
    level, split, tags = [0], {}, {}
    total = _volume(los[0], his[0], split_dims) or 1.0
    done = 0.0
    while level:
        nxt: list[int] = []
        for start in range(0, len(level), chunk):
            if limit.expired():
                raise _stop("time", limit.ran_out(), len(los), len(level) - start + len(nxt), 1 - done / total)
            part = level[start:start + chunk]
            try:
                out = classify(np.array([los[i] for i in part]), np.array([his[i] for i in part]))
            except BudgetExceeded as exc:
                if exc.undecided is not None:
                    raise
                raise _stop(exc.kind, str(exc), len(los), len(level) - start + len(nxt), 1 - done / total) from None
            for pos, (i, tag) in enumerate(zip(part, out), start):
                lo, hi = los[i], his[i]
                if tag is not None:
                    tags[i] = tag
                    done += _volume(lo, hi, split_dims)
                    continue
                d, left_hi, right_lo = _split(lo, hi, split_dims)
                kind = "width" if left_hi is None else "boxes" if len(los) + 2 > max_boxes else None
                if kind is not None:
                    head = ("a box reached the smallest float width" if kind == "width"
                            else f"the box budget of {max_boxes} boxes ran out")
                    raise _stop(kind, head, len(los), len(level) - pos + len(nxt), 1 - done / total)
                split[i] = (d, len(los), len(los) + 1)
                los += [lo, right_lo]
                his += [left_hi, hi]
                nxt += [len(los) - 2, len(los) - 1]
            if progress is not None:
                progress(done / total, 1.0)
        level = nxt
    tree, stack = [], [0]
    while stack:
        i = stack.pop()
        if i in tags:
            tree.append(tags[i])
        else:
            d, left, right = split[i]
            tree.append(int(d))
            stack += [right, left]
    return tree, len(los)
