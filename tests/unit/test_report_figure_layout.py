"""Report figures on generated specs of several sizes: nothing cut off, no label on another,
colour-bar ticks that differ, accessible SVG, and one window for the torus in every picture."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from certify.automaton import figures as simulation_figures
from certify.report import figures
from certify.report.tree import load as load_tree
from certify.system import load_system
from tests.generated_specs import sphere_world

ROOT = Path(__file__).resolve().parents[2]
LONG = ("heading", "east_position_in_metres", "north_position_in_metres")
SIZES = [("one", 1, 1.0, 2, ("s", "x", "y")), ("four", 4, 5.0, 4, ("s", "x", "y")),
         ("nine_long_names", 9, 80.0, 12, LONG)]


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """(system name, figure key) -> (matplotlib Figure, SVG markup) for the generated specs."""
    folder = tmp_path_factory.mktemp("specs")
    out = {}
    real = figures._svg

    def keep(fig, key, title):
        svg = real(fig, key, title)
        out[key] = (fig, svg)
        return svg

    figures._svg = keep
    try:
        for name, n, R, k, coords in SIZES:
            system = load_system(sphere_world(folder, name, n, R, k, coords))
            figures.phi_contours(system, [], False, [], [])
            figures.contact_branches(system)
            figures.driving_map(system, [], {})
    finally:
        figures._svg = real
    return out


def _extents(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    from matplotlib.text import Text

    texts = [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]
    return renderer, [(t.get_text(), t.get_window_extent(renderer)) for t in texts]


def test_the_generated_specs_give_every_figure(drawn):
    for name, *_ in SIZES:
        assert {f"{name}-phi", f"{name}-contact", f"{name}-delta"} <= set(drawn)


def test_no_text_is_cut_off_at_the_figure_edge(drawn):
    for key, (fig, _) in drawn.items():
        renderer, _ = _extents(fig)
        box = fig.get_tightbbox(renderer)  # inches: everything drawn, labels and legend included
        w, h = fig.get_size_inches()
        assert box.x0 >= -0.01 and box.y0 >= -0.01 and box.x1 <= w + 0.01 and box.y1 <= h + 0.01, (key, box)


def test_the_legend_sits_on_no_axis_label(drawn):
    for key, (fig, _) in drawn.items():
        renderer, _ = _extents(fig)
        legends = fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
        labels = [ax.xaxis.label for ax in fig.axes if ax.xaxis.label.get_text()]
        labels += [t for ax in fig.axes for t in ax.get_xticklabels() if t.get_text()]
        for legend in legends:
            box = legend.get_window_extent(renderer)
            hit = [t.get_text() for t in labels if box.overlaps(t.get_window_extent(renderer))]
            assert hit == [], (key, hit)


def test_phi_colour_bar_ticks_are_distinct_and_span_more_than_one_level(drawn):
    for name, *_ in SIZES:
        fig, _ = drawn[f"{name}-phi"]
        bar = fig.axes[1]  # the colour bar's axes
        labels = [t.get_text() for t in bar.get_yticklabels() if t.get_text()]
        assert len(labels) >= 4 and len(set(labels)) == len(labels), (name, labels)


@pytest.mark.parametrize("depth, want", [
    (np.linspace(-4, 0, 50), ["0.9999", "0.9990", "0.9900", "0.9000", "0.0000"]),
    (np.linspace(-14, 0, 50), None),
])
def test_phi_levels_resolve_phi_near_one(depth, want):
    levels = figures.phi_levels(depth)
    assert levels[0] <= np.quantile(depth, 0.02) and levels[-1] == 0.0
    assert np.all(np.diff(levels) > 0)
    ticks = levels[::4]
    labels = figures.phi_tick_labels(ticks)
    assert len(set(labels)) == len(labels)
    if want is not None:
        assert labels == want
    else:
        assert labels[0].startswith("1 - ") and labels[-1] == "0"


def test_every_svg_has_a_title_and_an_aria_label(drawn):
    for key, (_, svg) in drawn.items():
        head = re.match(r"\s*<svg\b[^>]*>", svg)
        assert head and 'role="img"' in head.group(0) and 'aria-label="' in head.group(0), key
        assert svg[head.end():].lstrip().startswith("<title>"), key


def test_the_torus_is_drawn_in_one_window_everywhere():
    beads = load_system(ROOT / "systems" / "beads.toml")
    window = simulation_figures.body_window(beads)
    grabbed = {}
    real = figures._svg

    def keep(fig, key, title):
        grabbed[key] = fig
        return real(fig, key, title)

    figures._svg = keep
    try:
        figures.phi_contours(beads, [], False, [], [])
        decoded, why = load_tree(ROOT / "proofs" / "beads" / "navigation.morse.json")
        assert decoded is not None, why
        figures.boxes(beads, decoded)
    finally:
        figures._svg = real
    runs = SimpleNamespace(trajectories=[])
    sim = simulation_figures.trajectories_figure(beads, runs, certified=True, grid=20)
    for fig in [*grabbed.values(), sim]:
        ax = fig.axes[0]
        assert np.allclose([ax.get_xlim(), ax.get_ylim()], window), (ax.get_xlim(), ax.get_ylim(), window)
    assert window[0][1] - window[0][0] == pytest.approx(2 * np.pi)


def test_the_report_names_obstacle_entries_as_the_spec_does():
    from certify.report.html import entry_names

    unicycle = load_system(ROOT / "systems" / "unicycle.toml")
    assert entry_names(unicycle) == ["workspace", "disks[0]", "disks[1]", "disks[2]"]
    beads = load_system(ROOT / "systems" / "beads.toml")
    assert entry_names(beads) == ["obstacles[0]"]
