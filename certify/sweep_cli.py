"""`certify sweep`: run a set of specs, or a grid of variants of them, and write one summary."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import click

from certify.cli import (
    UsageFailure,
    _check_ids,
    _check_outputs,
    _guard,
    check_scheduler,
    engine_options,
    entered_executor,
    terminal_options,
)

SWEEP_EPILOG = """\b
Grid axes: --grid KEY=V1,V2,... (repeatable; KEY is a spec key such as
navigation.k, constants.rho or body.sphere_world.disks[1].radius; the values
are TOML values), or --grid-file FILE with one table [grid] of "KEY" = [values].
Each grid point of each SPEC is written as sweeps/NAME/<system>-<i>.toml in the
project (the parent of --proofs), next to sweep.json and sweep.html.

\b
Exit codes: 0 every obligation of every item PROVED; 1 something REFUTED;
2 usage, spec or grid error (nothing runs, nothing is written); 3 something
UNKNOWN and nothing REFUTED; 4 internal error."""


@click.command(epilog=SWEEP_EPILOG)
@click.argument("specs", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--grid", "grid", multiple=True, metavar="KEY=V1,V2", help="A grid axis (repeatable).")
@click.option("--grid-file", type=click.Path(dir_okay=False), default=None, help="Grid axes from a TOML file.")
@click.option("--name", default=None, help="Name of the sweep (folder sweeps/NAME; default: the spec's stem).")
@click.option("--only", multiple=True, metavar="ID", help="Check only these obligation ids (repeatable).")
@click.option("--executor", type=click.Choice(["local", "dask"]), default="local", show_default=True,
              help="local: this machine's processes; dask: a dask.distributed cluster.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Dask scheduler address (tcp://host:8786); without it --executor dask starts a LocalCluster.")
@click.option("--workers", type=click.IntRange(min=1, max=1024), default=None,
              help="Worker processes of the local pool or LocalCluster (default: the CPU count; 1 = in this process).")
@click.option("--json", "as_json", is_flag=True, help="Print the summary JSON on stdout.")
@click.option("--reproducible", is_flag=True, help="Report 0.0 seconds so the JSON bytes depend on spec and seed only.")
@engine_options
@terminal_options
def sweep(specs, grid, grid_file, name, only, executor, scheduler, workers, as_json, reproducible, seed, samples,
          proofs, seconds, max_boxes):
    """Run every SPEC (or every grid variant of it); verdicts are decided here by the kernel's re-check."""
    from certify import pipeline
    from certify.spec.errors import SpecError
    from certify.sweep import prepare
    from certify.sweep.grid import GridError, axes_from_file, axis_from_option

    only = _check_ids(only)
    check_scheduler(executor, scheduler)
    try:
        axes = [axis_from_option(g) for g in grid] + (axes_from_file(grid_file) if grid_file else [])
        plan = prepare(list(specs), axes, Path(proofs), name)
    except (GridError, SpecError) as exc:
        raise UsageFailure(str(exc)) from None
    variants = [e for e in plan.entries if e.variant is not None]  # loaded once written, named by the grid
    folder = "the sweep's folder (sweeps/<--name>)"
    summaries = [(plan.folder / "sweep.json", folder), (plan.folder / "sweep.html", folder)]
    _check_outputs([e.system for e in plan.entries if e.system is not None], Path(proofs), None, only,
                   [(e.spec, folder) for e in variants], summaries, names=[e.variant.name for e in variants])
    names = [e.variant.name if e.variant is not None else e.system.name for e in plan.entries]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise UsageFailure(f"two sweep items would share the system name {dup[0]!r} (two specs with one [system] "
                           "name); proofs/ needs distinct names")
    workers = workers or os.cpu_count() or 1
    options = pipeline.RunOptions(samples=samples, seed=seed, proofs=Path(proofs), seconds=seconds,
                                  max_boxes=max_boxes, only=tuple(only))
    from certify.sweep import run_sweep
    from certify.ui import Progress

    pool = entered_executor(executor, workers, scheduler)  # the cluster is reached before anything is written
    try:
        with Progress(enabled=not as_json, total=len(plan.entries), unit="specs") as bar:
            summary = _guard(lambda: run_sweep(plan, options, pool, progress=lambda done, s: bar.step(s, done)))
    finally:
        pool.__exit__()
    from certify.sweep.summary import dumps, exit_code, print_summary, to_html

    text = dumps(summary, reproducible)
    plan.folder.mkdir(parents=True, exist_ok=True)
    (plan.folder / "sweep.json").write_text(text + "\n", encoding="utf-8")
    (plan.folder / "sweep.html").write_text(to_html(summary), encoding="utf-8")
    if as_json:
        click.echo(text)
    else:
        print_summary(summary)
        click.echo(f"summary: {(plan.folder / 'sweep.json').as_posix()}, {(plan.folder / 'sweep.html').as_posix()}")
    sys.exit(exit_code(summary))

