"""certify sweep on a Dask LocalCluster of two worker processes: the verdicts and certificate bytes of the in-process run.

Three small specs (the unicycle at two values of k, and a spec whose steering range
excludes 0, REFUTED) on cheap obligations; the cluster's workers import certify themselves,
as the workers of a real scheduler do.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from tests.conftest import FAILING, PAPER, invoke

distributed = pytest.importorskip("distributed")

CHEAP = ("structure.decoupled_obstacles", "inputs.full_steering_range", "navigation.destination",
         "brockett.obstruction")


def _project(tmp: Path) -> Path:
    (tmp / "systems").mkdir(parents=True)
    shutil.copy(PAPER["unicycle"], tmp / "systems" / "unicycle.toml")
    shutil.copy(FAILING / "steering_excludes_zero.toml", tmp / "systems" / "steering_excludes_zero.toml")
    return tmp


def _run(project: Path, *args: str) -> tuple[dict, dict[str, bytes]]:
    only = [a for oid in CHEAP for a in ("--only", oid)]
    for spec in ("unicycle.toml", "steering_excludes_zero.toml"):
        grid = ("--grid", "navigation.k=3,4") if spec == "unicycle.toml" else ("--grid", "navigation.k=4")
        run = invoke("sweep", project / "systems" / spec, "--proofs", project / "proofs", "--json", "--reproducible",
                     *grid, *only, *args)
        assert run.exit_code in (0, 1), run.stderr
    summary = {}
    for folder in sorted((project / "sweeps").iterdir()):
        for item in json.loads((folder / "sweep.json").read_text())["items"]:
            summary[item["system"]] = {o["id"]: o["verdict"] for o in item["obligations"]}
    certs = {p.relative_to(project).as_posix(): p.read_bytes() for p in sorted((project / "proofs").rglob("*.json"))}
    return summary, certs


def test_local_cluster_gives_the_in_process_verdicts_and_bytes(tmp_path):
    here, here_certs = _run(_project(tmp_path / "in_process"), "--workers", "1")
    assert set(here) == {"unicycle-0", "unicycle-1", "steering-excludes-zero-0"}
    assert here["steering-excludes-zero-0"]["inputs.full_steering_range"] == "REFUTED"
    assert set(here["unicycle-1"].values()) == {"PROVED"}
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, memory_limit="1GiB",
                                       dashboard_address=None)
    try:
        there, there_certs = _run(_project(tmp_path / "dask"), "--executor", "dask", "--scheduler",
                                  cluster.scheduler_address)
    finally:
        cluster.close()
    assert there == here
    assert there_certs == here_certs and len(here_certs) >= 10


def test_local_process_pool_gives_the_in_process_verdicts_and_bytes(tmp_path):
    here, here_certs = _run(_project(tmp_path / "in_process"), "--workers", "1")
    pool, pool_certs = _run(_project(tmp_path / "pool"), "--workers", "2")
    assert pool == here and pool_certs == here_certs


def test_bad_or_unreachable_scheduler_is_a_usage_error(tmp_path):
    from certify.sweep.executors import Executor, ExecutorError

    project = _project(tmp_path)
    run = invoke("sweep", project / "systems" / "unicycle.toml", "--proofs", project / "proofs", "--only",
                 "navigation.destination", "--executor", "dask", "--scheduler", "nonsense://x:1", "--grid", "navigation.k=3")
    assert run.exit_code == 2 and "--scheduler nonsense://x:1: cannot reach a Dask scheduler" in run.stderr
    assert run.stderr.count("\n") == 1 and not (project / "proofs").exists() and not (project / "sweeps").exists()
    with pytest.raises(ExecutorError, match="cannot reach"):  # nothing listens on port 9 (discard)
        Executor("dask", 1, "tcp://127.0.0.1:9", connect_seconds=1.0).__enter__()
