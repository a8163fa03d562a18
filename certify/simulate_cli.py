"""`certify simulate`: Monte Carlo runs of the switching automaton, only on certified systems.

Refuses (exit 1, one message) unless each obligation of the registry has an accepted,
fresh certificate with the claim PROVED (certify.kernel.check_file on
proofs/<system>/<id>.json); --force simulates anyway and labels every output
UNCERTIFIED.  The runs that start outside E are compared with the certified N and T of automaton.progress:
one beyond them is a failure of that certificate (exit 1).  Exit codes: 0 success_rate >= 0.99, 1 below that
bar, refused, or a certificate failure,
2 usage or spec error, 4 internal error.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from certify.cli import EXIT_REFUTED, FiniteFloat, UsageFailure, _guard, _load_all, terminal_options
from certify.verdict import finite


class Refusal(click.ClickException):
    exit_code = EXIT_REFUTED

    def show(self, file=None):
        click.echo(f"certify: {self.message}", err=True)


@click.command("simulate", epilog="""\b
Exit codes: 0 at least 99% of the runs reached (n, d) before the horizon;
1 fewer did, a run from outside E exceeded the certified N switches or time T
of automaton.progress (a failure of that certificate), or the simulation was refused (a certificate missing, stale or
not PROVED: re-run `certify run <spec>`); 2 usage or spec error; 4 internal error.""")
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--runs", type=click.IntRange(min=1, max=10_000_000), default=None,
              help="Number of runs (default: [simulation] runs).")
@click.option("--seed", type=click.IntRange(min=0), default=None, help="Seed of the starts (default: [simulation] seed).")
@click.option("--horizon", type=FiniteFloat(min=0, min_open=True), default=None,
              help="Time limit per run (default: [simulation] horizon).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--force", is_flag=True, help="Simulate without certificates; all output is labelled UNCERTIFIED.")
@click.option("--proofs", type=click.Path(file_okay=False), default="proofs", show_default=True,
              help="Folder of certificates (its parent is the root for spec paths).")
@click.option("--out", type=click.Path(file_okay=False), default=None,
              help="Folder for the pictures (default: reports/<system>).")
@click.option("--figures/--no-figures", default=True, show_default=True, help="Write the pictures.")
@terminal_options
def simulate(spec, runs, seed, horizon, as_json, force, proofs, out, figures):
    """Simulate the DONE/STEER/DRIVE automaton of SPEC from uniform random starts on Q = S x B."""
    (system,) = _load_all([spec])
    if figures:
        _check_figures(Path(out) if out else Path("reports") / system.name, "--out" if out else "the pictures' folder")
    from certify.automaton import gate
    from certify.obligations import IDS
    from certify.ui import Progress

    with Progress(enabled=not as_json, total=len(IDS), unit="certificates") as bar:
        statuses = gate.certificate_statuses(
            system, Path(proofs), progress=lambda i, oid: bar.step(f"{system.name}: checking {oid}", i))
    message = gate.refusal(system, statuses)
    certified = message is None
    if not certified and not force:
        raise Refusal(message)
    if not certified:
        click.echo(f"certify: warning: {system.name} is not certified; simulating anyway (--force), "
                   "all output is labelled UNCERTIFIED", err=True)
    runs = runs if runs is not None else system.simulation.runs
    seed = seed if seed is not None else system.simulation.seed
    horizon = float(horizon if horizon is not None else system.simulation.horizon)
    with Progress(enabled=not as_json, total=None, unit="") as bar:
        bar.step(f"{system.name}: compiling the plans, drawing {runs} starts", 0)
        starts, plans = _prepare(system, runs, seed)
    summary, paths = _guard(lambda: _simulate(system, starts, plans, seed, horizon, certified, statuses, out,
                                              figures, not as_json, proofs))
    summary["figures"] = [p.as_posix() for p in paths]
    if as_json:
        click.echo(json.dumps(finite(summary), indent=2))
    else:
        _print_summary(summary)
    sys.exit(summary["exit_code"])


def _check_figures(folder: Path, option: str) -> None:
    """Exit 2 before anything runs when a picture could not be written into `folder` (a file there, a folder at
    a picture's path, no room for a new file)."""
    from certify.faults import outputs_problem

    stems = ("simulation-modes", "simulation-phi")  # written for every system; the others depend on B and on E
    problem = outputs_problem([(folder / f"{stem}.{ext}", option) for stem in stems for ext in ("png", "svg")],
                              in_place=True)
    if problem:
        raise UsageFailure(problem)


def _prepare(system, runs, seed):
    """Starts and compiled plans; a system the simulator cannot handle is a usage error (exit 2)."""
    from certify.automaton import Plans, sample_starts

    try:
        plans = Plans.from_system(system)
        if plans.steering_moves_body() > 0:
            raise ValueError(f"{system.name}: delta(0, u1) is not 0 on U1, so STEER and DONE would move b; "
                             "the automaton cannot be simulated")
        return sample_starts(system, runs, seed), plans
    except ValueError as exc:
        raise UsageFailure(str(exc)) from None


def _simulate(system, starts, plans, seed, horizon, certified, statuses, out, figures, show_progress=True,
              proofs="proofs"):
    from certify.automaton import Options
    from certify.automaton import simulate as run_automaton
    from certify.automaton.figures import write_figures
    from certify.automaton.gate import certified_critical_points
    from certify.automaton.statistics import summarize
    from certify.ui import Progress

    with Progress(enabled=show_progress, total=len(starts), unit="runs") as bar:
        bar.step(f"{system.name}: simulating", 0)
        result = run_automaton(system, starts, Options(horizon=horizon), progress=bar, plans=plans)
    uncertified = [{"obligation": s.obligation, "reason": s.reason} for s in statuses if not s.accepted]
    summary = summarize(system, result, seed, horizon, certified, uncertified)
    if certified:
        _compare_progress(system, result, summary, horizon, proofs)
    paths = []
    if figures:
        folder = Path(out) if out else Path("reports") / system.name
        paths = write_figures(system, result, folder, certified, certified_critical_points(statuses))
        if "progress" in summary:
            from certify.automaton.progress import load_bounds
            from certify.report.progress_figure import write_progress_figure

            paths += write_progress_figure(system, result, load_bounds(Path(proofs), system.name), folder, certified)
    return summary, paths


def _compare_progress(system, result, summary: dict, horizon: float, proofs) -> None:
    """The certified N and T of automaton.progress against the runs; a run beyond them fails the certificate."""
    from certify.automaton.progress import compare, load_bounds

    bounds = load_bounds(Path(proofs), system.name)
    if bounds is None:
        return
    summary["progress"] = compare(system, result, bounds, horizon)
    if summary["progress"]["violations"]:
        summary["exit_code"] = 1


def _print_summary(s: dict) -> None:
    fmt = lambda x: "-" if x is None else f"{x:.3f}"  # noqa: E731
    click.echo(f"{s['system']} [{s['label']}]: {s['successes']}/{s['runs']} runs reached (n, d) "
               f"(success rate {s['success_rate']:.4f}, bar {s['success_bar']})")
    click.echo(f"  time to goal: median {fmt(s['median_time'])}, p95 {fmt(s['p95_time'])}, "
               f"max {fmt(s['max_time'])} (horizon {s['horizon']})")
    click.echo(f"  switches: max {s['max_switches']}, mean {fmt(s['mean_switches'])}; zero-length modes "
               f"{s['zero_length_modes']}; phi rose in DRIVE {s['phi_increase_in_drive']} times; "
               f"left the free space {s['left_free_space']} times")
    for f in s["failures"][:10]:
        start = ", ".join(f"{c} = {x:.4f}" for c, x in zip(s["coords"], f["start"]))
        click.echo(f"  failure run {f['run']}: {f['reason']} (start {start})")
    if len(s["failures"]) > 10:
        click.echo(f"  ... and {len(s['failures']) - 10} more failures (see --json)")
    p = s.get("progress")
    if p:
        top = "" if p["phi_top"] >= 1 else f" with phi <= {p['phi_top']:.10g}"
        click.echo(f"  certified bound (automaton.progress): N = {p['N']} switches, T = {p['T']:.4g}; worst of "
                   f"{p['reached_outside_E']} runs from outside E{top}: {p['max_switches']} switches, time "
                   f"{p['max_time']:.4g}")
        if p.get("stalled_outside_E"):
            click.echo(f"  {p['stalled_outside_E']} stalled runs from outside E are not compared with N and T")
        for v in p["violations"][:10]:
            click.echo(f"  CERTIFICATE FAILURE: run {v['run']} took {v['switches']} switches and time {v['time']:.4g}, "
                       "beyond the certified N or T")
    for p in s.get("figures", []):
        click.echo(f"  wrote {p}")
