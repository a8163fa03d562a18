"""automaton.progress grown in pieces (certify run --executor / --workers): the subtrees below a frontier of boxes
grown elsewhere and grafted give the tree of the in-process search, byte for byte; a piece that lowers phi_top,
stops or fails sends the search back to the in-process tree; a Dask LocalCluster of two workers and the local
process pool give the certificate and the JSON of the in-process run.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import certify.obligations.progress as progress
from certify.api import load_spec
from certify.obligations.declaration import SearchContext
from tests.conformance.test_progress import ONE_DISK
from tests.conftest import invoke


@pytest.fixture(scope="module")
def spec(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("pieces") / "one_disk.toml"
    path.write_text(ONE_DISK)
    return path


@pytest.fixture(scope="module")
def serial(spec):
    ev = progress.search_progress(load_spec(spec))
    assert ev.claim == "PROVED", ev.reason
    return ev


def _here(fn, payloads):
    return [fn(p) for p in payloads]


def test_pieces_grafted_here_give_the_serial_tree(spec, serial):
    seen = []

    def recording(fn, payloads):
        seen.extend(payloads)
        return _here(fn, payloads)

    ev = progress.search_progress(load_spec(spec), SearchContext(map=recording))
    assert len(seen) >= progress.PIECES  # the frontier was sent out, not grown here
    assert ev.certificate == serial.certificate and ev.detail == serial.detail


@pytest.mark.parametrize("change", ["lowered", "stopped", "raises", "too_many"])
def test_a_piece_that_cannot_be_grafted_sends_the_search_home(spec, serial, change):
    def broken(fn, payloads):
        out = _here(fn, payloads)
        out[0].update(tags=["o:0"], values=[])  # grafted, this would change the certificate
        if change == "raises":
            raise RuntimeError("a worker was lost")
        if change == "lowered":
            out[0]["lowered"] = True
        elif change == "stopped":
            out[-1]["stopped"] = "time cap (1 s) reached"
        else:
            out[0]["nodes"] = progress.MAX_NODES
        return out

    ev = progress.search_progress(load_spec(spec), SearchContext(map=broken))
    assert ev.certificate == serial.certificate and ev.detail == serial.detail


def _project(tmp: Path, spec: Path) -> Path:
    (tmp / "systems").mkdir(parents=True)
    shutil.copy(spec, tmp / "systems" / "one_disk.toml")
    return tmp


def _run(project: Path, *args) -> tuple[dict, bytes]:
    run = invoke("run", project / "systems" / "one_disk.toml", "--only", "automaton.progress", "--proofs",
                 project / "proofs", "--json", "--reproducible", *args)
    assert run.exit_code == 0, run.stderr
    out = json.loads(run.stdout)
    cert = (project / "proofs" / out["system"] / "automaton.progress.json").read_bytes()
    return {o["id"]: (o["verdict"], o["detail"]) for o in out["obligations"]}, cert


def test_local_pool_and_dask_give_the_in_process_certificate(tmp_path, spec):
    distributed = pytest.importorskip("distributed")
    here = _run(_project(tmp_path / "here", spec))
    assert here[0]["automaton.progress"][0] == "PROVED"
    assert _run(_project(tmp_path / "pool", spec), "--workers", "2") == here
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, memory_limit="1GiB",
                                       dashboard_address=None)
    try:
        there = _run(_project(tmp_path / "dask", spec), "--executor", "dask", "--scheduler", cluster.scheduler_address)
    finally:
        cluster.close()
    assert there == here


def test_a_scheduler_without_the_dask_executor_is_a_usage_error(tmp_path, spec):
    project = _project(tmp_path, spec)
    run = invoke("run", project / "systems" / "one_disk.toml", "--proofs", project / "proofs",
                 "--scheduler", "tcp://127.0.0.1:9")
    assert run.exit_code == 2 and "--scheduler tcp://127.0.0.1:9: needs --executor dask" in run.stderr
    assert not (project / "proofs").exists()
