"""`certify report SPEC... -o reports/`: run the pipeline and write one HTML assumption report per system."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from certify.cli import engine_options, terminal_options


@click.command(epilog="""\b
Exit codes: 0 the reports were written (with --gate: 1 something REFUTED,
3 something UNKNOWN, as certify run); 2 usage or spec error; 4 internal error.""")
@click.argument("specs", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(file_okay=False), default="reports", show_default=True,
              help="Folder for the reports: one <system>.html per spec.")
@engine_options
@click.option("--reproducible", is_flag=True, help="Show 0.00 seconds so the HTML bytes depend on spec and seed only.")
@click.option("--gate", is_flag=True, help="Exit as certify run does (1 REFUTED, 3 UNKNOWN) after writing.")
@terminal_options
def report(specs, output, seed, samples, proofs, seconds, max_boxes, reproducible, gate):
    """Write an HTML assumption report for each SPEC: what was assumed, proved, by which method, what fails."""
    from certify import cli, pipeline
    from certify.report import html
    from certify.ui import Progress

    systems = cli._load_all(specs)
    # a report's certificates need not be checkable from a project (certify run's rule): no root rule here
    cli._check_outputs(systems, Path(proofs), None, files=[(Path(output) / f"{s.name}.html", "-o") for s in systems],
                       root=False)
    codes = []
    from certify.obligations import IDS

    with Progress(total=len(systems) * len(IDS)) as bar:
        for system in systems:
            options = pipeline.RunOptions(samples=samples, seed=seed, proofs=Path(proofs), seconds=seconds,
                                          max_boxes=max_boxes, progress=bar.obligation, box_progress=bar.boxes)
            results = cli._guard(lambda system=system, options=options: pipeline.run_system(system, options))
            path = cli._guard(lambda system=system, results=results, options=options:
                              html.write(system, results, options, Path(output), reproducible))
            codes.append(pipeline.exit_code(results))
            click.echo(f"{path.as_posix()}  {_summary(results)}")
    sys.exit(cli._combine(codes) if gate else cli.EXIT_OK)


def _summary(results) -> str:
    counts: dict[str, int] = {}
    for r in results:
        counts[r.verdict.value] = counts.get(r.verdict.value, 0) + 1
    return ", ".join(f"{n} {v}" for v, n in sorted(counts.items()))
