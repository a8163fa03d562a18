"""The kernel's sin and cos over a range are remembered (certify/kernel/intervals.py _trig_range): the remembered
value is the computed one, range by range and at each arb precision, and it encloses the function."""

import math
import random

from flint import ctx, fmpq

from certify.kernel import intervals as I


def _ranges(rng: random.Random, count: int):
    for _ in range(count):
        mid = rng.uniform(-20.0, 20.0)
        width = 10 ** rng.uniform(-9, 1)
        lo = fmpq(int(mid * 2**30), 2**30)
        yield lo, lo + fmpq(max(1, int(width * 2**30)), 2**30)


def _same(a, b) -> bool:
    return I.bounds(a) == I.bounds(b)


def test_remembered_equals_computed_at_each_precision():
    rng = random.Random(5)
    ranges = list(_ranges(rng, 400))
    for prec in (53, 128):
        with ctx.workprec(prec):
            for lo, hi in ranges:
                for name in ("sin", "cos"):
                    fresh = I._trig_range.__wrapped__(lo, hi, name, prec)
                    first = I._trig(I.Iv(lo, hi), name)
                    again = I._trig(I.Iv(lo, hi), name)  # from the memo
                    assert _same(first, fresh) and _same(again, fresh), (lo, hi, name, prec)


def test_remembered_ranges_enclose_the_function():
    rng = random.Random(11)
    for lo, hi in _ranges(rng, 300):
        for name, fn in (("sin", math.sin), ("cos", math.cos)):
            I._trig(I.Iv(lo, hi), name)
            low, high = I.bounds(I._trig(I.Iv(lo, hi), name))
            for t in (0.0, 0.25, 0.5, 0.75, 1.0):
                x = float(lo) + t * (float(hi) - float(lo))
                assert float(low) - 1e-12 <= fn(x) <= float(high) + 1e-12
