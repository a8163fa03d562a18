"""The 4-bead necklace's navigation.morse certificate (294,702 leaves) is re-checked by the kernel: ACCEPTED, with
d the only minimum and one saddle (the rotation of d by pi), and the saddle listed as a minimum is REJECTED.  Slow: the engine
search and the re-check take minutes of CPU time."""

import hashlib
import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))
from dims_specs import necklace  # noqa: E402


@pytest.mark.slow
def test_the_four_bead_necklace_morse_certificate_is_accepted(tmp_path):
    from certify.engines.interval.bnb import Budget
    from certify.kernel import check_certificate
    from certify.obligations.declaration import SearchContext
    from certify.obligations.navigation import search_morse
    from certify.system import load_system

    path = tmp_path / "necklace4.toml"
    path.write_text(necklace(4, [0, math.pi / 2, math.pi, 3 * math.pi / 2], k=2))
    system = load_system(path)
    ev = search_morse(system, SearchContext(budget=Budget(4_000_000, 3600.0)))
    assert ev.claim == "PROVED", ev.reason
    data = path.read_bytes()
    cert = {"format": 1, "certify_version": "0.1.0", "system": system.name, "spec_path": "spec.toml",
            "spec_sha256": hashlib.sha256(data).hexdigest(), "obligation": "navigation.morse", "verdict": "PROVED",
            "method": "interval", "evidence": ev.certificate}
    verdict = check_certificate(cert, data)
    assert verdict.status == "ACCEPTED", verdict.reason
    assert sorted(z["index"] for z in ev.certificate["zeros"]) == [0, 1]
    saddle = next(z for z in cert["evidence"]["zeros"] if z["index"] == 1)
    saddle["index"] = 0  # the inertia of DN at the saddle says 1
    assert check_certificate(cert, data).status == "REJECTED"
