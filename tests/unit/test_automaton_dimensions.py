"""The simulator beyond the paper's dimensions: necklaces of 3 and 4 beads (dim B = 3, 4) and vector steering."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from certify.automaton import Mode, Options, Outcome, Plans, sample_starts, simulate
from certify.automaton.component import destination_component
from certify.automaton.figures import write_figures
from certify.automaton.plans import rotate, rotation_time, wrap_angle
from certify.automaton.switching import nest_distance
from certify.system import load_system

SPECS = Path(__file__).resolve().parents[1] / "specs"
NECKLACE3 = SPECS / "necklace" / "necklace3.toml"
NECKLACE4 = SPECS / "necklace" / "necklace4.toml"
ROOM3D = SPECS / "steering" / "room3d.toml"
RUNS = 6


def cyclic_order_of_d(B: np.ndarray) -> np.ndarray:
    """Whether beads B (n, N) sit in the cyclic order t1 < t2 < ... < tn counter-clockwise (d's component)."""
    gaps = np.mod(B[1:] - B[0], 2 * np.pi)
    return np.all(np.diff(gaps, axis=0) > 0, axis=0)


@pytest.fixture(scope="module")
def necklace3():
    return load_system(NECKLACE3)


@pytest.fixture(scope="module")
def room3d():
    return load_system(ROOM3D)


@pytest.fixture(scope="module")
def necklace_runs(necklace3):
    starts = sample_starts(necklace3, RUNS, 0, component=True)
    return starts, simulate(necklace3, starts, Options(horizon=400.0, record=RUNS))


@pytest.fixture(scope="module")
def room_runs(room3d):
    starts = sample_starts(room3d, RUNS, 0)
    return starts, simulate(room3d, starts, Options(horizon=200.0, record=RUNS))


def _ode(w0, gain, lo, hi, t):
    """A numerical solve of s_i' = sat_i(-(gain / 2) sin w_i), per coordinate, from w0 to time t."""
    sol = solve_ivp(lambda _, w: np.clip(-gain / 2 * np.sin(w), lo, hi), (0.0, t), w0, rtol=1e-11, atol=1e-13)
    return sol.y[:, -1]


@pytest.mark.parametrize("t", [0.05, 0.7, 3.0])
def test_per_coordinate_closed_form_matches_an_ode_solve(t):
    # three steering coordinates, one unsaturated, one capped on one side, one capped hard on both
    lo, hi = np.array([-10.0, -0.3, -0.2]), np.array([10.0, 2.0, 0.1])
    w0 = np.array([2.5, 2.9, -3.0])
    exact = rotate(w0[:, None], 4.0, np.full((3, 1), t), (lo[:, None], hi[:, None]))[:, 0]
    assert np.allclose(exact, _ode(w0, 4.0, lo, hi, t), atol=1e-8)
    back = rotation_time(w0[:, None], exact[:, None], 4.0, (lo[:, None], hi[:, None]))[:, 0]
    assert np.allclose(back, t, rtol=1e-8)


def test_component_grid_agrees_with_the_cyclic_order():
    """The grid labels of d's component against the necklace's invariant, the beads' cyclic order."""
    for path in (NECKLACE3, NECKLACE4):
        system = load_system(path)
        comp = destination_component(system)
        B = np.random.default_rng(3).random((len(system.body_syms), 4000)) * 2 * np.pi
        inside = system.numeric.inside(B)
        truth, got = inside & cyclic_order_of_d(B), comp.contains(B)
        assert not np.any(got & ~truth)  # never a point of another component
        # a point within a cell of the boundary may be missed (the grid's resolution), no more
        assert np.sum(truth & ~got) <= 0.05 * np.sum(truth)
        assert 0 < np.sum(got) < np.sum(inside)  # the other orders are free too, and left out


def test_necklace_starts_lie_in_the_component_of_d(necklace3):
    starts = sample_starts(necklace3, 200, 1, component=True)
    assert np.all(necklace3.numeric.inside(starts[:, 1:].T))
    assert np.all(cyclic_order_of_d(starts[:, 1:].T))
    everywhere = sample_starts(necklace3, 200, 1, component=False)
    assert not np.all(cyclic_order_of_d(everywhere[:, 1:].T))


def test_necklace_runs_reach_the_goal(necklace3, necklace_runs):
    _, runs = necklace_runs
    assert np.all(runs.outcome == Outcome.REACHED)
    lp = necklace3.numeric.log_phi(runs.finals[:, 1:].T)
    assert np.all(lp <= np.log(float(necklace3.automaton.done_phi)) + 1e-12)
    dist = nest_distance(runs.finals[:, :1].T - float(necklace3.nest[0]))
    assert np.all(dist <= float(necklace3.automaton.nest_tol) * (1 + 1e-9))
    assert int(np.sum(runs.phi_rises)) == 0 and sum(runs.zero_length.values()) == 0
    assert int(np.min(runs.switches)) >= 2


def test_necklace_trajectories_stay_in_the_free_space_and_the_component(necklace3, necklace_runs):
    _, runs = necklace_runs
    assert len(runs.trajectories) == RUNS
    for traj in runs.trajectories:
        B = traj[:, 3:-1].T
        assert B.shape[0] == 3
        assert np.all(necklace3.numeric.inside(B))
        assert np.all(cyclic_order_of_d(B))  # no bead ever passed another one
        drive = traj[:, 1] == Mode.DRIVE
        # log phi never rises along the recorded DRIVE samples (beyond round-off)
        assert np.all(np.diff(traj[drive, -1]) <= 1e-9 * (1 + np.abs(traj[drive, -1][:-1])))


def test_vector_steering_runs_reach_the_nest(room3d, room_runs):
    _, runs = room_runs
    assert runs.steer_dim == 2
    assert np.all(runs.outcome == Outcome.REACHED)
    nest = np.array([[float(q)] for q in room3d.nest])
    assert np.all(nest_distance(wrap_angle(runs.finals[:, :2].T - nest)) <= float(room3d.automaton.nest_tol) * 1.000001)
    lp = room3d.numeric.log_phi(runs.finals[:, 2:].T)
    assert np.all(lp <= np.log(float(room3d.automaton.done_phi)) + 1e-12)
    for traj in runs.trajectories:
        assert np.all(room3d.numeric.inside(traj[:, 4:-1].T))


def test_vector_steer_segments_follow_the_saturated_plan(room3d, room_runs):
    """Every recorded STEER/DONE segment is the ODE s_i' = sat_i(-(gain / 2) sin(s_i - target_i)) (U1 per
    coordinate), b fixed: checked by integrating that ODE numerically from the segment's first sample."""
    _, runs = room_runs
    plans = Plans.from_system(room3d)
    lo, hi = (np.asarray(u)[:, 0] for u in plans.u1)
    checked = 0
    for traj in runs.trajectories:
        mode = traj[:, 1].astype(int)
        for start in np.flatnonzero((mode[1:] == Mode.DONE) & (mode[:-1] != Mode.DONE)):
            seg = traj[start:][traj[start:, 1] == Mode.DONE]
            s0, gain = traj[start, 2:4], plans.nest_gain
            target = np.array([float(q) for q in room3d.nest])
            for row in seg[1:4]:
                w = _ode(wrap_angle(s0 - target), gain, lo, hi, row[0] - traj[start, 0])
                assert np.allclose(wrap_angle(row[2:4] - target), w, atol=1e-7)
                assert np.array_equal(row[4:-1], traj[start, 4:-1])  # b does not move
                checked += 1
    assert checked > 0


def test_dimension_figures_are_written_and_deterministic(necklace3, necklace_runs, tmp_path):
    runs = dataclasses.replace(necklace_runs[1], trajectories=necklace_runs[1].trajectories[:2])
    crit = [((0.0, 2 * np.pi / 3, 4 * np.pi / 3), 0), ((np.pi, 5 * np.pi / 3, np.pi / 3), 1)]
    first = write_figures(necklace3, runs, tmp_path / "a", True, crit)
    second = write_figures(necklace3, runs, tmp_path / "b", True, crit)
    names = sorted(p.name for p in first)
    assert "simulation-projections.svg" in names and "simulation-necklace.svg" in names
    assert "simulation-trajectories.svg" not in names  # the planar picture needs dim B = 2
    for a, b in zip(first, second):
        assert a.read_bytes() == b.read_bytes()
    text = (tmp_path / "a" / "simulation-projections.svg").read_text()
    assert "Date" not in text and "aria-label=" in text


def test_vector_numeric_branches_point_along_the_gradient(room3d):
    """Without [contact] hints the branches are numeric maximisers over S = T^2 of |pi_log| = |g . c(yaw, pitch)|;
    c is a unit vector, so the peak is |g| and the maximiser points along +g or -g (a closed form)."""
    plans = Plans.from_system(room3d)
    B = sample_starts(room3d, 40, 9)[:, 2:].T
    g = plans.body(B).g
    br = plans.branches(B, g)
    assert br.z.shape[:2] == (4, 2)
    norm = np.linalg.norm(g, axis=0)
    assert np.allclose(br.peak, norm, rtol=1e-9)
    best = np.argmax(br.value, axis=0)
    yaw, pitch = (br.z[best, a, np.arange(B.shape[1])] for a in (0, 1))
    c = np.stack([np.cos(yaw) * np.cos(pitch), np.sin(yaw) * np.cos(pitch), np.sin(pitch)])
    assert np.allclose(np.abs(np.sum(c * g, axis=0)), norm, rtol=1e-9)
    assert np.allclose(np.abs(c), np.abs(g / norm), atol=1e-5)


def test_dim_b_1_runs_and_pictures(tmp_path):
    """One bead on a circle with a wall: the runs reach d without crossing the wall; b(t) and the circle drawn."""
    system = load_system(SPECS / "necklace" / "necklace1.toml")
    starts = sample_starts(system, 8, 2)
    runs = simulate(system, starts, Options(horizon=100.0, record=8))
    assert np.all(runs.outcome == Outcome.REACHED)
    for traj in runs.trajectories:
        assert np.all(system.numeric.inside(traj[:, 3:-1].T))
    names = sorted(p.name for p in write_figures(system, runs, tmp_path, True))
    assert "simulation-body.svg" in names and "simulation-necklace.svg" in names
    assert "simulation-projections.svg" not in names and "simulation-trajectories.svg" not in names


def test_certify_simulate_with_vector_steering(cli, tmp_path):
    """`certify simulate --force` on dim S = 2, dim B = 3: the summary names both steering coordinates and the
    pictures for dim B = 3 are written (the simulator runs; no certificates, so UNCERTIFIED)."""
    import json

    out = tmp_path / "pictures"
    run = cli("simulate", ROOM3D, "--force", "--runs", "4", "--horizon", "200", "--json", "--proofs",
              tmp_path / "proofs", "--out", out)
    assert run.exit_code == 0, run.stderr
    summary = json.loads(run.stdout)
    assert summary["coords"][:2] == ["yaw", "pitch"] and summary["successes"] == 4
    assert summary["label"] == "UNCERTIFIED"
    assert (out / "simulation-projections.svg").is_file() and not (out / "simulation-necklace.svg").exists()
