"""The three plans in floats: exact STEER/DONE flow, log-form body values, branches, the DRIVE field."""

from __future__ import annotations

import numpy as np
import pytest

from certify.automaton.plans import Plans, nest_angle, rotate, rotation_time, wrap_angle
from tests.conftest import PAPER


@pytest.fixture(scope="module")
def plans(paper_systems):
    return {name: Plans.from_system(s) for name, s in paper_systems.items()}


def _inside_points(system, count, seed):
    from certify.automaton import sample_starts

    return sample_starts(system, count, seed).T  # (1 + n, N)


def test_rotate_solves_the_steering_ode():
    rng = np.random.default_rng(3)
    w0 = rng.uniform(-np.pi + 1e-3, np.pi - 1e-3, 200)
    t = rng.uniform(0.0, 3.0, 200)
    gain, dt = 4.0, 1e-6
    # central difference of the closed form against the right-hand side -(gain/2) sin w
    deriv = (rotate(w0, gain, t + dt) - rotate(w0, gain, t - dt)) / (2 * dt)
    assert np.allclose(deriv, -gain / 2 * np.sin(rotate(w0, gain, t)), atol=1e-6)
    assert np.allclose(rotate(w0, gain, 0.0), w0, atol=1e-15)


def test_rotation_time_inverts_rotate():
    w0 = np.array([3.0, -2.0, 0.5, -0.1])
    t = np.array([0.3, 1.0, 2.5, 0.01])
    assert np.allclose(rotation_time(w0, rotate(w0, 4.0, t), 4.0), t, rtol=1e-9)
    assert rotation_time(np.array(1.0), np.array(0.0), 4.0) == np.inf  # the target is never reached
    assert rotation_time(np.array(0.2), np.array(0.5), 4.0) == 0.0     # already past it


def test_nest_angle_matches_dist():
    for tol in (1e-4, 1e-2, 0.3):
        a = nest_angle(tol)
        assert (1 - np.cos(a)) / 2 == pytest.approx(tol, rel=1e-12)


def test_wrap_angle_range():
    w = wrap_angle(np.array([-7.0, -np.pi, 0.0, np.pi, 7.0]))
    assert np.all((w >= -np.pi) & (w < np.pi))
    assert np.allclose(np.cos(w), np.cos([-7.0, -np.pi, 0.0, np.pi, 7.0]))


@pytest.mark.parametrize("name", ["unicycle", "beads"])
def test_body_values_agree_with_the_numeric_system(name, plans, paper_systems):
    system = paper_systems[name]
    Q = _inside_points(system, 64, 1)
    bv = plans[name].body(Q[1:])
    assert np.all(bv.inside)
    assert np.allclose(bv.log_phi, system.numeric.log_phi(Q[1:]), rtol=1e-12, atol=1e-14)
    assert np.allclose(bv.g, system.numeric.g(Q[1:]), rtol=1e-12, atol=1e-12)


def test_body_values_outside_b_are_flagged(plans):
    B = np.array([[2.0, 0.0, 6.0], [0.0, -2.6, 0.0]])  # disk centre, a disk interior, outside the workspace
    bv = plans["unicycle"].body(B)
    assert not np.any(bv.inside)
    assert np.all(np.isnan(bv.log_phi)) and np.all(np.isnan(bv.g))


def test_unicycle_numeric_branches_are_the_two_headings(plans, unicycle):
    Q = _inside_points(unicycle, 40, 2)
    bv = plans["unicycle"].body(Q[1:])
    br = plans["unicycle"].branches(Q[1:], bv.g)
    heading = np.arctan2(bv.g[1], bv.g[0])
    norm = np.linalg.norm(bv.g, axis=0)
    for j in range(Q.shape[1]):
        found = br.z[np.isfinite(br.value[:, j]), j]
        # both maximisers atan2(g) and atan2(g) + pi, each with |pi_log| = |g|
        for target in (heading[j], heading[j] + np.pi):
            assert np.min(np.abs(wrap_angle(found - target))) < 1e-7
    assert np.allclose(br.peak, norm, rtol=1e-12)


def test_bead_branches_come_from_the_hints(plans, beads):
    Q = _inside_points(beads, 20, 4)
    bv = plans["beads"].body(Q[1:])
    br = plans["beads"].branches(Q[1:], bv.g)
    assert np.allclose(br.z, np.mod(Q[1:], 2 * np.pi))
    # the gripper supports are disjoint in B: pi_log(t_i, b) = g_i
    assert np.allclose(br.value, np.abs(bv.g), rtol=1e-12)


@pytest.mark.parametrize("name", ["unicycle", "beads"])
def test_drive_field_decreases_phi(name, plans, paper_systems):
    """d/dt log phi = (1 - phi^k) / k * g . b' <= 0 under DRIVE, and < 0 where pi != 0."""
    Q = _inside_points(paper_systems[name], 200, 5)
    dY, bv, pi = plans[name].drive_field(Q)
    rate = np.sum(bv.g * dY[1:], axis=0)
    assert np.all(rate <= 1e-12)
    assert np.all(rate[np.abs(pi) > 1e-6] < 0)


def test_drive_field_with_a_wrong_sign_plan_increases_phi(tmp_path):
    """A known-false plan (u0 = -v) must show phi rising: the check can fail."""
    from certify.system import load_system

    text = PAPER["unicycle"].read_text().replace('u0 = "v"', 'u0 = "-v"')
    path = tmp_path / "wrong.toml"
    path.write_text(text)
    system = load_system(path)
    plans = Plans.from_system(system)
    Q = _inside_points(system, 200, 5)
    dY, bv, pi = plans.drive_field(Q)
    rate = np.sum(bv.g * dY[1:], axis=0)
    assert np.any(rate > 1e-3)


def test_drive_field_is_nan_outside_b(plans):
    Y = np.array([[0.3], [2.0], [0.0]])  # b at a disk centre
    dY, _, _ = plans["unicycle"].drive_field(Y)
    assert np.all(np.isnan(dY))


def test_steering_keeps_the_body_still_on_the_paper_systems(plans, tmp_path):
    assert plans["unicycle"].steering_moves_body() == 0.0
    assert plans["beads"].steering_moves_body() == 0.0
    from certify.system import load_system

    path = tmp_path / "coupled.toml"
    path.write_text(PAPER["unicycle"].read_text().replace('delta = "u0"', 'delta = "u0 + u1"'))
    assert Plans.from_system(load_system(path)).steering_moves_body() > 0.5


@pytest.mark.parametrize("u1", [(-1.0, 1.0), (-0.3, 1.5), (-5.0, 5.0)])
def test_the_saturated_flow_solves_the_applied_ode(u1):
    # the automaton applies s' = clip(-(gain/2) sin w, lo, hi): the closed form must solve exactly that
    rng = np.random.default_rng(5)
    w0 = rng.uniform(-np.pi + 1e-3, np.pi - 1e-3, 200)
    t = rng.uniform(0.0, 3.0, 200)
    gain, dt = 4.0, 1e-6
    deriv = (rotate(w0, gain, t + dt, u1) - rotate(w0, gain, t - dt, u1)) / (2 * dt)
    applied = np.clip(-gain / 2 * np.sin(rotate(w0, gain, t, u1)), *u1)
    assert np.allclose(deriv, applied, atol=1e-6)
    assert np.allclose(rotation_time(w0, rotate(w0, gain, t, u1), gain, u1), t, rtol=1e-9)
    if min(-u1[0], u1[1]) >= gain / 2:  # a cap the plan never reaches changes nothing
        assert np.allclose(rotate(w0, gain, t, u1), rotate(w0, gain, t), atol=1e-14)


def test_saturation_slows_the_turn():
    # |s'| <= 1 against the plan's 2 |sin w|: from w0 = 3 the capped flow needs longer to reach 0.1
    free, capped = rotation_time(3.0, 0.1, 4.0), rotation_time(3.0, 0.1, 4.0, (-1.0, 1.0))
    assert capped > free
    assert rotation_time(1.0, 0.5, 4.0, (0.0, 1.0)) == np.inf  # U1 cannot turn it back: never reached
