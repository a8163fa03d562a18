"""The certification gate: simulate only systems whose obligations (all of the registry) the kernel accepted as PROVED.

A certificate counts when proofs/<system>/<id>.json exists, names this system and
obligation, was made for these very spec bytes (spec_sha256 and spec_path), and
certify.kernel.check_file re-checks it as ACCEPTED with the claim PROVED.  Anything
else (missing, stale, rejected, a REFUTED claim, no kernel) keeps the gate shut.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from certify.certificates import certificate_path
from certify.obligations import IDS


@dataclass(frozen=True)
class CertificateStatus:
    obligation: str
    path: str
    accepted: bool
    reason: str


def certificate_statuses(system, proofs: Path, progress=None) -> list[CertificateStatus]:
    """One status per obligation id, in registry order; progress(i, oid) before each kernel check."""
    proofs = Path(proofs)
    root = proofs.resolve().parent
    from certify.kernel import check_file  # a missing kernel is an internal error, not a refusal reason

    out = []
    for i, oid in enumerate(IDS):
        if progress is not None:
            progress(i, oid)
        path = certificate_path(proofs, system.name, oid)
        shown = path.as_posix()
        out.append(CertificateStatus(oid, shown, *_status(system, oid, path, root, check_file)))
    return out


def _status(system, oid: str, path: Path, root: Path, check_file) -> tuple[bool, str]:
    if not path.is_file():
        return False, "missing"
    try:
        cert = json.loads(path.read_text(encoding="ascii"))
    except (OSError, ValueError) as exc:
        return False, f"unreadable ({exc})"
    if not isinstance(cert, dict):
        return False, "not a certificate object"
    if cert.get("system") != system.name or cert.get("obligation") != oid:
        return False, f"made for {cert.get('system')!r} / {cert.get('obligation')!r}"
    if cert.get("spec_sha256") != system.spec_sha256:
        return False, "stale (made for other spec bytes)"
    spec_path = cert.get("spec_path")
    if not isinstance(spec_path, str) or (root / spec_path).resolve() != Path(system.spec_path).resolve():
        return False, f"made for the spec {spec_path!r}, not {system.spec_path}"
    verdict = check_file(path, root)
    if verdict.status != "ACCEPTED":
        return False, f"{verdict.status.lower()} by the kernel ({verdict.reason})"
    if verdict.verdict != "PROVED":
        return False, f"the kernel accepted the claim {verdict.verdict}, not PROVED"
    return True, "accepted: PROVED"


def refusal(system, statuses: list[CertificateStatus]) -> str | None:
    """The one message that refuses the simulation, or None when every obligation is certified."""
    bad = [s for s in statuses if not s.accepted]
    if not bad:
        return None
    items = "; ".join(f"{s.obligation} ({s.reason}: {s.path})" for s in bad)
    return (f"simulate refused: {system.name}: {len(bad)} of {len(statuses)} obligations have no accepted, "
            f"fresh PROVED certificate: {items}. Run `certify run {system.spec_path}` first, or pass --force "
            f"to simulate anyway (all output is then labelled UNCERTIFIED)")


def certified_critical_points(statuses: list[CertificateStatus]) -> list[tuple[tuple[float, ...], int]]:
    """(point, index) of phi's critical points from the accepted navigation.morse certificate, else [].

    The point is the certificate's Krawczyk midpoint m, inside a box holding exactly one
    critical point; the index is the one the kernel re-derived.
    """
    from fractions import Fraction

    morse = [s for s in statuses if s.obligation == "navigation.morse" and s.accepted]
    if not morse:
        return []
    cert = json.loads(Path(morse[0].path).read_text(encoding="ascii"))
    return [(tuple(float(Fraction(x)) for x in zero["m"]), int(zero["index"]))
            for zero in cert.get("evidence", {}).get("zeros", [])]
