"""Benchmark: end-to-end certification of each paper system (every obligation plus the kernel re-check).

Run:  python benchmarks/bench_end_to_end.py [--samples 20000] [--repeat 1]

Per system: CPU seconds of this process (time.process_time; the pipeline runs in it) of
load + run_system (every obligation of the registry; every certificate already passes the
kernel inside the pipeline) plus an independent kernel re-check of every certificate
written, and, measured in the same run, the baseline: the sampling pass alone (every
falsifier at the same budget).  Printed: CPU seconds, verdict counts, the ratio
end-to-end / sampling (what proving costs over falsifying, not a speed-up), and the
seconds the pipeline reports for the contact, plan and Brockett obligations.
Certificates go to a temporary folder.  Figures, not assertions.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = {"unicycle": ROOT / "systems" / "unicycle.toml", "beads": ROOT / "systems" / "beads.toml"}
OURS = ("contact.complete", "contact.smooth_cover", "plan.drive.realizes", "plan.drive.decrease",
        "plan.steer.decrease", "plan.done.decrease", "brockett.obstruction")


def end_to_end(spec: Path, samples: int):
    from certify import pipeline
    from certify.kernel import check_certificate
    from certify.system import load_system

    with tempfile.TemporaryDirectory() as tmp:
        proofs = Path(tmp) / "proofs"
        start = time.process_time()
        system = load_system(spec)
        results = pipeline.run_system(system, pipeline.RunOptions(samples=samples, proofs=proofs))
        spec_bytes = spec.read_bytes()
        rechecked = 0
        for path in sorted(proofs.glob("*/*.json")):
            verdict = check_certificate(json.loads(path.read_bytes()), spec_bytes)
            rechecked += verdict.status == "ACCEPTED"
        elapsed = time.process_time() - start
    counts: dict[str, int] = {}
    for r in results:
        counts[r.verdict.value] = counts.get(r.verdict.value, 0) + 1
    ours = {r.id: r.seconds for r in results if r.id in OURS}
    return elapsed, counts, rechecked, ours


def sampling(spec: Path, samples: int) -> float:
    from certify.obligations.declaration import SearchContext, resolve
    from certify.obligations.registry import OBLIGATIONS
    from certify.system import load_system

    start = time.process_time()
    system = load_system(spec)
    ctx = SearchContext(samples=samples, seed=0)
    for declared in OBLIGATIONS.values():
        if declared.falsifier is not None:
            resolve(declared.falsifier)(system, ctx)
    return time.process_time() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    for name, spec in SYSTEMS.items():
        runs = [end_to_end(spec, args.samples) for _ in range(args.repeat)]
        base = min(sampling(spec, args.samples) for _ in range(args.repeat))
        elapsed, counts, rechecked, ours = min(runs, key=lambda r: r[0])
        print(f"{name}: end-to-end {elapsed:.2f} CPU-s (verdicts {counts}, {rechecked} certificates re-checked), "
              f"sampling baseline {base:.2f} CPU-s, ratio {elapsed / base:.1f}x")
        print("  " + ", ".join(f"{oid} {sec:.2f} s" for oid, sec in ours.items()))


if __name__ == "__main__":
    main()
