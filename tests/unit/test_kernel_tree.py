"""The subdivision tree: leaves tile the root exactly, and the list must be consumed exactly."""

import random
from fractions import Fraction as F

import pytest

from certify.kernel.boxes import CertError, box, leaves, rational

ROOT = ((F(-1), F(1)), (F(0), F(3)))


def _random_tree(rng, depth=0):
    if depth > 6 or rng.random() < 0.3:
        return ["x:0"]
    return [rng.randrange(2)] + _random_tree(rng, depth + 1) + _random_tree(rng, depth + 1)


def _volume(b):
    return (b[0][1] - b[0][0]) * (b[1][1] - b[1][0])


def test_leaves_tile_the_root():
    rng = random.Random(3)
    for _ in range(50):
        out = leaves(_random_tree(rng), ROOT)
        assert sum(_volume(b) for b, _ in out) == _volume(ROOT)
        for i, (a, _) in enumerate(out):
            assert all(r[0] <= s[0] and s[1] <= r[1] for s, r in zip(a, ROOT))
            for b, _ in out[:i]:  # interiors are disjoint
                assert any(a[k][1] <= b[k][0] or b[k][1] <= a[k][0] for k in range(2))


def test_bisection_is_at_the_midpoint_in_pre_order():
    out = leaves([1, 0, "a", "b", "c"], ROOT)
    assert [b for b, _ in out] == [((F(-1), F(0)), (F(0), F(3, 2))), ((F(0), F(1)), (F(0), F(3, 2))),
                                   ((F(-1), F(1)), (F(3, 2), F(3)))]


@pytest.mark.parametrize("tree", [[0, "a"], [0, "a", "b", "c"], [], [2, "a", "b"], [-1, "a", "b"],
                                  [True, "a", "b"], [0.0, "a", "b"], [0, ["a"], "b"], "x:0", [None]])
def test_malformed_trees_are_rejected(tree):
    with pytest.raises(CertError):
        leaves(tree, ROOT)


@pytest.mark.parametrize("text", ["2/4", "+1", "1/1", "-0", "01", " 1", "1.5", "1/-2", "0/1", "1e3", "", "1/0"])
def test_rationals_have_one_spelling(text):
    with pytest.raises(CertError):
        rational(text, "t")


def test_canonical_rationals_and_boxes():
    assert rational("-3/4", "t") == F(-3, 4) and rational("0", "t") == 0
    assert box({"lo": ["0", "1/2"], "hi": ["1", "1/2"]}, 2, "b") == ((F(0), F(1)), (F(1, 2), F(1, 2)))
    with pytest.raises(CertError):
        box({"lo": ["1", "0"], "hi": ["0", "0"]}, 2, "b")
    with pytest.raises(CertError):
        box({"lo": ["0"], "hi": ["1"]}, 2, "b")
    with pytest.raises(CertError):
        box({"lo": ["0", "0"], "hi": ["1", "1"], "extra": 1}, 2, "b")


def test_the_tree_depth_is_capped():
    root = ((F(0), F(1)),)
    # a path of depth 256 is accepted, 257 is refused before any box past the cap is built
    assert len(leaves([0] * 256 + ["o:0"] * 257, root)) == 257
    with pytest.raises(CertError, match="deeper than 256"):
        leaves([0] * 257 + ["o:0"] * 258, root)
