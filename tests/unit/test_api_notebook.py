"""Report._repr_html_ and Result._repr_html_: the report's table and figures, inline in Jupyter."""

from __future__ import annotations

import html
import re
from pathlib import Path

import pytest

import certify
from tests.conftest import in_project

ROOT = Path(__file__).resolve().parents[2]
SMALL_K = ROOT / "systems" / "failing" / "sphere_world_small_k.toml"


@pytest.fixture(scope="module")
def refuted(tmp_path_factory):
    folder = tmp_path_factory.mktemp("notebook")
    return certify.check_system(certify.load_spec(in_project(folder, SMALL_K)),
                                only=["inputs.decoupled", "navigation.morse"], proofs=folder / "proofs", samples=256)


def test_a_report_shows_the_html_report_in_an_iframe(refuted):
    from certify.report import html as report_html

    shown = refuted._repr_html_()
    assert shown.startswith("<iframe") and shown.endswith("</iframe>")
    page = html.unescape(re.search(r'srcdoc="([^"]*)"', shown).group(1))
    assert page == report_html.render(refuted.system, list(refuted.results), refuted._options)
    assert 'id="obligations-table"' in page and "<svg" in page
    assert 'id="fail-navigation.morse"' in page  # the refutation, with its witness on the figure


def test_a_result_shows_its_row_witness_and_picture(refuted):
    morse = refuted["navigation.morse"]
    shown = morse._repr_html_()
    assert "navigation.morse" in shown and "REFUTED" in shown
    x, y = morse.witness.point
    assert f"x = {x:.6g}, y = {y:.6g}" in shown
    assert shown.count("<svg") == 1
    proved = refuted["inputs.decoupled"]._repr_html_()
    assert "PROVED" in proved and "<svg" not in proved and "delta(0, u1)" in html.unescape(proved)


def test_result_html_escapes_what_it_shows(refuted):
    from dataclasses import replace

    morse = refuted["navigation.morse"]
    hostile = replace(morse, detail="<script>alert(1)</script>")
    shown = hostile._repr_html_()
    assert "<script>" not in shown and "&lt;script&gt;" in shown


def test_a_result_without_its_run_shows_its_facts_only(refuted):
    from dataclasses import replace

    alone = replace(refuted["navigation.morse"], _context=None)
    shown = alone._repr_html_()
    assert "REFUTED" in shown and "<svg" not in shown and "certify run" not in shown
