"""Missing parts fail loudly: a command whose module does not import, or a search that does not exist, is an
internal error (exit 4) with its cause, never a missing command or an UNKNOWN with an unrelated reason."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from certify import cli
from tests.conftest import in_project


def test_a_command_whose_module_is_broken_exits_4_with_the_cause():
    broken = cli._broken_command("report", "certify.report.cli", ImportError("no module named jinja3"))
    result = CliRunner().invoke(broken, ["systems/unicycle.toml", "-o", "reports/"])
    assert result.exit_code == 4
    assert "internal error" in result.stderr and "jinja3" in result.stderr and "certify report" in result.stderr


def test_every_command_is_attached():
    assert {"run", "check", "simulate", "report", "sos", "tune"} <= set(cli.main.commands)
    assert all(not (cmd.help or "").startswith("(unavailable") for cmd in cli.main.commands.values())


def test_a_misspelt_search_in_a_declaration_is_exit_4(monkeypatch, tmp_path):
    from dataclasses import replace

    from certify.obligations import registry
    from certify.obligations.declaration import Prover

    declared = registry.OBLIGATIONS["inputs.decoupled"]
    monkeypatch.setitem(registry.OBLIGATIONS, "inputs.decoupled",
                        replace(declared, provers=(Prover("exact", "certify.obligations.inputs:search_decouple"),)))
    spec = in_project(tmp_path, Path("systems/unicycle.toml").resolve())
    result = CliRunner().invoke(cli.main, ["run", str(spec), "--only", "inputs.decoupled",
                                           "--proofs", str(tmp_path / "proofs")])
    assert result.exit_code == 4, result.output
    assert "search_decouple" in result.stderr
