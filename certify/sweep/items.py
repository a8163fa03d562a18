"""One sweep item, as a worker runs it: a spec's bytes in, its results and certificate bytes out.

`run_item` needs no shared file system: it writes the spec bytes at the same relative path
inside a private temporary project, runs the pipeline there (the worker's kernel checks
each certificate, as `certify run` does) and hands back the certificate files' bytes.
Certificates name their spec relative to the project root, so the bytes are those an
in-place run writes.  What comes back is only a claim: `certify.sweep.assemble` writes the
bytes into the real project and re-runs the kernel on each file before anything counts.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Item:
    """What a worker needs: the spec's bytes, its path relative to the project root, the run options."""

    spec_rel: str
    spec_bytes: bytes
    samples: int
    seed: int
    seconds: float
    max_boxes: int
    only: tuple[str, ...]


def run_item(item: Item) -> dict:
    """Run every obligation of the item's spec; {"system", "results", "certificates", "cpu_seconds"}.

    `results` are `Result.to_json()` dicts; `certificates` maps an obligation id to the bytes of the
    certificate file the run wrote for it; `cpu_seconds` is this process's CPU time for the item."""
    from certify import pipeline
    from certify.system import load_system

    cpu = time.process_time()
    with tempfile.TemporaryDirectory(prefix="certify-sweep-") as tmp:
        root = Path(tmp)
        spec = root / item.spec_rel
        spec.parent.mkdir(parents=True, exist_ok=True)
        spec.write_bytes(item.spec_bytes)
        system = load_system(spec)
        options = pipeline.RunOptions(samples=item.samples, seed=item.seed, proofs=root / "proofs",
                                      seconds=item.seconds, max_boxes=item.max_boxes, only=item.only)
        results = pipeline.run_system(system, options)
        certificates = {}
        for r in results:
            if r.certificate is not None:
                certificates[r.id] = Path(r.certificate).read_bytes()
        return {"system": system.name, "results": [r.to_json() for r in results], "certificates": certificates,
                "cpu_seconds": time.process_time() - cpu}
