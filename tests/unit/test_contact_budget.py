"""Budgets of the contact engines: subdivision trees, deadlines, and UNKNOWN when a budget runs out."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from certify import certificates
from certify.engines import subdivision
from certify.engines.interval.bnb import Budget
from certify.engines.subdivision import BudgetExceeded, Deadline, subdivide, subdivide_batched
from certify.obligations import contact, contact_flat
from certify.obligations.declaration import SearchContext
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class CountedDeadline(Deadline):
    """A deadline that expires after `calls` questions, so budget tests need no clock."""

    calls: int = 0
    asked: list = field(default_factory=lambda: [0])

    def expired(self) -> bool:
        self.asked[0] += 1
        return self.asked[0] > self.calls


def expired() -> Deadline:
    return Deadline(seconds=0.5, start=time.process_time() - 10.0)


def disk(lo, hi):
    """Tag boxes inside or outside the unit disk, and small boxes across its edge."""
    near = np.sum(np.minimum(lo ** 2, hi ** 2) * ((lo > 0) | (hi < 0)))
    far = np.sum(np.maximum(lo ** 2, hi ** 2))
    return "in" if far < 1 else "out" if near > 1 else "edge" if np.max(hi - lo) <= 1 / 16 else None


def disk_batched(lo, hi):
    return [disk(a, b) for a, b in zip(lo, hi)]


def leaves(tree, lo, hi):
    """Rebuild the leaves of a pre-order tree in exact rationals (as the kernel does)."""
    out, pos = [], 0

    def walk(lo, hi):
        nonlocal pos
        item = tree[pos]
        pos += 1
        if isinstance(item, str):
            out.append((lo, hi, item))
            return
        mid = (lo[item] + hi[item]) / 2
        walk(lo, hi[:item] + [mid] + hi[item + 1:])
        walk(lo[:item] + [mid] + lo[item + 1:], hi)

    walk([Fraction(x) for x in lo], [Fraction(x) for x in hi])
    assert pos == len(tree)
    return out


# -- subdivision --------------------------------------------------------------------------------


def test_subdivide_leaves_cover_the_root_and_are_tagged_truly():
    tree, nodes = subdivide([-2.0, -2.0], [2.0, 2.0], disk, [0, 1])
    cells = leaves(tree, [-2, -2], [2, 2])
    assert sum((h[0] - l[0]) * (h[1] - l[1]) for l, h, _ in cells) == 16
    assert nodes == len(tree)
    for lo, hi, tag in cells:
        far = sum(max(l * l, h * h) for l, h in zip(lo, hi))
        near = sum(0 if l <= 0 <= h else min(l * l, h * h) for l, h in zip(lo, hi))
        assert (tag == "in" and far < 1) or (tag == "out" and near > 1) or (
            tag == "edge" and max(h - l for l, h in zip(lo, hi)) <= Fraction(1, 16)), (lo, hi, tag)
    assert {tag for _, _, tag in cells} == {"in", "out", "edge"}


@pytest.mark.parametrize("chunk", [1, 3, 64, 10 ** 6])
def test_batched_tree_is_the_depth_first_tree_whatever_the_chunk(chunk):
    tree, _ = subdivide([-2.0, -2.0], [2.0, 2.0], disk, [0, 1])
    batched, nodes = subdivide_batched([-2.0, -2.0], [2.0, 2.0], disk_batched, [0, 1], chunk=chunk)
    assert batched == tree and nodes == len(tree)


def test_box_budget_names_the_undecided_part():
    with pytest.raises(BudgetExceeded) as info:
        subdivide([-2.0, -2.0], [2.0, 2.0], disk, [0, 1], budget=Budget(max_boxes=20))
    exc = info.value
    assert exc.kind == "boxes" and "box budget of 20 boxes" in str(exc)
    assert exc.undecided > 0 and 0 < exc.fraction < 1 and "undecided" in str(exc)
    with pytest.raises(BudgetExceeded) as info:
        subdivide_batched([-2.0, -2.0], [2.0, 2.0], disk_batched, [0, 1], budget=Budget(max_boxes=60))
    assert info.value.kind == "boxes" and 0 < info.value.fraction < 1


def test_an_expired_deadline_stops_before_the_first_box():
    for run, fn in ((subdivide, disk), (subdivide_batched, disk_batched)):
        with pytest.raises(BudgetExceeded) as info:
            run([-2.0, -2.0], [2.0, 2.0], fn, [0, 1], deadline=expired())
        assert info.value.kind == "time" and info.value.fraction == 1.0
        assert "CPU-time safety cap of 0.5 s" in str(info.value) and "1 box," in str(info.value)


def test_a_deadline_in_the_middle_of_a_level_counts_the_open_boxes():
    calls = []

    def classify(lo, hi):
        calls.append(len(lo))
        return disk_batched(lo, hi)

    with pytest.raises(BudgetExceeded) as info:
        subdivide_batched([-2.0, -2.0], [2.0, 2.0], classify, [0, 1], deadline=CountedDeadline(calls=6), chunk=2)
    exc = info.value
    assert len(calls) == 6 and max(calls) <= 2  # checked before every chunk, not once a level
    assert exc.kind == "time" and exc.undecided >= 1 and 0 < exc.fraction <= 1


def test_a_classifier_out_of_time_gets_the_tree_s_undecided_part():
    deadline = expired()

    def classify(lo, hi):
        deadline.check()
        return disk_batched(lo, hi)

    with pytest.raises(BudgetExceeded) as info:
        subdivide_batched([-2.0, -2.0], [2.0, 2.0], classify, [0, 1])
    assert info.value.undecided == 1 and "undecided: 1 box" in str(info.value)


def test_a_box_at_float_resolution_is_reported():
    tiny = 5e-324
    with pytest.raises(BudgetExceeded) as info:
        subdivide([0.0], [2 * tiny], lambda lo, hi: None, [0])
    assert info.value.kind == "width"


# -- the engines under a budget ------------------------------------------------------------------


def test_complete_out_of_time_is_unknown_and_names_what_was_not_tried(beads):
    ev = contact.search_complete(beads, SearchContext(budget=expired()))
    assert ev.claim is None and ev.certificate is None
    assert "CPU-time safety cap of 0.5 s" in ev.reason and "4, 8, 16 headings were not tried" in ev.reason
    ev = contact.search_complete(beads, SearchContext(budget=Budget(max_boxes=10)))
    assert ev.claim is None and ev.certificate is None and "box budget of 10 boxes" in ev.reason


@pytest.mark.parametrize("name, calls, where", [("unicycle", 20, "(alpha)"), ("beads", 120, "(alpha, y0, y1)")])
def test_cover_out_of_time_is_unknown_with_the_undecided_boxes(name, calls, where, paper_systems):
    ev = contact.search_smooth_cover(paper_systems[name], SearchContext(budget=CountedDeadline(seconds=7.0, calls=calls)))
    assert ev.claim is None and ev.certificate is None
    assert "CPU-time safety cap of 7 s" in ev.reason and f"{where} root box" in ev.reason
    assert ev.detail["ran_out"] == "time" and ev.detail["undecided_boxes"] >= 1
    assert 0 < ev.detail["undecided_fraction"] <= 1


def test_cover_out_of_boxes_is_unknown(unicycle):
    ev = contact.search_smooth_cover(unicycle, SearchContext(budget=Budget(max_boxes=5)))
    assert ev.claim is None and ev.certificate is None and "box budget of 5 boxes" in ev.reason
    assert ev.detail["budget"] == {"seconds": 60.0, "max_boxes": 5}


def test_cover_deadline_covers_the_flat_search_too(beads):
    ev = contact.search_smooth_cover(beads, SearchContext(budget=expired()))
    assert ev.claim is None and "flat maximiser" in ev.reason and ev.detail["ran_out"] == "time"


def test_flat_refutation_out_of_time_raises():
    system = load_system(ROOT / "systems" / "failing" / "beads_flat_gripper.toml")
    b, anchor = contact_flat.flat_candidate(system)
    with pytest.raises(BudgetExceeded, match="refutation at b"):
        contact_flat.refute_flat(system, b, anchor, deadline=expired())


def test_cover_is_unknown_when_obstacles_depend_on_steering():
    system = load_system(ROOT / "systems" / "failing" / "heading_obstacle.toml")
    ev = contact.search_smooth_cover(system)
    assert ev.claim is None and "depend on the steering" in ev.reason


def test_certificate_bytes_do_not_depend_on_the_chunk(unicycle, monkeypatch):
    ev = contact.search_smooth_cover(unicycle, SearchContext(budget=Budget(seconds=600.0)))
    monkeypatch.setattr(subdivision, "CHUNK", 5)
    again = contact.search_smooth_cover(unicycle, SearchContext(budget=Budget(seconds=600.0)))
    assert ev.claim == again.claim == "PROVED"
    assert certificates.canonical_bytes(ev.certificate) == certificates.canonical_bytes(again.certificate)
