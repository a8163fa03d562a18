"""A fixed CPU-bound task, to state how fast this machine was while a benchmark ran.

CPU seconds on a shared virtual machine vary with what its neighbours do (the same run of the
12-disk world took 20 CPU-s on one day and 30 on another).  `task` is exact rational
arithmetic like the kernel's; a benchmark runs it before and after its own work and prints
its figures also in units of it, which compare across machines and days where seconds do not.
"""

from __future__ import annotations

import time
from fractions import Fraction


def task(n: int = 60_000) -> float:
    """A fixed pure-Python task (n steps of exact rational arithmetic); returns its CPU seconds."""
    start, x = time.process_time(), Fraction(1, 3)
    for i in range(1, n):
        x = (x * x + Fraction(1, i)) / (x + 1)
        x = Fraction(x.numerator % (1 << 64), (x.denominator % (1 << 64)) or 1)
    return time.process_time() - start


def reference(repeat: int = 3) -> float:
    """The least CPU seconds of `repeat` runs of task (the least: the machine at its least disturbed)."""
    return min(task() for _ in range(repeat))
