"""The certified closed-loop bounds (automaton.progress: N switches, time T) against the simulated runs.

One picture, simulation-progress.{png,svg}, written by `certify simulate` beside its other pictures (so the report
embeds it with them): per counted run (it starts outside E with phi <= phi_top) that reaches the goal, its switch count and its time, on log
axes, with the certified N and T as lines.  Every point must lie below its line; the gap is the price of a uniform
bound.  Rendered like the other simulation pictures (certify.automaton.figures: deterministic bytes).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from certify.automaton.figures import _figure, _label, _save, _title
from certify.automaton.progress import counted
from certify.automaton.simulator import Outcome

STEM = "simulation-progress"
TITLE = "switches and time to the goal against the certified N and T"


def progress_figure(system, runs, bounds: dict, certified: bool):
    _, outside = counted(system, runs, bounds)
    ok = (runs.outcome == Outcome.REACHED) & outside
    fig = _figure(8.0, 3.6)
    axes = fig.subplots(1, 2)
    order = np.arange(int(ok.sum()))
    for ax, values, bound, what in ((axes[0], runs.switches[ok].astype(float), float(bounds["N"]), "switches"),
                                    (axes[1], runs.time[ok].astype(float), float(bounds["T"]), "time")):
        shown = np.maximum(values, 0.5 if what == "switches" else 1e-3)
        ax.scatter(order, np.sort(shown), s=6, color="#1f77b4", label=f"simulated ({ok.sum()} runs)")
        ax.axhline(bound, color="#d62728", lw=1.5, label=f"certified {'N' if what == 'switches' else 'T'} = {bound:.3g}")
        ax.set_yscale("log")
        ax.set_xlabel("runs from outside E, sorted" if bounds["phi_top"] >= 1 else
                      f"runs from outside E with phi <= {bounds['phi_top']:.10g}, sorted")
        ax.set_ylabel(what)
        ax.legend(loc="center right", fontsize=8)
    fig.suptitle(_title(system, TITLE, certified), fontsize=10)
    _label(fig, certified)
    return fig


def write_progress_figure(system, runs, bounds: dict, out: Path, certified: bool) -> list[Path]:
    """simulation-progress.{png,svg} under `out`; returns the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return _save(progress_figure(system, runs, bounds, certified), out, STEM, _title(system, TITLE, certified))
