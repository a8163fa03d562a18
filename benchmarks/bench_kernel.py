"""Kernel re-check time per certificate kind and per leaf, as ratios to a baseline run alongside.

    python benchmarks/bench_kernel.py [--engine] [--repeat 3]

Certificates: tests/conformance/fixtures/proofs/, proofs/ and, with --engine, the
navigation certificates the engine produces for systems/unicycle.toml and beads.toml.
Baseline (same run, same leaves): the kernel's own tree rebuild alone (no evaluation),
and one exact-rational evaluation of N at every leaf's centre.  Ratios, not seconds,
are the figures to compare across machines.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from pathlib import Path

from flint import ctx

from certify.kernel import PRECISION, check_certificate
from certify.kernel.balls import to_fmpq
from certify.kernel.boxes import box, leaves
from certify.kernel.navigation import navigation_field
from certify.kernel.spec import read_spec

ROOT = Path(__file__).resolve().parents[1]


def _certificates(engine: bool):
    for base in (ROOT / "tests/conformance/fixtures", ROOT):
        for path in sorted((base / "proofs").glob("*/*.json")):
            cert = json.loads(path.read_bytes())
            yield f"{path.parent.name}/{path.stem}", cert, (base / cert["spec_path"]).read_bytes()
    if engine:
        from certify.obligations.declaration import SearchContext
        from certify.obligations.navigation import Budget, search_boundary, search_morse
        from certify.system import load_system
        for spec in ("systems/unicycle.toml", "systems/beads.toml"):
            data = (ROOT / spec).read_bytes()
            system = load_system(ROOT / spec)
            for ob, fn in (("navigation.morse", search_morse), ("navigation.boundary", search_boundary)):
                ev = fn(system, SearchContext(budget=Budget()))
                if ev.certificate is not None:
                    yield f"engine:{Path(spec).stem}/{ob}", {
                        "format": 1, "certify_version": "0.1.0", "system": Path(spec).stem, "spec_path": spec,
                        "spec_sha256": hashlib.sha256(data).hexdigest(), "obligation": ob, "verdict": ev.claim,
                        "method": ev.method, "evidence": ev.certificate}, data


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def _baselines(cert, spec_bytes, repeat):
    ev = cert["evidence"]
    if cert["obligation"] not in ("navigation.morse", "navigation.boundary") or not ev.get("tree"):
        return None, None, 0  # the rebuild and N baselines apply to navigation trees only
    spec = read_spec(spec_bytes)
    with ctx.workprec(PRECISION):
        root = box(ev["domain"], len(spec.body), "domain")
        rebuilt = leaves(ev["tree"], root)
        field = navigation_field(spec)
        centres = [{n: to_fmpq((lo + hi) / 2) for n, (lo, hi) in zip(spec.body, b)} for b, _ in rebuilt]
        rebuild = _best(lambda: leaves(ev["tree"], root), repeat)
        points = _best(lambda: [field.N.run(env) for env in centres], repeat)
    return rebuild, points, len(rebuilt)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engine", action="store_true", help="also check the engine's navigation certificates")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(f"{'certificate':46} {'status':9} {'leaves':>7} {'check s':>9} {'us/leaf':>8} {'x rebuild':>10} {'x N(centre)':>11}")
    for name, cert, spec_bytes in _certificates(args.engine):
        status = check_certificate(cert, spec_bytes).status
        seconds = _best(lambda cert=cert, spec_bytes=spec_bytes: check_certificate(cert, spec_bytes), args.repeat)
        rebuild, points, count = _baselines(cert, spec_bytes, args.repeat)
        per_leaf = f"{seconds / count * 1e6:8.0f}" if count else f"{'-':>8}"
        r1 = f"{seconds / rebuild:10.0f}" if rebuild else f"{'-':>10}"
        r2 = f"{seconds / points:11.2f}" if points else f"{'-':>11}"
        print(f"{name:46} {status:9} {count:7d} {seconds:9.4f} {per_leaf} {r1} {r2}")


if __name__ == "__main__":
    main()
