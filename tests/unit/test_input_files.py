"""Inputs are read only from regular files of bounded size: a FIFO (which would block), a device (/dev/zero never
ends), a directory or an oversized file is one message and exit code 2, before any content is read."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from certify.spec.errors import SpecError
from certify.spec.files import InputFileError, read_input
from certify.spec.loader import MAX_SPEC_BYTES, load_spec
from certify.sweep.grid import GridError, axes_from_file

ROOT = Path(__file__).resolve().parents[2]


def _fifo(tmp_path: Path) -> Path:
    path = tmp_path / "fifo.toml"
    os.mkfifo(path)
    return path


def _zero(tmp_path: Path) -> Path:
    path = tmp_path / "zero.toml"
    path.symlink_to("/dev/zero")
    return path


def _sparse(tmp_path: Path) -> Path:
    path = tmp_path / "huge.toml"
    with open(path, "wb") as out:
        out.truncate(50 * MAX_SPEC_BYTES)  # sparse: no disk is used, and nothing is read
    return path


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX only")
@pytest.mark.parametrize("make", [_fifo, _zero, _sparse])
def test_special_and_huge_files_are_refused_before_reading(tmp_path, make):
    path = make(tmp_path)
    with pytest.raises(InputFileError):
        read_input(path, MAX_SPEC_BYTES)
    with pytest.raises(SpecError) as err:
        load_spec(path)
    assert str(path) in str(err.value)
    with pytest.raises(GridError):
        axes_from_file(str(path))


def test_a_regular_file_is_read_whole_and_a_missing_one_is_named(tmp_path):
    spec = ROOT / "systems" / "unicycle.toml"
    assert read_input(spec, MAX_SPEC_BYTES) == spec.read_bytes()
    with pytest.raises(FileNotFoundError):
        read_input(tmp_path / "nope.toml", MAX_SPEC_BYTES)
    with pytest.raises(InputFileError):
        read_input(spec, len(spec.read_bytes()) - 1)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX only")
def test_certify_run_on_a_fifo_exits_2_at_once(tmp_path):
    path = _fifo(tmp_path)
    done = subprocess.run([sys.executable, "-c", "import sys; from certify.cli import main; sys.exit(main())", "run",
                           str(path), "-q"], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 2 and "not a regular file" in done.stderr and "Traceback" not in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo.toml"]
