"""Benchmark: `certify run` (the in-process pipeline) on the paper's systems against its sampling pass.

Run:  python benchmarks/bench_run.py [--samples 20000] [--repeat 3] [--max-boxes 200000] [--seconds 60]

For each system of the paper the whole pipeline (spec loading and System building,
exact decisions, sampling, proof engines, kernel re-checks) is timed in CPU seconds of this
process (time.process_time; the pipeline runs in it), and so is the
baseline measured in the same run: the sampling pass alone (every falsifier of
certify.obligations.falsify at the same sample budget and seed, on a freshly built
System so that no compiled program is shared).  Printed: best-of-repeat seconds of
each, and the ratio pipeline / sampling (how much proving costs over falsifying).
Certificates go to a temporary folder.  No assertion: figures, not tests.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = {"unicycle": ROOT / "systems" / "unicycle.toml", "beads": ROOT / "systems" / "beads.toml"}


def time_pipeline(spec: Path, samples: int, seed: int, max_boxes: int, seconds: float) -> tuple[float, dict, list]:
    from certify import pipeline
    from certify.system import load_system

    with tempfile.TemporaryDirectory() as tmp:
        start = time.process_time()
        system = load_system(spec)
        options = pipeline.RunOptions(samples=samples, seed=seed, proofs=Path(tmp) / "proofs", seconds=seconds,
                                      max_boxes=max_boxes)
        results = pipeline.run_system(system, options)
        elapsed = time.process_time() - start
    counts: dict[str, int] = {}
    for r in results:
        counts[r.verdict.value] = counts.get(r.verdict.value, 0) + 1
    slowest = sorted(((r.seconds, r.id) for r in results), reverse=True)[:3]
    return elapsed, counts, slowest


def time_sampling(spec: Path, samples: int, seed: int) -> float:
    from certify.obligations.declaration import SearchContext, resolve
    from certify.obligations.registry import OBLIGATIONS
    from certify.system import load_system

    start = time.process_time()
    system = load_system(spec)
    ctx = SearchContext(samples=samples, seed=seed)
    for declared in OBLIGATIONS.values():
        if declared.falsifier is not None:
            resolve(declared.falsifier)(system, ctx)
    return time.process_time() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=20000, help="sample budget (the CLI's default)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--max-boxes", type=int, default=200_000)
    parser.add_argument("--seconds", type=float, default=60.0)
    args = parser.parse_args()

    # warm up imports and caches once, so that the first system does not pay for them
    time_sampling(SYSTEMS["beads"], 64, args.seed)

    print(f"samples={args.samples} seed={args.seed} repeat={args.repeat} (best of repeat, CPU seconds)")
    print(f"{'system':10} {'pipeline':>10} {'sampling':>10} {'ratio':>8}  verdicts")
    for name, spec in SYSTEMS.items():
        runs = [time_pipeline(spec, args.samples, args.seed, args.max_boxes, args.seconds) for _ in range(args.repeat)]
        base = [time_sampling(spec, args.samples, args.seed) for _ in range(args.repeat)]
        best, counts, slowest = min(runs, key=lambda r: r[0])
        baseline = min(base)
        spread = statistics.pstdev([r[0] for r in runs]) if len(runs) > 1 else 0.0
        verdicts = ", ".join(f"{v} {n}" for v, n in sorted(counts.items()))
        print(f"{name:10} {best:10.3f} {baseline:10.3f} {best / baseline:8.2f}  {verdicts}  (pipeline sd {spread:.3f})")
        print(" " * 11 + "slowest: " + ", ".join(f"{oid} {sec:.2f}s" for sec, oid in slowest))


if __name__ == "__main__":
    main()
