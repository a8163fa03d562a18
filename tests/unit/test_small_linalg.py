"""certify.engines.small_linalg, and that the navigation search does not reach LAPACK.

LAPACK's kernels depend on the CPU and thread count, and Newton centres and Krawczyk
preconditioners go into certificates: re-running `certify run` on another machine must
give the same certificate bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from certify.engines import small_linalg


def test_solve_agrees_with_lapack_on_well_conditioned_systems():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(200, 3, 3)) + 4 * np.eye(3)
    b = rng.normal(size=(200, 3, 2))
    x, ok = small_linalg.solve(a, b)
    assert ok.all()
    assert np.allclose(x, np.linalg.solve(a, b), rtol=1e-12, atol=1e-12)
    inv, ok = small_linalg.inverse(a)
    assert ok.all() and np.allclose(inv @ a, np.eye(3), atol=1e-12)


def test_singular_and_non_finite_matrices_are_flagged_not_solved():
    a = np.array([[[1.0, 2.0], [2.0, 4.0]], [[1.0, np.nan], [0.0, 1.0]], [[0.0, 1.0], [1.0, 0.0]]])
    x, ok = small_linalg.solve(a, np.ones((3, 2, 1)))
    assert ok.tolist() == [False, False, True]
    assert np.all(np.isnan(x[:2])) and x[2, :, 0].tolist() == [1.0, 1.0]  # the pivot row swap is exact


def test_the_result_of_one_matrix_does_not_depend_on_the_batch_it_is_in():
    rng = np.random.default_rng(2)
    a = rng.normal(size=(64, 2, 2))
    b = rng.normal(size=(64, 2, 1))
    whole, _ = small_linalg.solve(a, b)
    one, _ = small_linalg.solve(a[17:18], b[17:18])
    assert whole[17].tobytes() == one[0].tobytes()


def test_the_morse_search_never_calls_lapack(monkeypatch):
    """Newton steps and Krawczyk preconditioners are machine independent: np.linalg.solve,
    inv and det are not used on the way to the zeros of N (eigvalsh only counts signs)."""
    from certify.engines.interval.bnb import Budget
    from certify.obligations.declaration import SearchContext
    from certify.obligations.navigation import search_morse
    from certify.system import load_system

    system = load_system(Path(__file__).resolve().parents[1] / "conformance" / "fixtures" / "systems" / "disk1.toml")

    def refuse(*args, **kwargs):
        raise AssertionError("LAPACK was called")

    for name in ("solve", "inv", "det"):
        monkeypatch.setattr(np.linalg, name, refuse)
    ev = search_morse(system, SearchContext(budget=Budget(max_boxes=200_000, seconds=3600)))
    assert ev.claim == "PROVED", ev.reason
    assert len(ev.certificate["zeros"]) >= 2  # d and the saddle behind the disk: Newton and Krawczyk both ran


@pytest.mark.parametrize("n", [1, 2, 4])
def test_solve_handles_every_small_dimension(n):
    rng = np.random.default_rng(n)
    a = rng.normal(size=(10, n, n)) + 3 * np.eye(n)
    x, ok = small_linalg.solve(a, np.ones((10, n, 1)))
    assert ok.all() and np.allclose(np.einsum("cij,cjk->cik", a, x), 1.0, atol=1e-12)
