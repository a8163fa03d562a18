"""navigation.morse's certified critical points against an independent computation (benchmarks/check_critical_points.py).

On a seeded sphere world the search did not see while it was tuned, the kernel-checked certificate's zeros other
than d must be exactly the zeros of grad log(gamma^k / beta) that scipy's root finder reaches from a grid of starts (numpy code
written from the disk geometry, sharing nothing with the engine or the kernel), with the Morse index of a finite-
difference Hessian: the same count, every independent zero inside a certified box of the same index, and back.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from check_critical_points import compare  # noqa: E402


def test_certified_zeros_are_the_independent_ones():
    row = compare(5, 11, 6, grid=24)  # k = 6: the smallest of bench_scale.KS with PROVED here
    assert row["verdict"] == "PROVED", row
    assert row["certified"] == row["independent"], row
    assert row["certified"]["saddle"] == 5 + row["certified"]["max"], row  # 1 - saddles + maxima = chi(B) = 1 - 5
    assert row["agree"], row
