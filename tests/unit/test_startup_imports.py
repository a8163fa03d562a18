"""Start-up: the CLI loads the numerical libraries only where a command needs them (issue 13, item 4).

Each check runs in a fresh interpreter and reads sys.modules afterwards; no test here measures a time.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("scipy", "cvxpy", "clarabel", "matplotlib", "sympy", "numpy", "rich", "dask")


def _loaded(code: str, cwd: Path = ROOT) -> list[str]:
    script = code + f"\nimport sys, json\nprint(json.dumps(sorted(set({list(HEAVY)!r}) & set(sys.modules))))"
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=cwd, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_importing_the_cli_loads_no_numerics():
    assert _loaded("import certify.cli") == []


def test_help_loads_no_numerics():
    code = ("from certify.cli import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit as exc:\n    assert exc.code == 0, exc.code")
    assert _loaded(code) == []


def test_a_structural_run_loads_no_solver_and_no_plotting(tmp_path):
    (tmp_path / "systems").mkdir()
    shutil.copy(ROOT / "systems" / "unicycle.toml", tmp_path / "systems")
    code = ("from certify.cli import main\n"
            "try:\n    main(['run', 'systems/unicycle.toml', '--only', 'structure.decoupled_obstacles', '--proofs', "
            "'proofs'])\nexcept SystemExit as exc:\n    assert exc.code == 0, exc.code")
    loaded = _loaded(code, tmp_path)
    assert not {"cvxpy", "clarabel", "matplotlib", "dask"} & set(loaded), loaded
    assert (tmp_path / "proofs" / "unicycle" / "structure.decoupled_obstacles.json").is_file()
