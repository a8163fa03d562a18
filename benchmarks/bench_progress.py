"""Benchmark: the cost of the closed-loop certificate (automaton.progress) next to navigation.morse.

Run:  python benchmarks/bench_progress.py [--systems unicycle beads necklace3]

Per system, CPU seconds (time.process_time) of: the navigation.morse search, the automaton.progress search
(which runs the morse search first, for the critical points: each on a fresh System, so none is reused), and
the kernel re-check of each certificate; the leaves of each tree, the certified N, T and phi_top (necklace3:
below 1); and the ratios progress / morse, measured in the same run.  Figures, not assertions.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _cpu(fn):
    start = time.process_time()
    out = fn()
    return out, time.process_time() - start


def measure(name: str) -> dict:
    from flint import ctx

    from certify.api import load_spec
    from certify.certificates import envelope
    from certify.kernel import check_certificate
    from certify.obligations.navigation import search_morse
    from certify.obligations.progress import search_progress

    spec = ROOT / "systems" / f"{name}.toml"
    spec_bytes = spec.read_bytes()
    out = {}
    for oid, search in (("navigation.morse", search_morse), ("automaton.progress", search_progress)):
        system = load_spec(spec)  # a fresh System: progress would reuse the morse search of the same one
        ev, seconds = _cpu(lambda search=search, system=system: search(system))
        cert = envelope(system, oid, ev.claim or "PROVED", ev.method, ev.certificate or {}, ROOT)
        with ctx.workprec(128):
            verdict, check = _cpu(lambda cert=cert: check_certificate(cert, spec_bytes))
        leaves = sum(isinstance(x, str) for x in (ev.certificate or {}).get("tree", []))
        out[oid] = {"search": seconds, "kernel": check, "status": verdict.status, "leaves": leaves,
                    "N": ev.detail.get("N"), "T": ev.detail.get("T"), "phi_top": ev.detail.get("phi_top")}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", nargs="+", default=["unicycle", "beads"])
    args = parser.parse_args()
    for name in args.systems:
        m = measure(name)
        morse, prog = m["navigation.morse"], m["automaton.progress"]
        own = prog["search"] - morse["search"]  # the progress search repeats the morse search first
        print(f"{name}: navigation.morse search {morse['search']:.2f} s, kernel {morse['kernel']:.2f} s, "
              f"{morse['leaves']} leaves ({morse['status']})")
        print(f"{name}: automaton.progress search {prog['search']:.2f} s (of which its own tree {own:.2f} s), "
              f"kernel {prog['kernel']:.2f} s, {prog['leaves']} leaves ({prog['status']}); N = {prog['N']}, "
              f"T = {prog['T']:.4g}, phi_top = {prog['phi_top']}")
        print(f"{name}: ratios progress / morse: search {prog['search'] / morse['search']:.1f}x, "
              f"kernel {prog['kernel'] / max(morse['kernel'], 1e-9):.1f}x")


if __name__ == "__main__":
    main()
