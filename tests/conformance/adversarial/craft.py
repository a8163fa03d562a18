"""Hand-crafting certificates for the adversarial tests: envelopes, trees and Krawczyk boxes.

The trees are found with the kernel's own leaf test (a forger may use any oracle it
likes); what the tests assert is only the kernel's verdict on the finished certificate.
"""

from __future__ import annotations

import copy
import hashlib
import json
from fractions import Fraction
from pathlib import Path

from certify.kernel import canonical_bytes, check_certificate
from certify.kernel.balls import bounds
from certify.kernel.navigation import _leaf_fails, _point, navigation_field
from certify.kernel.spec import read_spec

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
FIXTURES = HERE.parent / "fixtures"


def spec_bytes(name: str) -> bytes:
    return (HERE / name).read_bytes()


def envelope(spec: bytes, system: str, obligation: str, verdict: str, method: str, evidence: dict,
             spec_path: str = "spec.toml") -> dict:
    return {"format": 1, "certify_version": "0.1.0", "system": system, "spec_path": spec_path,
            "spec_sha256": hashlib.sha256(spec).hexdigest(), "obligation": obligation, "verdict": verdict,
            "method": method, "evidence": evidence}


def fixture(system: str, obligation: str, root: Path = FIXTURES) -> tuple[dict, bytes]:
    """A stored, accepted certificate and its spec bytes."""
    cert = json.loads((root / "proofs" / system / f"{obligation}.json").read_bytes())
    spec = (root / cert["spec_path"]).read_bytes()
    assert check_certificate(cert, spec).status == "ACCEPTED", "the starting certificate must be valid"
    return copy.deepcopy(cert), spec


def resealed(cert: dict, spec: bytes) -> dict:
    """The certificate re-hashed for (possibly edited) spec bytes."""
    out = copy.deepcopy(cert)
    out["spec_sha256"] = hashlib.sha256(spec).hexdigest()
    return out


def verdict(cert: dict, spec: bytes | None):
    return check_certificate(cert, spec)


def write_tree(root: Path, cert: dict, spec: bytes, spec_rel: str) -> Path:
    """Lay out root/<spec_rel> and root/proofs/<system>/<obligation>.json in canonical bytes."""
    (root / spec_rel).parent.mkdir(parents=True, exist_ok=True)
    (root / spec_rel).write_bytes(spec)
    cert = dict(cert, spec_path=spec_rel)
    path = root / "proofs" / cert["system"] / f"{cert['obligation']}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(canonical_bytes(cert))
    return path


def q(v) -> str:
    return str(Fraction(v))


def box_json(b) -> dict:
    return {"lo": [q(lo) for lo, _ in b], "hi": [q(hi) for _, hi in b]}


def zero_at(spec_data: bytes, point, radius) -> dict:
    """A Krawczyk box of half-width `radius` about `point`, Y = DN(point)^-1 (2 x 2, exact)."""
    spec = read_spec(spec_data)
    field = navigation_field(spec)
    point = [Fraction(p) for p in point]
    dn = [Fraction(str((lo + hi) / 2)) for lo, hi in map(bounds, field.DN.run(_point(spec, point)))]
    a, b, c, d = dn
    det = a * d - b * c
    y = [[d / det, -b / det], [-c / det, a / det]]
    box = [(p - Fraction(radius), p + Fraction(radius)) for p in point]
    return {"box": box_json(box), "m": [q(p) for p in point], "Y": [[q(v) for v in row] for row in y], "index": 0}


def bisection_tree(spec_data: bytes, root, zeros: list[dict], allowed: str, max_depth: int = 14) -> list:
    """A pre-order tree over root whose every leaf passes one of the allowed tags."""
    from certify.kernel.navigation import _read_zero

    spec = read_spec(spec_data)
    field = navigation_field(spec)
    parsed = [_read_zero(z, i, len(spec.body)) for i, z in enumerate(zeros)]
    tags = [(k, None) for k in allowed if k == "n"] + [
        (k, i) for k in allowed if k != "n"
        for i in range(len(parsed) if k == "z" else field.m if k == "o" else field.n)]
    out: list = []

    def go(b, depth, axis):
        for kind, idx in tags:
            try:
                ok = _leaf_fails(field, spec, parsed, b, kind, idx, allowed) is None
            except ArithmeticError:
                ok = False
            if ok:
                out.append(kind if idx is None else f"{kind}:{idx}")
                return
        if depth >= max_depth:
            raise RuntimeError(f"no tag holds on {b}")
        lo, hi = b[axis]
        mid = (lo + hi) / 2
        out.append(axis)
        go(b[:axis] + ((lo, mid),) + b[axis + 1:], depth + 1, (axis + 1) % len(b))
        go(b[:axis] + ((mid, hi),) + b[axis + 1:], depth + 1, (axis + 1) % len(b))

    go(tuple((Fraction(lo), Fraction(hi)) for lo, hi in root), 0, 0)
    return out


def run_isolated(code: str, timeout: float, memory_mb: int = 2048):
    """Run `code` in a fresh interpreter with an address-space cap; (finished, returncode, stdout)."""
    import resource
    import subprocess
    import sys

    def limit():
        cap = memory_mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    try:
        done = subprocess.run([sys.executable, "-c", code], cwd=str(REPO), capture_output=True, text=True,
                              timeout=timeout, preexec_fn=limit)
    except subprocess.TimeoutExpired:
        return False, None, ""
    return True, done.returncode, done.stdout + done.stderr


def counted(fn, *args, python_only: bool = False):
    """fn(*args) and the number of Python and C function calls made while it ran.

    A measure of work that does not depend on how busy the machine is: the resource
    tests bound it (linear in the input, say) instead of the seconds taken.  With
    python_only, only calls of Python functions count (sys.settrace: no cost inside C
    loops such as hashing a long list, where counting every C call would cost seconds).
    """
    import sys

    calls = 0

    def count(frame, event, arg):
        nonlocal calls
        if event in ("call", "c_call"):
            calls += 1

    hook = sys.settrace if python_only else sys.setprofile
    hook(count)
    try:
        out = fn(*args)
    finally:
        hook(None)
    return out, calls
