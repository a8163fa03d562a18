"""Kernel re-check cost, compiled balls against the exact interpreter on the same leaves, in CPU seconds.

    python benchmarks/bench_kernel.py [--parts certificates,ops,leaves,necklace4,share] [--ms 1,2,4,8,12,16]
                                      [--sample 2000]

Every figure is process CPU time (time.process_time), so the load of a shared machine does not inflate it.
The baseline is the exact interpreter (Tape.run over rationals and exact-endpoint intervals) that every leaf
used before the compiled balls, run in the same process on the same leaves and checks: the context variable
certify.kernel.balls.BALLS switched off.  A verdict does not depend on it (tests/unit/test_kernel_arbcode.py).

- certificates: every certificate of proofs/ and tests/conformance/fixtures/proofs/, checked both ways.
- ops: instructions of the programs for N (all outputs) and DN as the number M of disks grows.
- leaves: sphere worlds of M disks (benchmarks/bench_scale.py's seeded layouts; k the smallest of bench_scale.KS
  with navigation.morse PROVED by the engine): us per leaf of the navigation.morse certificate's leaves, balls
  and exact, on the same leaves (an even sample of at most --sample leaves).
- necklace4: the 4-bead necklace (benchmarks/dims_specs.py): the engine's navigation.morse search, the kernel's
  re-check with balls in full, and the exact baseline on an even sample of the same leaves (scaled per leaf).
- share: the kernel's share of a full run (every obligation) of unicycle, beads, necklace3 and an M = 12 world.

Measured on the shared 2-core machine (CPU-s; balls / exact us per leaf of navigation.morse, same leaves):
M = 1: 100 / 143, 2: 217 / 425, 4: 228 / 891, 8: 350 / 1,860, 12 (k = 24): 1,005 / 4,436, 16: 889 / 4,336; the N
program has 43, 61, 97, 168, 237, 313 instructions for M = 1, 2, 4, 8, 12, 16 (linear: prefix and suffix
products).  necklace4: engine 50.8 CPU-s, 294,702 leaves; kernel re-check ACCEPTED in 66.6 CPU-s (balls 292 us per
leaf, exact 5,037: ~1,480 CPU-s for the leaves alone).  Full runs (CPU-s, kernel share): unicycle 28.8, 30%;
beads 49.0, 36%; necklace3 74.3, 4% (14 PROVED, 1 UNKNOWN); the M = 12 world at k = 24 200.7, 28% (14 PROVED,
automaton.progress UNKNOWN).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT))


def _cpu(fn) -> tuple[float, object]:
    start = time.process_time()
    out = fn()
    return time.process_time() - start, out


def _with_balls(on: bool, fn):
    from certify.kernel.balls import BALLS

    token = BALLS.set(on)
    try:
        return _cpu(fn)
    finally:
        BALLS.reset(token)


def certificates() -> None:
    from certify.kernel import check_certificate

    print(f"{'certificate':48} {'status':9} {'balls s':>8} {'exact s':>8} {'ratio':>6}")
    total = [0.0, 0.0]
    for base in (ROOT / "tests/conformance/fixtures", ROOT):
        for path in sorted((base / "proofs").glob("*/*.json")):
            cert = json.loads(path.read_bytes())
            spec = (base / cert["spec_path"]).read_bytes()
            fast, v1 = _with_balls(True, lambda cert=cert, spec=spec: check_certificate(cert, spec))
            slow, v2 = _with_balls(False, lambda cert=cert, spec=spec: check_certificate(cert, spec))
            total[0] += fast
            total[1] += slow
            same = "" if v1.status == v2.status else "  DIFFERENT VERDICTS"
            print(f"{path.parent.name + '/' + path.stem:48} {v1.status:9} {fast:8.2f} {slow:8.2f} "
                  f"{slow / max(fast, 1e-9):6.1f}{same}", flush=True)
    print(f"{'total':48} {'':9} {total[0]:8.2f} {total[1]:8.2f} {total[1] / max(total[0], 1e-9):6.1f}")


def _world(folder: Path, m: int, k: int) -> Path:
    from bench_scale import write_spec

    return write_spec(folder, m, 0, k)


def ops(ms) -> None:
    from certify.kernel.navigation import navigation_field
    from certify.kernel.spec import read_spec

    print(f"{'M':>3} {'N ops':>6} {'N_0 ops':>8} {'DN ops':>7} {'DN row 0':>9} {'levels':>7}")
    with tempfile.TemporaryDirectory() as tmp:
        for m in ms:
            spec = read_spec(_world(Path(tmp), m, 4).read_bytes())
            f = navigation_field(spec)
            n = len(spec.body)
            print(f"{m:3d} {len(f.N.code):6d} {len(f.N._slice((0,))):8d} {len(f.DN.code):7d} "
                  f"{len(f.DN._slice(tuple(range(n)))):9d} {len(f.levels.code):7d}", flush=True)


def _engine_morse(spec_path: Path):
    from certify.engines.interval.bnb import Budget
    from certify.obligations.declaration import SearchContext
    from certify.obligations.navigation import search_morse
    from certify.system import load_system

    system = load_system(spec_path)
    seconds, ev = _cpu(lambda: search_morse(system, SearchContext(budget=Budget(4_000_000, 1200.0))))
    return seconds, ev, system


def _leaf_times(spec_bytes: bytes, evidence: dict, sample: int) -> tuple[int, int, float, float]:
    """(leaves, sampled, us per sampled leaf with balls, the same exactly), on an even sample of the leaves."""
    from certify.kernel import navigation as nav
    from certify.kernel.balls import BALLS
    from certify.kernel.boxes import box, leaves, tag
    from certify.kernel.spec import read_spec

    spec = read_spec(spec_bytes)
    field = nav.navigation_field(spec)
    n = len(spec.body)
    zeros = [nav._read_zero(z, q, n) for q, z in enumerate(evidence["zeros"])]
    rebuilt = leaves(evidence["tree"], box(evidence["domain"], n, "domain"))
    step = max(1, len(rebuilt) // sample)
    chosen = [(leaf, *tag(text, "leaf")) for leaf, text in rebuilt[::step]]
    allowed = "oxzg" + ("c" if spec.component else "")
    out = []
    for on in (True, False):
        token = BALLS.set(on)
        try:
            seconds, failures = _cpu(lambda: [nav.leaf_failure(field, spec, zeros, leaf, kind, idx, allowed)
                                              for leaf, kind, idx in chosen])
        finally:
            BALLS.reset(token)
        if any(failures):
            raise SystemExit(f"a leaf failed ({'balls' if on else 'exact'}): {next(f for f in failures if f)}")
        out.append(seconds / len(chosen) * 1e6)
    return len(rebuilt), len(chosen), out[0], out[1]


def _tuned(folder: Path, m: int):
    """(spec path, k, engine evidence) for the smallest k of bench_scale.KS with navigation.morse PROVED by the
    engine, or None."""
    from bench_scale import KS

    for k in KS:
        path = _world(folder, m, k)
        _, ev, _ = _engine_morse(path)
        if ev.claim == "PROVED":
            return path, k, ev
    return None


def per_leaf(ms, sample: int) -> None:
    from bench_scale import KS

    print(f"{'M':>3} {'k':>3} {'leaves':>7} {'sampled':>8} {'balls us/leaf':>14} {'exact us/leaf':>14} {'ratio':>6}")
    with tempfile.TemporaryDirectory() as tmp:
        for m in ms:
            tuned = _tuned(Path(tmp), m)
            if tuned is None:
                print(f"{m:3d}   -  navigation.morse not PROVED by the engine for k in {KS}")
                continue
            path, k, ev = tuned
            count, chosen, fast, slow = _leaf_times(path.read_bytes(), ev.certificate, sample)
            print(f"{m:3d} {k:3d} {count:7d} {chosen:8d} {fast:14.0f} {slow:14.0f} {slow / fast:6.1f}", flush=True)


def necklace4(sample: int) -> None:
    from dims_specs import necklace

    from certify.kernel import check_certificate

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "necklace4.toml"
        path.write_text(necklace(4, [0, math.pi / 2, math.pi, 3 * math.pi / 2], k=2))
        engine, ev, system = _engine_morse(path)
        print(f"necklace4 navigation.morse: engine {ev.claim or 'UNKNOWN'} {engine:.1f} CPU-s, "
              f"{ev.detail.get('leaves', 0)} leaves", flush=True)
        if ev.certificate is None:
            return
        data = path.read_bytes()
        cert = {"format": 1, "certify_version": "0.1.0", "system": system.name, "spec_path": "spec.toml",
                "spec_sha256": hashlib.sha256(data).hexdigest(), "obligation": "navigation.morse",
                "verdict": ev.claim, "method": "interval", "evidence": ev.certificate}
        kernel, verdict = _with_balls(True, lambda: check_certificate(cert, data))
        print(f"  kernel re-check with balls: {verdict.status} {kernel:.1f} CPU-s ({verdict.reason})", flush=True)
        count, chosen, fast, slow = _leaf_times(data, ev.certificate, sample)
        print(f"  leaf checks on {chosen} of {count} leaves: balls {fast:.0f} us/leaf, exact {slow:.0f} us/leaf "
              f"({slow / fast:.1f}x); the exact leaf checks alone would take ~{slow * count / 1e6:.0f} CPU-s")


def share(only: str) -> None:
    from bench_scale import KernelClock

    from certify import pipeline
    from certify.system import load_system

    print(f"{'system':22} {'run CPU-s':>10} {'kernel CPU-s':>13} {'kernel share':>13}  verdicts")
    with tempfile.TemporaryDirectory() as tmp:
        specs = {name: ROOT / "systems" / f"{name}.toml" for name in ("unicycle", "beads", "necklace3")}
        tuned = _tuned(Path(tmp), 12) if "sphere" in only or not only else None
        if tuned is not None:
            specs[f"sphere world M = 12, k = {tuned[1]}"] = tuned[0]
        for name, spec in specs.items():
            if only and only not in name:
                continue
            with KernelClock() as clock:
                start = time.process_time()
                system = load_system(spec)
                options = pipeline.RunOptions(seed=0, proofs=Path(tmp) / "proofs" / name)
                results = pipeline.run_system(system, options)
                run = time.process_time() - start
            kernel = sum(clock.cpu.values())
            verdicts = {v: sum(r.verdict.value == v for r in results) for v in ("PROVED", "REFUTED", "UNKNOWN")}
            others = [r.id for r in results if r.verdict.value != "PROVED"]
            print(f"{name:22} {run:10.1f} {kernel:13.1f} {kernel / run:13.0%}  {verdicts}"
                  f"{'  not proved: ' + ', '.join(others) if others else ''}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parts", default="certificates,ops,leaves,necklace4,share")
    parser.add_argument("--ms", default="1,2,4,8,12,16")
    parser.add_argument("--sample", type=int, default=2000, help="leaves per certificate for the per-leaf figures")
    parser.add_argument("--only", default="", help="share: only the systems whose name contains this")
    args = parser.parse_args()
    ms = [int(x) for x in args.ms.split(",")]
    parts = args.parts.split(",")
    for part, run in (("certificates", certificates), ("ops", lambda: ops(ms)), ("leaves", lambda: per_leaf(ms, args.sample)),
                      ("necklace4", lambda: necklace4(args.sample)), ("share", lambda: share(args.only))):
        if part in parts:
            print(f"== {part}")
            run()


if __name__ == "__main__":
    main()
