"""Terminal output: the obligations table and progress on stderr (rich)."""

from __future__ import annotations

import sys

from rich.console import Console
from rich.table import Table

COLORS = {"PROVED": "green", "REFUTED": "red", "UNKNOWN": "yellow", "NOT_APPLICABLE": "bright_black"}


class Progress:
    """A one-line status on stderr while obligations run (only on a terminal)."""

    def __init__(self, enabled: bool = True):
        self.console = Console(stderr=True)
        self.enabled = enabled and self.console.is_terminal
        self.status = None
        self.current = ""

    def __enter__(self):
        if self.enabled:
            self.status = self.console.status("starting")
            self.status.__enter__()
        return self

    def __exit__(self, *exc):
        if self.status is not None:
            self.status.__exit__(*exc)

    def obligation(self, system: str, oid: str) -> None:
        self.current = f"{system}: {oid}"
        if self.status is not None:
            self.status.update(self.current)

    def boxes(self, done: int, total: int | None = None, *_args) -> None:
        if self.status is not None:
            extra = f" ({done} boxes" + (f" of {total})" if total else ")")
            self.status.update(self.current + extra)


def print_table(system, results) -> None:
    console = Console(file=sys.stdout, highlight=False, soft_wrap=False, width=None if sys.stdout.isatty() else 160)
    counts = {}
    for r in results:
        counts[r.verdict.value] = counts.get(r.verdict.value, 0) + 1
    summary = ", ".join(f"{n} {v}" for v, n in sorted(counts.items()))
    table = Table(title=f"{system.name} ({system.spec_path}): {summary}", title_justify="left")
    table.add_column("obligation")
    table.add_column("verdict")
    table.add_column("method")
    table.add_column("seconds", justify="right")
    table.add_column("detail", overflow="fold")
    for r in results:
        color = COLORS[r.verdict.value]
        detail = r.detail
        if r.witness is not None:
            pt = ", ".join(f"{c} = {x:.4f}" for c, x in zip(r.witness.coords, r.witness.point))
            detail += f" [witness {r.witness.kind}: {pt}]"
        table.add_row(r.id, f"[{color}]{r.verdict.value}[/{color}]", "+".join(r.methods) if r.methods else r.method,
                      f"{r.seconds:.2f}", detail)
    console.print(table)
