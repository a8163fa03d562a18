"""Same spec and seed, same certificate bytes, in fresh processes that differ in hash seed and BLAS threads.

The float parts of a certificate (Krawczyk boxes, centres, preconditioners of navigation.morse,
the leaves of navigation.boundary) must be a function of the spec and seed only: not of
PYTHONHASHSEED (set and dict order of strings), nor of the BLAS/OpenMP thread count, nor of
the process.  Load enters only through the CPU-time cap, which is far away here; the runs
under a CPU burner are benchmarks/check_determinism.py.
"""

from __future__ import annotations

import os
import subprocess
import sys

from tests.generated_specs import sphere_world

ONLY = ("navigation.boundary", "navigation.morse")


def _run(project, hash_seed: str, threads: str) -> dict[str, bytes]:
    env = dict(os.environ, PYTHONHASHSEED=hash_seed, OPENBLAS_NUM_THREADS=threads, OMP_NUM_THREADS=threads,
               MKL_NUM_THREADS=threads)
    only = [a for oid in ONLY for a in ("--only", oid)]
    out = subprocess.run([sys.executable, "-m", "certify.cli", "run", "systems/two.toml", "--samples", "2048", "-q",
                          *only], cwd=project, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    return {p.relative_to(project).as_posix(): p.read_bytes() for p in sorted((project / "proofs").rglob("*.json"))}


def test_certificate_bytes_do_not_depend_on_hash_seed_or_threads(tmp_path):
    projects = [tmp_path / "a", tmp_path / "b"]
    for p in projects:
        sphere_world(p / "systems", "two", 2, 6.0, k=4)
    first = _run(projects[0], "1", "1")
    second = _run(projects[1], "4242", "2")
    assert sorted(first) == [f"proofs/two/{oid}.json" for oid in sorted(ONLY)]
    assert b'"z:' in first["proofs/two/navigation.morse.json"] or b"zeros" in first["proofs/two/navigation.morse.json"]
    assert first == second
