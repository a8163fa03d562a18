"""Decode a certificate's subdivision tree (docs/certificates.md) into leaf boxes for plots.

The tree is a pre-order list: an integer d bisects the current box at the midpoint of
coordinate d (left subtree, then right), a string is a leaf tag.  Decoding here serves
pictures only; the kernel rebuilds and checks the boxes itself.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path


class TreeError(ValueError):
    """A tree that does not decode (wrong item, unconsumed tail, missing leaves)."""


@dataclass(frozen=True)
class Leaf:
    lo: tuple[Fraction, ...]
    hi: tuple[Fraction, ...]
    tag: str
    depth: int


@dataclass(frozen=True)
class Zero:
    lo: tuple[Fraction, ...]
    hi: tuple[Fraction, ...]
    index: int | None


@dataclass(frozen=True)
class DecodedTree:
    """The leaves of one certificate with its obligation, domain and Krawczyk zero boxes."""

    obligation: str
    verdict: str
    domain_lo: tuple[Fraction, ...]
    domain_hi: tuple[Fraction, ...]
    leaves: tuple[Leaf, ...]
    zeros: tuple[Zero, ...]

    def counts(self) -> dict[str, int]:
        """Number of leaves per tag family ("o", "x", "z", "b", "n", ...), sorted by family."""
        out: dict[str, int] = {}
        for leaf in self.leaves:
            fam = tag_family(leaf.tag)
            out[fam] = out.get(fam, 0) + 1
        return dict(sorted(out.items()))


def tag_family(tag: str) -> str:
    """"o:2" -> "o"; "n" -> "n"."""
    return tag.split(":", 1)[0]


def box(obj) -> tuple[tuple[Fraction, ...], tuple[Fraction, ...]]:
    try:
        lo = tuple(Fraction(str(v)) for v in obj["lo"])
        hi = tuple(Fraction(str(v)) for v in obj["hi"])
    except (KeyError, TypeError, ValueError, ZeroDivisionError) as exc:
        raise TreeError(f"not a box: {exc}") from None
    if len(lo) != len(hi) or any(a > b for a, b in zip(lo, hi)):
        raise TreeError("not a box: lo and hi differ in length or lo > hi")
    return lo, hi


def leaves(lo, hi, tree: list, max_leaves: int = 1_000_000) -> tuple[Leaf, ...]:
    """The leaf boxes of `tree` over the root box [lo, hi], in pre-order."""
    out: list[Leaf] = []
    # An explicit stack instead of recursion: certificate trees can be deeper than Python's limit.
    stack = [(tuple(lo), tuple(hi), 0)]
    pos = 0
    while stack:
        blo, bhi, depth = stack.pop()
        if pos >= len(tree):
            raise TreeError("the tree ends before every box has a leaf")
        item = tree[pos]
        pos += 1
        if isinstance(item, bool) or not isinstance(item, (int, str)):
            raise TreeError(f"tree item {pos - 1} is neither a coordinate nor a tag: {item!r}")
        if isinstance(item, str):
            out.append(Leaf(blo, bhi, item, depth))
            if len(out) > max_leaves:
                raise TreeError(f"more than {max_leaves} leaves")
            continue
        if not 0 <= item < len(blo):
            raise TreeError(f"tree item {pos - 1} bisects coordinate {item} of a {len(blo)}-dimensional box")
        mid = (blo[item] + bhi[item]) / 2
        left_hi = bhi[:item] + (mid,) + bhi[item + 1:]
        right_lo = blo[:item] + (mid,) + blo[item + 1:]
        # Pre-order: the left child is decoded first, so it goes on the stack last.
        stack.append((right_lo, bhi, depth + 1))
        stack.append((blo, left_hi, depth + 1))
    if pos != len(tree):
        raise TreeError(f"{len(tree) - pos} tree items are left over")
    return tuple(out)


def decode(cert: dict) -> DecodedTree:
    """The leaves and zero boxes of a navigation certificate (`evidence.domain`, `evidence.tree`)."""
    try:
        ev = cert["evidence"]
        lo, hi = box(ev["domain"])
        tree = ev.get("tree", [])
    except (KeyError, TypeError, AttributeError) as exc:
        raise TreeError(f"no domain or tree in the certificate: {exc}") from None
    if not isinstance(tree, list):
        raise TreeError("the tree is not a list")
    leafs = leaves(lo, hi, tree) if tree else ()
    zeros = []
    for z in ev.get("zeros", []) or []:
        zlo, zhi = box(z.get("box", {}))
        idx = z.get("index")
        zeros.append(Zero(zlo, zhi, idx if isinstance(idx, int) and not isinstance(idx, bool) else None))
    return DecodedTree(str(cert.get("obligation", "")), str(cert.get("verdict", "")), lo, hi, leafs, tuple(zeros))


def load(path: Path) -> tuple[DecodedTree | None, str | None]:
    """Decode the certificate file at `path`: (tree, None), or (None, why it cannot be drawn)."""
    try:
        cert = json.loads(Path(path).read_text(encoding="ascii"))
    except FileNotFoundError:
        return None, f"{Path(path).as_posix()} does not exist"
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        return None, f"{Path(path).as_posix()} is not a readable JSON certificate ({type(exc).__name__})"
    try:
        return decode(cert), None
    except TreeError as exc:
        return None, f"{Path(path).as_posix()}: {exc}"
