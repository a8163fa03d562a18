"""certify.engines.sobol gives scipy.stats.qmc.Sobol's scrambled points to the last bit, without scipy.stats."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from certify.engines import sampling, sobol

qmc = pytest.importorskip("scipy.stats.qmc")


def _scipy(dim: int, m: int, seed: int) -> np.ndarray:
    return qmc.Sobol(d=dim, scramble=True, seed=np.random.default_rng(seed)).random_base2(m)


@pytest.mark.parametrize("dim", [1, 2, 3, 4, 6, 9, 17, 33, sobol.MAXDIM])
def test_points_equal_scipy_bit_for_bit(dim):
    rng = np.random.default_rng(dim)
    for seed in [0, 1, 2**31 - 1, *map(int, rng.integers(0, 2**62, size=3))]:
        for m in (0, 1, 3, 8, 11):
            ours, theirs = sobol.points(dim, m, seed), _scipy(dim, m, seed)
            assert ours.shape == theirs.shape == (2 ** m, dim)
            assert np.array_equal(ours, theirs), (dim, seed, m)


def test_sampling_points_in_the_box_past_maxdim_too():
    box = [(-1.0, 2.0), (0.0, 6.283185307179586), (3.0, 3.5)]
    pts = sampling.sobol(box, 100, 7)
    assert pts.shape == (3, 100)
    assert np.array_equal(pts, sampling.sobol(box, 100, 7))  # the seed decides
    assert not np.array_equal(pts, sampling.sobol(box, 100, 8))
    for i, (lo, hi) in enumerate(box):
        assert np.all(pts[i] >= lo) and np.all(pts[i] < hi)
    wide = [(0.0, 1.0)] * (sobol.MAXDIM + 1)  # scipy's own generator past the table
    assert np.array_equal(sampling.sobol(wide, 64, 3), _scipy(sobol.MAXDIM + 1, 6, 3).T)


def test_out_of_range_is_refused():
    for dim, m in ((0, 3), (sobol.MAXDIM + 1, 3), (2, -1), (2, sobol.BITS + 1)):
        with pytest.raises(ValueError):
            sobol.points(dim, m, 0)


def test_sampling_does_not_import_scipy_stats():
    code = ("import sys; from certify.engines import sampling; sampling.sobol([(0.0, 1.0)] * 3, 4096, 0); "
            "print('scipy.stats' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
