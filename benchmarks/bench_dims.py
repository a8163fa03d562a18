"""Benchmark: navigation.boundary and navigation.morse as dim B grows (beads, necklaces, 3-D ball worlds).

Run:  python benchmarks/bench_dims.py [--max-boxes 4000000] [--seconds 1200] [--only NAME ...] [--kernel]

For each system: CPU seconds (time.process_time: the time this process ran, not the wall clock of a shared
machine) of the engine search, its leaves and boxes, the verdict; with --kernel also the CPU seconds of the kernel's
re-check of the certificate.  dim B = 2: systems/beads.toml; 3: systems/necklace3.toml (B the component of d);
4: a 4-bead necklace (d = (0, pi/2, pi, 3 pi/2), B the component of d); 3-D: three balls in a ball of radius 5.
No assertion: figures, not tests.  Measured on the 2-core machine (engine CPU-s, leaves): necklace4
navigation.morse PROVED 52.5 s, 294,702 leaves (200,119 "x",
56,913 "o", 30,620 "c", 6,901 "g", 149 "z"; zeros d, index 0, and the rotation of d by pi, index 1; the coarse
component tree included).
"""

from __future__ import annotations

import argparse
import hashlib
import math
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from dims_specs import ball_world, necklace  # noqa: E402

BALLS3 = [((2.0, 0.0, 0.0), 1.0), ((-2.0, 1.0, 0.5), 0.7), ((0.0, -2.5, -0.5), 0.8)]


def systems(folder: Path) -> dict[str, Path]:
    out = {"beads (dim 2)": ROOT / "systems" / "beads.toml", "necklace3 (dim 3)": ROOT / "systems" / "necklace3.toml"}
    n4 = folder / "necklace4.toml"
    n4.write_text(necklace(4, [0, math.pi / 2, math.pi, 3 * math.pi / 2], k=2))
    out["necklace4 (dim 4)"] = n4
    b3 = folder / "balls3d.toml"
    b3.write_text(ball_world(3, BALLS3, [3.5, 0.0, 0.0], k=4))
    out["balls3d (3-D world)"] = b3
    return out


def measure(spec: Path, obligation: str, max_boxes: int, seconds: float, kernel: bool) -> str:
    from certify.engines.interval.bnb import Budget
    from certify.kernel import check_certificate
    from certify.obligations.declaration import SearchContext
    from certify.obligations.navigation import search_boundary, search_morse
    from certify.system import load_system

    system = load_system(spec)
    search = search_morse if obligation == "navigation.morse" else search_boundary
    start = time.process_time()
    ev = search(system, SearchContext(budget=Budget(max_boxes, seconds)))
    cpu = time.process_time() - start
    line = (f"{obligation:20s} {ev.claim or 'UNKNOWN':8s} engine {cpu:8.1f} CPU-s  leaves {ev.detail.get('leaves', 0):>8}"
            f"  boxes {ev.detail.get('boxes', 0):>8}")
    if kernel and ev.certificate is not None:
        data = spec.read_bytes()
        cert = {"format": 1, "certify_version": "0.1.0", "system": system.name, "spec_path": "spec.toml",
                "spec_sha256": hashlib.sha256(data).hexdigest(), "obligation": obligation, "verdict": ev.claim,
                "method": "interval", "evidence": ev.certificate}
        start = time.process_time()
        v = check_certificate(cert, data)
        line += f"  kernel {time.process_time() - start:8.1f} CPU-s ({v.status})"
    if ev.claim is None:
        line += f"  [{(ev.reason or '')[:120]}]"
    return line


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-boxes", type=int, default=4_000_000)
    ap.add_argument("--seconds", type=float, default=1200.0)
    ap.add_argument("--only", action="append", default=[], help="substring of a system name (repeatable)")
    ap.add_argument("--kernel", action="store_true", help="also time the kernel's re-check")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for name, spec in systems(Path(tmp)).items():
            if args.only and not any(o in name for o in args.only):
                continue
            print(name, flush=True)
            for obligation in ("navigation.boundary", "navigation.morse"):
                print("  " + measure(spec, obligation, args.max_boxes, args.seconds, args.kernel), flush=True)


if __name__ == "__main__":
    main()
