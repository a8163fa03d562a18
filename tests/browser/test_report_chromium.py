"""The paper systems' reports rendered by headless Chromium: a non-blank page with the table and its figures.

Run with `pytest -m browser tests/browser` (the default run deselects the marker).
Chromium is installed from Debian (`apt-get install -y chromium`) only when it is absent.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from certify.obligations.registry import IDS

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[2]
PAPER = ("unicycle", "beads")
NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync")


def _find() -> str | None:
    for name in NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def _install() -> str:
    """apt-get update && apt-get install -y chromium; the reason it failed, or "" on success."""
    if shutil.which("apt-get") is None:
        return "apt-get is not available"
    prefix = [] if os.geteuid() == 0 else (["sudo", "-n"] if shutil.which("sudo") else None)
    if prefix is None:
        return "not root and no sudo: cannot install chromium"
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for cmd in (["apt-get", "update"], ["apt-get", "install", "-y", "chromium"]):
        try:
            done = subprocess.run(prefix + cmd, env=env, capture_output=True, text=True, timeout=1200)
        except (OSError, subprocess.TimeoutExpired) as exc:
            return f"{' '.join(cmd)} failed: {exc}"
        if done.returncode != 0:
            tail = (done.stderr or done.stdout).strip().splitlines()[-1:] or [""]
            return f"{' '.join(cmd)} exited {done.returncode}: {tail[0]}"
    return ""


@pytest.fixture(scope="module")
def chromium() -> str:
    path = _find()
    if path is None:
        why = _install()
        path = _find()
        if path is None:
            pytest.skip(f"chromium is not installed and could not be installed ({why or 'not found after install'})")
    return path


@pytest.fixture(scope="module")
def reports(tmp_path_factory) -> dict[str, Path]:
    """The paper systems' reports, written by `certify report` into a private folder."""
    tmp = tmp_path_factory.mktemp("browser")
    (tmp / "systems").mkdir()
    for name in PAPER:
        shutil.copy(ROOT / "systems" / f"{name}.toml", tmp / "systems" / f"{name}.toml")
    specs = [f"systems/{name}.toml" for name in PAPER]
    done = subprocess.run(["certify", "report", *specs, "-o", "reports", "--proofs", "proofs", "--samples", "256",
                           "--seconds", "2", "--max-boxes", "20000", "--reproducible"],
                          cwd=tmp, capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, done.stderr
    return {name: tmp / "reports" / f"{name}.html" for name in PAPER}


def _run(chromium: str, profile: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([chromium, *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True, text=True,
                          timeout=180)


@pytest.mark.parametrize("name", PAPER)
def test_screenshot_is_not_blank(chromium, reports, tmp_path, name):
    from PIL import Image, ImageStat

    png = tmp_path / f"{name}.png"
    done = _run(chromium, tmp_path / "profile", f"--screenshot={png}", "--window-size=1280,2400",
                reports[name].as_uri())
    assert png.exists(), done.stderr[-2000:]
    image = Image.open(png).convert("RGB")
    assert image.size == (1280, 2400)
    grey = image.convert("L")
    assert ImageStat.Stat(grey).stddev[0] > 20, "the screenshot is (almost) one flat colour"
    colours = image.getcolors(maxcolors=1 << 20) or []
    commonest = max(colours)[0] if colours else image.size[0] * image.size[1]
    assert commonest < 0.9 * image.size[0] * image.size[1]
    # The summary banner at the top carries a status colour (green, red or amber), not white.
    r, g, b = image.getpixel((10, 10))
    assert (r, g, b) != (255, 255, 255) and max(r, g, b) - min(r, g, b) > 60


@pytest.mark.parametrize("name", PAPER)
def test_dom_shows_the_table_and_the_figures(chromium, reports, tmp_path, name):
    done = _run(chromium, tmp_path / "profile", "--dump-dom", reports[name].as_uri())
    dom = done.stdout
    assert 'id="obligations-table"' in dom, done.stderr[-2000:]
    table = re.search(r'<table id="obligations-table">.*?</table>', dom, re.S).group(0)
    for oid in IDS:
        assert f'id="ob-{oid}"' in table
    figures = re.findall(r'<figure id="fig-[^"]+">.*?</figure>', dom, re.S)
    assert len(figures) >= 3
    assert sum("<svg" in f for f in figures) >= 3
    assert 'id="fig-phi"' in dom and 'id="fig-contact"' in dom and 'id="fig-delta"' in dom


# -- a generated spec: nine disks, long coordinate names, the report at 760 px -------------------------------

LAYOUT_PROBE = """<script>
const broken = [...document.querySelectorAll("td.ob-id code")].filter(c => c.getClientRects().length > 1);
const svgs = [...document.querySelectorAll("figure svg")];
const wide = svgs.filter(s => s.getBoundingClientRect().right > document.documentElement.clientWidth + 1);
document.body.setAttribute("data-broken-ids", broken.map(c => c.textContent).join(" "));
document.body.setAttribute("data-wide-figures", String(wide.length));
document.body.setAttribute("data-figures", String(svgs.length));
</script>"""


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> Path:
    """The report of a generated spec, after certify run, certify simulate and certify report."""
    from tests.generated_specs import sphere_world

    tmp = tmp_path_factory.mktemp("generated")
    sphere_world(tmp / "systems", "nine_disks", 9, 80.0, 12, ("heading", "east_position_m", "north_position_m"))
    spec = "systems/nine_disks.toml"
    run = subprocess.run(["certify", "run", spec, "--samples", "256", "--quiet"], cwd=tmp, capture_output=True,
                         text=True, timeout=1800)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    sim = subprocess.run(["certify", "simulate", spec, "--runs", "16", "--out", "reports/nine_disks", "--quiet"],
                         cwd=tmp, capture_output=True, text=True, timeout=1800)
    assert sim.returncode in (0, 1) and "refused" not in sim.stderr, sim.stderr[-2000:]
    rep = subprocess.run(["certify", "report", spec, "-o", "reports", "--samples", "256", "--reproducible",
                          "--quiet"], cwd=tmp, capture_output=True, text=True, timeout=1800)
    assert rep.returncode == 0, rep.stderr[-2000:]
    return tmp / "reports" / "nine_disks.html"


def test_a_generated_spec_renders_at_760_px_with_ids_whole_and_figures_inside(chromium, generated, tmp_path):
    probe = tmp_path / "probe.html"
    probe.write_text(generated.read_text().replace("</body>", LAYOUT_PROBE + "</body>"))
    done = _run(chromium, tmp_path / "profile", "--window-size=760,3000", "--dump-dom", probe.as_uri())
    body = re.search(r"<body[^>]*>", done.stdout).group(0)
    assert 'data-broken-ids=""' in body, body
    assert 'data-wide-figures="0"' in body, body
    assert int(re.search(r'data-figures="(\d+)"', body).group(1)) >= 6  # phi, contact, delta, 2 box pictures, runs


def test_a_generated_spec_report_titles_and_labels_its_figures(chromium, generated, tmp_path):
    dom = _run(chromium, tmp_path / "profile", "--dump-dom", generated.as_uri()).stdout
    figures = re.findall(r'<figure id="fig-[^"]+">.*?</figure>', dom, re.S)
    assert figures
    for f in figures:
        svg = re.search(r"<svg\b[^>]*>", f).group(0)
        assert 'role="img"' in svg and 'aria-label="' in svg, svg
    headings = re.findall(r"<h3>(Simulation: [^<]*)</h3>", dom)
    assert headings and not any("simulation-" in h for h in headings), headings  # what it shows, not a file name
    assert "<th>seconds</th>" not in dom and "Seconds are not shown" in dom  # --reproducible
