"""The verdicts of a sweep item, decided in this process from certificate files the kernel re-checks here.

A worker's output is a claim.  For each obligation: a PROVED or REFUTED counts only if the
worker sent a certificate, the certificate is written to proofs/<system>/<id>.json in this
project, and this process's kernel (`check_file`, which reads the spec file named by the
certificate from this project) ACCEPTS that file with the same claim for the same system,
obligation and spec path.  Anything else is UNKNOWN with the reason, and leaves no file.
A worker's UNKNOWN stays UNKNOWN; no other verdict is taken without a certificate.
"""

from __future__ import annotations

import json
from pathlib import Path

from certify import certificates


def assemble(system, spec_rel: str, output: dict, proofs: Path, ids: tuple[str, ...]) -> list[dict]:
    """The obligation rows (the shape of `Result.to_json()`) with verdicts set from local kernel checks."""
    from certify.kernel import check_file

    root = proofs.resolve().parent
    sent = {r.get("id"): r for r in output.get("results", []) if isinstance(r, dict)}
    rows = []
    for oid in ids:
        missing = {"id": oid, "verdict": "UNKNOWN", "method": "none", "methods": [], "seconds": 0.0, "witness": None,
                   "detail": output.get("error") or "the worker returned no result", "certificate": None, "facts": {}}
        row = dict(sent.get(oid) or missing)
        path = certificates.certificate_path(proofs, system.name, oid)
        data = output.get("certificates", {}).get(oid)
        claim = row.get("verdict")
        if data is None:
            _remove(path)
            if claim != "UNKNOWN":
                row.update(verdict="UNKNOWN", certificate=None,
                           detail=f"the worker said {claim} without a certificate; {row.get('detail', '')}")
            rows.append(row)
            continue
        why = _write(path, data)
        verdict = None if why else check_file(path, root)
        if verdict is not None and verdict.status == "ACCEPTED":
            why = _mismatch(path, verdict, system.name, oid, spec_rel, claim)
        elif verdict is not None:
            why = f"the kernel here {verdict.status}: {verdict.reason}"
        if why:
            _remove(path)
            row.update(verdict="UNKNOWN", certificate=None, methods=[],
                       detail=f"{claim} by the worker, not counted: {why}")
        else:
            row["certificate"] = path.as_posix()
        rows.append(row)
    return rows


def _write(path: Path, data: bytes) -> str | None:
    try:
        cert = json.loads(data.decode("ascii"))
    except (UnicodeDecodeError, ValueError) as exc:
        return f"the certificate bytes are not JSON ({exc})"
    if not isinstance(cert, dict):
        return "the certificate is not a JSON object"
    certificates.write(path, cert)
    return None


def _mismatch(path: Path, verdict, system: str, oid: str, spec_rel: str, claim) -> str | None:
    spec_path = json.loads(path.read_bytes()).get("spec_path")
    if (verdict.system, verdict.obligation, spec_path) != (system, oid, spec_rel):
        return (f"the certificate is for {verdict.system}/{verdict.obligation} of {spec_path!r}, "
                f"not {system}/{oid} of {spec_rel!r}")
    if verdict.verdict != claim:
        return f"the certificate shows {verdict.verdict}, the worker said {claim}"
    return None


def _remove(path: Path) -> None:
    if path.is_file():
        path.unlink()
