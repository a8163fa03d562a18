"""Benchmark: the contact obligations in dim B = 2, 3, 4 (necklaces) and on the 3-D yaw/pitch sphere world.

Run:  python benchmarks/bench_contact_dims.py [--seconds 900] [--only contact.smooth_cover]

Per spec and obligation: the verdict, the engine's seconds and leaves (from the evidence detail) and the
seconds of the kernel's re-check of the certificate.  The necklaces are tests/specs/necklace{3,4}_contact.toml
(the 2-bead one is systems/beads.toml); room3d is systems/failing/room3d.toml.  Figures, not assertions.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPECS = {"beads (B = T^2)": ROOT / "systems" / "beads.toml",
         "necklace3 (B = T^3)": ROOT / "tests" / "specs" / "necklace3_contact.toml",
         "necklace4 (B = T^4)": ROOT / "tests" / "specs" / "necklace4_contact.toml",
         "room3d (B in R^3, S = T^2)": ROOT / "systems" / "failing" / "room3d.toml"}
OBLIGATIONS = ("contact.complete", "contact.smooth_cover")


def main() -> None:
    from certify import certificates
    from certify.kernel import check_certificate
    from certify.obligations import contact
    from certify.obligations.declaration import SearchContext
    from certify.system import load_system

    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=900.0)
    parser.add_argument("--only", action="append", choices=OBLIGATIONS)
    args = parser.parse_args()

    class Budget:
        seconds, max_boxes = args.seconds, 2_000_000

    search = {"contact.complete": contact.search_complete, "contact.smooth_cover": contact.search_smooth_cover}
    print(f"{'system':28} {'obligation':22} {'verdict':8} {'engine s':>9} {'leaves':>7} {'kernel s':>9}")
    for name, spec in SPECS.items():
        system = load_system(spec)
        for oid in args.only or OBLIGATIONS:
            start = time.process_time()
            ev = search[oid](system, SearchContext(budget=Budget()))
            engine = time.process_time() - start
            kernel = float("nan")
            if ev.certificate is not None:
                cert = certificates.envelope(system, oid, ev.claim, "interval", ev.certificate, ROOT)
                start = time.process_time()
                verdict = check_certificate(cert, spec.read_bytes())
                kernel = time.process_time() - start
                assert verdict.status == "ACCEPTED", verdict.reason
            leaves = (ev.detail or {}).get("leaves", "-")
            print(f"{name:28} {oid:22} {str(ev.claim):8} {engine:9.2f} {leaves!s:>7} {kernel:9.2f}", flush=True)


if __name__ == "__main__":
    main()
