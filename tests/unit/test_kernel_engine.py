"""The engine's navigation certificates, checked by the kernel (both sides of the contract)."""

import hashlib
from pathlib import Path

import pytest

from certify.kernel import check_certificate

ROOT = Path(__file__).resolve().parents[2]


def _certify(spec: str, obligation: str):
    from certify.obligations import navigation
    from certify.obligations.declaration import SearchContext
    from certify.system import load_system

    system = load_system(ROOT / spec)
    search = navigation.search_morse if obligation == "navigation.morse" else navigation.search_boundary
    evidence = search(system, SearchContext(budget=navigation.Budget(seconds=3600)))
    assert evidence.certificate is not None, f"the engine gave no certificate: {evidence.reason}"
    data = (ROOT / spec).read_bytes()
    cert = {"format": 1, "certify_version": "0.1.0", "system": Path(spec).stem, "spec_path": spec,
            "spec_sha256": hashlib.sha256(data).hexdigest(), "obligation": obligation,
            "verdict": evidence.claim, "method": evidence.method, "evidence": evidence.certificate}
    return check_certificate(cert, data)


@pytest.mark.parametrize("obligation", ["navigation.morse", "navigation.boundary"])
def test_beads_certificates_are_accepted(obligation):
    verdict = _certify("systems/beads.toml", obligation)
    assert verdict.status == "ACCEPTED", verdict.reason


@pytest.mark.slow
@pytest.mark.parametrize("obligation", ["navigation.morse", "navigation.boundary"])
def test_unicycle_certificates_are_accepted(obligation):
    verdict = _certify("systems/unicycle.toml", obligation)
    assert verdict.status == "ACCEPTED", verdict.reason
