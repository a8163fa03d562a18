"""The component of the free space that holds d, as leaves of a coarse tree (for `[body] component`).

A first subdivision tags each box "o:j" (some e_j < 0, outside the free space) or keeps it, once it is at most
`width` wide (or certainly free), as a candidate leaf.  Candidate leaves that touch (closed boxes, modulo 2 pi on
a torus, with a small float slack so that near misses count as touching) are joined by union-find over a grid
hash; the class of the leaf that holds d is B, every other class "c".  A later tree over the same root box
refines this one (the same bisection rule), so each of its boxes lies in one coarse leaf or holds several:
`Components.status` gives "c" or "B" for the first kind and "split" for the second, and no B-leaf of the later
tree can meet a "c" leaf.  The kernel checks that itself (certify/kernel/component.py); nothing here is trusted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from certify.engines.interval.bnb import UNDECIDED, Budget, branch_and_bound
from certify.engines.interval.critical import TWO_PI, CriticalMaps, clearly_negative, clearly_positive

SLACK = 1e-9


@dataclass
class Components:
    """Coarse leaves (lo, hi: (L, n)) with their class: 0 outside, 1 B, 2 other; the tree as node arrays."""

    lo: np.ndarray
    hi: np.ndarray
    cls: np.ndarray
    split_dim: np.ndarray  # per node: coordinate bisected, -1 for a leaf
    mid: np.ndarray
    left: np.ndarray
    right: np.ndarray
    leaf: np.ndarray  # per node: leaf number, -1 for an inner node
    count: int  # number of classes of candidate leaves (free components seen at this resolution)
    node_lo: np.ndarray
    node_hi: np.ndarray
    mask: np.ndarray  # per node: bit c set when a leaf below it has class c

    def locate(self, p: np.ndarray) -> np.ndarray:
        """The coarse leaf holding each point (rows of p)."""
        node = np.zeros(p.shape[0], dtype=int)
        while True:
            d = self.split_dim[node]
            inner = d >= 0
            if not np.any(inner):
                return self.leaf[node]
            rows = np.flatnonzero(inner)
            go_right = p[rows, d[rows]] >= self.mid[node[rows]]
            node[rows] = np.where(go_right, self.right[node[rows]], self.left[node[rows]])

    def status(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Per box (a node of the same bisection): 0, 1 or 2 when every coarse leaf it meets has that class (0
        outside the free space, 1 B, 2 another component), -1 when it holds leaves of several classes."""
        c = 0.5 * (lo + hi)
        node = np.zeros(lo.shape[0], dtype=int)
        while True:
            d = self.split_dim[node]
            same = np.all((self.node_lo[node] == lo) & (self.node_hi[node] == hi), axis=1)
            go = (d >= 0) & ~same
            if not np.any(go):
                break
            rows = np.flatnonzero(go)
            right = c[rows, d[rows]] >= self.mid[node[rows]]
            node[rows] = np.where(right, self.right[node[rows]], self.left[node[rows]])
        inside = np.all((lo >= self.node_lo[node]) & (hi <= self.node_hi[node]), axis=1)
        m = self.mask[node]
        pure = np.where(m == 1, 0, np.where(m == 2, 1, np.where(m == 4, 2, -1)))
        return np.where(inside, pure, -1)

    def holds(self, p: np.ndarray) -> np.ndarray:
        """Whether each point (rows) lies in a B leaf (a float test, for the search only)."""
        return self.cls[self.locate(p)] == 1


def _nodes(root_lo, root_hi, tree):
    """Node arrays of a pre-order tree: split coordinate (-1 at a leaf), midpoint, children, leaf number; leaves."""
    split_dim, mid, left, right, leaf, boxes, node_lo, node_hi = [], [], [], [], [], [], [], []
    stack = [(np.array(root_lo, float), np.array(root_hi, float), -1, 0)]
    for item in tree:
        lo, hi, parent, side = stack.pop()
        me = len(split_dim)
        if parent >= 0:
            (left if side == 0 else right)[parent] = me
        split_dim.append(-1)
        node_lo.append(lo)
        node_hi.append(hi)
        mid.append(0.0)
        left.append(-1)
        right.append(-1)
        leaf.append(-1)
        if isinstance(item, str):
            leaf[me] = len(boxes)
            boxes.append((lo, hi, item))
            continue
        d = int(item)
        m = (lo[d] + hi[d]) * 0.5
        split_dim[me], mid[me] = d, m
        l_hi, r_lo = hi.copy(), lo.copy()
        l_hi[d], r_lo[d] = m, m
        stack.append((r_lo, hi, me, 1))
        stack.append((lo, l_hi, me, 0))
    return (np.array(split_dim), np.array(mid), np.array(left), np.array(right), np.array(leaf), boxes,
            np.array(node_lo), np.array(node_hi))


def _touching(lo, hi, periodic) -> np.ndarray:
    """Pairs (rows i < j) of boxes that touch (closed, with SLACK), modulo 2 pi where periodic: a grid hash with
    cells of the median side, vectorised over the boxes."""
    count, n = lo.shape
    if count == 0:
        return np.zeros((0, 2), dtype=int)
    size = np.median(hi - lo, axis=0)
    r_lo, r_hi = lo.min(axis=0), hi.max(axis=0)
    base = r_lo - 2 * TWO_PI - 1.0
    los, his, owners = [lo], [hi], [np.arange(count)]
    shifts = [np.zeros(n)]
    for i, per in enumerate(periodic):
        if per:
            shifts = shifts + [s + k * TWO_PI * np.eye(n)[i] for s in shifts for k in (-1, 1)]
    for s in shifts[1:]:
        keep = np.all((lo + s <= r_hi + SLACK) & (hi + s >= r_lo - SLACK), axis=1)
        los.append(lo[keep] + s)
        his.append(hi[keep] + s)
        owners.append(np.flatnonzero(keep))
    LO, HI, OWN = np.concatenate(los), np.concatenate(his), np.concatenate(owners)
    a = np.floor((LO - SLACK - base) / size).astype(np.int64)
    b = np.floor((HI + SLACK - base) / size).astype(np.int64)
    dims = tuple(int(v) + 2 for v in b.max(axis=0))
    keys, rows = [], []
    small = np.all(b - a <= 1, axis=1)
    for offset in np.ndindex(*(2,) * n):
        o = np.array(offset)
        ok = small & np.all(a + o <= b, axis=1)
        keys.append(np.ravel_multi_index(tuple((a[ok] + o).T), dims))
        rows.append(np.flatnonzero(ok))
    for q in np.flatnonzero(~small):
        cells = np.array(list(np.ndindex(*(b[q] - a[q] + 1)))) + a[q]
        keys.append(np.ravel_multi_index(tuple(cells.T), dims))
        rows.append(np.full(cells.shape[0], q))
    key, row = np.concatenate(keys), np.concatenate(rows)
    order = np.argsort(key, kind="stable")
    key, row = key[order], row[order]
    pairs = []
    off = 1
    while off < key.size:
        same = np.flatnonzero(key[:-off] == key[off:])
        if same.size == 0:
            break
        p, q = row[same], row[same + off]
        hit = np.all((LO[p] <= HI[q] + SLACK) & (LO[q] <= HI[p] + SLACK), axis=1)
        pairs.append(np.stack([OWN[p[hit]], OWN[q[hit]]], axis=1))
        off += 1
    if not pairs:
        return np.zeros((0, 2), dtype=int)
    out = np.sort(np.concatenate(pairs), axis=1)
    out = out[out[:, 0] != out[:, 1]]
    return np.unique(out, axis=0)


def components(maps: CriticalMaps, root_lo, root_hi, periodic, destination, width: float,
               budget: Budget) -> Components | None:
    """The coarse tree at `width` and its classes; None when the budget ran out or d is in no candidate leaf."""
    M = maps.M

    def classify(lo, hi):
        e_lo, e_hi = maps.main(lo, hi)
        tags = np.full(lo.shape[0], UNDECIDED, dtype=object)
        small = np.max(hi - lo, axis=1) <= width
        free = np.all(clearly_positive(e_lo[:, :M], e_hi[:, :M]), axis=1)
        tags[small | free] = "a"
        for j in reversed(range(M)):
            tags[clearly_negative(e_lo[:, j], e_hi[:, j])] = f"o:{j}"
        return tags

    search = branch_and_bound(root_lo, root_hi, classify, budget)
    if not search.complete:
        return None
    sd, md, lt, rt, lf, boxes, n_lo, n_hi = _nodes(search.root_lo, search.root_hi, search.tree)
    lo = np.array([b[0] for b in boxes])
    hi = np.array([b[1] for b in boxes])
    cand = np.array([b[2] == "a" for b in boxes])
    idx = np.flatnonzero(cand)
    pairs = _touching(lo[idx], hi[idx], periodic)
    from scipy.sparse import coo_matrix  # imported here: a run that never asks for components does not pay for scipy
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(pairs.shape[0]), (pairs[:, 0], pairs[:, 1])), shape=(idx.size, idx.size))
    _, roots = connected_components(graph, directed=False)
    d = np.array([float(v) for v in destination])
    lifts = [d]
    for i, per in enumerate(periodic):
        if per:
            lifts = lifts + [p + k * TWO_PI * np.eye(len(d))[i] for p in lifts for k in (-1, 1)]
    holding = set()
    for p in lifts:
        at = np.all((lo[idx] - SLACK <= p) & (p <= hi[idx] + SLACK), axis=1)
        holding |= set(roots[at].tolist())
    if len(holding) != 1:
        return None
    mine = holding.pop()
    cls = np.zeros(len(boxes), dtype=int)
    cls[idx] = np.where(roots == mine, 1, 2)
    mask = np.zeros(sd.size, dtype=int)
    at_leaf = lf >= 0
    mask[at_leaf] = 1 << cls[lf[at_leaf]]
    for i in range(sd.size - 1, -1, -1):  # children come after their parent in pre-order
        if sd[i] >= 0:
            mask[i] = mask[lt[i]] | mask[rt[i]]
    return Components(lo, hi, cls, sd, md, lt, rt, lf, len(set(roots.tolist())), n_lo, n_hi, mask)


def component_width(lo, hi) -> float:
    """The coarse resolution: 1/32 of the largest root side (enough to part the necklace's cyclic orders)."""
    return float(np.max(np.asarray(hi) - np.asarray(lo))) / 32.0


def interior_path(comps: Components, maps: CriticalMaps, destination, goal_lo, goal_hi) -> list | None:
    """Boxes inside int B (every e_j certainly > 0), each meeting the next in R^n, from a small box about d to the
    box [goal_lo, goal_hi]: the coarse B leaves certified free, joined breadth first; None if none is found."""
    M = maps.M
    d = np.array([float(v) for v in destination])
    start = None
    for r in (2.0 ** -k for k in range(6, 30)):
        lo, hi = (d - r)[None], (d + r)[None]
        e_lo, e_hi = maps.main(lo, hi)
        if np.all(clearly_positive(e_lo[0, :M], e_hi[0, :M])):
            start = (lo[0], hi[0])
            break
    if start is None:
        return None
    idx = np.flatnonzero(comps.cls == 1)
    lo, hi = comps.lo[idx], comps.hi[idx]
    e_lo, e_hi = maps.main(lo, hi)
    free = np.all(clearly_positive(e_lo[:, :M], e_hi[:, :M]), axis=1)
    lo, hi = lo[free], hi[free]
    pairs = _touching(lo, hi, (False,) * lo.shape[1])
    nbrs: dict[int, list[int]] = {}
    for a, b in pairs.tolist():
        if np.all(lo[a] <= hi[b]) and np.all(lo[b] <= hi[a]):  # exact: shared dyadic faces
            nbrs.setdefault(a, []).append(b)
            nbrs.setdefault(b, []).append(a)

    def meets(q, box_lo, box_hi) -> bool:
        return bool(np.all(lo[q] <= box_hi) and np.all(box_lo <= hi[q]))

    firsts = [q for q in range(lo.shape[0]) if meets(q, *start)]
    back: dict[int, int] = {q: -1 for q in firsts}
    queue, head = list(firsts), 0
    while head < len(queue):
        q = queue[head]
        head += 1
        if meets(q, goal_lo, goal_hi):
            chain = []
            while q >= 0:
                chain.append((lo[q], hi[q]))
                q = back[q]
            return [start] + chain[::-1] + [(np.asarray(goal_lo), np.asarray(goal_hi))]
        for r in nbrs.get(q, ()):
            if r not in back:
                back[r] = q
                queue.append(r)
    return None
