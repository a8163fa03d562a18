"""A sweep of 20 specs on a Dask LocalCluster of two workers against one worker, and against the local executor.

The 20 specs are a grid over a two-disk sphere world (tests/generated_specs.py, workspace
radius 6): navigation.k = 2, 3, 4, 6, 8 x radius of its first disk = 0.9, 0.95, 1.0, 1.05,
on navigation.destination, navigation.boundary and navigation.morse (two interval branch and
bounds and their kernel re-checks per spec, about two CPU seconds each).  Printed per run: wall seconds, CPU seconds of this
process, of the worker processes (getrusage of the reaped children) and of the items as the
workers measured them, and whether the verdicts and certificate bytes equal those of the
local executor in this process.  The machine may be shared: the wall ratio says how much
the second worker helped here and now; the CPU figures say how much work was done.  Two
baselines measured in the same run: the same sweep on the local process pool of two workers
(the same items, no Dask), and the machine's own ceiling: a fixed pure-Python task (exact
rational arithmetic, as in the kernel) run twice one after the other against twice at once in
two processes, with each copy's CPU seconds alone and side by side (on two vCPUs that share a
physical core, or a host that is busy, the copies run slower side by side and no executor can
reach 2x).

    python benchmarks/bench_sweep.py [--quick] [--hypotheses] [--disks M]
        --quick: 6 specs; --hypotheses: every obligation but automaton.progress (the fourteen hypotheses, about
        four times the work per item, so the cluster's fixed start-up cost weighs less);
        --disks M: M disks instead of two (more work per item)
"""

from __future__ import annotations

import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
ONLY = ("navigation.destination", "navigation.boundary", "navigation.morse")


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def machine_ceiling() -> dict:
    """Wall seconds of two copies of _task one after the other and at once (two processes), and per-copy CPU."""
    from concurrent.futures import ProcessPoolExecutor

    from benchmarks.reference import task as _task

    with ProcessPoolExecutor(max_workers=2) as pool:
        list(pool.map(_task, [1000, 1000]))  # start both processes
        wall = time.perf_counter()
        alone = [pool.submit(_task).result() for _ in range(2)]
        serial = time.perf_counter() - wall
        wall = time.perf_counter()
        together = list(pool.map(_task, [60_000, 60_000]))
        parallel = time.perf_counter() - wall
    return {"serial": serial, "parallel": parallel, "alone": sum(alone) / 2, "together": sum(together) / 2}


def run(project: Path, kind: str, workers: int, ks, radii, only=ONLY, disks: int = 2) -> dict:
    from certify import pipeline
    from certify.sweep import prepare, run_sweep
    from certify.sweep.executors import Executor
    from certify.sweep.grid import axis_from_option
    from tests.generated_specs import sphere_world

    spec = sphere_world(project / "systems", "two" if disks == 2 else f"disks{disks}", disks, 6.0)
    axes = [axis_from_option("navigation.k=" + ",".join(map(str, ks))),
            axis_from_option("body.sphere_world.disks[0].radius=" + ",".join(map(str, radii)))]
    plan = prepare([str(spec)], axes, project / "proofs", "bench")
    options = pipeline.RunOptions(samples=4096, proofs=project / "proofs", seconds=600.0, only=only)
    wall, cpu, children = time.perf_counter(), time.process_time(), _children_cpu()
    with Executor(kind, workers) as executor:
        summary = run_sweep(plan, options, executor)
    out = {"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu,
           "children": _children_cpu() - children,
           "items_cpu": sum(i["worker_cpu_seconds"] for i in summary["items"]),
           "check_cpu": summary["local_check_cpu_seconds"],
           "verdicts": {i["system"]: [o["verdict"] for o in i["obligations"]] for i in summary["items"]},
           "bytes": {p.relative_to(project).as_posix(): p.read_bytes() for p in sorted((project / "proofs").rglob("*"))
                     if p.is_file()}}
    return out


def main(argv: list[str]) -> int:
    quick = "--quick" in argv
    only = ONLY
    disks = int(argv[argv.index("--disks") + 1]) if "--disks" in argv else 2
    if "--hypotheses" in argv:
        from certify.obligations.registry import OBLIGATIONS
        only = tuple(o for o in OBLIGATIONS if o != "automaton.progress")
    ks, radii = ((2, 4), (0.9, 1.0, 1.05)) if quick else ((2, 3, 4, 6, 8), (0.9, 0.95, 1.0, 1.05))
    n = len(ks) * len(radii)
    with tempfile.TemporaryDirectory() as tmp:
        runs = {}
        for label, kind, workers in (("local, in this process", "local", 1), ("local pool, 2 workers", "local", 2),
                                     ("dask, 1 worker", "dask", 1), ("dask, 2 workers", "dask", 2)):
            runs[label] = run(Path(tmp) / label.replace(" ", "_").replace(",", ""), kind, workers, ks, radii, only, disks)
    ceiling = machine_ceiling()
    base = runs["local, in this process"]
    print(f"certify sweep of {n} specs ({disks} disks: navigation.k in {ks} x disks[0].radius in {radii}), "
          f"obligations {', '.join(only)}")
    print(f"{'executor':24} {'wall s':>8} {'main CPU s':>11} {'worker CPU s':>13} {'items CPU s':>12} "
          f"{'local check CPU s':>18}  same verdicts and bytes")
    for label, r in runs.items():
        same = r["verdicts"] == base["verdicts"] and r["bytes"] == base["bytes"]
        print(f"{label:24} {r['wall']:8.2f} {r['cpu']:11.2f} {r['children']:13.2f} {r['items_cpu']:12.2f} "
              f"{r['check_cpu']:18.2f}  {same}")
    one, two = runs["dask, 1 worker"], runs["dask, 2 workers"]
    print(f"wall speed-up, 2 workers over 1: {one['wall'] / two['wall']:.2f}x "
          f"(items CPU {one['items_cpu']:.1f} s vs {two['items_cpu']:.1f} s: the same work)")
    pool = runs["local pool, 2 workers"]
    print(f"baseline, the local process pool of 2 workers over this process: {base['wall'] / pool['wall']:.2f}x wall")
    print(f"machine ceiling (a fixed task twice, one after the other vs at once in two processes): "
          f"{ceiling['serial'] / ceiling['parallel']:.2f}x wall; CPU per copy {ceiling['alone']:.2f} s alone, "
          f"{ceiling['together']:.2f} s side by side ({ceiling['together'] / ceiling['alone']:.2f}x)")
    reach = (one["wall"] / two["wall"]) / (ceiling["serial"] / ceiling["parallel"])
    print(f"the 2-over-1 speed-up is {reach:.0%} of the machine's ceiling measured now")
    verdicts = sorted({v for vs in base["verdicts"].values() for v in vs})
    print(f"verdicts: {verdicts}; {len(base['bytes'])} certificate files compared byte for byte")
    ok = all(r["verdicts"] == base["verdicts"] and r["bytes"] == base["bytes"] for r in runs.values())
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
