"""One declaration per obligation, one kernel checker per (obligation, method): the two sides must agree.

Adding an obligation means a declaration in its family module plus a kernel checker (docs/adding-an-obligation.md);
each test here fails when either side is missing or names something that is not there.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from certify.kernel.checkers import CHECKERS
from certify.obligations.declaration import resolve
from certify.obligations.registry import IDS, OBLIGATIONS
from certify.spec.schema import SPHERE_WORLD_KEYS, TABLES

ROOT = Path(__file__).resolve().parents[2]
ADHOC = {"sos.nonnegative", "sos.lower_bound"}  # `certify sos` claims: kernel-only, no obligation of a system


def test_the_registry_and_the_kernel_table_hold_the_same_pairs():
    declared = {(o.id, p.method) for o in OBLIGATIONS.values() for p in o.provers}
    kernel = {pair for pair in CHECKERS if pair[0] not in ADHOC}
    assert declared == kernel, (sorted(declared - kernel), sorted(kernel - declared))


def test_the_ids_in_the_papers_order_then_the_closed_loop():
    assert IDS == ("structure.decoupled_obstacles", "inputs.decoupled", "inputs.full_steering_range",
                   "inputs.full_driving_range", "navigation.destination", "navigation.boundary",
                   "navigation.morse", "contact.complete", "contact.smooth_cover", "plan.drive.realizes",
                   "plan.drive.decrease", "plan.steer.decrease", "plan.done.decrease", "brockett.obstruction",
                   "automaton.progress")
    assert len(set(IDS)) == len(IDS)


@pytest.mark.parametrize("oid", IDS)
def test_every_declared_search_resolves_and_is_named_search_or_falsify(oid):
    declared = OBLIGATIONS[oid]
    assert declared.provers, oid
    for prover in declared.provers:
        assert prover.search.partition(":")[2].startswith("search_"), prover.search
        assert callable(resolve(prover.search))
    if declared.falsifier is not None:
        assert declared.falsifier.partition(":")[2].startswith("falsify_")
        assert callable(resolve(declared.falsifier))


@pytest.mark.parametrize("oid", IDS)
def test_every_declared_spec_place_exists_in_the_schema(oid):
    for table, key in OBLIGATIONS[oid].places:
        if table == "body.sphere_world":
            assert key is None or key in SPHERE_WORLD_KEYS
            continue
        assert table in TABLES, (oid, table)
        assert key is None or key in TABLES[table], (oid, table, key)


def test_a_misspelt_search_does_not_resolve():
    with pytest.raises(AttributeError):
        resolve("certify.obligations.navigation:search_mors")
    with pytest.raises(ModuleNotFoundError):
        resolve("certify.obligations.navigatio:search_morse")


def test_every_kernel_checker_is_in_the_kernel_and_named_check():
    for (oid, method), fn in CHECKERS.items():
        assert fn.__module__.startswith("certify.kernel."), (oid, method, fn.__module__)
        assert fn.__name__.startswith("check_"), fn.__name__


def test_the_engines_define_no_check_functions():
    # searching and checking never share a name: check_* lives in the kernel only
    offenders = []
    for path in (ROOT / "certify").rglob("*.py"):
        if "kernel" in path.parts:
            continue
        for line in path.read_text().splitlines():
            if line.startswith("def check_") and path.parent.name in ("obligations", "engines"):
                offenders.append(f"{path.relative_to(ROOT)}: {line}")
    assert not offenders, offenders


@pytest.mark.parametrize("oid", IDS)
def test_the_certificate_docs_describe_every_obligation(oid):
    assert f"`{oid}`" in (ROOT / "docs" / "certificates.md").read_text()
