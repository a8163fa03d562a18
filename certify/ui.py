"""Terminal output: the obligations table and progress on stderr (rich)."""

from __future__ import annotations

import sys

from rich.console import Console
from rich.markup import escape
from rich.table import Table

COLORS = {"PROVED": "green", "REFUTED": "red", "UNKNOWN": "yellow", "NOT_APPLICABLE": "bright_black"}


def quiet_requested() -> bool:
    """--quiet was given to the running command (no progress at all)."""
    import click

    ctx = click.get_current_context(silent=True)
    return bool(ctx is not None and ctx.meta.get(QUIET_KEY))


QUIET_KEY = "certify.quiet"


class Progress:
    """Progress on stderr: a bar with counts, elapsed time and an estimate of the time left.

    Shown only when stderr is a terminal and --quiet was not given; the counts are of
    whole steps (obligations, certificates, runs), and `boxes` adds what the running
    engine reports: the fraction of its root box already decided, as a percentage.
    """

    def __init__(self, enabled: bool = True, total: int | None = None, unit: str = "obligations", console=None):
        self.console = console or Console(stderr=True)
        self.enabled = enabled and not quiet_requested() and self.console.is_terminal
        self.total, self.unit = total, unit
        self.bar = None
        self.task = None
        self.started = 0

    def __enter__(self):
        if self.enabled:
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn
            from rich.progress import Progress as Bar

            self.bar = Bar(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                           TextColumn("{task.fields[unit]}"), TimeElapsedColumn(), TextColumn("left"),
                           TimeRemainingColumn(), TextColumn("{task.fields[detail]}"),
                           console=self.console, transient=True)
            self.bar.__enter__()
            self.task = self.bar.add_task("starting", total=self.total, unit=self.unit, detail="")
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)

    def obligation(self, system: str, oid: str) -> None:
        """The pipeline starts `oid` of `system`: the one before it is done."""
        if self.bar is not None:
            self.bar.update(self.task, description=f"{system}: {oid}", completed=self.started, detail="")
        self.started += 1

    def boxes(self, done: float, total: float | None = None, *_args) -> None:
        """An engine's own progress: the decided fraction of its root box's volume (done of total)."""
        if self.bar is not None:
            share = done / total if total else done
            self.bar.update(self.task, detail=f"(box {100.0 * share:.1f}% decided)")

    def step(self, label: str, done: int) -> None:
        """Generic counts: `done` of the total steps, the current one named `label`."""
        if self.bar is not None:
            self.bar.update(self.task, description=label, completed=done)

    def __call__(self, done: int, total: int) -> None:
        """The simulator's callback: `done` of `total` runs have ended."""
        if self.bar is not None:
            self.bar.update(self.task, total=total, completed=done)


def print_table(system, results) -> None:
    console = Console(file=sys.stdout, highlight=False, soft_wrap=False, width=None if sys.stdout.isatty() else 160)
    counts = {}
    for r in results:
        counts[r.verdict.value] = counts.get(r.verdict.value, 0) + 1
    summary = ", ".join(f"{n} {v}" for v, n in sorted(counts.items()))
    # user text (paths, details naming [body] or a [witness ...]) is shown as written, never read as rich markup
    table = Table(title=escape(f"{system.name} ({system.spec_path}): {summary}"), title_justify="left")
    table.add_column("obligation")
    table.add_column("verdict")
    table.add_column("method")
    table.add_column("CPU s", justify="right")
    table.add_column("detail", overflow="fold")
    for r in results:
        color = COLORS[r.verdict.value]
        detail = r.detail
        if r.witness is not None:
            pt = ", ".join(f"{c} = {x:.4f}" for c, x in zip(r.witness.coords, r.witness.point))
            detail += f" [witness {r.witness.kind}: {pt}]"
        table.add_row(escape(r.id), f"[{color}]{r.verdict.value}[/{color}]",
                      escape("+".join(r.methods) if r.methods else r.method), f"{r.seconds:.2f}", escape(detail))
    console.print(table)
