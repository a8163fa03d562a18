"""Branch and bound: the tree's leaves tile the root box, every tag is true of its leaf,
budgets end in an incomplete search with the undecided volume, progress is reported."""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from certify.engines.interval.bnb import STUCK, Budget, branch_and_bound, rebuild_leaves


def _disk_classifier(lo, hi):
    """'out' when x^2 + y^2 > 1 on the box, 'in' when < 1 (exact bounds of x^2 on a box)."""
    sq_lo = np.where(lo > 0, lo**2, np.where(hi < 0, hi**2, 0.0)).sum(axis=1)
    sq_hi = np.maximum(lo**2, hi**2).sum(axis=1)
    tags = np.full(lo.shape[0], "", dtype=object)
    tags[sq_lo > 1.0000001] = "out"
    tags[sq_hi < 0.9999999] = "in"
    return tags


def _exact_leaves(root_lo, root_hi, tree):
    """Rebuild with exact rationals, independently of the float mirror."""
    stack = [([Fraction(v) for v in root_lo], [Fraction(v) for v in root_hi])]
    out = []
    for item in tree:
        lo, hi = stack.pop()
        if isinstance(item, str):
            out.append((lo, hi, item))
            continue
        mid = (lo[item] + hi[item]) / 2
        stack.append((lo[:item] + [mid] + lo[item + 1:], hi))
        stack.append((lo, hi[:item] + [mid] + hi[item + 1:]))
    assert not stack
    return out


def test_leaves_tile_the_root_and_tags_are_true():
    s = branch_and_bound([-2.0, -1.5], [2.0, 2.5], _disk_classifier, Budget(200_000, 3600),
                         min_width=[1e-3, 1e-3])
    leaves = _exact_leaves(s.root_lo, s.root_hi, s.tree)
    assert len(leaves) == s.leaves
    vol = sum((h[0] - l[0]) * (h[1] - l[1]) for l, h, _ in leaves)
    assert vol == Fraction(4) * Fraction(4)  # exact tiling (leaves are disjoint pieces of a bisection)
    floats = rebuild_leaves(s.root_lo, s.root_hi, s.tree)
    for (l, h, t), (fl, fh, ft) in zip(leaves, floats):
        assert t == ft and [float(v) for v in l] == list(fl) and [float(v) for v in h] == list(fh)
        corners = [(a, b) for a in (l[0], h[0]) for b in (l[1], h[1])]
        r2 = [a * a + b * b for a, b in corners]
        if t == "in":
            assert max(r2) < 1
        elif t == "out":
            # outside the unit disk: the nearest point of the box is outside
            nx = min(max(Fraction(0), l[0]), h[0])
            ny = min(max(Fraction(0), l[1]), h[1])
            assert nx * nx + ny * ny > 1
    assert not s.complete and s.undecided_volume > 0  # the circle itself never resolves
    assert 0 < s.undecided_volume < 1e-2
    assert s.tag_counts[STUCK] > 0


def test_complete_search_has_no_undecided_volume():
    def all_in(lo, hi):
        tags = np.full(lo.shape[0], "", dtype=object)
        tags[np.max(hi - lo, axis=1) <= 0.25] = "ok"
        return tags

    s = branch_and_bound([0.0, 0.0], [1.0, 1.0], all_in, Budget())
    assert s.complete and s.undecided_volume == 0.0 and s.reason == ""
    assert s.leaves == 16 and s.nodes == 31 and STUCK not in s.tree


def test_box_budget_ends_incomplete():
    s = branch_and_bound([-2.0, -2.0], [2.0, 2.0], _disk_classifier, Budget(max_boxes=500, seconds=3600))
    assert not s.complete and "box budget" in s.reason
    assert s.nodes <= 500
    assert s.undecided_volume > 0
    leaves = rebuild_leaves(s.root_lo, s.root_hi, s.tree)
    assert sum(1 for *_, t in leaves if t == STUCK) == s.undecided_lo.shape[0]


def test_time_budget_ends_incomplete():
    s = branch_and_bound([-2.0, -2.0], [2.0, 2.0], _disk_classifier, Budget(seconds=0.0))
    assert not s.complete and "CPU-time safety cap" in s.reason and s.undecided_volume == 1.0


def test_progress_is_monotone_and_reaches_one():
    seen = []

    def ok_small(lo, hi):
        tags = np.full(lo.shape[0], "", dtype=object)
        tags[np.max(hi - lo, axis=1) <= 1 / 64] = "ok"
        return tags

    branch_and_bound([0.0, 0.0], [1.0, 1.0], ok_small, Budget(), progress=lambda d, t: seen.append((d, t)),
                     batch=64)
    assert seen and all(t == 1.0 for _, t in seen)
    dones = [d for d, _ in seen]
    assert dones == sorted(dones) and dones[-1] == 1.0


def test_classifier_may_give_up_on_a_box():
    def give_up(lo, hi):
        tags = np.full(lo.shape[0], "", dtype=object)
        tags[np.max(hi - lo, axis=1) <= 0.5] = STUCK
        return tags

    s = branch_and_bound([0.0, 0.0], [1.0, 1.0], give_up, Budget())
    assert not s.complete and s.undecided_volume == 1.0 and s.leaves == 4
