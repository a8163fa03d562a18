"""Branch and bound over boxes: midpoint bisection, vectorised classification, budgets.

The root box has float endpoints (exact rationals) and every bisection is at the exact
midpoint of one coordinate, checked to be representable, so the float boxes here are
exactly the boxes the kernel rebuilds from the pre-order tree of docs/certificates.md.
A classifier maps a batch of boxes to leaf tags ("" = undecided); undecided boxes are
bisected along their widest side (lowest index on ties) until every leaf is tagged, or
a budget (boxes, seconds) runs out, or a box reaches the minimum width.  Anything left
undecided is reported with its volume: the run is then incomplete and proves nothing.
Periodic coordinates need nothing special here: the caller's root box spans at least
one period and the functions are periodic.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

UNDECIDED = ""
STUCK = "?"


@dataclass(frozen=True)
class Budget:
    """Limits of one search: nodes of the subdivision tree (the budget), and a CPU-time safety cap in seconds."""

    max_boxes: int = 200_000
    seconds: float = 60.0


@dataclass(frozen=True)
class Search:
    """The outcome of a branch and bound run.

    tree: pre-order list (int d: bisect coordinate d; str: leaf tag; STUCK for leaves
    left undecided).  complete: every leaf tagged.  undecided_volume: the fraction of
    the root's volume in undecided leaves.  reason: why the run stopped early ("" when
    complete).
    """

    root_lo: tuple[float, ...]
    root_hi: tuple[float, ...]
    tree: list = field(repr=False)
    complete: bool
    nodes: int
    leaves: int
    undecided_volume: float
    undecided_lo: np.ndarray = field(repr=False)
    undecided_hi: np.ndarray = field(repr=False)
    reason: str
    tag_counts: dict


Classifier = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _exact_midpoints(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lo + hi) / 2 and a mask of where it is exact (TwoSum error 0, no overflow)."""
    s = lo + hi
    exact = np.isfinite(s) & (s - lo == hi) & (s - hi == lo)
    mid = s * 0.5
    exact &= (mid * 2.0 == s) & (mid > lo) & (mid < hi)
    return mid, exact


def branch_and_bound(root_lo, root_hi, classify: Classifier, budget: Budget, progress=None,
                     min_width=None, batch: int = 8192) -> Search:
    """Subdivide the root box until `classify` tags every leaf (or a limit is reached).

    classify(lo, hi) gets arrays (b, n) and returns an object array of b tags:
    UNDECIDED ("") to bisect, STUCK ("?") to leave undecided without bisecting.
    min_width: per coordinate, boxes whose split side would fall below it are left
    undecided (STUCK).  progress(done, total) is called with the decided volume
    fraction and 1.0 after each batch.
    """
    t0 = time.process_time()
    root_lo = np.asarray(root_lo, dtype=float)
    root_hi = np.asarray(root_hi, dtype=float)
    n = root_lo.size
    if not np.all(root_hi > root_lo):
        raise ValueError("root box must have lo < hi in every coordinate")
    min_width = np.zeros(n) if min_width is None else np.asarray(min_width, dtype=float)
    root_vol = float(np.prod(root_hi - root_lo))
    split_dim: list[int] = [-1]
    first_child: list[int] = [-1]
    tags: dict[int, str] = {}
    q_lo = root_lo[None, :].copy()
    q_hi = root_hi[None, :].copy()
    q_id = np.array([0])
    decided_vol = 0.0
    reason = ""
    stuck_lo, stuck_hi = [], []
    while q_id.size:
        if time.process_time() - t0 > budget.seconds:
            reason = (f"the CPU-time safety cap of {budget.seconds:g} s ran out (a limit of this machine, not a "
                      "property of the spec: raise --seconds)")
            break
        take = min(batch, q_id.size)
        lo, hi, ids = q_lo[:take], q_hi[:take], q_id[:take]
        q_lo, q_hi, q_id = q_lo[take:], q_hi[take:], q_id[take:]
        got = np.asarray(classify(lo, hi), dtype=object)
        gave_up = got == STUCK
        done = (got != UNDECIDED) & ~gave_up
        for i, t in zip(ids[done].tolist(), got[done].tolist()):
            tags[i] = t
        vols = np.prod(hi - lo, axis=1)
        decided_vol += float(np.sum(vols[done]))
        if np.any(gave_up):
            for i in ids[gave_up].tolist():
                tags[i] = STUCK
            stuck_lo.append(lo[gave_up])
            stuck_hi.append(hi[gave_up])
        und = ~done & ~gave_up
        if not np.any(und):
            if progress is not None:
                progress(min(decided_vol / root_vol, 1.0), 1.0)
            continue
        ulo, uhi, uid = lo[und], hi[und], ids[und]
        widths = uhi - ulo
        dim = np.argmax(widths, axis=1)
        rows = np.arange(uid.size)
        a, b = ulo[rows, dim], uhi[rows, dim]
        mid, exact = _exact_midpoints(a, b)
        splittable = exact & ((b - a) * 0.5 >= min_width[dim])
        if not np.all(splittable):
            s_mask = ~splittable
            for i in uid[s_mask].tolist():
                tags[i] = STUCK
            stuck_lo.append(ulo[s_mask])
            stuck_hi.append(uhi[s_mask])
            ulo, uhi, uid, dim, mid, rows = (ulo[splittable], uhi[splittable], uid[splittable],
                                             dim[splittable], mid[splittable], np.arange(int(np.sum(splittable))))
        if len(split_dim) + 2 * uid.size > budget.max_boxes:
            reason = f"box budget of {budget.max_boxes} boxes ran out"
            q_lo = np.concatenate([ulo, q_lo])
            q_hi = np.concatenate([uhi, q_hi])
            q_id = np.concatenate([uid, q_id])
            break
        base = len(split_dim)
        k = uid.size
        left = base + 2 * np.arange(k)
        split_dim.extend([-1] * (2 * k))
        first_child.extend([-1] * (2 * k))
        for i, d, c in zip(uid.tolist(), dim.tolist(), left.tolist()):
            split_dim[i] = d
            first_child[i] = c
        l_hi = uhi.copy()
        l_hi[rows, dim] = mid
        r_lo = ulo.copy()
        r_lo[rows, dim] = mid
        child_lo = np.empty((2 * k, n))
        child_hi = np.empty((2 * k, n))
        child_lo[0::2], child_hi[0::2] = ulo, l_hi
        child_lo[1::2], child_hi[1::2] = r_lo, uhi
        child_id = np.empty(2 * k, dtype=int)
        child_id[0::2], child_id[1::2] = left, left + 1
        q_lo = np.concatenate([q_lo, child_lo])
        q_hi = np.concatenate([q_hi, child_hi])
        q_id = np.concatenate([q_id, child_id])
        if progress is not None:
            progress(min(decided_vol / root_vol, 1.0), 1.0)
    for i in q_id.tolist():
        tags[i] = STUCK
    if q_id.size:
        stuck_lo.append(q_lo)
        stuck_hi.append(q_hi)
    und_lo = np.concatenate(stuck_lo) if stuck_lo else np.zeros((0, n))
    und_hi = np.concatenate(stuck_hi) if stuck_hi else np.zeros((0, n))
    und_vol = float(np.sum(np.prod(und_hi - und_lo, axis=1))) / root_vol if und_lo.size else 0.0
    if und_lo.shape[0] and not reason:
        reason = f"{und_lo.shape[0]} boxes reached the minimum width undecided"
    tree = _preorder(split_dim, first_child, tags)
    counts: dict[str, int] = {}
    for t in tags.values():
        key = t.split(":")[0]
        counts[key] = counts.get(key, 0) + 1
    return Search(tuple(root_lo.tolist()), tuple(root_hi.tolist()), tree, und_lo.shape[0] == 0, len(split_dim),
                  len(tags), und_vol, und_lo, und_hi, reason, dict(sorted(counts.items())))


def _preorder(split_dim: list[int], first_child: list[int], tags: dict[int, str]) -> list:
    out: list = []
    stack = [0]
    while stack:
        i = stack.pop()
        d = split_dim[i]
        if d < 0:
            out.append(tags.get(i, STUCK))
        else:
            out.append(d)
            c = first_child[i]
            stack.append(c + 1)
            stack.append(c)
    return out


def rebuild_leaves(root_lo, root_hi, tree: list) -> list[tuple[tuple[float, ...], tuple[float, ...], str]]:
    """The leaves (lo, hi, tag) of a pre-order tree, in order (a float mirror of the
    kernel's exact rebuild, for tests and reports)."""
    out = []
    stack = [(tuple(float(v) for v in root_lo), tuple(float(v) for v in root_hi))]
    for item in tree:
        lo, hi = stack.pop()
        if isinstance(item, str):
            out.append((lo, hi, item))
            continue
        d = int(item)
        mid = (lo[d] + hi[d]) * 0.5
        left_hi = hi[:d] + (mid,) + hi[d + 1:]
        right_lo = lo[:d] + (mid,) + lo[d + 1:]
        stack.append((right_lo, hi))
        stack.append((lo, left_hi))
    if stack:
        raise ValueError("tree ended before every box was a leaf")
    return out
