"""Start-up: CPU seconds of `certify --help` and of a structural-only `certify run`, each in a fresh process.

Run:  python benchmarks/bench_startup.py [--repeat 5]

A structural-only run checks the five obligations that need no search (structure.decoupled_obstacles,
inputs.decoupled, inputs.full_steering_range, inputs.full_driving_range, navigation.destination) on
systems/unicycle.toml, writes their certificates to a temporary proofs/ folder and re-checks them with
the kernel.  Baselines measured in the same run, in fresh processes too: `python -c pass` (the
interpreter alone) and `python -c "import sympy, numpy, flint"` (the libraries such a run cannot do
without: the spec's expressions are parsed with sympy, the kernel computes with python-flint).  The
host may be shared and its speed drifts: each figure is the least of --repeat runs (the rounds
alternate between the commands), printed with the fixed task of benchmarks/reference.py measured
before and after, and in units of that task.  CPU time is user + system of the child process
(getrusage of the reaped children).  The children run as an installed certify does, with compiled
bytecode: PYTHONDONTWRITEBYTECODE is dropped and the bytecode goes to a temporary
PYTHONPYCACHEPREFIX, written by one warm-up run of each command (so the work tree stays clean);
`--no-bytecode` runs them with PYTHONDONTWRITEBYTECODE=1 instead: the libraries' installed bytecode
is read, certify's own modules (a work tree without __pycache__) are compiled at every start.  No assertion: figures, not tests.
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
STRUCTURAL = ("structure.decoupled_obstacles", "inputs.decoupled", "inputs.full_steering_range",
              "inputs.full_driving_range", "navigation.destination")


def _child_cpu(args: list[str], cwd: Path, env: dict) -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run(args, cwd=cwd, capture_output=True, text=True, env=env)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(args)} exited {done.returncode}: {done.stderr[-400:]}")
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv: list[str]) -> int:
    from benchmarks.reference import task

    repeat = int(argv[argv.index("--repeat") + 1]) if "--repeat" in argv else 5
    bytecode = "--no-bytecode" not in argv
    py = sys.executable
    only = [a for oid in STRUCTURAL for a in ("--only", oid)]
    with tempfile.TemporaryDirectory() as tmp:
        project = Path(tmp)
        (project / "systems").mkdir()
        shutil.copy(ROOT / "systems" / "unicycle.toml", project / "systems" / "unicycle.toml")
        commands = {
            "python -c pass": [py, "-c", "pass"],
            "python -c 'import sympy, numpy, flint'": [py, "-c", "import sympy, numpy, flint"],
            "certify --help": [py, "-m", "certify.cli", "--help"],
            "certify run (structural only)": [py, "-m", "certify.cli", "run", "systems/unicycle.toml", *only, "-q"],
        }
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE", "PYTHONPYCACHEPREFIX")}
        if bytecode:
            env["PYTHONPYCACHEPREFIX"] = str(project / "pycache")
            for args in commands.values():
                _child_cpu(args, project, env)  # writes the bytecode
        else:
            env["PYTHONDONTWRITEBYTECODE"] = "1"
        best = {label: float("inf") for label in commands}
        ref_before = task()
        for _ in range(repeat):
            for label, args in commands.items():
                best[label] = min(best[label], _child_cpu(args, project, env))
        ref_after = task()
    ref = min(ref_before, ref_after)
    print(f"fixed task (benchmarks/reference.py): {ref_before:.3f} CPU-s before, {ref_after:.3f} after; "
          f"{'compiled bytecode' if bytecode else 'PYTHONDONTWRITEBYTECODE=1: certify compiled at every start'}")
    print(f"{'command':40} {'CPU s (least of ' + str(repeat) + ')':>20} {'task units':>11}")
    for label, seconds in best.items():
        print(f"{label:40} {seconds:20.3f} {seconds / ref:11.2f}")
    floor = best["python -c 'import sympy, numpy, flint'"]
    run = best["certify run (structural only)"]
    print(f"structural run over its libraries' import: {run / floor:.2f}x ({run - floor:.3f} CPU-s of certify's own)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
