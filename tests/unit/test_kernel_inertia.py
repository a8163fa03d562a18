"""Exact inertia on known matrices: definite, indefinite, singular, and a hidden rotation."""

import random
from fractions import Fraction as F

import numpy as np
import pytest

from certify.kernel.poly import inertia


@pytest.mark.parametrize("matrix,expected", [
    ([[2, 0], [0, 3]], (0, 0, 2)),
    ([[-2, 0], [0, 3]], (1, 0, 1)),
    ([[1, 2], [2, 1]], (1, 0, 1)),
    ([[1, 1], [1, 1]], (0, 1, 1)),
    ([[0, 0], [0, 0]], (0, 2, 0)),
    ([[-1, 0, 0], [0, -1, 0], [0, 0, -1]], (3, 0, 0)),
    ([[F(1, 3), F(1, 6)], [F(1, 6), F(1, 12)]], (0, 1, 1)),  # rank one, exactly singular
    ([[0, 1], [1, 0]], (1, 0, 1)),
])
def test_known_inertias(matrix, expected):
    assert inertia(matrix) == expected


def test_rotated_diagonal_with_a_tiny_eigenvalue():
    # Q diag(-1, 10^-30, 5) Q^T with the rational rotation (3/5, 4/5): floats would call the middle one 0
    c, s = F(3, 5), F(4, 5)
    q = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    d = [F(-1), F(1, 10**30), F(5)]
    a = [[sum(q[i][k] * d[k] * q[j][k] for k in range(3)) for j in range(3)] for i in range(3)]
    assert inertia(a) == (1, 0, 2)
    d[1] = F(0)
    a = [[sum(q[i][k] * d[k] * q[j][k] for k in range(3)) for j in range(3)] for i in range(3)]
    assert inertia(a) == (1, 1, 1)


def test_random_symmetric_matrices_against_well_separated_float_eigenvalues():
    rng = random.Random(7)
    checked = 0
    for _ in range(200):
        n = rng.randint(1, 5)
        a = [[0] * n for _ in range(n)]
        for i in range(n):
            for j in range(i, n):
                a[i][j] = a[j][i] = rng.randint(-9, 9)
        eig = np.linalg.eigvalsh(np.array(a, dtype=float))
        if np.min(np.abs(eig)) < 1e-6:
            continue
        checked += 1
        assert inertia(a) == (int(np.sum(eig < 0)), 0, int(np.sum(eig > 0)))
    assert checked > 100


def test_rejects_non_symmetric_input():
    with pytest.raises(ValueError):
        inertia([[1, 2], [3, 4]])
