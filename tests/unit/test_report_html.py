"""The HTML assumption report: complete, self-contained, deterministic, escaped, and honest about failures."""

from __future__ import annotations

import hashlib
import re
import shutil
from pathlib import Path

import pytest

from certify.obligations.registry import IDS
from certify.pipeline import RunOptions, run_system
from certify.report import html
from certify.system import load_system
from certify.verdict import Result, Verdict, Witness
from tests.generated_specs import DRIVE, plane_spec

ROOT = Path(__file__).resolve().parents[2]
PAPER = ("unicycle", "beads")
# The beads' contact.smooth_cover search overruns a 1 s budget by far; the report's table
# lists every id whatever ran, and the other thirteen give real engine results.
SKIP = {"beads": ("contact.smooth_cover",)}


def _options(tmp: Path, **kw) -> RunOptions:
    # A box budget small enough to run out before the time budget: the Results repeat exactly.
    return RunOptions(samples=64, seed=0, proofs=tmp / "proofs", seconds=3600.0, max_boxes=50, **kw)


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    """Each paper system with the Results of one small pipeline run, in a private folder."""
    out = {}
    for name in PAPER:
        tmp = tmp_path_factory.mktemp(name)
        spec = tmp / "systems" / f"{name}.toml"
        spec.parent.mkdir()
        shutil.copy(ROOT / "systems" / f"{name}.toml", spec)
        system = load_system(spec)
        options = _options(tmp, only=tuple(oid for oid in IDS if oid not in SKIP.get(name, ())))
        out[name] = (system, run_system(system, options), options, tmp)
    return out


def _render(entry, **kw):
    system, results, options, tmp = entry
    return html.render(system, results, options, tmp / "reports", **kw)


@pytest.fixture(scope="module")
def pages(paper):
    """Two independent reproducible renders of each paper system's report."""
    return {name: (_render(paper[name], reproducible=True), _render(paper[name], reproducible=True))
            for name in PAPER}


@pytest.mark.parametrize("name", PAPER)
def test_report_lists_every_obligation_and_three_figures(paper, pages, name):
    text = pages[name][0]
    table = re.search(r'<table id="obligations-table">.*?</table>', text, re.S).group(0)
    for oid in IDS:
        assert f'id="ob-{oid}"' in table, oid
        assert f"--only {oid}" in table
    assert len(re.findall(r"<svg\b", text)) >= 3
    assert paper[name][0].spec_sha256 in text


@pytest.mark.parametrize("name", PAPER)
def test_report_is_self_contained(pages, name):
    text = pages[name][0]
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", text, re.I)
    assert "<script" not in text.lower()
    assert "<link" not in text.lower()
    assert "@import" not in text
    # The only absolute URLs left are XML namespace names, which browsers never fetch.
    for url in re.findall(r"https?://[^\s\"'<>)]+", text):
        assert url in ("http://www.w3.org/2000/svg", "http://www.w3.org/1999/xlink"), url


@pytest.mark.parametrize("name", PAPER)
def test_report_bytes_are_deterministic(pages, name):
    first, second = pages[name]
    assert first == second


def test_second_pipeline_run_gives_the_same_reproducible_report(paper, pages):
    system, _, options, tmp = paper["unicycle"]
    again = run_system(system, options)
    assert html.render(system, again, options, tmp / "reports", reproducible=True) == pages["unicycle"][0]


def test_seconds_are_left_out_only_when_reproducible(paper):
    system, results, options, tmp = paper["unicycle"]
    slow = [Result(r.id, r.verdict, r.method, r.detail, 12.345, r.witness, r.certificate, r.methods, r.facts)
            for r in results]
    shown = html.render(system, slow, options, tmp / "reports")
    hidden = html.render(system, slow, options, tmp / "reports", reproducible=True)
    assert ">12.35<" in shown and "<th>seconds</th>" in shown
    # no column of made-up 0.00: the column is left out, and the report says why
    assert ">12.35<" not in hidden and "<td class=\"num\">0.00</td>" not in hidden and "<th>seconds</th>" not in hidden
    assert "Seconds are not shown: this report was made with --reproducible" in hidden


def test_certificate_hash_is_the_hash_of_the_file(paper):
    system, results, options, tmp = paper["unicycle"]
    proved = [r for r in results if r.verdict is Verdict.PROVED and r.certificate]
    assert proved, "the exact obligations of the unicycle are proved by the kernel"
    text = _render(paper["unicycle"])
    for r in proved:
        digest = hashlib.sha256(Path(r.certificate).read_bytes()).hexdigest()
        assert digest in text
    # A tampered certificate file changes the hash the report shows.
    path = Path(proved[0].certificate)
    old = hashlib.sha256(path.read_bytes()).hexdigest()
    path.write_bytes(path.read_bytes() + b" ")
    try:
        assert old not in _render(paper["unicycle"])
    finally:
        path.write_bytes(path.read_bytes()[:-1])


def test_summary_colour_follows_the_worst_verdict(paper):
    system, results, options, tmp = paper["unicycle"]
    proved = [Result(oid, Verdict.PROVED, "exact", "ok", 0.0) for oid in IDS]
    assert 'class="banner status-PROVED"' in html.render(system, proved, options, tmp)
    one_unknown = proved[:-1] + [Result(IDS[-1], Verdict.UNKNOWN, "sampling", "budget", 0.0)]
    assert 'class="banner status-UNKNOWN"' in html.render(system, one_unknown, options, tmp)
    refuted = one_unknown[:-2] + [Result(IDS[-2], Verdict.REFUTED, "sampling", "bad", 0.0)] + one_unknown[-1:]
    assert 'class="banner status-REFUTED"' in html.render(system, refuted, options, tmp)
    na = proved[:-1] + [Result(IDS[-1], Verdict.NOT_APPLICABLE, "none", "n/a", 0.0)]
    text = html.render(system, na, options, tmp)
    assert 'class="banner status-PROVED"' in text and ">N/A<" in text


def test_missing_obligations_are_shown_as_not_run(paper):
    system, results, options, tmp = paper["unicycle"]
    text = html.render(system, results[:3], options, tmp)
    table = re.search(r'<table id="obligations-table">.*?</table>', text, re.S).group(0)
    for oid in IDS[3:]:
        assert f'id="ob-{oid}"' in table
    assert table.count(">not run<") == len(IDS) - 3
    assert 'class="banner status-UNKNOWN"' in text


def test_malicious_strings_are_escaped(tmp_path):
    evil = '<script>alert("x")</script><img src=x onerror=alert(1)>'
    spec = tmp_path / "systems" / "evil.toml"
    spec.parent.mkdir()
    text = (ROOT / "systems" / "unicycle.toml").read_text()
    text = re.sub(r'^description = ".*"$', "description = '" + evil + "'", text, flags=re.M)
    spec.write_text(text)
    system = load_system(spec)
    assert system.description == evil
    options = _options(tmp_path, only=("navigation.destination",))
    results = run_system(system, options)
    results.append(Result("contact.complete", Verdict.UNKNOWN, "sampling", evil, 0.0, facts={evil: evil}))
    page = html.render(system, results, options, tmp_path / "reports")
    assert "<script" not in page and "<img" not in page
    assert "&lt;script&gt;alert(" in page


def _written(tmp_path, name: str, text: str):
    """The System of `text` written to tmp_path/systems/<name>.toml (the parent of --proofs holds the spec)."""
    spec = tmp_path / "systems" / f"{name}.toml"
    spec.parent.mkdir(exist_ok=True)
    spec.write_text(text)
    return load_system(spec)


def test_assumptions_name_the_declared_bounds_box_and_the_engine_facts(tmp_path):
    system = _written(tmp_path, "box", _BOX_SPEC)
    assert system.body_box_declared
    options = _options(tmp_path, only=("navigation.destination",))
    results = run_system(system, options)
    results.append(Result("navigation.morse", Verdict.UNKNOWN, "interval", "budget", 0.0,
                          facts={"excluded_radius": 0.125, "budget": {"boxes": 5000}}))
    page = html.render(system, results, options, tmp_path / "reports")
    section = re.search(r'<table id="assumptions-table">.*?</table>', page, re.S).group(0)
    assert "declared bounds box" in section and "[-3, 3] x [-2, 2]" in section
    assert "excluded radius" in section and "0.125" in section
    assert "budget" in section and "boxes: 5000" in section
    assert "projection = log" in section


def test_refuted_witness_is_described_and_drawn(tmp_path):
    text = (ROOT / "systems" / "unicycle.toml").read_text()
    system = _written(tmp_path, "gamma", text.replace("k = 4", 'k = 4\ngamma = "(x - 3.5)^2 + y^2 - 1"'))
    options = _options(tmp_path, only=("navigation.boundary",))
    results = run_system(system, options)
    (r,) = results
    assert r.verdict is Verdict.REFUTED and r.witness is not None
    page = html.render(system, results, options, tmp_path / "reports")
    assert 'class="banner status-REFUTED"' in page
    failure = re.search(r'<div class="failure" id="fail-navigation.boundary">.*?</div>', page, re.S).group(0)
    assert f"x = {r.witness.point[0]:.6g}" in failure
    assert 'href="#fig-phi"' in failure
    phi = re.search(r'<figure id="fig-phi">.*?</figure>', page, re.S).group(0)
    assert "navigation.boundary" in phi  # the witness label on the picture


def test_input_witness_is_drawn_on_the_driving_map(paper):
    system, results, options, tmp = paper["unicycle"]
    bad = Result("inputs.decoupled", Verdict.REFUTED, "exact", "delta(0, 0.5) = 1 != 0", 0.0,
                 witness=Witness((0.0, 0.5), ("u0", "u1"), "coupled_inputs", {"delta": 1.0}))
    page = html.render(system, [bad], options, tmp)
    delta = re.search(r'<figure id="fig-delta">.*?</figure>', page, re.S).group(0)
    assert "inputs.decoupled" in delta
    assert 'href="#fig-delta"' in page


def test_critical_points_from_the_morse_facts_are_listed(paper):
    system, results, options, tmp = paper["unicycle"]
    cps = [{"point": ["7/2", "0"], "index": 0, "kind": "minimum", "phi": 0.0},
           {"point": [-0.6, 0.3], "index": 1, "kind": "saddle", "phi": 0.98}]
    morse = Result("navigation.morse", Verdict.PROVED, "interval", "ok", 0.0, facts={"critical_points": cps})
    page = html.render(system, [morse], options, tmp)
    table = re.search(r'<table id="critical-table">.*?</table>', page, re.S).group(0)
    assert ">3.5<" in table and ">-0.6<" in table and ">saddle<" in table
    assert "certified by the kernel" in page
    assert "2 zeros of N (certified by navigation.morse)" in page


def test_non_planar_body_skips_the_planar_pictures_with_a_sentence(tmp_path):
    system = _written(tmp_path, "ball", _BALL_SPEC)
    options = _options(tmp_path, only=("navigation.destination",))
    page = html.render(system, run_system(system, options), options, tmp_path / "reports")
    assert "The body has dimension 3, not 2" in page
    assert 'id="fig-phi"' not in page and 'id="fig-contact"' not in page
    assert 'id="fig-delta"' in page


def test_write_puts_one_file_per_system_and_keeps_bytes(paper, tmp_path):
    system, results, options, _ = paper["beads"]
    path = html.write(system, results, options, tmp_path / "out", reproducible=True)
    assert path == tmp_path / "out" / "beads.html"
    first = path.read_bytes()
    html.write(system, results, options, tmp_path / "out", reproducible=True)
    assert path.read_bytes() == first
    assert first.startswith(b"<!DOCTYPE html>")


def test_replay_command_carries_non_default_settings(paper):
    system, _, options, _ = paper["unicycle"]
    cmd = html.replay_command(system, "navigation.morse", options)
    assert cmd.startswith("certify run ") and "--only navigation.morse" in cmd
    assert "--samples 64" in cmd
    plain = html.replay_command(system, "navigation.morse", RunOptions())
    assert plain == f"certify run {system.spec_path} --only navigation.morse"


_BOX_SPEC = plane_spec("boxed", """obstacles = ["4 - x^2 / 2 - y^2"]
bounds = [[-3.0, 3.0], [-2.0, 2.0]]
""", "1.0, 0.0", navigation="euler_characteristic = 1\n", tail=DRIVE)

_BALL_SPEC = plane_spec("ball", """obstacles = ["9 - x^2 - y^2 - z^2"]
bounds = [[-3.0, 3.0], [-3.0, 3.0], [-3.0, 3.0]]
""", "1.0, 0.0, 0.0", coords=("x", "y", "z"), navigation="euler_characteristic = 1\n", tail=DRIVE)
