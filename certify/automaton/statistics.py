"""Summary statistics of a Monte Carlo simulation, as the deterministic JSON object of `certify simulate`.

The bar: a simulation passes when success_rate = (runs reaching (n, d): DONE and then
DIST(s - n) <= nest_tol before the horizon) / runs is at least SUCCESS_BAR.  Times are
over the successful runs; p95 is numpy's linear-interpolation percentile.
"""

from __future__ import annotations

import numpy as np

from certify.automaton.simulator import REASONS, Outcome, Runs

SUCCESS_BAR = 0.99


def _num(x: float | None) -> float | None:
    """A float rounded to 12 significant digits (stable bytes), None for no value."""
    if x is None or not np.isfinite(x):
        return None
    return float(f"{float(x):.12g}")


def summarize(system, runs: Runs, seed: int, horizon: float, certified: bool,
              uncertified: list[dict] | None = None) -> dict:
    """The JSON summary; `failures` lists every failed run with its start and reason."""
    N = len(runs.outcome)
    ok = runs.outcome == Outcome.REACHED
    times = runs.time[ok]
    success_rate = float(np.sum(ok)) / N if N else 0.0
    failures = []
    for i in np.flatnonzero(~ok):
        failures.append({
            "run": int(i),
            "start": [_num(x) for x in runs.starts[i]],
            "reason": REASONS[Outcome(int(runs.outcome[i]))],
            "time": _num(runs.time[i]),
            "final": [_num(x) for x in runs.finals[i]],
        })
    ends = (Outcome.HORIZON, Outcome.SADDLE, Outcome.MINIMUM, Outcome.CRITICAL, Outcome.LEFT_B, Outcome.BUDGET,
            Outcome.STALLED)
    counts = {REASONS[o]: int(np.sum(runs.outcome == o)) for o in ends}
    out = {
        "system": system.name,
        "spec_sha256": system.spec_sha256,
        "certified": bool(certified),
        "label": "CERTIFIED" if certified else "UNCERTIFIED",
        "runs": int(N),
        "seed": int(seed),
        "horizon": _num(horizon),
        "successes": int(np.sum(ok)),
        "success_rate": _num(success_rate),
        "success_bar": SUCCESS_BAR,
        "left_free_space": counts["left B"],
        "failure_counts": counts,
        "median_time": _num(float(np.median(times))) if times.size else None,
        "p95_time": _num(float(np.percentile(times, 95))) if times.size else None,
        "max_time": _num(float(np.max(times))) if times.size else None,
        "max_switches": int(np.max(runs.switches)) if N else 0,
        "mean_switches": _num(float(np.mean(runs.switches))) if N else None,
        "zero_length_modes": int(sum(runs.zero_length.values())),
        "zero_length_by_mode": dict(runs.zero_length),
        "phi_increase_in_drive": int(np.sum(runs.phi_rises)),
        "drive_steps": int(runs.drive_steps),
        "rejected_steps": int(runs.rejected_steps),
        "guard_residual": _num(runs.guard_residual),
        "coords": list(runs.coords),
        "failures": failures,
    }
    if not certified:
        out["uncertified_obligations"] = list(uncertified or [])
    out["exit_code"] = exit_code(out)
    return out


def exit_code(summary: dict) -> int:
    """0 when the success rate meets SUCCESS_BAR, else 1."""
    return 0 if summary["success_rate"] is not None and summary["success_rate"] >= SUCCESS_BAR else 1
