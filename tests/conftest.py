"""Shared fixtures: repository paths, the paper's systems, and an in-process `certify` runner."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "systems"
FAILING = SYSTEMS / "failing"
INVALID = ROOT / "tests" / "specs" / "invalid"
PAPER = {"unicycle": SYSTEMS / "unicycle.toml", "beads": SYSTEMS / "beads.toml"}


@dataclass(frozen=True)
class CliRun:
    """One `certify` invocation: exit code and the two output streams, kept apart."""

    exit_code: int
    stdout: str
    stderr: str
    exception: BaseException | None


def invoke(*args: str) -> CliRun:
    """Run `certify ARGS` in-process (click's CliRunner; stderr is captured separately)."""
    from click.testing import CliRunner

    from certify.cli import main

    result = CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=True)
    exception = result.exception if not isinstance(result.exception, SystemExit) else None
    return CliRun(result.exit_code, result.stdout, result.stderr, exception)


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def unicycle():
    from certify.system import load_system

    return load_system(PAPER["unicycle"])


@pytest.fixture(scope="session")
def beads():
    from certify.system import load_system

    return load_system(PAPER["beads"])


@pytest.fixture(scope="session")
def paper_systems(unicycle, beads):
    return {"unicycle": unicycle, "beads": beads}


@pytest.fixture
def cli():
    return invoke


@pytest.fixture
def stub_search(monkeypatch):
    """install(oid, search, method="exact", falsifier=None): the obligation's only prover becomes `search`
    (called as search(system, ctx)), and its sampling pass `falsifier` (None: none)."""
    from dataclasses import replace

    from certify import pipeline
    from certify.obligations import registry
    from certify.obligations.declaration import Prover

    stubs, real = {}, pipeline.resolve

    def install(oid, search, method="exact", falsifier=None):
        stubs[f"stub:{oid}"], stubs[f"stub-falsifier:{oid}"] = search, falsifier
        declared = replace(registry.OBLIGATIONS[oid], provers=(Prover(method, f"stub:{oid}"),),
                           falsifier=f"stub-falsifier:{oid}" if falsifier else None)
        monkeypatch.setitem(registry.OBLIGATIONS, oid, declared)

    monkeypatch.setattr(pipeline, "resolve", lambda dotted: stubs[dotted] if dotted in stubs else real(dotted))
    return install


def in_project(folder: Path, *specs: Path) -> Path | list[Path]:
    """Copies of `specs` under folder/systems: `certify run` refuses a spec outside the folder that holds
    its --proofs (certify check would reject the certificates), so a run with --proofs folder/proofs needs them."""
    import shutil

    (folder / "systems").mkdir(parents=True, exist_ok=True)
    copies = [Path(shutil.copy(spec, folder / "systems" / Path(spec).name)) for spec in specs]
    return copies[0] if len(copies) == 1 else copies


def certify_cli(project: Path, *args: str):
    """`certify ARGS` in a fresh process with the project as working folder (the CompletedProcess, text)."""
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "certify.cli", *args], cwd=project, capture_output=True, text=True,
                          timeout=600)


def coarse_progress(system):
    """automaton.progress searched with a coarse tree (no refinement rounds, drive leaves up to a quarter of the
    root): a certificate that re-checks in seconds."""
    import certify.obligations.progress as progress

    saved = progress.REFINE_ROUNDS, progress.MAX_SIDE_SHARE
    progress.REFINE_ROUNDS, progress.MAX_SIDE_SHARE = 0, 4
    try:
        return progress.search_progress(system)
    finally:
        progress.REFINE_ROUNDS, progress.MAX_SIDE_SHARE = saved
