"""The terminal tables show user text as written: bracketed words ([body], a [witness ...]) are not read as
markup and dropped."""

from types import SimpleNamespace

from certify.sweep.summary import print_summary
from certify.ui import print_table
from certify.verdict import Result, Verdict, Witness


def test_run_table_keeps_bracketed_text(capsys):
    system = SimpleNamespace(name="demo", spec_path="systems/[odd]/demo.toml")
    witness = Witness(point=(1.5, -2.0), coords=("x", "y"), kind="minimum")
    results = [Result("navigation.morse", Verdict.REFUTED, "interval", "declare [body] bounds or [red]no[/red]", 0.5,
                       witness=witness)]
    print_table(system, results)
    out = capsys.readouterr().out
    assert "[odd]" in out and "[body] bounds" in out and "[red]no[/red]" in out
    assert "[witness minimum: x = 1.5000, y = -2.0000]" in out


def test_sweep_table_keeps_bracketed_parameters(capsys):
    from rich.console import Console

    row = {"system": "demo-0", "params": {"task.destination": [1.0, 2.0], "system.description": "[bold]x"},
           "worker_cpu_seconds": 0.1, "obligations": [{"id": "navigation.destination", "verdict": "PROVED"}]}
    summary = {"name": "demo", "items": [row], "executor": "local",
               "grid": {"task.destination": [[1.0, 2.0]], "system.description": ["[bold]x"]}}
    print_summary(summary, Console(width=200))
    out = capsys.readouterr().out
    assert "[1.0, 2.0]" in out and "'[bold]x'" in out
