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

Dask is timed two ways, each configuration `--repeat` times (default 3), one worker and two
alternating so that a host whose speed drifts weighs on both alike, the machine's ceiling
measured before each round; printed: each pair's ratio, its share of its round's ceiling, and
the median of the pairs' ratios:
- end to end: `certify sweep --executor dask --workers N` as a user runs it, the LocalCluster's
  start (worker processes spawned, Dask imported) and close inside the timing;
- on a running cluster: the `--scheduler ADDRESS` path (`certify sweep --executor dask
  --scheduler tcp://...`), a LocalCluster of N workers started before the timing and its
  address given to the executor; each cluster is fresh, so its workers still import certify
  during their first item, inside the timing.

    python benchmarks/bench_sweep.py [--quick] [--hypotheses] [--disks M] [--repeat R]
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


def run(project: Path, kind: str, workers: int, ks, radii, only=ONLY, disks: int = 2,
        scheduler: str | None = None) -> dict:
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
    with Executor(kind, workers, scheduler) as executor:
        summary = run_sweep(plan, options, executor)
    out = {"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu,
           "children": _children_cpu() - children,
           "items_cpu": sum(i["worker_cpu_seconds"] for i in summary["items"]),
           "check_cpu": summary["local_check_cpu_seconds"],
           "verdicts": {i["system"]: [o["verdict"] for o in i["obligations"]] for i in summary["items"]},
           "bytes": {p.relative_to(project).as_posix(): p.read_bytes() for p in sorted((project / "proofs").rglob("*"))
                     if p.is_file()}}
    return out


def run_on_cluster(project: Path, workers: int, ks, radii, only, disks: int) -> dict:
    """The sweep through --scheduler ADDRESS on a fresh LocalCluster of `workers` started before the timing."""
    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.worker.profile.enabled": False}):  # as certify's own LocalCluster
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               memory_limit="2GiB")
    children = _children_cpu()
    try:
        out = run(project, "dask", workers, ks, radii, only, disks, scheduler=cluster.scheduler_address)
    finally:
        cluster.close()
    out["children"] = _children_cpu() - children  # the workers are reaped at close: their CPU, start-up included
    return out


def _median(values: list[float]) -> float:
    values = sorted(values)
    n = len(values)
    return values[n // 2] if n % 2 else (values[n // 2 - 1] + values[n // 2]) / 2


def main(argv: list[str]) -> int:
    quick = "--quick" in argv
    only = ONLY
    disks = int(argv[argv.index("--disks") + 1]) if "--disks" in argv else 2
    repeat = max(1, int(argv[argv.index("--repeat") + 1])) if "--repeat" in argv else 3
    if "--hypotheses" in argv:
        from certify.obligations.registry import OBLIGATIONS
        only = tuple(o for o in OBLIGATIONS if o != "automaton.progress")
    ks, radii = ((2, 4), (0.9, 1.0, 1.05)) if quick else ((2, 3, 4, 6, 8), (0.9, 0.95, 1.0, 1.05))
    n = len(ks) * len(radii)
    runs: dict[str, list[dict]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        def once(label, fn, *args):
            folder = Path(tmp) / f"{label.replace(' ', '_').replace(',', '')}_{len(runs.get(label, []))}"
            runs.setdefault(label, []).append(fn(folder, *args))

        once("local, in this process", run, "local", 1, ks, radii, only, disks)
        once("local pool, 2 workers", run, "local", 2, ks, radii, only, disks)
        ceilings = []
        for r in range(repeat):  # one worker and two alternate, first one then the other
            ceilings.append(machine_ceiling())  # the host's own 2-over-1 now, beside this round's pairs
            order = (1, 2) if r % 2 == 0 else (2, 1)
            for w in order:
                once(f"dask, {w} worker{'s' if w > 1 else ''}", run, "dask", w, ks, radii, only, disks)
            for w in order:
                once(f"running cluster, {w} worker{'s' if w > 1 else ''}", run_on_cluster, w, ks, radii, only, disks)
    base = runs["local, in this process"][0]
    print(f"certify sweep of {n} specs ({disks} disks: navigation.k in {ks} x disks[0].radius in {radii}), "
          f"obligations {', '.join(only)}")
    print(f"{'executor':31} {'wall s':>8} {'main CPU s':>11} {'worker CPU s':>13} {'items CPU s':>12} "
          f"{'local check CPU s':>18}  same verdicts and bytes")
    for label, rs in runs.items():
        for i, r in enumerate(rs):
            same = r["verdicts"] == base["verdicts"] and r["bytes"] == base["bytes"]
            shown = label if len(rs) == 1 else f"{label} #{i + 1}"
            print(f"{shown:31} {r['wall']:8.2f} {r['cpu']:11.2f} {r['children']:13.2f} {r['items_cpu']:12.2f} "
                  f"{r['check_cpu']:18.2f}  {same}")
    tops = [c["serial"] / c["parallel"] for c in ceilings]
    copies = ", ".join(f"{c['alone']:.2f}/{c['together']:.2f} s" for c in ceilings)
    print(f"machine ceiling before each round (a fixed task twice, one after the other vs at once in two processes): "
          f"{', '.join(f'{t:.2f}x' for t in tops)} wall; CPU per copy alone / side by side {copies}")
    ratios = {}
    for how in ("dask", "running cluster"):
        one, two = runs[f"{how}, 1 worker"], runs[f"{how}, 2 workers"]
        pairs = [a["wall"] / b["wall"] for a, b in zip(one, two)]
        ratios[how] = _median(pairs)
        what = ("end to end (LocalCluster start and close timed)" if how == "dask"
                else "on a running cluster (--scheduler ADDRESS; workers import certify in their first item)")
        print(f"wall speed-up, 2 workers over 1, {what}: {ratios[how]:.2f}x, the median of "
              f"{', '.join(f'{p:.2f}x' for p in pairs)} (items CPU {_median([a['items_cpu'] for a in one]):.1f} s "
              f"vs {_median([b['items_cpu'] for b in two]):.1f} s: the same work); of each round's ceiling "
              f"{', '.join(f'{p / t:.0%}' for p, t in zip(pairs, tops))}")
    pool = runs["local pool, 2 workers"][0]
    print(f"baseline, the local process pool of 2 workers over this process: {base['wall'] / pool['wall']:.2f}x wall")
    verdicts = sorted({v for vs in base["verdicts"].values() for v in vs})
    print(f"verdicts: {verdicts}; {len(base['bytes'])} certificate files compared byte for byte in each run")
    ok = all(r["verdicts"] == base["verdicts"] and r["bytes"] == base["bytes"] for rs in runs.values() for r in rs)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
