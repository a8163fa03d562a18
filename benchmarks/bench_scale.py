"""How a full run and navigation.morse grow with the number M of disks of a sphere world, in CPU seconds.

For each M (default 1, 2, 4, 8, 12, 16, 24) a seeded layout of M non-overlapping disks in a
workspace disk of radius 10 (radii in [0.5, 0.9], gaps >= 0.5, the destination (8, 0)
clear of every disk) is written as a spec; k is chosen as `certify tune` would: the
smallest k of 2, 3, 4, 6, 8, 12, 16, 24 for which navigation.morse is PROVED (kernel-checked).  Then
every obligation runs once, each timed in process CPU seconds, with the kernel's re-checks
timed apart (the pipeline's `check_certificate` wrapped).  Printed per M: k, the CPU seconds
of tune, of the full run, of the engines (the run less the kernel), of the kernel and of
navigation.morse, the morse and boundary leaves, the kernel's share of the run and of morse,
the verdict counts and the three slowest obligations; then the exponent e of a least-squares fit
y ~ M^e over M >= 2 for each column.  Stops before the next M once `--cpu-budget` CPU seconds
are spent.  Figures, not tests.

    python benchmarks/bench_scale.py [--ms 1,2,4,8,12,16,24] [--cpu-budget 900] [--seed 0] [--obligations ID,...]
"""

from __future__ import annotations

import argparse
import math
import random
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.generated_specs import TEMPLATE  # noqa: E402

KS = (2, 3, 4, 6, 8, 12, 16, 24)
R, DEST = 10.0, (8.0, 0.0)


def layout(m: int, seed: int) -> list[tuple[float, float, float]]:
    """M disks (x, y, r), non-overlapping with gaps >= 0.5, inside the workspace, clear of the destination."""
    rng = random.Random(seed * 1000 + m)
    disks: list[tuple[float, float, float]] = []
    while len(disks) < m:
        r = round(rng.uniform(0.5, 0.9), 3)
        x, y = (round(rng.uniform(-R, R), 3) for _ in range(2))
        if math.hypot(x, y) > R - r - 0.5 or math.hypot(x - DEST[0], y - DEST[1]) < r + 0.5:
            continue
        if all(math.hypot(x - a, y - b) >= r + c + 0.5 for a, b, c in disks):
            disks.append((x, y, r))
    return disks


def write_spec(folder: Path, m: int, seed: int, k: int) -> Path:
    rows = "\n".join(f"  {{ center = [{x}, {y}], radius = {r} }}," for x, y, r in layout(m, seed))
    text = TEMPLATE.format(n=m, R=R, name=f"scale-{m}", s="s", x="x", y="y", disks=rows, dx=DEST[0], k=k)
    path = folder / f"scale_{m}_k{k}.toml"
    path.write_text(text)
    return path


class KernelClock:
    """Wraps the pipeline's kernel call: CPU seconds spent in the kernel, per obligation."""

    def __init__(self):
        from certify import pipeline

        self.pipeline, self.inner, self.cpu = pipeline, pipeline.check_certificate, {}

    def __enter__(self):
        def timed(cert, spec_bytes, *args, **kwargs):
            start = time.process_time()
            try:
                return self.inner(cert, spec_bytes, *args, **kwargs)
            finally:
                oid = cert.get("obligation", "?")
                self.cpu[oid] = self.cpu.get(oid, 0.0) + time.process_time() - start
        self.pipeline.check_certificate = timed
        return self

    def __exit__(self, *exc):
        self.pipeline.check_certificate = self.inner


def choose_k(folder: Path, m: int, seed: int, options) -> tuple[int | None, float, str]:
    """The smallest k of KS with navigation.morse PROVED, the CPU seconds of the search, what each k gave."""
    from certify.tune import sweep

    start, seen = time.process_time(), []
    for k in KS:
        (point,) = sweep(str(write_spec(folder, m, seed, k)), [k], options)
        seen.append(f"k={k} {point.result.verdict.value}")
        if point.result.verdict.value == "PROVED":
            return k, time.process_time() - start, ", ".join(seen)
        if point.result.verdict.value == "UNKNOWN":
            seen[-1] += f" ({point.result.detail[:160]})"
    return None, time.process_time() - start, ", ".join(seen)


def measure(m: int, seed: int, args) -> dict:
    from certify import pipeline
    from certify.obligations import IDS
    from certify.system import load_system

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        opts = pipeline.RunOptions(samples=args.samples, seed=seed, seconds=args.seconds, max_boxes=args.max_boxes)
        k, tune_cpu, tried = choose_k(folder, m, seed, opts)
        row = {"M": m, "k": k, "tune": tune_cpu, "tried": tried}
        if k is None:
            return row
        spec = write_spec(folder, m, seed, k)
        cpu, results = {}, []
        with KernelClock() as clock:
            start = time.process_time()
            system = load_system(spec)
            load_cpu = time.process_time() - start
            for oid in (args.obligations.split(",") if args.obligations else IDS):
                options = pipeline.RunOptions(samples=args.samples, seed=seed, proofs=folder / "proofs",
                                              seconds=args.seconds, max_boxes=args.max_boxes, only=(oid,))
                start = time.process_time()
                results += pipeline.run_system(system, options)
                cpu[oid] = time.process_time() - start
        by = {r.id: r for r in results}
        run = load_cpu + sum(cpu.values())
        kernel = sum(clock.cpu.values())
        top = sorted(cpu, key=lambda o: -cpu[o])[:3]
        row.update(run=run, engine=run - kernel, kernel=kernel, morse=cpu["navigation.morse"], kernel_run=kernel / run,
                   slowest=", ".join(f"{o} {cpu[o]:.1f} (kernel {clock.cpu.get(o, 0.0):.1f})" for o in top),
                   kernel_morse=clock.cpu.get("navigation.morse", 0.0) / max(cpu["navigation.morse"], 1e-9),
                   leaves=by["navigation.morse"].facts.get("leaves"),
                   boundary_leaves=by["navigation.boundary"].facts.get("leaves") if "navigation.boundary" in by else None,
                   verdicts={v: sum(r.verdict.value == v for r in results) for v in ("PROVED", "REFUTED", "UNKNOWN")},
                   unknown=[r.id for r in results if r.verdict.value != "PROVED"])
        return row


def exponent(rows: list[dict], key: str) -> float | None:
    pts = [(math.log(r["M"]), math.log(r[key])) for r in rows if r["M"] >= 2 and r.get(key)]
    if len(pts) < 2:
        return None
    mx, my = (sum(p[i] for p in pts) / len(pts) for i in (0, 1))
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    return sum((x - mx) * (y - my) for x, y in pts) / sxx if sxx else None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ms", default="1,2,4,8,12,16,24")
    parser.add_argument("--cpu-budget", type=float, default=900.0, help="stop before the next M past this")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--samples", type=int, default=20000)
    parser.add_argument("--seconds", type=float, default=600.0, help="CPU-time safety cap per obligation")
    parser.add_argument("--max-boxes", type=int, default=200_000)
    parser.add_argument("--obligations", default="", help="comma-separated ids (default: all fifteen); the run "
                        "columns then cover these only, navigation.morse among them")
    args = parser.parse_args()
    from benchmarks.reference import reference

    unit = reference()
    rows, start = [], time.process_time()
    print(f"{'M':>3} {'k':>3} {'tune s':>7} {'run s':>7} {'engine s':>8} {'kernel s':>8} {'morse s':>8} {'leaves':>7} "
          f"{'bnd leaves':>10} {'kernel/run':>10} {'kernel/morse':>12}  verdicts; slowest obligations (CPU s)")
    for m in (int(x) for x in args.ms.split(",")):
        if time.process_time() - start > args.cpu_budget:
            print(f"stopped before M = {m}: {time.process_time() - start:.0f} CPU s spent (--cpu-budget "
                  f"{args.cpu_budget:g})")
            break
        row = measure(m, args.seed, args)
        rows.append(row)
        if row["k"] is None:
            print(f"{m:3d}   -  {row['tune']:7.1f}  navigation.morse not PROVED for any k in {KS}: {row['tried']}")
            continue
        print(f"{m:3d} {row['k']:3d} {row['tune']:7.1f} {row['run']:7.1f} {row['engine']:8.1f} {row['kernel']:8.1f} "
              f"{row['morse']:8.1f} {row['leaves']!s:>7} {row['boundary_leaves']!s:>10} {row['kernel_run']:10.0%} "
              f"{row['kernel_morse']:12.0%}  {row['verdicts']}"
              f"{'  not proved: ' + ', '.join(row['unknown']) if row['unknown'] else ''}; {row['slowest']}", flush=True)
    done = [r for r in rows if r.get("run")]
    fits = {key: exponent(done, key) for key in ("run", "engine", "kernel", "morse", "leaves", "boundary_leaves")}
    print("growth exponents (y ~ M^e, M >= 2): " + ", ".join(
        f"{key} {e:.2f}" if e is not None else f"{key} -" for key, e in fits.items()))
    print(f"total {time.process_time() - start:.0f} CPU s")
    after = reference()
    print(f"machine: the fixed task of benchmarks/reference.py took {unit:.2f} CPU s before and {after:.2f} after; "
          "run s in its units: " + ", ".join(f"M={r['M']} {r['run'] / unit:.1f}" for r in done))
    return 0


if __name__ == "__main__":
    sys.exit(main())
