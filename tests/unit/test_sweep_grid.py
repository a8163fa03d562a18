"""certify sweep: grid keys and values, the generated spec files, the error contract, the local verdict assembly."""

from __future__ import annotations

import json
import shutil
import tomllib
from pathlib import Path

import pytest

from certify.sweep.grid import GridError, axes_from_file, axis_from_option, parse_path, variants
from tests.conftest import PAPER, invoke

EXACT = ("structure.decoupled_obstacles", "inputs.full_steering_range", "navigation.destination", "brockett.obstruction")


@pytest.fixture
def project(tmp_path) -> Path:
    (tmp_path / "systems").mkdir()
    shutil.copy(PAPER["unicycle"], tmp_path / "systems" / "unicycle.toml")
    return tmp_path


def _sweep(project: Path, *args: str):
    only = [a for oid in EXACT for a in ("--only", oid)]
    return invoke("sweep", project / "systems" / "unicycle.toml", "--proofs", project / "proofs", "--workers", "1",
                  *only, *args)


def test_paths_with_tables_sub_tables_and_list_entries():
    assert parse_path("navigation.k", "x") == ("navigation", "k")
    assert parse_path("body.sphere_world.disks[1].radius", "x") == ("body", "sphere_world", "disks", 1, "radius")
    assert parse_path("task.destination[0]", "x") == ("task", "destination", 0)
    for bad in ("k", "navigation..k", "navigation.k[x]", "a b.c", "system.name", "[0].k"):
        with pytest.raises(GridError):
            parse_path(bad, "--grid")


def test_values_are_toml_values_never_python():
    assert axis_from_option("navigation.k=2,4,8").values == (2, 4, 8)
    assert axis_from_option("task.destination=[3.5, 0.0], [3.0, 0.5]").values == ([3.5, 0.0], [3.0, 0.5])
    assert axis_from_option("system.description='a', \"b\"").values == ("a", "b")
    for bad in ("navigation.k", "navigation.k=", "navigation.k=__import__('os')", "navigation.k=2,,3"):
        with pytest.raises(GridError, match="--grid"):
            axis_from_option(bad)


def test_grid_file(tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text('[grid]\n"navigation.k" = [2, 4]\n"constants.rho" = [0.4]\n')
    assert [(a.key, a.values) for a in axes_from_file(str(path))] == [("navigation.k", (2, 4)),
                                                                      ("constants.rho", (0.4,))]
    path.write_text('[grid]\n"navigation.k" = 2\n')
    with pytest.raises(GridError, match="non-empty list"):
        axes_from_file(str(path))
    path.write_text('[other]\n"navigation.k" = [2]\n')
    with pytest.raises(GridError, match=r"\[grid\]"):
        axes_from_file(str(path))


def test_variants_are_the_product_last_axis_fastest():
    text = PAPER["unicycle"].read_text()
    axes = [axis_from_option("navigation.k=2,4"), axis_from_option("body.sphere_world.disks[0].radius=0.9,1.0,1.1")]
    out = variants("systems/unicycle.toml", text, axes)
    assert [v.name for v in out] == [f"unicycle-{i}" for i in range(6)]
    data = [tomllib.loads(v.text) for v in out]
    assert [(d["navigation"]["k"], d["body"]["sphere_world"]["disks"][0]["radius"]) for d in data] == [
        (2, 0.9), (2, 1.0), (2, 1.1), (4, 0.9), (4, 1.0), (4, 1.1)]
    base = tomllib.loads(text)
    for d in data:  # nothing else changes
        d["navigation"]["k"] = base["navigation"]["k"]
        d["body"]["sphere_world"]["disks"][0]["radius"] = 1.0
        d["system"]["name"] = "unicycle"
        assert d == base


@pytest.mark.parametrize("option, words", [
    ("constants.rho=0.4", ["--grid constants.rho=0.4", "has no constants"]),
    ("body.sphere_world.disks[7].radius=1.0", ["disks[7]", "a list of 3"]),
    ("navigation.k='a',2", ["navigation.k is a number", "'a'"]),
    ("navigation.k=a,b", ["--grid navigation.k=a,b", "not a comma-separated list of TOML values"]),
    ("navigation.k=0,2", ["--grid navigation.k=0,2", "navigation", "k=0"]),
    ("navigation.kk=2", ["--grid navigation.kk=2", "kk"]),
    ("navigation.k=2.5", ["--grid navigation.k=2.5", "k=2.5"]),
    ("system.name=x", ["[system] name cannot be swept"]),
])
def test_bad_grid_is_exit_2_naming_key_and_value_nothing_written(project, option, words):
    run = _sweep(project, "--grid", option)
    assert run.exit_code == 2, run.stderr
    assert run.exception is None and "Traceback" not in run.stderr
    assert run.stderr.count("\n") == 1 and run.stderr.startswith("certify: ")
    for word in words:
        assert word in run.stderr
    assert not (project / "proofs").exists() and not (project / "sweeps").exists()


def test_a_spec_outside_the_project_and_a_bad_name_are_refused(project, tmp_path_factory):
    outside = tmp_path_factory.mktemp("elsewhere") / "proofs"
    run = invoke("sweep", project / "systems" / "unicycle.toml", "--proofs", outside)  # in place: must be inside
    assert run.exit_code == 2 and "outside" in run.stderr
    run = invoke("sweep", project / "systems" / "unicycle.toml", "--proofs", outside, "--grid", "navigation.k=4",
                 "--only", "navigation.destination", "--workers", "1")  # a variant is written inside the project
    assert run.exit_code == 0, run.stderr
    assert (outside.parent / "sweeps" / "unicycle" / "unicycle-0.toml").is_file()
    assert _sweep(project, "--name", "Bad Name").exit_code == 2
    (project / "systems" / "copy.toml").write_bytes((project / "systems" / "unicycle.toml").read_bytes())
    run = _sweep(project, project / "systems" / "copy.toml", "--grid", "navigation.k=4")  # both named unicycle
    assert run.exit_code == 2 and "'unicycle-0'" in run.stderr
    run = _sweep(project, "--scheduler", "tcp://127.0.0.1:1")
    assert run.exit_code == 2 and "needs --executor dask" in run.stderr


def test_grid_sweep_writes_specs_certificates_and_summary(project):
    run = _sweep(project, "--grid", "navigation.k=2,4", "--json", "--reproducible")
    assert run.exit_code == 0, run.stderr
    summary = json.loads(run.stdout)
    assert [(i["system"], i["params"], i["exit_code"]) for i in summary["items"]] == [
        ("unicycle-0", {"navigation.k": 2}, 0), ("unicycle-1", {"navigation.k": 4}, 0)]
    folder = project / "sweeps" / "unicycle"
    assert json.loads((folder / "sweep.json").read_text()) == summary
    assert "unicycle-1" in (folder / "sweep.html").read_text()
    for item in summary["items"]:
        assert item["spec"] == f"sweeps/unicycle/{item['system']}.toml"
        for o in item["obligations"]:
            assert o["verdict"] == "PROVED"
            assert json.loads(Path(o["certificate"]).read_text())["spec_path"] == item["spec"]
    assert invoke("check", project / "proofs").exit_code == 0


def test_a_set_of_specs_without_grid_uses_them_in_place(project):
    shutil.copy(PAPER["beads"], project / "systems" / "beads.toml")
    only = [a for oid in EXACT for a in ("--only", oid)]
    run = invoke("sweep", project / "systems" / "unicycle.toml", project / "systems" / "beads.toml", "--proofs",
                 project / "proofs", "--workers", "1", "--json", *only)
    assert run.exit_code == 0, run.stderr
    summary = json.loads(run.stdout)
    assert summary["name"] == "sweep" and [i["spec"] for i in summary["items"]] == [
        "systems/unicycle.toml", "systems/beads.toml"]
    assert (project / "proofs" / "beads" / "navigation.destination.json").is_file()


# the verdict is assembled here: a worker's claim counts only through a certificate the local kernel accepts

def _worker_output(project):
    from certify.sweep import prepare
    from certify.sweep.items import Item, run_item

    plan = prepare([str(project / "systems" / "unicycle.toml")], [], project / "proofs", None)
    entry = plan.entries[0]
    item = Item("systems/unicycle.toml", entry.spec.read_bytes(), 512, 0, 60.0, 1000, EXACT)
    return entry.system, run_item(item)


def _assemble(project, system, output):
    from certify.sweep.assemble import assemble

    return {r["id"]: r for r in assemble(system, "systems/unicycle.toml", output, project / "proofs", EXACT)}


def test_honest_worker_output_is_proved(project):
    system, output = _worker_output(project)
    rows = _assemble(project, system, output)
    assert {r["verdict"] for r in rows.values()} == {"PROVED"}


def test_tampered_missing_or_misplaced_certificates_are_unknown(project):
    system, output = _worker_output(project)
    oid = "brockett.obstruction"
    for tamper in (lambda c: c["evidence"].update(tree=[]),            # a leaf dropped
                   lambda c: c["evidence"].update(v=["0", "0"]),       # a number changed
                   lambda c: c.update(verdict="REFUTED")):             # the claim flipped
        cert = json.loads(output["certificates"][oid])
        tamper(cert)
        tampered = dict(output, certificates=dict(output["certificates"], **{oid: json.dumps(cert).encode()}))
        rows = _assemble(project, system, tampered)
        assert rows[oid]["verdict"] == "UNKNOWN" and "not counted" in rows[oid]["detail"]
        assert not (project / "proofs" / "unicycle" / f"{oid}.json").exists()
        assert rows["navigation.destination"]["verdict"] == "PROVED"

    oid = "navigation.destination"
    dropped = dict(output, certificates={k: v for k, v in output["certificates"].items() if k != oid})
    rows = _assemble(project, system, dropped)
    assert rows[oid]["verdict"] == "UNKNOWN" and "without a certificate" in rows[oid]["detail"]

    swapped = dict(output, certificates=dict(output["certificates"]))
    swapped["certificates"][oid] = output["certificates"]["structure.decoupled_obstacles"]
    rows = _assemble(project, system, swapped)
    assert rows[oid]["verdict"] == "UNKNOWN"

    garbage = dict(output, certificates=dict(output["certificates"], **{oid: b"\xff not json"}))
    assert _assemble(project, system, garbage)[oid]["verdict"] == "UNKNOWN"


def test_a_lost_worker_is_unknown_for_its_item_only(project):
    from certify.sweep.executors import _output

    class Dead:
        def result(self):
            raise MemoryError("worker killed")

    system, _ = _worker_output(project)
    rows = _assemble(project, system, _output(Dead()))
    assert {r["verdict"] for r in rows.values()} == {"UNKNOWN"}
    assert all("the worker failed (MemoryError: worker killed)" in r["detail"] for r in rows.values())
