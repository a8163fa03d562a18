"""The witness a REFUTED verdict shows is the one the kernel checked: read off the certificate's evidence.

For every REFUTED form the bundled failing specs reach, `certify run SPEC --json` shows the point the stored
certificate's evidence names (re-derived here from the evidence and the spec, not from the kernel's code); a
search whose witness differs from its own certificate (wrapped below to say a bogus point) does not get its point
shown; the forms no bundled spec reaches are checked on the kernel's verdict of known certificates.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import pytest

from certify import pipeline
from certify.kernel import check_certificate, check_file
from certify.kernel.checkers import CHECKERS
from certify.system import load_system
from certify.verdict import Verdict, Witness
from tests.conftest import in_project

ROOT = Path(__file__).resolve().parents[2]
FAILING = ROOT / "systems" / "failing"
FIXTURES = Path(__file__).resolve().parent / "fixtures" / "proofs"


def _floats(texts) -> list[float]:
    return [float(Fraction(x)) for x in texts]


def expected(oid: str, ev: dict, spec: dict) -> tuple[list[str], list[str], dict]:
    """(coords, point as exact strings, values the witness must show) that the certificate's evidence names.

    An independent reading of docs/certificates.md: the REFUTED evidence of each form and where its point is."""
    steer, body = spec.get("steering", {}).get("coords", ["s"]), spec["body"].get("coords", [])
    u1_names = ["u1"] if len(steer) == 1 else [f"u1_{i + 1}" for i in range(len(steer))]
    if oid == "structure.decoupled_obstacles":
        return steer + body, ev["point"], {"entry": ev["entry"], "coordinate": ev["coordinate"]}
    if oid == "inputs.decoupled" and "u0" in ev:
        return ["u0_lo", "u0_hi"], ev["u0"], {}
    if oid == "inputs.decoupled":
        return ["u0", *u1_names], ["0", *([ev["u1"]] if isinstance(ev["u1"], str) else ev["u1"])], {}
    if oid == "inputs.full_steering_range":
        name = u1_names[ev.get("coordinate", 0)]
        return [f"{name}_lo", f"{name}_hi"], ev["u1"], {}
    if oid == "inputs.full_driving_range":  # no point: the box U on which delta keeps to one side
        u0, u1 = spec["inputs"]["u0"], spec["inputs"]["u1"]
        boxes = [u0] + ([u1] if not isinstance(u1[0], list) else u1)
        names = [f"{n}_{end}" for n in ["u0", *u1_names] for end in ("lo", "hi")]
        return names, [str(Fraction(str(x))) for pair in boxes for x in pair], {"side": ev["side"],
                                                                                "bound": float(Fraction(ev["bound"]))}
    if oid == "navigation.destination":
        return body, [str(Fraction(str(x))) for x in spec["task"]["destination"]], {"entry": ev["entry"]}
    if oid == "navigation.boundary":
        return body, ev["point"], {}
    if oid == "navigation.morse":
        minima = [z for z in ev["zeros"] if z["index"] == 0]
        assert len(minima) == 1, "these certificates list the one spurious minimum"
        return body, minima[0]["m"], {"index": 0}
    if oid == "contact.complete":
        lo, hi = ev["segment"]["lo"], ev["segment"]["hi"]
        return body, [str((Fraction(a) + Fraction(b)) / 2) for a, b in zip(lo, hi)], {"moving": body[ev["moving"]]}
    if oid == "contact.smooth_cover" and ev["reason"] == "flat":
        if ev["s0"] is not None:
            s0 = ev["s0"]
        else:  # the anchor branch at b; the bundled spec's branches are body coordinates
            s0 = ev["point"][body.index(spec["contact"]["branches"][ev["anchor"]])]
        return steer + body, [s0, *ev["point"]], {"order": ev["order"]}
    if oid == "contact.smooth_cover" and ev["reason"] == "vertical":
        point = list(ev["m"])
        point.insert(ev["vertical"], ev["height"])
        return body, point, {"vertical": body[ev["vertical"]], "yaw": steer[ev["yaw"]]}
    if oid == "plan.drive.realizes":
        return ["v"], [ev["v"]], {}
    if oid == "plan.drive.decrease":
        return steer + body, ev["point"], {}
    if oid in ("plan.steer.decrease", "plan.done.decrease"):
        target = "n" if oid == "plan.done.decrease" else "z(b)"
        return [f"{s} - {target}" for s in steer], [ev["w"]] if isinstance(ev["w"], str) else ev["w"], {}
    raise AssertionError(f"no expected witness for {oid} ({sorted(ev)})")


def _same(witness: dict, coords, point, values) -> None:
    assert witness["coords"] == coords, witness
    assert witness["point"] == _floats(point), (witness["point"], point)
    for key, value in values.items():
        assert witness["values"][key] == value, (key, witness["values"])


CASES = [
    ("heading_obstacle", "structure.decoupled_obstacles"),
    ("coupled_inputs", "inputs.decoupled"),
    ("steering_excludes_zero", "inputs.full_steering_range"),
    ("delta_squared", "inputs.full_driving_range"),
    ("delta_squared", "plan.drive.realizes"),
    ("delta_squared", "plan.drive.decrease"),
    ("steering_excludes_zero", "plan.steer.decrease"),
    ("steering_excludes_zero", "plan.done.decrease"),
    ("sphere_world_small_k", "navigation.morse"),
    ("beads_spurious_minimum", "navigation.morse"),
    ("beads_flat_gripper", "contact.smooth_cover"),
    ("room3d", "contact.smooth_cover"),  # the vertical form
    pytest.param("necklace3_whole_free_space", "navigation.morse", marks=pytest.mark.slow),  # about 16 s
]


@pytest.mark.parametrize("name, oid", CASES)
def test_the_json_witness_is_the_certificates(name, oid, cli, tmp_path):
    spec_path = in_project(tmp_path, FAILING / f"{name}.toml")
    run = cli("run", spec_path, "--json", "--only", oid, "--proofs", tmp_path / "proofs")
    assert run.exception is None, run.exception
    item = json.loads(run.stdout)["systems"][0]["obligations"][0]
    assert item["verdict"] == "REFUTED" and run.exit_code == 1, item["detail"]
    cert = json.loads(Path(item["certificate"]).read_bytes())
    assert cert["verdict"] == "REFUTED" and check_file(item["certificate"]).verdict == "REFUTED"
    coords, point, values = expected(oid, cert["evidence"], tomllib.loads(spec_path.read_text()))
    _same(item["witness"], coords, point, values)
    # the bundled searches' own witnesses agree with their certificates, so their reasons are shown
    assert "is not the certificate's" not in item["detail"], item["detail"]


def _bogus_searches(monkeypatch) -> None:
    """Every search and sampling pass says a witness one unit off the point its certificate holds."""
    real = pipeline.resolve

    def resolve(dotted):
        search = real(dotted)

        def lying(system, ctx):
            ev = search(system, ctx)
            if ev.witness is None:
                return ev
            bogus = tuple(x + 1.0 for x in ev.witness.point)
            return replace(ev, witness=replace(ev.witness, point=bogus), reason=f"a point at {bogus}")
        return lying

    monkeypatch.setattr(pipeline, "resolve", resolve)


@pytest.mark.parametrize("name, oid", [
    ("heading_obstacle", "structure.decoupled_obstacles"),  # an exact search
    ("sphere_world_small_k", "navigation.morse"),            # a Krawczyk box
    ("delta_squared", "plan.drive.decrease"),                # a sampling pass's certificate
])
def test_a_search_whose_witness_is_not_its_certificates_is_not_shown(name, oid, monkeypatch, tmp_path):
    _bogus_searches(monkeypatch)
    spec_path = in_project(tmp_path, FAILING / f"{name}.toml")
    system = load_system(spec_path)
    results = pipeline.run_system(system, pipeline.RunOptions(proofs=tmp_path / "proofs", only=(oid,)))
    result = results[0]
    assert result.verdict is Verdict.REFUTED, result.detail
    cert = json.loads(Path(result.certificate).read_bytes())
    coords, point, values = expected(oid, cert["evidence"], tomllib.loads(spec_path.read_text()))
    shown = pipeline.to_json(system, results)["obligations"][0]["witness"]
    _same(shown, coords, point, values)
    assert list(result.witness.point) == _floats(point)
    assert "a point at" not in result.detail and "is not the certificate's" in result.detail, result.detail


def _fixture(path: Path) -> tuple[dict, bytes]:
    cert = json.loads(path.read_bytes())
    return cert, (FIXTURES.parent / cert["spec_path"]).read_bytes()


@pytest.mark.parametrize("path", sorted(p for p in FIXTURES.rglob("*.json")
                                        if json.loads(p.read_bytes())["verdict"] == "REFUTED"), ids=lambda p: p.stem)
def test_the_kernel_witness_of_a_fixture_refutation_is_its_evidence(path):
    cert, spec_bytes = _fixture(path)
    verdict = check_file(path)
    assert verdict.status == "ACCEPTED" and verdict.verdict == "REFUTED", verdict.reason
    coords, point, values = expected(cert["obligation"], cert["evidence"], tomllib.loads(spec_bytes.decode()))
    assert list(verdict.witness.coords) == coords and list(verdict.witness.point) == [str(Fraction(x)) for x in point]
    assert all(dict(verdict.witness.values)[k] == v for k, v in values.items()), verdict.witness.values


def _certificate(spec: bytes, obligation: str, method: str, evidence: dict, system: str) -> dict:
    return {"format": 1, "certify_version": "0.1.0", "system": system, "spec_path": "systems/x.toml",
            "spec_sha256": hashlib.sha256(spec).hexdigest(), "obligation": obligation, "method": method,
            "verdict": "REFUTED", "evidence": evidence}


def test_the_u0_form_shows_the_interval_u0():
    text = (ROOT / "systems" / "unicycle.toml").read_text()
    assert "u0 = [-1.0, 1.0]" in text
    spec = text.replace("u0 = [-1.0, 1.0]", "u0 = [0.5, 1.0]", 1).encode()
    evidence = {"u0": ["1/2", "1"]}
    verdict = check_certificate(_certificate(spec, "inputs.decoupled", "exact", evidence, "unicycle"), spec)
    assert verdict.status == "ACCEPTED", verdict.reason
    w = verdict.witness
    assert (w.kind, w.coords, w.point) == ("zero_not_in_U0", ("u0_lo", "u0_hi"), ("1/2", "1"))


def test_a_stuck_segment_shows_its_midpoint():
    from tests.conformance.test_refutation_in_b import STUCK, _spec

    spec = _spec("[[-2, 7], [-2, 2]]")
    verdict = check_certificate(_certificate(spec, "contact.complete", "interval", STUCK, "one_disk"), spec)
    assert verdict.status == "ACCEPTED", verdict.reason
    coords, point, values = expected("contact.complete", STUCK, tomllib.loads(spec.decode()))
    w = verdict.witness
    assert list(w.coords) == coords and list(w.point) == point and w.radius == "9/10", w
    assert dict(w.values)["moving"] == "x"


def test_a_sampled_boundary_refutation_shows_the_certificates_point(tmp_path):
    from tests.conformance.test_soundness_gaps import _run, _spec, _write

    path = _write(tmp_path, "neg", _spec("gamma_negative"))
    result = _run(path, "navigation.boundary")["navigation.boundary"]
    assert result.verdict is Verdict.REFUTED, result.detail
    cert = json.loads(Path(result.certificate).read_bytes())
    coords, point, _ = expected("navigation.boundary", cert["evidence"], tomllib.loads(path.read_text()))
    assert list(result.witness.coords) == coords and list(result.witness.point) == _floats(point)
    assert result.witness.kind == "gamma_negative" and result.witness.values["gamma"] < 0


def test_a_refutation_checker_that_names_no_witness_is_rejected(monkeypatch):
    path = FIXTURES / "badplane" / "inputs.decoupled.json"
    real = CHECKERS["inputs.decoupled", "exact"]
    assert check_file(path).status == "ACCEPTED"
    monkeypatch.setitem(CHECKERS, ("inputs.decoupled", "exact"), lambda cert, spec: real(cert, spec).summary)
    verdict = check_file(path)
    assert verdict.status == "REJECTED" and "witness" in verdict.reason, verdict.reason


def test_witness_of_the_result_is_the_kernels_as_floats():
    from certify.kernel.witness import refutation
    from certify.refuted import agrees, certified

    witnessed = refutation("s", "minimum", ("x", "y"), (Fraction(1, 3), Fraction(-2)), Fraction(1, 100)).witness
    assert certified(witnessed) == Witness((1 / 3, -2.0), ("x", "y"), "minimum", {})
    assert agrees(Witness((1 / 3 + 0.009, -2.0), ("x", "y"), "minimum"), witnessed)
    assert not agrees(Witness((1 / 3 + 0.02, -2.0), ("x", "y"), "minimum"), witnessed)
    assert not agrees(Witness((1 / 3,), ("x",), "minimum"), witnessed)  # a certified coordinate left out
    assert not agrees(None, witnessed)
