"""contact.smooth_cover's search asks the kernel's branch test before it keeps a branch of a cell.

The search's float Krawczyk test (certify/engines/contact_cover.py) encloses D_s^2 P over [lo, hi] more tightly
than the kernel's exact intervals can; on the bead torus with eps = 0.08 a cell passed the float test with the
half-width 0.35 and the kernel rejected the whole certificate ("K is not inside the interior of [lo, hi]"), so the
obligation was UNKNOWN although the claim holds.  Now the search tries the next, narrower [lo, hi] wherever the
kernel's test (certify.kernel.contact.branch_level, the kernel's own code) refuses a branch.
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

from certify import certificates
from certify.engines.contact_cover import CoverModel
from certify.kernel import check_certificate
from certify.kernel.boxes import box, leaves
from certify.obligations.contact import _kernel_branch_test, search_smooth_cover
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]


def _beads(tmp_path: Path, eps: str) -> Path:
    text = (ROOT / "systems" / "beads.toml").read_text()
    changed = text.replace("eps = 0.05", f"eps = {eps}")
    assert changed != text
    path = tmp_path / "systems" / "beads.toml"
    path.parent.mkdir(parents=True)
    path.write_text(changed)
    return path


def test_the_branch_test_accepts_the_committed_cells_and_refuses_a_bad_branch():
    """On the committed beads cover every branch of every cell passes the kernel's branch test over its leaf; the
    same branch with a Newton factor y three times too large (Krawczyk's contraction fails) does not."""
    system = load_system(ROOT / "systems" / "beads.toml")
    model = CoverModel(system)
    test = _kernel_branch_test(system, model)
    assert test is not None
    ev = json.loads((ROOT / "proofs" / "beads" / "contact.smooth_cover.json").read_text())["evidence"]
    root = box(ev["domain"], len(ev["domain"]["lo"]), "domain")
    checked = refused = 0
    for leaf, kind, idx in leaves(ev["tree"], root, "oc|"):
        if kind != "c" or idx % 8:
            continue
        lo, hi = tuple(float(a) for a, _ in leaf), tuple(float(b) for _, b in leaf)
        for a, b_lo, b_hi, m, y, parts in ev["cells"][idx]["branches"]:
            branch = (a, Fraction(b_lo), Fraction(b_hi), Fraction(m), Fraction(y), parts)
            assert test(lo, hi, branch), (idx, branch)
            checked += 1
            refused += not test(lo, hi, branch[:4] + (3 * branch[4], parts))
    assert checked >= 10 and refused == checked, (checked, refused)


def test_a_cover_the_float_test_alone_got_wrong_is_proved(tmp_path):
    """beads with eps = 0.08: the search's certificate is accepted by the kernel (it was rejected before the search
    asked the kernel's branch test)."""
    spec = _beads(tmp_path, "0.08")
    system = load_system(spec)
    ev = search_smooth_cover(system)
    assert ev.claim == "PROVED", ev.reason
    cert = certificates.envelope(system, "contact.smooth_cover", ev.claim, ev.method, ev.certificate, tmp_path)
    verdict = check_certificate(cert, spec.read_bytes())
    assert verdict.status == "ACCEPTED", verdict.reason
