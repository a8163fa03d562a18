"""Report pictures: certificate trees decode exactly, SVG is inlined safely, box pictures appear when a tree exists."""

from __future__ import annotations

import re
import shutil
from fractions import Fraction
from pathlib import Path

import pytest

from certify.certificates import canonical_bytes
from certify.pipeline import RunOptions
from certify.report import figures, html
from certify.report.tree import TreeError, decode, leaves
from certify.system import load_system
from certify.verdict import Result, Verdict

ROOT = Path(__file__).resolve().parents[2]
F = Fraction


def test_tree_leaves_are_the_bisected_boxes_in_preorder():
    out = leaves((F(0), F(0)), (F(1), F(1)), [0, "o:0", 1, "x:0", "z:0"])
    assert [(l.lo, l.hi, l.tag, l.depth) for l in out] == [
        ((0, 0), (F(1, 2), 1), "o:0", 1),
        ((F(1, 2), 0), (1, F(1, 2)), "x:0", 2),
        ((F(1, 2), F(1, 2)), (1, 1), "z:0", 2),
    ]
    area = sum((l.hi[0] - l.lo[0]) * (l.hi[1] - l.lo[1]) for l in out)
    assert area == 1


@pytest.mark.parametrize("tree, why", [
    ([0, "o:0"], "ends before"),
    ([0, "o:0", "x:0", "x:1"], "left over"),
    ([2, "o:0", "o:0"], "bisects coordinate 2"),
    ([True, "o:0", "o:0"], "neither"),
    ([0, 1.5, "o:0"], "neither"),
])
def test_malformed_trees_are_rejected(tree, why):
    with pytest.raises(TreeError, match=why):
        leaves((F(0), F(0)), (F(1), F(1)), tree)


def test_deep_trees_decode_without_recursion():
    depth = 3000
    tree = [0] * depth + ["x:0"] * (depth + 1)
    out = leaves((F(0), F(0)), (F(1), F(1)), tree)
    assert len(out) == depth + 1 and out[0].hi[0] == F(1, 2 ** depth)


def _morse_certificate(system) -> dict:
    lo, hi = system.body_box[0][0], system.body_box[0][1]
    return {"format": 1, "system": system.name, "obligation": "navigation.morse", "verdict": "PROVED",
            "method": "interval",
            "evidence": {"domain": {"lo": [str(lo), str(lo)], "hi": [str(hi), str(hi)]},
                         "tree": [0, 1, "o:0", "x:1", 1, "z:0", "x:0"],
                         "zeros": [{"box": {"lo": ["3", "-1/4"], "hi": ["4", "1/4"]}, "m": ["7/2", "0"],
                                    "Y": [["1", "0"], ["0", "1"]], "index": 0}],
                         "euler_characteristic": -2}}


def test_decoded_certificate_counts_tags_and_zero_boxes():
    system = load_system(ROOT / "systems" / "unicycle.toml")
    d = decode(_morse_certificate(system))
    assert d.counts() == {"o": 1, "x": 2, "z": 1}
    assert d.zeros[0].index == 0 and d.zeros[0].lo == (3, F(-1, 4))


def test_box_picture_appears_when_the_certificate_exists(tmp_path):
    spec = tmp_path / "systems" / "unicycle.toml"
    spec.parent.mkdir()
    shutil.copy(ROOT / "systems" / "unicycle.toml", spec)
    system = load_system(spec)
    options = RunOptions(proofs=tmp_path / "proofs")
    page = html.render(system, [], options, tmp_path / "reports")
    assert 'id="fig-boxes-navigation.morse"' not in page
    assert "No box picture for navigation.morse" in page
    path = tmp_path / "proofs" / "unicycle" / "navigation.morse.json"
    path.parent.mkdir(parents=True)
    path.write_bytes(canonical_bytes(_morse_certificate(system)))
    page = html.render(system, [], options, tmp_path / "reports")
    fig = re.search(r'<figure id="fig-boxes-navigation.morse">.*?</figure>', page, re.S).group(0)
    assert "4 leaves" in fig and "1 o, 2 x, 1 z" in fig and "index 0" in fig
    # A tampered tree is not drawn, and the report says why.
    bad = _morse_certificate(system)
    bad["evidence"]["tree"].append("x:0")
    path.write_bytes(canonical_bytes(bad))
    page = html.render(system, [], options, tmp_path / "reports")
    assert 'id="fig-boxes-navigation.morse"' not in page
    assert "left over" in page


def test_many_leaves_are_drawn_coarser():
    system = load_system(ROOT / "systems" / "unicycle.toml")
    cert = _morse_certificate(system)
    depth = 12  # a uniform tree of 4096 leaves
    tree: list = []

    def build(level):
        if level == depth:
            tree.append("x:0")
            return
        tree.append(level % 2)
        build(level + 1)
        build(level + 1)

    build(0)
    cert["evidence"]["tree"] = tree
    d = decode(cert)
    assert len(d.leaves) == 4096
    pic = figures.boxes(system, d, max_rects=400)
    assert "drawn merged into" in pic.caption
    assert pic.svg.count("<path") < 2000


def test_inline_svg_prefixes_ids_and_references():
    raw = ('<?xml version="1.0"?><!DOCTYPE svg PUBLIC "x" "http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">'
           '<svg><metadata>m</metadata><defs><path id="m1"/><clipPath id="c1"/></defs>'
           '<use xlink:href="#m1"/><g clip-path="url(#c1)"/></svg>')
    out = figures.inline_svg(raw, "fig")
    assert out.startswith("<svg") and "DOCTYPE" not in out and "metadata" not in out
    assert 'id="fig-m1"' in out and 'href="#fig-m1"' in out and "url(#fig-c1)" in out


@pytest.mark.parametrize("body", [
    '<svg><script>alert(1)</script></svg>',
    '<svg><image href="https://example.org/x.png"/></svg>',
    '<svg><a xlink:href="//example.org">x</a></svg>',
    '<svg onload="alert(1)"></svg>',
    '<svg><foreignObject></foreignObject></svg>',
])
def test_unsafe_simulation_pictures_are_not_embedded(tmp_path, body):
    path = tmp_path / "simulation-bad.svg"
    path.write_text(body)
    svg, why = figures.external_svg(path, "sim")
    assert svg is None and "not embedded" in why


def test_simulation_pictures_are_embedded_inline(tmp_path):
    spec = tmp_path / "systems" / "unicycle.toml"
    spec.parent.mkdir()
    shutil.copy(ROOT / "systems" / "unicycle.toml", spec)
    system = load_system(spec)
    sims = tmp_path / "reports" / "unicycle"
    sims.mkdir(parents=True)
    (sims / "simulation-paths.svg").write_text('<?xml version="1.0"?><svg><g id="a"><circle r="3"/></g></svg>')
    (sims / "simulation-evil.svg").write_text('<svg><script>alert(1)</script></svg>')
    page = html.render(system, [Result("navigation.destination", Verdict.PROVED, "exact", "ok", 0.0)],
                       RunOptions(proofs=tmp_path / "proofs"), tmp_path / "reports")
    assert '<g id="unicycle-sim1-a"><circle r="3"/></g>' in page
    assert "simulation-evil.svg refers to external resources or scripts" in page
    assert "<script" not in page


def test_phi_picture_marks_critical_points_by_index():
    from certify.report.facts import CriticalPoint

    system = load_system(ROOT / "systems" / "beads.toml")
    pts = [CriticalPoint((0.0, 3.14159), 0, "minimum", 0.0), CriticalPoint((-3.14159, 0.0), 1, "saddle", 0.9)]
    pic = figures.phi_contours(system, pts, True, [], [], grid=41)
    assert "2 zeros of N (certified by navigation.morse)" in pic.caption
    # The saddle at t1 = -pi is wrapped into the plotted window [0, 2*pi).
    assert re.search(r">1</text>", pic.svg) and re.search(r">0</text>", pic.svg)
