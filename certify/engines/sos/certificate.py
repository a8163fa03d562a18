"""Certificate files for SOS evidence: the envelope of docs/certificates.md and canonical bytes."""

from __future__ import annotations

from certify.engines.sos.polys import to_terms
from certify.engines.sos.rationalize import ExactCertificate
from certify.kernel.boxes import canonical_bytes
from certify.kernel.sos import claim_sha256

FORMAT = 1


def _version() -> str:
    from certify import __version__

    return str(__version__)


def canonical(obj) -> str:
    return canonical_bytes(obj).decode("ascii")


def sos_evidence(coords, cert: ExactCertificate) -> dict:
    """The Gram blocks and equality multipliers as exact rational strings."""
    return {
        "coordinates": list(coords),
        "sigma": [{"multiplier": list(b.multiplier), "basis": [list(m) for m in b.basis],
                   "gram": [[str(x) for x in row] for row in b.gram]} for b in cert.blocks],
        "lambda": [to_terms(lam) for lam in cert.lambdas],
    }


def adhoc_envelope(obligation: str, verdict: str, claim_text: dict, evidence: dict) -> dict:
    """A certificate for a claim of `certify sos`: system "adhoc", spec_sha256 of the claim."""
    return {"format": FORMAT, "certify_version": _version(), "system": "adhoc", "spec_path": None,
            "spec_sha256": claim_sha256(claim_text), "obligation": obligation, "verdict": verdict,
            "method": "sos", "evidence": dict(evidence, claim=claim_text)}
