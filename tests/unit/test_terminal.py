"""The terminal: progress with counts (never a fraction as a count), --quiet, --debug, help
texts and exit codes in every command's --help, the STALE hint, errors of several files at once."""

from __future__ import annotations

import io
import re
import sys
from pathlib import Path

import click
import pytest
from rich.console import Console

from certify.cli import main
from certify.ui import Progress
from tests.conftest import in_project

ROOT = Path(__file__).resolve().parents[2]
UNICYCLE = ROOT / "systems" / "unicycle.toml"
INVALID = ROOT / "tests" / "specs" / "invalid"
COMMANDS = ["run", "check", "tune", "simulate", "report"]


def _terminal() -> tuple[Console, io.StringIO]:
    out = io.StringIO()
    return Console(file=out, force_terminal=True, width=160, color_system=None), out


def test_progress_counts_obligations_and_shows_the_box_share_as_a_percentage():
    console, out = _terminal()
    with Progress(total=3, console=console) as bar:
        bar.obligation("unicycle", "navigation.morse")
        bar.boxes(0.9918289184570312, 1.0)
        bar.bar.refresh()
        first = out.getvalue()
        bar.obligation("unicycle", "navigation.boundary")
        bar.bar.refresh()
    text = first + out.getvalue()
    assert "0/3" in first and "obligations" in first and "99.2% decided" in first
    assert "1/3" in text and "unicycle: navigation.boundary" in text
    assert "0.9918" not in text and "boxes of" not in text  # a volume fraction is not a box count
    assert re.search(r"\d:\d\d:\d\d", text)  # elapsed time (and the estimate left)


def test_no_progress_when_not_a_terminal_or_when_quiet():
    out = io.StringIO()
    with Progress(total=2, console=Console(file=out, force_terminal=False)) as bar:
        bar.obligation("s", "x")
    assert out.getvalue() == ""

    @click.command()
    @click.option("-q", "--quiet", is_flag=True, expose_value=False,
                  callback=lambda ctx, p, v: ctx.meta.__setitem__("certify.quiet", v))
    def probe():
        console, buf = _terminal()
        with Progress(total=1, console=console) as bar:
            click.echo(f"enabled={bar.enabled}")

    from click.testing import CliRunner

    assert "enabled=False" in CliRunner().invoke(probe, ["--quiet"]).output
    assert "enabled=True" in CliRunner().invoke(probe, []).output


@pytest.mark.parametrize("command", COMMANDS)
def test_every_option_has_a_help_text(command):
    cmd = main.commands[command]
    missing = [p.name for p in cmd.params if isinstance(p, click.Option) and not p.help]
    assert missing == []


@pytest.mark.parametrize("command, codes", [("run", "01234"), ("check", "0124"), ("tune", "01234"),
                                            ("simulate", "0124"), ("report", "0234")])
def test_help_lists_the_exit_codes_quiet_and_debug(command, codes, cli):
    text = cli(command, "--help").stdout
    assert "Exit codes:" in text
    said = text[text.index("Exit codes:"):]
    for code in codes:
        assert re.search(rf"(^|[ ;:(]){code} ", said), (code, said)
    assert "--quiet" in text and "--debug" in text


def test_quiet_and_debug_are_accepted(cli, tmp_path):
    for flag in ("--quiet", "-q", "--debug"):
        run = cli("run", in_project(tmp_path, UNICYCLE), flag, "--only", "inputs.decoupled", "--proofs",
                  tmp_path / "proofs")
        assert run.exit_code == 0, run.stderr


def test_debug_prints_the_traceback_of_an_internal_error(cli, tmp_path, monkeypatch):
    from certify import pipeline

    def boom(system, options):
        raise RuntimeError("simulated failure")

    monkeypatch.setattr(pipeline, "run_system", boom)
    monkeypatch.setattr(sys, "argv", ["certify", "run", str(UNICYCLE), "--debug"])
    run = cli("run", in_project(tmp_path, UNICYCLE), "--debug", "--proofs", tmp_path / "proofs")
    assert run.exit_code == 4
    assert "Traceback" in run.stderr and "RuntimeError: simulated failure" in run.stderr


def test_a_stale_certificate_says_how_to_refresh_it(cli, tmp_path):
    spec = tmp_path / "systems" / "unicycle.toml"
    spec.parent.mkdir()
    spec.write_text(UNICYCLE.read_text())
    proofs = tmp_path / "proofs"
    assert cli("run", spec, "--only", "inputs.decoupled", "--proofs", proofs).exit_code == 0
    spec.write_text(spec.read_text() + "# a comment\n")
    run = cli("check", proofs)
    assert run.exit_code == 1
    assert "STALE" in run.stdout and "re-run `certify run systems/unicycle.toml`" in run.stdout


def test_the_errors_of_every_spec_file_are_reported_at_once(cli, tmp_path):
    bad = [INVALID / "k_zero.toml", INVALID / "bad_system_name.toml"]
    run = cli("run", *bad, UNICYCLE, "--proofs", tmp_path / "proofs")
    assert run.exit_code == 2 and run.stdout == ""
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 2 and all(line.startswith("certify: ") for line in lines)
    assert str(bad[0]) in lines[0] and str(bad[1]) in lines[1]
