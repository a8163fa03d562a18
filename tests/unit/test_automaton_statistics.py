"""The simulation summary: rates, times, failures with their starts, the exit-code bar, stable bytes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from certify.automaton.simulator import Outcome, Runs
from certify.automaton.statistics import SUCCESS_BAR, exit_code, summarize


def _runs(outcomes, times=None):
    N = len(outcomes)
    times = np.arange(1.0, N + 1.0) if times is None else np.asarray(times, dtype=float)
    starts = np.column_stack([np.linspace(0, 1, N), np.linspace(1, 2, N), np.linspace(2, 3, N)])
    return Runs(coords=("s", "x", "y"), starts=starts, finals=starts + 0.5, outcome=np.asarray(outcomes, np.int8),
                time=times, switches=np.arange(N), phi_rises=np.zeros(N, dtype=np.int64),
                zero_length={"DONE": 0, "STEER": 1, "DRIVE": 2}, drive_steps=10 * N, rejected_steps=N,
                guard_residual=1e-13)


def test_rates_times_and_counts(unicycle):
    outcomes = [Outcome.REACHED] * 6 + [Outcome.HORIZON, Outcome.SADDLE, Outcome.MINIMUM, Outcome.LEFT_B]
    s = summarize(unicycle, _runs(outcomes), seed=3, horizon=400.0, certified=True)
    assert s["runs"] == 10 and s["successes"] == 6 and s["success_rate"] == 0.6
    assert s["median_time"] == 3.5 and s["p95_time"] == pytest.approx(np.percentile(np.arange(1, 7), 95))
    assert s["left_free_space"] == 1
    assert s["failure_counts"] == {"horizon reached": 1, "stopped at a saddle of phi": 1,
                                   "stopped at a local minimum of phi other than d": 1,
                                   "stopped at a critical point of phi (a maximum, or degenerate)": 0,
                                   "left B": 1, "round budget exhausted": 0,
                                   "stalled (its clock stopped: a DRIVE field that is not smooth there, or chattering)": 0}
    assert s["max_switches"] == 9 and s["zero_length_modes"] == 3
    assert [f["reason"] for f in s["failures"]] == ["horizon reached", "stopped at a saddle of phi",
                                                    "stopped at a local minimum of phi other than d", "left B"]
    assert s["failures"][3]["start"] == [1.0, 2.0, 3.0] and s["failures"][3]["run"] == 9
    assert s["certified"] is True and s["label"] == "CERTIFIED" and s["exit_code"] == 1


def test_the_bar_is_ninety_nine_percent(unicycle):
    assert SUCCESS_BAR == 0.99
    ok = summarize(unicycle, _runs([Outcome.REACHED] * 99 + [Outcome.HORIZON]), 0, 1.0, True)
    bad = summarize(unicycle, _runs([Outcome.REACHED] * 98 + [Outcome.HORIZON] * 2), 0, 1.0, True)
    assert (ok["exit_code"], bad["exit_code"]) == (0, 1)
    assert exit_code({"success_rate": None}) == 1


def test_uncertified_summaries_say_so(unicycle):
    s = summarize(unicycle, _runs([Outcome.REACHED] * 3), 0, 1.0, False,
                  [{"obligation": "navigation.morse", "reason": "missing"}])
    assert s["label"] == "UNCERTIFIED" and s["certified"] is False
    assert s["uncertified_obligations"] == [{"obligation": "navigation.morse", "reason": "missing"}]


def test_no_success_gives_no_times(unicycle):
    s = summarize(unicycle, _runs([Outcome.HORIZON] * 3), 0, 1.0, True)
    assert s["median_time"] is None and s["p95_time"] is None and s["success_rate"] == 0.0


def test_same_runs_same_bytes(unicycle):
    a = json.dumps(summarize(unicycle, _runs([Outcome.REACHED, Outcome.HORIZON], [0.1 + 0.2, 1 / 3]), 0, 1.0, True))
    b = json.dumps(summarize(unicycle, _runs([Outcome.REACHED, Outcome.HORIZON], [0.1 + 0.2, 1 / 3]), 0, 1.0, True))
    assert a == b
