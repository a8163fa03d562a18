"""navigation.morse end to end: engine claims, kernel acceptance, known-false systems,
tampered certificates, degenerate critical points, budgets, determinism."""

from __future__ import annotations

import copy
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize

from certify.certificates import canonical_bytes, envelope
from certify.engines.interval.bnb import Budget
from certify.kernel import check_certificate
from certify.obligations.declaration import SearchContext
from certify.obligations.navigation import search_morse
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
SPECS = Path(__file__).resolve().parent / "specs"
OID = "navigation.morse"


@cache
def system(rel: str):
    return load_system(ROOT / rel if not rel.startswith("/") else rel)


@cache
def evidence(rel: str):
    return search_morse(system(rel), SearchContext(budget=Budget(200_000, 3600)))


def kernel(rel: str, claim: str, cert_body: dict):
    s = system(rel)
    env = envelope(s, OID, claim, "interval", cert_body, ROOT)
    return check_certificate(env, Path(s.spec_path).read_bytes(), rel)


def kinds(ev):
    return sorted(c["kind"] for c in ev.detail["critical_points"])


@pytest.mark.parametrize("rel, want", [
    ("systems/unicycle.toml", ["minimum", "saddle", "saddle", "saddle"]),
    ("systems/beads.toml", ["minimum", "saddle"]),
    ("systems/torus_interior_maximum.toml", ["maximum", "minimum", "saddle", "saddle"]),
])
def test_paper_systems_are_proved_and_the_kernel_accepts(rel, want):
    ev = evidence(rel)
    assert ev.claim == "PROVED", ev.reason
    assert kinds(ev) == want
    dest = [c for c in ev.detail["critical_points"] if c["destination"]]
    assert len(dest) == 1 and dest[0]["kind"] == "minimum"
    assert all(0 <= c["phi"] < 1 for c in ev.detail["critical_points"])
    verdict = kernel(rel, "PROVED", ev.certificate)
    assert verdict.status == "ACCEPTED" and verdict.verdict == "PROVED", verdict.reason


def test_interior_maximum_is_listed_below_one():
    ev = evidence("systems/torus_interior_maximum.toml")
    maxima = [c for c in ev.detail["critical_points"] if c["kind"] == "maximum"]
    assert len(maxima) == 1 and maxima[0]["index"] == 2 and 0.9 < maxima[0]["phi"] < 1


def _true_minimum(s, start):
    psi = lambda p: float(s.numeric.psi(np.asarray(p, dtype=float)[:, None])[0])  # noqa: E731
    return minimize(psi, start, method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-14}).x


@pytest.mark.parametrize("rel", ["systems/failing/sphere_world_small_k.toml",
                                 "systems/failing/beads_spurious_minimum.toml"])
def test_spurious_minimum_is_refuted_with_a_close_witness(rel):
    ev = evidence(rel)
    assert ev.claim == "REFUTED" and ev.witness is not None and ev.witness.kind == "minimum"
    assert ev.certificate["reason"] == "spurious_minimum" and ev.certificate["tree"] == []
    s = system(rel)
    # an independent float minimisation of psi = log(gamma^k / beta) from a nearby start
    start = np.asarray(ev.witness.point) + 0.02
    true = _true_minimum(s, start)
    assert np.max(np.abs(true - np.asarray(ev.witness.point))) < 0.05
    verdict = kernel(rel, "REFUTED", ev.certificate)
    assert verdict.status == "ACCEPTED" and verdict.verdict == "REFUTED", verdict.reason


def test_refutation_is_rejected_once_its_box_misses_the_minimum():
    rel = "systems/failing/sphere_world_small_k.toml"
    cert = copy.deepcopy(evidence(rel).certificate)
    z = cert["zeros"][0]
    z["box"]["lo"][0] = z["box"]["hi"][0]  # a degenerate box beside the minimum
    assert kernel(rel, "REFUTED", cert).status == "REJECTED"


@pytest.mark.parametrize("tamper", ["index", "drop_zero", "tag", "truncate", "chi"])
def test_tampered_certificates_are_rejected(tamper):
    # a one-disk layout (a minimum and a saddle): the kernel walks a small tree to the tampered leaf
    rel = "tests/conformance/fixtures/systems/disk1.toml"
    cert = copy.deepcopy(evidence(rel).certificate)
    if tamper == "index":
        cert["zeros"][1]["index"] = 0 if cert["zeros"][1]["index"] else 1
    elif tamper == "drop_zero":
        last = len(cert["zeros"]) - 1
        cert["zeros"].pop()
        cert["tree"] = ["x:0" if t == f"z:{last}" else t for t in cert["tree"]]
    elif tamper == "tag":
        pos = cert["tree"].index("z:0")
        cert["tree"][pos] = "x:0"  # a leaf around d, where N vanishes
    elif tamper == "truncate":
        cert["tree"] = cert["tree"][:-1]
    elif tamper == "chi":
        cert["euler_characteristic"] = cert["euler_characteristic"] + 1
    assert kernel(rel, "PROVED", cert).status == "REJECTED"


def test_degenerate_critical_points_are_unknown_with_their_location():
    rel = str(SPECS / "torus_degenerate.toml")
    ev = search_morse(system(rel), SearchContext(budget=Budget(100_000, 3600)))
    assert ev.claim is None and ev.certificate is None
    assert "degenerate" in ev.reason
    cands = np.asarray(ev.detail["candidates"])
    # the degenerate points sit on the circle t2 = pi (mod 2 pi)
    assert np.all(np.abs(np.cos(cands[:, 1]) + 1) < 1e-6)


def test_budget_exhaustion_is_unknown_with_undecided_volume():
    ev = search_morse(system("systems/unicycle.toml"), SearchContext(budget=Budget(max_boxes=300, seconds=3600)))
    assert ev.claim is None and ev.certificate is None
    assert "budget" in ev.reason and 0 < ev.detail["undecided_volume"] <= 1


def test_large_k_works_from_the_critical_map(tmp_path):
    text = (ROOT / "systems/unicycle.toml").read_text().replace("k = 4\n", "k = 50\n")
    spec = tmp_path / "unicycle_k50.toml"
    spec.write_text(text.replace('name = "unicycle"', 'name = "unicycle_k50"'))
    s = load_system(spec)
    ev = search_morse(s, SearchContext(budget=Budget(200_000, 3600)))
    assert ev.claim == "PROVED", ev.reason
    assert kinds(ev) == ["minimum", "saddle", "saddle", "saddle"]
    env = envelope(s, OID, "PROVED", "interval", ev.certificate, tmp_path)
    assert check_certificate(env, spec.read_bytes(), str(spec)).status == "ACCEPTED"


def test_certificates_are_deterministic():
    s = load_system(ROOT / "systems/beads.toml")  # a fresh System: nothing cached
    a = search_morse(s, SearchContext(budget=Budget(seconds=3600)))
    b = search_morse(load_system(ROOT / "systems/beads.toml"), SearchContext(budget=Budget(seconds=3600)))
    assert canonical_bytes(a.certificate) == canonical_bytes(b.certificate)
    assert a.detail == b.detail
