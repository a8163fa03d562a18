"""Scrambled Sobol points, the same numbers as scipy.stats.qmc.Sobol without importing scipy.stats.

`points(dim, m, seed)` is scipy's `Sobol(d=dim, scramble=True, seed=np.random.default_rng(seed))
.random_base2(m)` (30 bits, linear matrix scramble then a digital shift, the points in Gray-code
order) to the last bit, for dim <= MAXDIM: the direction numbers below are the first rows of Joe
and Kuo's new-joe-kuo-6.21201 table that scipy ships, and the draws are scipy's (from the first
child of the seed's SeedSequence, as scipy spawns a Generator it is given: the shift bits, then
the lower triangular scramble matrices, both `integers(2, ...)` as uint32).  Importing scipy.stats costs
about a second of every run that samples; this module needs numpy only.  Proves nothing: the
points only seed searches for counterexamples.
"""

from __future__ import annotations

import numpy as np

BITS = 30
MAXDIM = 64
# primitive polynomials of dimensions 2..MAXDIM (dimension 1 is the van der Corput sequence), bit i the x^i coefficient
POLY = (
    3, 7, 11, 13, 19, 25, 37, 41, 47, 55, 59, 61, 67, 91, 97, 103, 109, 115, 131, 137, 143, 145, 157,
    167, 171, 185, 191, 193, 203, 211, 213, 229, 239, 241, 247, 253, 285, 299, 301, 333, 351, 355, 357,
    361, 369, 391, 397, 425, 451, 463, 487, 501, 529, 539, 545, 557, 563, 601, 607, 617, 623, 631, 637
)
# the initial direction numbers m_1, ..., m_s of dimensions 2..MAXDIM (s the polynomial's degree)
VINIT = (
    (1,), (1, 3), (1, 3, 1), (1, 1, 1), (1, 1, 3, 3), (1, 3, 5, 13), (1, 1, 5, 5, 17), (1, 1, 5, 5, 5),
    (1, 1, 7, 11, 19), (1, 1, 5, 1, 1), (1, 1, 1, 3, 11), (1, 3, 5, 5, 31), (1, 3, 3, 9, 7, 49), (1, 1,
    1, 15, 21, 21), (1, 3, 1, 13, 27, 49), (1, 1, 1, 15, 7, 5), (1, 3, 1, 15, 13, 25), (1, 1, 5, 5, 19,
    61), (1, 3, 7, 11, 23, 15, 103), (1, 3, 7, 13, 13, 15, 69), (1, 1, 3, 13, 7, 35, 63), (1, 3, 5, 9,
    1, 25, 53), (1, 3, 1, 13, 9, 35, 107), (1, 3, 1, 5, 27, 61, 31), (1, 1, 5, 11, 19, 41, 61), (1, 3,
    5, 3, 3, 13, 69), (1, 1, 7, 13, 1, 19, 1), (1, 3, 7, 5, 13, 19, 59), (1, 1, 3, 9, 25, 29, 41), (1,
    3, 5, 13, 23, 1, 55), (1, 3, 7, 3, 13, 59, 17), (1, 3, 1, 3, 5, 53, 69), (1, 1, 5, 5, 23, 33, 13),
    (1, 1, 7, 7, 1, 61, 123), (1, 1, 7, 9, 13, 61, 49), (1, 3, 3, 5, 3, 55, 33), (1, 3, 1, 15, 31, 13,
    49, 245), (1, 3, 5, 15, 31, 59, 63, 97), (1, 3, 1, 11, 11, 11, 77, 249), (1, 3, 1, 11, 27, 43, 71,
    9), (1, 1, 7, 15, 21, 11, 81, 45), (1, 3, 7, 3, 25, 31, 65, 79), (1, 3, 1, 1, 19, 11, 3, 205), (1,
    1, 5, 9, 19, 21, 29, 157), (1, 3, 7, 11, 1, 33, 89, 185), (1, 3, 3, 3, 15, 9, 79, 71), (1, 3, 7, 11,
    15, 39, 119, 27), (1, 1, 3, 1, 11, 31, 97, 225), (1, 1, 1, 3, 23, 43, 57, 177), (1, 3, 7, 7, 17, 17,
    37, 71), (1, 3, 1, 5, 27, 63, 123, 213), (1, 1, 3, 5, 11, 43, 53, 133), (1, 3, 5, 5, 29, 17, 47,
    173, 479), (1, 3, 3, 11, 3, 1, 109, 9, 69), (1, 1, 1, 5, 17, 39, 23, 5, 343), (1, 3, 1, 5, 25, 15,
    31, 103, 499), (1, 1, 1, 11, 11, 17, 63, 105, 183), (1, 1, 5, 11, 9, 29, 97, 231, 363), (1, 1, 5,
    15, 19, 45, 41, 7, 383), (1, 3, 7, 7, 31, 19, 83, 137, 221), (1, 1, 1, 3, 23, 15, 111, 223, 83), (1,
    1, 5, 13, 31, 15, 55, 25, 161), (1, 1, 3, 13, 25, 47, 39, 87, 257)
)


def _direction_numbers(dim: int) -> np.ndarray:
    """The unscrambled direction numbers v[d, j] (j-th bit from the top), as integers of BITS bits; shape (dim, BITS)."""
    v = np.zeros((dim, BITS), dtype=np.int64)
    v[0, :] = 1
    for d in range(1, dim):
        p, m = POLY[d - 1], POLY[d - 1].bit_length() - 1
        row = list(VINIT[d - 1]) + [0] * (BITS - m)
        for j in range(m, BITS):  # Bratley and Fox's recurrence from the polynomial's coefficients
            new = row[j - m]
            for k in range(m):
                if (p >> (m - 1 - k)) & 1:
                    new ^= row[j - k - 1] << (k + 1)
            row[j] = new
        v[d, :] = row[:BITS]
    return v << (BITS - 1 - np.arange(BITS, dtype=np.int64))


def _bits(values: np.ndarray) -> np.ndarray:
    """The BITS bits of each value, the most significant first: shape values.shape + (BITS,)."""
    return (values[..., None] >> (BITS - 1 - np.arange(BITS, dtype=np.int64))) & 1


def _scrambled(v: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The digital shift and the scrambled direction numbers, drawn exactly as scipy's Sobol draws them."""
    dim = v.shape[0]
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed).spawn(1)[0]))
    shift_bits = rng.integers(0, 2, size=(dim, BITS), dtype=np.uint32).astype(np.int64)
    shift = shift_bits @ (np.int64(1) << np.arange(BITS, dtype=np.int64))
    ltm = np.tril(rng.integers(0, 2, size=(dim, BITS, BITS), dtype=np.uint32).astype(np.int64))
    ltm[:, np.arange(BITS), np.arange(BITS)] = 1
    # bit p (from the top) of a scrambled number is the parity of row p of the matrix against its bits (from the top)
    y = np.einsum("dpk,djk->djp", ltm, _bits(v)) & 1
    return shift, y @ (np.int64(1) << (BITS - 1 - np.arange(BITS, dtype=np.int64)))


def points(dim: int, m: int, seed: int) -> np.ndarray:
    """The first 2^m scrambled Sobol points in [0, 1)^dim, shape (2^m, dim): scipy's random_base2(m)."""
    if not 1 <= dim <= MAXDIM or not 0 <= m <= BITS:
        raise ValueError(f"Sobol points of dimension {dim} (1..{MAXDIM}) and 2^{m} points (m in 0..{BITS})")
    shift, v = _scrambled(_direction_numbers(dim), seed)
    index = np.arange(2 ** m, dtype=np.int64)
    gray = index ^ (index >> 1)
    quasi = np.broadcast_to(shift, (2 ** m, dim)).copy()
    for b in range(m):  # point i is the shift XOR the direction numbers of the bits of gray(i)
        on = ((gray >> b) & 1).astype(bool)
        quasi[on] ^= v[:, b]
    return quasi.astype(np.float64) / float(2 ** BITS)
