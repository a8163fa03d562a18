"""certify simulate against automaton.progress: a run from outside E beyond N or T is a failure of the certificate."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from certify.automaton.progress import compare, in_E
from certify.automaton.simulator import Outcome

BOUNDS = {"N": 10, "T": 50.0, "eta": 0.1, "E": [[(0.9, 1.1), (-0.1, 0.1)]], "phi_top": 1.0}
SYSTEM = SimpleNamespace(body_periodic=(False, False))


def _runs(switches, times, outcomes, starts):
    return SimpleNamespace(switches=np.array(switches), time=np.array(times, dtype=float),
                           outcome=np.array([int(o) for o in outcomes]), starts=np.array(starts, dtype=float))


def test_runs_within_the_bounds_pass_and_report_ratios():
    runs = _runs([2, 4], [10.0, 25.0], [Outcome.REACHED] * 2, [[0, 0, 0], [0, 2, 2]])
    out = compare(SYSTEM, runs, BOUNDS, horizon=400.0)
    assert out["violations"] == [] and out["max_switches"] == 4 and out["switch_ratio"] == 10 / 4
    assert out["time_ratio"] == 50.0 / 25.0 and out["reached_outside_E"] == 2


def test_a_run_beyond_N_or_T_is_a_violation():
    runs = _runs([11, 3, 2], [10.0, 60.0, 1.0], [Outcome.REACHED] * 3, [[0, 0, 0], [0, 2, 2], [0, 3, 3]])
    out = compare(SYSTEM, runs, BOUNDS, horizon=400.0)
    assert [v["run"] for v in out["violations"]] == [0, 1]


def test_a_run_that_starts_in_E_is_not_judged():
    runs = _runs([99], [999.0], [Outcome.REACHED], [[0, 1.0, 0.0]])
    out = compare(SYSTEM, runs, BOUNDS, horizon=400.0)
    assert out["violations"] == [] and out["starts_outside_E"] == 0


def test_a_run_still_going_past_T_is_a_violation():
    runs = _runs([3], [60.0], [Outcome.HORIZON], [[0, 2.0, 2.0]])
    assert compare(SYSTEM, runs, BOUNDS, horizon=60.0)["violations"]


def test_E_is_taken_modulo_two_pi_on_a_torus():
    assert in_E(np.array([1.0 + 2 * np.pi, 0.05]), BOUNDS["E"], (True, True))
    assert not in_E(np.array([1.0 + 2 * np.pi, 0.05]), BOUNDS["E"], (False, False))
