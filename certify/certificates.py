"""Certificate files: the envelope of docs/certificates.md and canonical JSON bytes."""

from __future__ import annotations

import os
from pathlib import Path

from certify import __version__
from certify.kernel.boxes import canonical_bytes  # the one canonical writer

FORMAT = 1


def envelope(system, obligation: str, claim: str, method: str, evidence: dict, root: Path) -> dict:
    return {
        "format": FORMAT,
        "certify_version": __version__,
        "system": system.name,
        "spec_path": spec_path_for(system.spec_path, root),
        "spec_sha256": system.spec_sha256,
        "obligation": obligation,
        "verdict": claim,
        "method": method,
        "evidence": evidence,
    }


def spec_path_for(spec_path: str, root: Path) -> str:
    """The spec's path relative to `root` (the folder holding proofs/), POSIX, or absolute."""
    spec = Path(spec_path).resolve()
    try:
        return spec.relative_to(root.resolve()).as_posix()
    except ValueError:
        rel = os.path.relpath(spec, root.resolve())
        return Path(rel).as_posix()


def certificate_path(proofs: Path, system_name: str, obligation: str) -> Path:
    return proofs / system_name / f"{obligation}.json"


def write(path: Path, cert: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    data = canonical_bytes(cert)
    if path.exists() and path.read_bytes() == data:
        return
    tmp = path.with_suffix(".json.tmp")
    tmp.write_bytes(data)
    tmp.replace(path)
