"""Simulated runs against the certified closed-loop bounds of automaton.progress (N switches, time T).

The certificate (proofs/<system>/automaton.progress.json, accepted by the kernel before any simulation) claims:
from every start with b outside E (the listed critical points' boxes grown by eta) and phi(b) <= phi_top, the
automaton reaches its goal or enters E within N switches and time T.  A run that starts there (a counted run) and
reaches the goal with more than N switches or after more than T, or that is still running past T without having
reached a critical point, is a failure of the certificate, and `certify simulate` says so with a nonzero exit.
Floats: this judges runs only (a start within float error of phi_top may be counted or not).
"""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np

from certify.automaton.simulator import Outcome


def load_bounds(proofs: Path, name: str) -> dict | None:
    """N, T, eta and the E boxes (floats) of the progress certificate, or None when there is none."""
    path = Path(proofs) / name / "automaton.progress.json"
    if not path.is_file():
        return None
    try:
        ev = json.loads(path.read_text())["evidence"]
        eta = float(Fraction(ev["eta"]))
        boxes = [[(float(Fraction(lo)) - eta, float(Fraction(hi)) + eta)
                  for lo, hi in zip(z["box"]["lo"], z["box"]["hi"])] for z in ev["zeros"]]
        return {"N": int(ev["N"]), "T": float(Fraction(ev["T"])), "eta": eta, "E": boxes,
                "phi_top": float(Fraction(ev["phi_top"]))}
    except (KeyError, TypeError, ValueError, ZeroDivisionError):
        return None  # not a progress certificate of this form (the gate decides what is accepted)


def in_E(b: np.ndarray, boxes, periodic) -> bool:
    """b (one body point) lies in one of the boxes (modulo 2 pi in periodic coordinates)."""
    for bx in boxes:
        inside = True
        for x, (lo, hi), wrap in zip(b, bx, periodic):
            if wrap:
                x = lo + (x - lo) % (2 * math.pi)
            inside = inside and lo <= x <= hi
        if inside:
            return True
    return False


def counted(system, runs, bounds: dict) -> tuple[np.ndarray, np.ndarray]:
    """(outside E, counted): the runs that start with b outside E, and those of them with phi(b) <= phi_top."""
    from certify.automaton.plans import Plans

    periodic = tuple(system.body_periodic)
    outside = np.array([not in_E(s[1:], bounds["E"], periodic) for s in runs.starts], dtype=bool)
    if bounds["phi_top"] >= 1 or not len(runs.starts):
        return outside, outside
    with np.errstate(all="ignore"):
        phi = np.exp(Plans.from_system(system).body(np.asarray(runs.starts, dtype=float)[:, 1:].T).log_phi)
    return outside, outside & (phi <= bounds["phi_top"])


def compare(system, runs, bounds: dict, horizon: float) -> dict:
    """The comparison: counts, worst switches and times of the counted runs (b outside E, phi(b) <= phi_top), and
    every violation."""
    in_free, outside = counted(system, runs, bounds)
    reached = (runs.outcome == Outcome.REACHED) & outside
    late = (runs.outcome == Outcome.HORIZON) & outside & (runs.time > bounds["T"])
    over = reached & ((runs.switches > bounds["N"]) | (runs.time > bounds["T"]))
    violations = [{"run": int(i), "switches": int(runs.switches[i]), "time": float(runs.time[i])}
                  for i in np.flatnonzero(over | late)]
    worst_n = int(np.max(runs.switches[reached])) if reached.any() else 0
    worst_t = float(np.max(runs.time[reached])) if reached.any() else 0.0
    return {"N": bounds["N"], "T": bounds["T"], "eta": bounds["eta"], "phi_top": bounds["phi_top"],
            "starts_outside_E": int(in_free.sum()), "starts_counted": int(outside.sum()),
            "reached_outside_E": int(reached.sum()), "max_switches": worst_n, "max_time": worst_t,
            "switch_ratio": bounds["N"] / worst_n if worst_n else None,
            "time_ratio": bounds["T"] / worst_t if worst_t else None,
            "horizon_below_T": bool(horizon < bounds["T"]), "violations": violations,
            # a stalled run (the simulator could not follow a DRIVE field that is not smooth) is not compared
            "stalled_outside_E": int(((runs.outcome == Outcome.STALLED) & outside).sum())}
