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
