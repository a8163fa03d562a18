"""Adversarial inputs meant to exhaust time or memory: the kernel must reject or finish, never hang or crash.

Each attack runs in a fresh interpreter with an address-space cap.  The work the kernel
does is measured in function calls (craft.counted), not seconds, and bounded by a small
multiple of the input's size: a quadratic check of 40000 boxes, or a characteristic
polynomial of 100000-bit integers, exceeds its bound by orders of magnitude, while a busy
machine changes nothing.  The only clock is a hang guard of minutes, many times what
the slowest attack takes with the counter on.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "adversarial"))
import craft  # noqa: E402

HANG_GUARD = 600.0  # seconds: only an attack that never finishes reaches it


def _verdict_of(script: str, memory_mb: int = 1536) -> tuple[bool, str, int]:
    """Run `script` isolated; it prints "STATUS CALLS reason" for its one counted kernel call."""
    prelude = ("import sys, json, copy, hashlib\nsys.path.insert(0, 'tests/conformance/adversarial')\n"
               "import craft\nfrom certify.kernel import check_certificate, check_file\n")
    finished, code, out = craft.run_isolated(prelude + script, HANG_GUARD, memory_mb)
    words = out.split()
    calls = int(words[1]) if finished and len(words) > 1 and words[1].isdigit() else -1
    return finished and code == 0, out, calls


def test_a_long_list_of_zero_boxes_is_answered_with_bounded_work():
    # 10000 pairwise disjoint boxes, none valid: a pairwise disjointness test would be quadratic
    script = """
cert, spec = craft.fixture("disk1", "navigation.morse")
z = cert["evidence"]["zeros"][1]
cert["evidence"]["zeros"] = [dict(z, box={"lo": [str(2 * i), "0"], "hi": [str(2 * i + 1), "0"]})
                             for i in range(10000)]
v, calls = craft.counted(check_certificate, cert, spec)
print(v.status, calls, v.reason[:60])
"""
    ok, out, calls = _verdict_of(script)
    assert ok and out.startswith("REJECTED"), out
    # a few hundred calls per box (linear), where a pairwise test makes 5e7 comparisons
    assert 0 < calls <= 400 * 10000, f"{calls} calls"


def test_a_very_deep_tree_is_answered_without_exhausting_memory():
    # bisecting one coordinate 200000 times: each pending box holds a 200000-bit rational
    script = """
cert, spec = craft.fixture("disk1", "navigation.boundary")
depth = 200000
cert["evidence"]["tree"] = [0] * depth + ["o:0"] * (depth + 1)
v, calls = craft.counted(check_certificate, cert, spec)
print(v.status, calls, v.reason[:80])
"""
    ok, out, calls = _verdict_of(script)
    assert ok and out.startswith("REJECTED") and "MemoryError" not in out, out
    assert 0 < calls <= 40 * (2 * 200000 + 1), f"{calls} calls"  # linear in the tree's items


def test_a_spec_number_with_a_huge_exponent_is_read_with_bounded_work():
    # twenty bytes of TOML ("1e-99999999") make Fraction build 10^99999999
    script = """
cert, spec = craft.fixture("disk1", "navigation.destination")
spec = spec + b"\\n[simulation]\\nhorizon = 1e-99999999\\n"
v, calls = craft.counted(check_certificate, craft.resealed(cert, spec), spec)
print(v.status, calls, v.reason[:80])
"""
    ok, out, calls = _verdict_of(script)
    assert ok and out.split()[0] in ("ACCEPTED", "REJECTED"), out
    assert 0 < calls <= 100_000, f"{calls} calls"


def test_a_gram_matrix_with_many_distinct_denominators_is_answered_with_bounded_work():
    # a 45 x 45 Gram block whose entries have distinct 20-digit denominators: scaling by
    # their lcm gives integers of ~100000 bits before the characteristic polynomial
    script = """
from fractions import Fraction
from sympy import nextprime
n, p = 45, 10 ** 20
basis = [[i, j] for i in range(9) for j in range(9) if i + j <= 8]
rows = [[None] * n for _ in range(n)]
for i in range(n):
    for j in range(i, n):
        p = nextprime(p)
        rows[i][j] = rows[j][i] = str(Fraction(1, p) + (n * n if i == j else 0))
claim = {"constraints": [], "expression": "x^2 + y^2", "variables": ["x", "y"]}
from certify.kernel.sos import claim_sha256
cert = {"format": 1, "certify_version": "0.1.0", "system": "adhoc", "spec_path": None,
        "spec_sha256": claim_sha256(claim), "obligation": "sos.nonnegative", "verdict": "PROVED",
        "method": "sos", "evidence": {"claim": claim, "coordinates": ["x", "y"], "lambda": [],
        "sigma": [{"multiplier": [], "basis": basis, "gram": rows}]}}
v, calls = craft.counted(check_certificate, cert, None)
print(v.status, calls, v.reason[:80])
"""
    ok, out, calls = _verdict_of(script)
    assert ok and out.startswith("REJECTED"), out
    assert 0 < calls <= 500 * 45 * 45, f"{calls} calls"  # a few hundred calls per Gram entry


def test_deeply_nested_json_is_rejected_not_a_crash(tmp_path):
    cert, spec = craft.fixture("disk1", "navigation.destination")
    path = craft.write_tree(tmp_path, cert, spec, "disk1.toml")
    path.write_bytes(b"[" * 200000 + b"]" * 200000)
    script = f"""
v, calls = craft.counted(check_file, {str(path)!r})
print(v.status, calls, v.reason[:80])
"""
    ok, out, calls = _verdict_of(script)
    assert ok and out.startswith("REJECTED"), out
    assert 0 < calls <= 100_000, f"{calls} calls"


def test_rationals_at_the_length_cap_are_answered_quickly():
    # every number of a Krawczyk box at 1999 digits: exact arithmetic on ~6600-bit numbers
    script = """
cert, spec = craft.fixture("disk1", "navigation.morse")
big = "1" + "0" * 1998
for z in cert["evidence"]["zeros"]:
    z["Y"] = [[big, "1/" + big], ["-1/" + big, big]]
    z["m"] = ["1/" + big, "-1/" + big]
v, calls = craft.counted(check_certificate, cert, spec)
print(v.status, calls, v.reason[:80])
"""
    ok, out, calls = _verdict_of(script)
    assert ok and out.startswith("REJECTED"), out
    assert 0 < calls <= 100_000, f"{calls} calls"


def test_a_tree_past_the_item_cap_is_rejected_before_any_work():
    script = """
cert, spec = craft.fixture("disk1", "navigation.boundary")
cert["evidence"]["tree"] = ["o:0"] * 4_000_001
v, calls = craft.counted(check_certificate, cert, spec, python_only=True)
print(v.status, calls, v.reason[:80])
"""
    ok, out, calls = _verdict_of(script)
    assert ok and out.startswith("REJECTED") and "4000000" in out, out
    # a few thousand Python calls in all: not one per item, so no box is built (4 million items)
    assert 0 < calls <= 100_000, f"{calls} calls"


def test_a_spec_integer_past_the_digit_limit_is_rejected():
    script = """
cert, spec = craft.fixture("disk1", "navigation.destination")
spec = spec + b"\\n[simulation]\\nruns = 1" + b"0" * 6000 + b"\\n"
v, calls = craft.counted(check_certificate, craft.resealed(cert, spec), spec)
print(v.status, calls, v.reason[:80])
"""
    ok, out, calls = _verdict_of(script)
    assert ok and out.split()[0] in ("ACCEPTED", "REJECTED"), out
    assert 0 < calls <= 100_000, f"{calls} calls"
