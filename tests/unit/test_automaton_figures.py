"""Simulation pictures: written as PNG and SVG, byte-for-byte deterministic, labelled when uncertified."""

from __future__ import annotations

import pytest

from certify.automaton import Options, sample_starts, simulate
from certify.automaton.figures import write_figures


@pytest.fixture(scope="module")
def bead_runs(beads):
    return simulate(beads, sample_starts(beads, 3, 0), Options(horizon=100.0, record=3))


def test_six_files_same_bytes_twice(beads, bead_runs, tmp_path):
    a = write_figures(beads, bead_runs, tmp_path / "a", certified=True)
    b = write_figures(beads, bead_runs, tmp_path / "b", certified=True)
    assert sorted(p.name for p in a) == sorted(
        f"simulation-{k}.{e}" for k in ("trajectories", "modes", "phi") for e in ("png", "svg"))
    for pa, pb in zip(a, b):
        assert pa.read_bytes() == pb.read_bytes(), pa.name
    svg = (tmp_path / "a" / "simulation-modes.svg").read_text()
    assert "UNCERTIFIED" not in svg and "<dc:date>" not in svg


def test_uncertified_pictures_are_labelled(beads, bead_runs, tmp_path):
    paths = write_figures(beads, bead_runs, tmp_path, certified=False)
    for p in paths:
        if p.suffix == ".svg":
            assert "UNCERTIFIED" in p.read_text(), p.name


def test_critical_points_are_drawn(unicycle, tmp_path):
    runs = simulate(unicycle, sample_starts(unicycle, 1, 0), Options(horizon=1.0, record=1))
    plain = write_figures(unicycle, runs, tmp_path / "plain", True)[1].read_text()
    marked = write_figures(unicycle, runs, tmp_path / "marked", True, [((0.7556, -0.3374), 1)])[1].read_text()
    assert "critical point: saddle" in marked and "critical point" not in plain


def test_pictures_embed_in_the_report(beads, bead_runs, tmp_path):
    import certify.report.figures as figures
    for p in write_figures(beads, bead_runs, tmp_path, certified=True):
        if p.suffix == ".svg":
            text, why = figures.external_svg(p, "sim")
            assert text is not None, why
