"""`certify report`: one HTML file per spec in the output folder; spec errors exit 2 with one line."""

from __future__ import annotations

import shutil
from pathlib import Path

from click.testing import CliRunner

from certify.cli import main

ROOT = Path(__file__).resolve().parents[2]
FAST = ["--samples", "64", "--seconds", "0.5", "--max-boxes", "2000"]
# A box budget (not a time budget) runs out first, so two runs give the same Results.
REPEATABLE = ["--samples", "64", "--seconds", "3600", "--max-boxes", "50"]


def _spec(tmp_path: Path, text: str | None = None) -> Path:
    path = tmp_path / "systems" / "unicycle.toml"
    path.parent.mkdir(exist_ok=True)
    if text is None:
        shutil.copy(ROOT / "systems" / "unicycle.toml", path)
    else:
        path.write_text(text)
    return path


def test_report_command_writes_one_file_per_system(tmp_path):
    spec = _spec(tmp_path)
    out = tmp_path / "reports"
    args = ["report", str(spec), "-o", str(out), "--proofs", str(tmp_path / "proofs"), "--reproducible", *REPEATABLE]
    first = CliRunner().invoke(main, args)
    assert first.exit_code == 0, first.output
    page = out / "unicycle.html"
    assert page.exists() and f"{page.as_posix()}  " in first.output
    data = page.read_bytes()
    again = CliRunner().invoke(main, args)
    assert again.exit_code == 0 and page.read_bytes() == data
    assert b"navigation.morse" in data and b"<svg" in data


def test_report_gate_exits_like_run(tmp_path):
    text = (ROOT / "systems" / "unicycle.toml").read_text().replace("k = 4", 'k = 4\ngamma = "(x - 3.5)^2 + y^2 - 1"')
    spec = _spec(tmp_path, text)
    args = ["report", str(spec), "-o", str(tmp_path / "r"), "--proofs", str(tmp_path / "proofs"), *FAST]
    assert CliRunner().invoke(main, args).exit_code == 0
    gated = CliRunner().invoke(main, [*args, "--gate"])
    assert gated.exit_code == 1, gated.output
    assert b"status-REFUTED" in (tmp_path / "r" / "unicycle.html").read_bytes()


def test_report_spec_error_is_one_line_and_writes_nothing(tmp_path):
    text = (ROOT / "systems" / "unicycle.toml").read_text().replace("k = 4", "k = 0")
    spec = _spec(tmp_path, text)
    res = CliRunner().invoke(main, ["report", str(spec), "-o", str(tmp_path / "r"), *FAST])
    assert res.exit_code == 2
    lines = [l for l in res.output.splitlines() if l.strip()]
    assert len(lines) == 1 and "[navigation] k=0" in lines[0]
    assert not (tmp_path / "r").exists()
