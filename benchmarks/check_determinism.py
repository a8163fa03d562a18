"""Same spec and seed, same verdicts and certificate bytes: whatever the load, hash seed and BLAS threads.

Runs `certify run SPEC --json --reproducible` `--repeat` times for each spec, each in a fresh
process in its own copy of the project (so the certificates name the same relative spec
path), with a different PYTHONHASHSEED and OPENBLAS/OMP/MKL thread count per run, while
`--load N` busy-loop processes keep the CPUs busy; then compares, run against run, the
JSON (seconds zeroed) and every certificate file byte for byte.  Exit 0 when all agree.
Nothing here depends on speed, except that a run which hits the CPU-time safety cap
reports it (UNKNOWN, naming the cap), which this script prints as a difference.

    python benchmarks/check_determinism.py systems/unicycle.toml systems/beads.toml --repeat 3 --load 2
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _burn(stop_at: float) -> None:
    x = 0
    while time.time() < stop_at:
        x = (x * 1103515245 + 12345) % 2147483648


def run_once(spec: Path, workdir: Path, index: int, extra: list[str]) -> tuple[dict, dict[str, bytes], float]:
    project = workdir / f"run{index}"
    (project / "systems").mkdir(parents=True)
    shutil.copy(spec, project / "systems" / spec.name)
    threads = str(1 + index % 2)
    env = dict(os.environ, PYTHONHASHSEED=str(1000 + 7 * index), OPENBLAS_NUM_THREADS=threads,
               OMP_NUM_THREADS=threads, MKL_NUM_THREADS=threads)
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "certify.cli", "run", f"systems/{spec.name}", "--json",
                          "--reproducible", "-q", *extra], cwd=project, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if out.returncode not in (0, 1, 3):
        raise SystemExit(f"{spec}: certify run exited {out.returncode}: {out.stderr.strip()}")
    summary = json.loads(out.stdout)
    certs = {p.relative_to(project).as_posix(): p.read_bytes() for p in sorted((project / "proofs").rglob("*.json"))}
    return summary, certs, wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("specs", nargs="+", type=Path)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--load", type=int, default=0, help="busy-loop processes running during the runs")
    parser.add_argument("--only", action="append", default=[])
    args = parser.parse_args()
    extra = [a for oid in args.only for a in ("--only", oid)]
    burners = []
    if args.load:
        stop_at = time.time() + 4 * 3600
        burners = [multiprocessing.Process(target=_burn, args=(stop_at,), daemon=True) for _ in range(args.load)]
        for b in burners:
            b.start()
    same = True
    try:
        for spec in args.specs:
            with tempfile.TemporaryDirectory() as tmp:
                runs = [run_once(spec.resolve(), Path(tmp), i, extra) for i in range(args.repeat)]
            first, first_certs, _ = runs[0]
            verdicts = [o["verdict"] for o in first["obligations"]]
            for i, (summary, certs, wall) in enumerate(runs):
                diff = [p for p in sorted(set(certs) | set(first_certs)) if certs.get(p) != first_certs.get(p)]
                agree = summary == first and not diff
                same &= agree
                print(f"{spec} run {i}: {wall:7.1f} s wall, exit {summary['exit_code']}, "
                      f"{sum(v == 'PROVED' for v in verdicts)}/{len(verdicts)} PROVED, {len(certs)} certificates, "
                      f"{'identical to run 0' if agree else 'DIFFERS: ' + (', '.join(diff) or 'the JSON')}",
                      flush=True)
    finally:
        for b in burners:
            b.terminate()
            b.join()
    print("identical verdicts and certificate bytes" if same else "DIFFERENCES FOUND")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
