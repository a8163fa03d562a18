"""navigation.boundary end to end: claims on the paper's systems, kernel acceptance,
tampering, budgets."""

from __future__ import annotations

import copy
from functools import cache
from pathlib import Path

import pytest

from certify.certificates import canonical_bytes, envelope
from certify.engines.interval.bnb import Budget
from certify.kernel import check_certificate
from certify.obligations.declaration import SearchContext
from certify.obligations.navigation import search_boundary
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
OID = "navigation.boundary"


@cache
def run(rel: str):
    s = load_system(ROOT / rel)
    return s, search_boundary(s, SearchContext(budget=Budget(200_000, 3600)))


def kernel(s, claim, body):
    env = envelope(s, OID, claim, "interval", body, ROOT)
    return check_certificate(env, Path(s.spec_path).read_bytes(), s.spec_path)


@pytest.mark.parametrize("rel", ["systems/unicycle.toml", "systems/beads.toml", "systems/torus_interior_maximum.toml",
                                 "systems/failing/sphere_world_small_k.toml"])
def test_boundary_is_proved_and_accepted(rel):
    s, ev = run(rel)
    assert ev.claim == "PROVED", ev.reason
    tags = ev.detail["tags"]
    assert tags.get("b", 0) > 0 and tags.get("n", 0) > 0 and "?" not in tags
    v = kernel(s, "PROVED", ev.certificate)
    assert v.status == "ACCEPTED", v.reason


@pytest.mark.parametrize("tamper", ["n_on_boundary", "n_inside_obstacle", "truncate", "small_domain"])
def test_tampered_boundary_certificates_are_rejected(tamper):
    s, ev = run("systems/unicycle.toml")
    cert = copy.deepcopy(ev.certificate)
    tree = cert["tree"]
    if tamper == "n_on_boundary":
        tree[tree.index("b:0" if "b:0" in tree else "b:1")] = "n"
    elif tamper == "n_inside_obstacle":
        tree[tree.index("o:1")] = "n"  # a leaf inside disk 1 claimed to be inside int B
    elif tamper == "truncate":
        cert["tree"] = tree[:-2]
    elif tamper == "small_domain":
        cert["domain"]["hi"][0] = "4"
    v = kernel(s, "PROVED", cert)
    assert v.status == "REJECTED", v.reason


def test_boundary_budget_is_unknown():
    s = load_system(ROOT / "systems/unicycle.toml")
    ev = search_boundary(s, SearchContext(budget=Budget(max_boxes=50, seconds=3600)))
    assert ev.claim is None and "budget" in ev.reason and ev.detail["undecided_volume"] > 0


def test_boundary_certificate_is_deterministic():
    a = search_boundary(load_system(ROOT / "systems/beads.toml"), SearchContext(budget=Budget(seconds=3600)))
    b = search_boundary(load_system(ROOT / "systems/beads.toml"), SearchContext(budget=Budget(seconds=3600)))
    assert canonical_bytes(a.certificate) == canonical_bytes(b.certificate)
