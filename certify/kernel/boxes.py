"""Certificate data the kernel reads: canonical rationals, evidence objects, boxes, the subdivision tree."""

from __future__ import annotations

import json
import re
from fractions import Fraction
from math import gcd

MAX_RATIONAL_CHARS, MAX_TREE_ITEMS, MAX_TREE_DEPTH = 2000, 4_000_000, 256
_RATIONAL = re.compile(r"-?(0|[1-9][0-9]*)(/[1-9][0-9]*)?")
_TAG = re.compile(r"([a-z])(?::(0|[1-9][0-9]*))?")


def canonical_bytes(obj) -> bytes:
    """The one byte string a certificate (or an ad hoc claim) is stored and hashed as."""
    return (json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True) + "\n").encode("ascii")


class CertError(ValueError):
    """A certificate that fails a rule; str() is the "RULE: reason" line."""

    def __init__(self, rule: str, reason: str):
        super().__init__(f"{rule}: {reason}")
        self.rule = rule


def is_int(value) -> bool:
    return type(value) is int


def integer(value, lo: int, hi: int, where: str) -> int:
    if not is_int(value) or not lo <= value <= hi:
        raise CertError("format", f"{where}: expected an integer in [{lo}, {hi}], got {value!r:.20}")
    return value


def rational(value, where: str) -> Fraction:
    """An exact rational in its one canonical spelling, str(Fraction): "p/q" or "p"."""
    if not isinstance(value, str) or len(value) > MAX_RATIONAL_CHARS or not _RATIONAL.fullmatch(value):
        raise CertError("format", f"{where}: {value!r:.60} is not a rational written as \"p/q\"")
    top, slash, bottom = value.partition("/")
    p, q = int(top), int(bottom or 1)
    if gcd(p, q) != 1 or (slash and q == 1) or value == "-0":
        raise CertError("format", f"{where}: {value!r:.60} is not in lowest terms (write {str(Fraction(p, q))!r})")
    return Fraction(p, q)


def vector(value, n: int, where: str) -> tuple[Fraction, ...]:
    if not isinstance(value, list) or len(value) != n:
        raise CertError("format", f"{where}: expected a list of {n} rationals")
    return tuple(rational(v, f"{where}[{i}]") for i, v in enumerate(value))


def matrix(value, n: int, where: str) -> tuple[tuple[Fraction, ...], ...]:
    if not isinstance(value, list) or len(value) != n:
        raise CertError("format", f"{where}: expected {n} rows")
    return tuple(vector(row, n, f"{where}[{i}]") for i, row in enumerate(value))


def keys(obj, required: set[str], where: str) -> dict:
    """obj is an object with exactly the keys `required`."""
    if not isinstance(obj, dict) or set(obj) != set(required):
        found = sorted(obj) if isinstance(obj, dict) else type(obj).__name__
        raise CertError("format", f"{where}: expected exactly the keys {sorted(required)}, found {found}")
    return obj


def evidence(cert: dict, proved: set[str], refuted: set[str] | None = None) -> dict:
    """The evidence object with exactly the keys of the certificate's verdict (None: no REFUTED form)."""
    if cert["verdict"] == "REFUTED" and refuted is None:
        raise CertError("format", f"{cert['obligation']} has no REFUTED form")
    return keys(cert["evidence"], proved if cert["verdict"] == "PROVED" else (refuted or set()), "evidence")


def box(value, n: int, where: str) -> tuple:
    keys(value, {"lo", "hi"}, where)
    lo, hi = vector(value["lo"], n, f"{where}.lo"), vector(value["hi"], n, f"{where}.hi")
    if any(a > b for a, b in zip(lo, hi)):
        raise CertError("format", f"{where}: lo > hi")
    return tuple(zip(lo, hi))


def inside(inner, outer) -> bool:
    return all(o[0] <= i[0] and i[1] <= o[1] for i, o in zip(inner, outer))


def contains_point(b, point) -> bool:
    return all(lo <= p <= hi for (lo, hi), p in zip(b, point))


def tag(text, where: str) -> tuple[str, int | None]:
    """A leaf tag "k" or "k:i" with a canonical index."""
    m = _TAG.fullmatch(text) if isinstance(text, str) else None
    if not m:
        raise CertError("tree", f"{where}: {text!r:.40} is not a leaf tag")
    return m.group(1), (int(m.group(2)) if m.group(2) is not None else None)


def leaves(tree, root, allowed: str | None = None) -> list:
    """The (box, tag) leaves of the pre-order bisection tree over root; with `allowed`, (box, kind, index).

    An integer d bisects the current box at the midpoint of coordinate d, left subtree first; the leaves
    tile the root by construction and the list must be consumed exactly.  `allowed` lists the leaf kinds
    that take an index ("o:j") followed, after "|", by those that take none ("p").
    """
    if not isinstance(tree, list) or len(tree) > MAX_TREE_ITEMS:
        raise CertError("tree", f"the tree is not a list of at most {MAX_TREE_ITEMS} items")
    n, out, stack = len(root), [], [(root, 0)]
    for pos, item in enumerate(tree):
        if not stack:
            raise CertError("tree", f"item {pos} follows a complete tree (trailing items)")
        current, depth = stack.pop()
        if is_int(item) and 0 <= item < n:
            # the depth bounds the bits of every endpoint and the pending boxes (time and memory)
            if depth >= MAX_TREE_DEPTH:
                raise CertError("tree", f"item {pos}: the tree is deeper than {MAX_TREE_DEPTH}")
            lo, hi = current[item]
            mid = (lo + hi) / 2
            stack += [(current[:item] + ((mid, hi),) + current[item + 1:], depth + 1),
                      (current[:item] + ((lo, mid),) + current[item + 1:], depth + 1)]
        elif isinstance(item, str):
            out.append((current, item))
        else:
            raise CertError("tree", f"item {pos}: {item!r:.40} is neither a coordinate nor a tag")
    if stack:
        raise CertError("tree", f"the tree ends with {len(stack)} box(es) not covered")
    if allowed is None:
        return out
    indexed, _, plain = allowed.partition("|")
    found = []
    for pos, (leaf, text) in enumerate(out):
        kind, idx = tag(text, f"leaf {pos}")
        if kind not in (indexed if idx is not None else plain):
            raise CertError("tree", f"leaf {pos}: tag {text!r:.20} not allowed here")
        found.append((leaf, kind, idx))
    return found
