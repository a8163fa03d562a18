"""Every fact a verdict rests on is read or checked by the kernel, and every verdict can be replayed.

One class of false PROVED (or missing REFUTED) per test, each with a spec of its own; the truth of each
claim is argued in the spec's comment and, where it is numeric, checked independently (scipy / numpy).
"""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from certify import pipeline
from certify.kernel import canonical_bytes, check_certificate, check_file
from certify.kernel.plans import poly_range
from certify.spec import SpecError
from certify.system import load_system
from certify.verdict import Verdict

SPECS = Path(__file__).resolve().parent / "soundness"


def _write(tmp_path: Path, name: str, text: str) -> Path:
    (tmp_path / "systems").mkdir(exist_ok=True)
    path = tmp_path / "systems" / f"{name}.toml"
    path.write_text(text)
    return path


def _run(path: Path, *only: str, samples: int = 2048):
    system = load_system(path)
    opts = pipeline.RunOptions(samples=samples, proofs=path.parent.parent / "proofs", only=only, seconds=120.0)
    return {r.id: r for r in pipeline.run_system(system, opts)}


def _replayed(result):
    """The stored certificate of a verdict, re-checked from its file: the kernel's claim."""
    assert result.certificate, f"{result.id}: {result.verdict} without a certificate"
    verdict = check_file(result.certificate)
    assert verdict.status == "ACCEPTED", verdict.reason
    return verdict.verdict


def _spec(name: str, **replace) -> str:
    text = (SPECS / f"{name}.toml").read_text()
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


# -- 1. steering bounds are read: probes, branch points and witnesses lie in S ----------------------------


def test_contact_from_headings_outside_S_is_refuted_not_proved(tmp_path):
    # on S = [-1/2, 1/2] the body moves along x only (bump(2 - s) = 0 for s <= 1): pi = D_x phi vanishes on
    # the curve D_x phi = 0, where D_y phi != 0; probe headings on the whole circle would "prove" contact
    path = _write(tmp_path, "sbounds", _spec("steering_interval"))
    result = _run(path, "contact.complete")["contact.complete"]
    assert result.verdict is Verdict.REFUTED, result.detail
    assert _replayed(result) == "REFUTED"
    x, y = result.witness.point
    system = load_system(path)
    g = system.numeric.g(np.array([[x], [y]]))[:, 0]
    assert abs(g[0]) < 1e-6 * abs(g[1]) and abs(g[1]) > 0  # independent: D_x phi = 0, dphi != 0 there


def test_a_probe_heading_outside_S_is_rejected_by_the_kernel(tmp_path):
    path = _write(tmp_path, "sbounds", _spec("steering_interval"))
    cert = {"format": 1, "certify_version": "0.1.0", "system": "sbounds", "spec_path": "systems/sbounds.toml",
            "spec_sha256": load_system(path).spec_sha256, "obligation": "contact.complete", "verdict": "PROVED",
            "method": "interval", "evidence": {"probes": [{"s": "0"}, {"s": "3"}], "kappa2": "1/100",
                                               "domain": None, "tree": ["p"]}}
    verdict = check_certificate(cert, path.read_bytes())
    assert verdict.status == "REJECTED" and "not in S" in verdict.reason
    # the same form on a circle of headings (where c must be periodic) is a valid certificate
    circle = path.read_text().replace('space = "interval"\nbounds = [[-0.5, 0.5]]', 'space = "circle"').replace(
        'c = ["1", "bump(2 - s)"]', 'c = ["cos(s)", "sin(s)"]')
    (tmp_path / "systems/sbounds.toml").write_text(circle)
    cert["evidence"]["probes"] = [{"s": "0"}, {"s": "3/2"}]
    cert["spec_sha256"] = load_system(tmp_path / "systems/sbounds.toml").spec_sha256
    assert check_certificate(cert, circle.encode()).status == "ACCEPTED"


def test_a_nest_outside_S_is_unreadable_for_the_kernel(tmp_path):
    from certify.kernel.spec import SpecError as KernelSpecError
    from certify.kernel.spec import read_spec

    text = _spec("steering_interval", **{"nest = [0.0]": "nest = [2.0]"})
    with pytest.raises(KernelSpecError, match="nest"):
        read_spec(text.encode())


# -- 2. [body] bounds must hold B ------------------------------------------------------------------------


def test_bounds_that_cut_the_free_space_are_a_spec_error(tmp_path):
    path = _write(tmp_path, "cut", _spec("bounds_cut"))
    with pytest.raises(SpecError) as err:
        load_system(path)
    assert "bounds" in str(err.value) and "cuts the free space" in str(err.value)


def test_the_kernel_rejects_certificates_over_bounds_that_cut_B(tmp_path, monkeypatch):
    # build the system past the loader's check: the kernel must still refuse what the engine proves there
    import certify.system as system_module

    monkeypatch.setattr(system_module, "check_bounds_faces", lambda system: None)
    path = _write(tmp_path, "cut", _spec("bounds_cut"))
    results = _run(path, "navigation.boundary", "navigation.morse")  # contact.complete holds for every b here
    for oid, result in results.items():
        assert result.verdict is not Verdict.PROVED, (oid, result.detail)
        assert "[body] bounds" in result.detail or result.verdict is Verdict.REFUTED, (oid, result.detail)


def test_bounds_that_hold_B_still_prove(tmp_path):
    path = _write(tmp_path, "held", _spec("bounds_cut", **{"bounds = [[-4.5, 2.0], [-4.5, 4.5]]":
                                                             "bounds = [[-4.5, 4.5], [-4.5, 4.5]]"}))
    result = _run(path, "navigation.boundary")["navigation.boundary"]
    assert result.verdict is Verdict.PROVED, result.detail
    assert _replayed(result) == "PROVED"


# -- 3. chi: computed in R^n, declared values never refute phi ----------------------------------------------


def test_a_wrong_declared_chi_is_named_and_does_not_refute_phi(tmp_path):
    # the bead torus of systems/beads.toml has chi = 0; declaring 1 is a spec mistake, not a false phi
    text = (Path(__file__).resolve().parents[2] / "systems/beads.toml").read_text()
    assert "euler_characteristic" not in text or "euler_characteristic = 0" in text
    text = text.replace("euler_characteristic = 0", "euler_characteristic = 1") if "euler_characteristic = 0" in \
        text else text.replace("[navigation]\n", "[navigation]\neuler_characteristic = 1\n")
    path = _write(tmp_path, "beads", text)
    result = _run(path, "navigation.morse")["navigation.morse"]
    assert result.verdict is Verdict.PROVED, result.detail
    assert "euler_characteristic = 1 is wrong" in result.detail
    assert result.facts["euler_characteristic_contradiction"] == {"declared": 1, "certified": 0}
    assert _replayed(result) == "PROVED"


def test_a_declared_chi_that_differs_from_the_sphere_worlds_is_a_spec_error(tmp_path):
    text = (Path(__file__).resolve().parents[2] / "systems/unicycle.toml").read_text()
    path = _write(tmp_path, "unicycle", text.replace("[navigation]\n", "[navigation]\neuler_characteristic = 0\n"))
    with pytest.raises(SpecError, match="euler_characteristic"):
        load_system(path)
    from certify.kernel.spec import SpecError as KernelSpecError
    from certify.kernel.spec import read_spec

    with pytest.raises(KernelSpecError, match="euler_characteristic"):
        read_spec(path.read_bytes())


@pytest.mark.parametrize("n, holes, chi", [(2, 3, -2), (3, 1, 2), (3, 2, 3), (1, 2, 3)])
def test_chi_of_a_ball_with_ball_holes(n, holes, chi):
    from certify.kernel.spec import SphereWorld, sphere_chi

    disks = tuple(((Fraction(3 * i - 3), *([Fraction(0)] * (n - 1))), Fraction(1, 2)) for i in range(holes))
    world = SphereWorld((Fraction(0),) * n, Fraction(10), disks, Fraction(0))
    assert sphere_chi(world) == chi == 1 + (-1) ** (n - 1) * holes


def _critical_points(system, starts: int = 400):
    """Independent ground truth: multi-start scipy root finding of N = k beta grad(gamma) - gamma grad(beta) in
    int B (its zeros are d and the critical points of phi), the index from the inertia of a central-difference
    Jacobian of N (a positive multiple of Hess phi there)."""
    from scipy.optimize import root

    from certify.expr.numeric import run
    from certify.expr.program import Program

    program = Program.from_sympy(list(system.critical_map), system.body_syms)
    ns, rng = system.numeric, np.random.default_rng(7)

    class N:
        @staticmethod
        def g(x):
            return np.array([np.broadcast_to(v, x.shape[1]) for v in run(program, list(x))])

    lo = np.array([float(a) for a, _ in system.body_box])
    hi = np.array([float(b) for _, b in system.body_box])
    found = []
    for _ in range(starts):
        x0 = lo + (hi - lo) * rng.random(lo.size)
        if not ns.inside(x0[:, None])[0]:
            continue
        sol = root(lambda x: N.g(x[:, None])[:, 0], x0, tol=1e-14)
        x = sol.x
        if not (sol.success and ns.inside(x[:, None])[0] and np.linalg.norm(N.g(x[:, None])[:, 0]) < 1e-9):
            continue
        if any(np.linalg.norm(x - y) < 1e-5 for y, _ in found):
            continue
        h = 1e-5
        jac = np.array([(N.g((x + h * e)[:, None])[:, 0] - N.g((x - h * e)[:, None])[:, 0]) / (2 * h)
                        for e in np.eye(x.size)])
        found.append((x, int(np.sum(np.linalg.eigvalsh(0.5 * (jac + jac.T)) < 0))))
    return found


def test_a_ball_with_a_ball_hole_in_R3_is_a_navigation_function(tmp_path):
    # chi = 2 in R^3 (the plane's 1 - M would be 0 and "refute" a true navigation function)
    path = _write(tmp_path, "ball3", _spec("ball3"))
    result = _run(path, "navigation.morse")["navigation.morse"]
    assert result.verdict is Verdict.PROVED, result.detail
    assert _replayed(result) == "PROVED" and "wrong" not in result.detail
    truth = _critical_points(load_system(path))
    certified = result.facts["critical_points"]
    assert sorted(i for _, i in truth) == sorted(p["index"] for p in certified) == [0, 2]
    for x, index in truth:
        assert any(np.linalg.norm(x - np.array(p["point"])) < 1e-3 and p["index"] == index for p in certified)


# -- 4. plans are judged as applied (saturated to U) -------------------------------------------------------


@pytest.mark.parametrize("u1", ["[0.0, 1.0]", "[0.2, 1.0]", "[-1.0, 0.0]"])
def test_steer_and_done_with_U1_not_around_zero_are_refuted(tmp_path, u1):
    path = _write(tmp_path, "u1pos", _spec("u1_positive", **{"u1 = [0.0, 1.0]": f"u1 = {u1}"}))
    results = _run(path, "plan.steer.decrease", "plan.done.decrease")
    for result in results.values():
        assert result.verdict is Verdict.REFUTED, result.detail
        assert _replayed(result) == "REFUTED"
        # independent: the saturated input at the witness gives d/dt DIST = sin(w)/2 * sat(...) >= 0
        (w,) = result.witness.point
        lo, hi = json.loads(u1)
        applied = min(max(-2.0 * math.sin(w) / 2, lo), hi)
        assert 0.5 * math.sin(w) * applied >= 0 and abs(math.sin(w)) > 0.1


def test_an_exact_plan_certificate_is_rejected_when_saturation_breaks_it(tmp_path):
    path = _write(tmp_path, "u1pos", _spec("u1_positive"))
    for oid, plan in (("plan.steer.decrease", "steer"), ("plan.done.decrease", "done")):
        cert = {"format": 1, "certify_version": "0.1.0", "system": "u1pos", "spec_path": "systems/u1pos.toml",
                "spec_sha256": load_system(path).spec_sha256, "obligation": oid, "verdict": "PROVED",
                "method": "exact", "evidence": {"plan": plan}}
        verdict = check_certificate(cert, path.read_bytes())
        assert verdict.status == "REJECTED" and "neighbourhood of 0" in verdict.reason


# -- 5. certified refutations where there were none -------------------------------------------------------


def test_a_body_moving_along_one_axis_refutes_complete_contact(tmp_path):
    path = _write(tmp_path, "axis", _spec("one_axis"))
    result = _run(path, "contact.complete")["contact.complete"]
    assert result.verdict is Verdict.REFUTED, result.detail
    assert _replayed(result) == "REFUTED"
    system = load_system(path)
    g = system.numeric.g(np.array(result.witness.point)[:, None])[:, 0]
    assert abs(g[0]) < 1e-6 * abs(g[1])


def test_a_drive_law_that_raises_phi_is_refuted(tmp_path):
    path = _write(tmp_path, "raise", _spec("drive_raises"))
    result = _run(path, "plan.drive.decrease")["plan.drive.decrease"]
    assert result.verdict is Verdict.REFUTED, result.detail
    assert _replayed(result) == "REFUTED"
    s, x, y = result.witness.point
    system = load_system(path)
    pi = system.numeric.pi_log(np.array([[s]]), np.array([[x], [y]]))[0]
    v = -pi / (1 + abs(pi))
    assert pi * (-v) > 0  # delta(u0(v)) = u0 = -v: d/dt phi = h pi (-v) > 0, independently


def test_a_stuck_certificate_needs_a_real_sign_change(tmp_path):
    path = _write(tmp_path, "axis", _spec("one_axis"))
    result = _run(path, "contact.complete")["contact.complete"]
    cert = json.loads(Path(result.certificate).read_bytes())
    seg = cert["evidence"]["segment"]
    seg["hi"] = list(seg["lo"])  # a point: no sign change to speak of
    assert check_certificate(cert, path.read_bytes()).status == "REJECTED"
    cert["evidence"]["segment"] = {"lo": ["1", "1"], "hi": ["2", "1"]}
    cert["evidence"]["moving"] = 1  # c_0 = cos(s) is not 0 on S
    assert check_certificate(cert, path.read_bytes()).status == "REJECTED"


# -- 6. every REFUTED is a kernel-checked certificate, replayed by `certify check` -------------------------


def test_a_sampled_gamma_below_zero_is_a_kernel_certificate(tmp_path):
    path = _write(tmp_path, "neg", _spec("gamma_negative"))
    result = _run(path, "navigation.boundary")["navigation.boundary"]
    assert result.verdict is Verdict.REFUTED, result.detail
    assert _replayed(result) == "REFUTED"
    cert = json.loads(Path(result.certificate).read_bytes())
    cert["evidence"]["point"] = ["-3", "0"]  # gamma(-3, 0) = 9 - 1/4 > 0 there: no refutation
    assert check_certificate(cert, path.read_bytes()).status == "REJECTED"


def test_a_witness_without_a_certificate_is_unknown(tmp_path, stub_search):
    from certify.obligations.navigation import search_boundary
    from certify.verdict import Evidence, Witness

    fake = Evidence("sampling", "REFUTED", "a float said so", witness=Witness((0.0, 0.0), ("x", "y"), "x"))
    stub_search("navigation.boundary", search_boundary, "interval", falsifier=lambda system, ctx: fake)
    path = _write(tmp_path, "neg", _spec("gamma_negative"))
    result = _run(path, "navigation.boundary")["navigation.boundary"]
    assert result.verdict is not Verdict.REFUTED or result.certificate, result.detail


def test_every_refutation_of_the_failing_systems_is_replayed(tmp_path):
    root = Path(__file__).resolve().parents[2] / "systems" / "failing"
    spec = _write(tmp_path, "steering_excludes_zero", (root / "steering_excludes_zero.toml").read_text())
    system = load_system(spec)
    opts = pipeline.RunOptions(samples=512, proofs=tmp_path / "proofs", only=("inputs.full_steering_range",
                                                                            "plan.steer.decrease"))
    for result in pipeline.run_system(system, opts):
        assert result.verdict is Verdict.REFUTED, result.detail
        assert check_file(result.certificate).verdict == "REFUTED"


# -- 7. smaller defects ---------------------------------------------------------------------------------


def test_poly_range_of_a_constant_is_the_constant():
    assert poly_range({(0,): Fraction(1, 2)}, Fraction(-1), Fraction(1)) == (Fraction(1, 2), Fraction(1, 2))
    assert poly_range({(2,): Fraction(1)}, Fraction(-1), Fraction(2)) == (Fraction(0), Fraction(4))


def test_a_constant_drive_input_inside_U_is_realized(tmp_path):
    path = _write(tmp_path, "const", _spec("drive_raises", **{'u0 = "-v"': 'u0 = "v"', 'u1 = "0"': 'u1 = "0.5"',
                                                               "u1 = [-1.0, 1.0]": "u1 = [0.4, 1.0]"}))
    result = _run(path, "plan.drive.realizes")["plan.drive.realizes"]
    assert result.verdict is Verdict.PROVED, result.detail


def test_pi_folds_as_a_constant_in_the_kernel():
    from certify.kernel.calculus import collapse, free_vars
    from certify.kernel.expr import parse

    assert collapse(parse("t2 + pi - t2 - pi", {"t2"}, {}, {})) == ("num", Fraction(0))
    assert free_vars(collapse(parse("DIST(t1 + s + pi - s - pi)", {"t1", "s"}, {}, {}))) == {"t1"}


def test_decoupled_obstacles_with_a_cancelling_pi_term_is_proved(tmp_path):
    path = _write(tmp_path, "pis", _spec("drive_raises", **{'u0 = "-v"': 'u0 = "v"'}).replace(
        "[navigation]\n", '[navigation]\ngamma = "(x - 3.5)^2 + y^2 + 0*(s + pi - s - pi) + (s + pi - s - pi)^2"\n'))
    result = _run(path, "structure.decoupled_obstacles")["structure.decoupled_obstacles"]
    assert result.verdict is Verdict.PROVED, result.detail


def test_a_gamma_with_abs_gets_a_verdict_not_an_engine_error(tmp_path):
    path = _write(tmp_path, "absg", _spec("drive_raises", **{'u0 = "-v"': 'u0 = "v"'}).replace(
        "[navigation]\n", '[navigation]\ngamma = "(x - 3.5)^2 + abs(y)^3"\n'))
    results = _run(path, "navigation.boundary", "navigation.morse", "contact.complete", "contact.smooth_cover")
    for result in results.values():
        assert "engine error" not in result.detail, result.detail
        assert result.verdict is not Verdict.UNKNOWN or "abs" in result.detail or "budget" in result.detail, result.detail


def test_c_that_is_not_periodic_on_a_circle_is_a_spec_error(tmp_path):
    path = _write(tmp_path, "aperiodic", _spec("drive_raises", **{'c = ["cos(s)", "sin(s)"]':
                                                                   'c = ["cos(s)", "sin(s/2)"]'}))
    with pytest.raises(SpecError, match=r"c\[1\].*periodic"):
        load_system(path)


def test_canonical_bytes_of_a_refutation_repeat(tmp_path):
    path = _write(tmp_path, "u1pos", _spec("u1_positive"))
    first = Path(_run(path, "plan.done.decrease")["plan.done.decrease"].certificate).read_bytes()
    second = Path(_run(path, "plan.done.decrease")["plan.done.decrease"].certificate).read_bytes()
    assert first == second == canonical_bytes(json.loads(first))


def test_expressions_too_large_for_the_engine_are_unknown_by_a_work_budget(tmp_path, monkeypatch):
    # the symbolic build of N and DN is outside the box budget: a deterministic work estimate bounds it
    from certify.obligations import navigation

    monkeypatch.setattr(navigation, "MAX_MAP_WORK", 100)
    path = _write(tmp_path, "neg", _spec("gamma_negative").replace('gamma = "x^2 + y^2 - 1/4"\n', ""))
    result = _run(path, "navigation.morse")["navigation.morse"]
    assert result.verdict is Verdict.UNKNOWN and "too large for the interval engine" in result.detail


def test_a_maximiser_at_an_end_of_an_interval_S_refutes_smooth_contact_cover(tmp_path):
    # S = [-1/2, 1/2], c = (cos s, sin s): where dphi points at an angle outside S, |pi| is largest at an end of
    # S, where D_s pi != 0 (found by the review as an UNKNOWN on a false claim)
    text = _spec("steering_interval", **{'c = ["1", "bump(2 - s)"]': 'c = ["cos(s)", "sin(s)"]'})
    path = _write(tmp_path, "sbounds", text)
    result = _run(path, "contact.smooth_cover")["contact.smooth_cover"]
    assert result.verdict is Verdict.REFUTED, result.detail
    assert _replayed(result) == "REFUTED"
    s0, x, y = result.witness.point
    system = load_system(path)
    g = system.numeric.g(np.array([[x], [y]]))[:, 0]
    ss = np.linspace(-0.5, 0.5, 2001)
    pi = g[0] * np.cos(ss) + g[1] * np.sin(ss)  # independent: the maximiser on S and its slope there
    j = int(np.argmax(np.abs(pi)))
    assert abs(ss[j] - s0) < 1e-12 and abs(-g[0] * np.sin(s0) + g[1] * np.cos(s0)) > 1e-3 * np.linalg.norm(g)


def test_a_wide_interval_S_with_interior_maximisers_is_not_refuted(tmp_path):
    text = _spec("steering_interval", **{'c = ["1", "bump(2 - s)"]': 'c = ["cos(s)", "sin(s)"]',
                                         "bounds = [[-0.5, 0.5]]": "bounds = [[-3.0, 3.0]]"})
    path = _write(tmp_path, "sbounds", text)
    result = _run(path, "contact.smooth_cover")["contact.smooth_cover"]
    assert result.verdict is not Verdict.REFUTED, result.detail


def test_an_endpoint_certificate_pushed_past_what_it_shows_is_rejected(tmp_path):
    text = _spec("steering_interval", **{'c = ["1", "bump(2 - s)"]': 'c = ["cos(s)", "sin(s)"]'})
    path = _write(tmp_path, "sbounds", text)
    result = _run(path, "contact.smooth_cover")["contact.smooth_cover"]
    good = json.loads(Path(result.certificate).read_bytes())
    spec = path.read_bytes()
    assert check_certificate(good, spec).status == "ACCEPTED"
    for change in ({"end": "lo" if good["evidence"]["end"] == "hi" else "hi"},  # the other end
                   {"pieces": good["evidence"]["pieces"][:-3]},                  # S not covered
                   {"pieces": good["evidence"]["pieces"] + [["1/2", "1/2"]]},     # an empty piece
                   {"pieces": good["evidence"]["pieces"] + [["-1/2", "1/2"]]},    # |pi| reaches |pi(s0)| there
                   {"point": ["3", "0"]}):                                       # not a point of int B
        bad = json.loads(json.dumps(good))
        bad["evidence"].update(change)
        assert check_certificate(bad, spec).status == "REJECTED", change
