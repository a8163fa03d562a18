"""The vectorised simulator on the paper's systems (few runs) and on systems that must fail."""

from __future__ import annotations

import numpy as np
import pytest

from certify.automaton import Mode, Options, Outcome, Plans, sample_starts, simulate
from certify.automaton.plans import wrap_angle
from certify.system import load_system
from tests.conftest import PAPER

RUNS = 8


@pytest.fixture(scope="module")
def sims(paper_systems):
    out = {}
    for name, system in paper_systems.items():
        starts = sample_starts(system, RUNS, 11)
        out[name] = (system, starts, simulate(system, starts, Options(horizon=200.0, record=RUNS)))
    return out


def _variant(tmp_path, name, old, new):
    text = PAPER["unicycle"].read_text()
    assert old in text
    path = tmp_path / f"{name}.toml"
    path.write_text(text.replace(old, new).replace('name = "unicycle"', f'name = "{name}"'))
    return load_system(path)


def test_starts_are_in_q_and_reproducible(paper_systems):
    for system in paper_systems.values():
        starts = sample_starts(system, 300, 5)
        assert starts.shape == (300, 1 + len(system.body_syms))
        assert np.all((starts[:, 0] >= 0) & (starts[:, 0] < 2 * np.pi))
        assert np.all(system.numeric.inside(starts[:, 1:].T))
        assert np.array_equal(starts, sample_starts(system, 300, 5))
        assert not np.array_equal(starts, sample_starts(system, 300, 6))


def test_starts_cover_the_box_uniformly(unicycle):
    starts = sample_starts(unicycle, 4000, 0)
    # the disk world is symmetric enough that the mean heading is near pi and x spans the disk
    assert abs(starts[:, 0].mean() - np.pi) < 0.15
    assert starts[:, 1].min() < -4.5 and starts[:, 1].max() > 4.5


@pytest.mark.parametrize("name", ["unicycle", "beads"])
def test_paper_systems_reach_the_goal(name, sims):
    system, starts, runs = sims[name]
    assert np.all(runs.outcome == Outcome.REACHED)
    assert int(np.sum(runs.phi_rises)) == 0
    assert sum(runs.zero_length.values()) == 0
    assert int(np.max(runs.switches)) >= 2  # the runs really switch between STEER and DRIVE
    # the end state is the goal: b with phi <= done_phi and s within nest_tol of n
    lp = system.numeric.log_phi(runs.finals[:, 1:].T)
    assert np.all(lp <= np.log(float(system.automaton.done_phi)) + 1e-12)
    dist = (1 - np.cos(runs.finals[:, 0] - float(system.nest[0]))) / 2
    assert np.all(dist <= float(system.automaton.nest_tol) * (1 + 1e-9))
    assert np.all(runs.time > 0) and np.all(runs.time <= 200.0)


@pytest.mark.parametrize("name", ["unicycle", "beads"])
def test_guards_are_located_on_the_threshold(name, sims):
    system, _, runs = sims[name]
    assert runs.guard_residual < 1e-9
    leave = float(system.automaton.align_leave)
    plans = Plans.from_system(system)
    checked = 0
    for traj in runs.trajectories:
        mode = traj[:, 1].astype(int)
        # the last DRIVE sample before a STEER sample is the located switch: alignment = align_leave
        for i in np.flatnonzero((mode[:-1] == Mode.DRIVE) & (mode[1:] == Mode.STEER)):
            s, b = traj[i, 2], traj[i, 3:-1][:, None]
            bv = plans.body(b)
            ratio = plans.alignment(plans.contact(np.array([s]), b, bv.g), plans.peak(b, bv.g))[0]
            assert ratio == pytest.approx(leave, abs=1e-9)
            checked += 1
    assert checked > 0


@pytest.mark.parametrize("name", ["unicycle", "beads"])
def test_recorded_trajectories_obey_the_plans(name, sims):
    system, starts, runs = sims[name]
    assert len(runs.trajectories) == RUNS
    for j, traj in enumerate(runs.trajectories):
        assert np.allclose(traj[0, 2:-1], starts[j])
        mode = traj[1:, 1].astype(int)
        d_lp = np.diff(traj[:, -1])
        # phi never rises in DRIVE; b is still in STEER and DONE
        assert np.all(d_lp[mode == Mode.DRIVE] <= 1e-10)
        still = mode != Mode.DRIVE
        assert np.allclose(np.diff(traj[:, 3:-1], axis=0)[still], 0.0)
        assert np.all(np.diff(traj[:, 0]) >= 0)
        assert mode[-1] == Mode.DONE


def test_simulation_is_deterministic(unicycle):
    starts = sample_starts(unicycle, 4, 2)
    a = simulate(unicycle, starts, Options(horizon=10.0, record=2))
    b = simulate(unicycle, starts, Options(horizon=10.0, record=2))
    assert np.array_equal(a.time, b.time) and np.array_equal(a.finals, b.finals)
    assert all(np.array_equal(x, y) for x, y in zip(a.trajectories, b.trajectories))


def test_a_plan_that_climbs_phi_leaves_the_free_space(tmp_path):
    """Tampered DRIVE plan (u0 = -v): every run is caught at the boundary, with phi rising."""
    system = _variant(tmp_path, "wrong", 'u0 = "v"', 'u0 = "-v"')
    starts = sample_starts(system, 6, 0)
    runs = simulate(system, starts, Options(horizon=60.0))
    assert np.all(runs.outcome == Outcome.LEFT_B)
    assert int(np.sum(runs.phi_rises)) > 0


def test_the_horizon_ends_unfinished_runs(unicycle):
    starts = sample_starts(unicycle, 5, 0)
    runs = simulate(unicycle, starts, Options(horizon=0.5))
    assert np.all(runs.outcome == Outcome.HORIZON)
    assert np.allclose(runs.time, 0.5)


def test_a_start_at_a_saddle_stalls(unicycle):
    from scipy.optimize import root

    numeric = unicycle.numeric
    sol = root(lambda x: numeric.g(np.array(x)[:, None])[:, 0], (0.5, 0.0), tol=1e-14)
    assert np.linalg.norm(numeric.g(sol.x[:, None])) < 1e-10
    starts = np.array([[1.0, *sol.x]])
    runs = simulate(unicycle, starts, Options(horizon=20.0))
    assert runs.outcome[0] == Outcome.SADDLE


def test_a_start_in_done_finishes_by_steering_only(unicycle):
    d = [float(q) for q in unicycle.destination]
    starts = np.array([[2.0, d[0] + 1e-3, d[1]]])
    runs = simulate(unicycle, starts, Options(horizon=50.0, record=1))
    assert runs.outcome[0] == Outcome.REACHED and runs.switches[0] == 0
    assert np.allclose(runs.finals[0, 1:], starts[0, 1:])
    assert abs(wrap_angle(runs.finals[0, 0] - float(unicycle.nest[0]))) < 0.021


def test_coupled_inputs_are_refused(tmp_path):
    system = _variant(tmp_path, "coupled", 'delta = "u0"', 'delta = "u0 + u1"')
    with pytest.raises(ValueError, match="STEER and DONE would move b"):
        simulate(system, sample_starts(system, 2, 0))


def test_without_hysteresis_the_automaton_chatters(unicycle):
    """One threshold for entering and leaving DRIVE gives zero-length modes, and they are counted."""
    from certify.automaton import Thresholds

    th = Thresholds.from_system(unicycle)
    single = Thresholds(align_enter=0.9, align_leave=0.9, log_done_phi=th.log_done_phi, nest_tol=th.nest_tol)
    starts = sample_starts(unicycle, 4, 0)
    runs = simulate(unicycle, starts, Options(horizon=3.0, thresholds=single, max_rounds=40))
    assert sum(runs.zero_length.values()) > 0
    hysteresis = simulate(unicycle, starts, Options(horizon=3.0))
    assert sum(hysteresis.zero_length.values()) == 0


def test_a_start_at_a_spurious_minimum_is_named_a_minimum_not_a_saddle():
    """A refuted spec (phi has a local minimum besides d): the run stops there, and says so."""
    from pathlib import Path

    from scipy.optimize import root

    from certify.automaton.simulator import REASONS
    from certify.system import load_system

    system = load_system(Path(__file__).resolve().parents[2] / "systems" / "failing" / "sphere_world_small_k.toml")
    sol = root(lambda x: system.numeric.g(np.array(x)[:, None])[:, 0], (-2.6474, -2.4789), tol=1e-14)
    assert np.linalg.norm(system.numeric.g(sol.x[:, None])) < 1e-10
    runs = simulate(system, np.array([[1.0, *sol.x]]), Options(horizon=20.0))
    assert runs.outcome[0] == Outcome.MINIMUM
    assert REASONS[Outcome.MINIMUM] == "stopped at a local minimum of phi other than d"


def test_a_run_sliding_along_a_kink_of_gamma_ends_stalled(tmp_path):
    """gamma = |x - 3.5| + |y| has a kink along y = 0 that DRIVE slides along with ever smaller steps: the run
    ends as STALLED (its clock stopped), named so, long before the round budget, and the other runs go on."""
    from certify.automaton.simulator import REASONS, STALL_ROUNDS

    system = _variant(tmp_path, "kinked", "k = 4", 'k = 4\ngamma = "abs(x - 3.5) + abs(y)"')
    starts = np.array([[3.5216, 0.4362, -0.5962], [5.1404, -3.2434, -0.3995], [0.7826, 1.3696, -2.0130]])
    runs = simulate(system, starts, Options(horizon=20.0, max_rounds=200_000))
    assert runs.outcome[0] == Outcome.STALLED and runs.outcome[1] == Outcome.STALLED
    assert 0 < runs.time[0] < 20.0 and runs.finals[0, 2] == pytest.approx(0.0, abs=1e-6)  # on the kink y = 0
    assert runs.outcome[2] != Outcome.STALLED and runs.time[2] == pytest.approx(20.0)
    assert "stalled" in REASONS[Outcome.STALLED]
    # the stall rule ends them within a few windows of STALL_ROUNDS rounds, not at the budget
    assert runs.drive_steps + runs.rejected_steps < 40 * STALL_ROUNDS


def test_smooth_runs_never_stall_even_with_short_windows(sims, monkeypatch):
    """With windows of 5 rounds instead of 1,000 (the paper's runs take up to a few hundred rounds), every
    paper run ends as it does with the rule out of reach: a smooth DRIVE field keeps the clock moving."""
    import certify.automaton.simulator as simulator

    monkeypatch.setattr(simulator, "STALL_ROUNDS", 5)
    for name, (system, starts, runs) in sims.items():
        short = simulate(system, starts, Options(horizon=200.0, record=0))
        assert not np.any(short.outcome == Outcome.STALLED), name
        assert np.array_equal(short.outcome, runs.outcome) and np.array_equal(short.time, runs.time), name


def test_the_stall_bound_does_not_grow_with_the_horizon(monkeypatch):
    """Steps are capped at h_max: a smooth run at a huge horizon moves its clock at most STALL_ROUNDS h_max per
    window, which must not count as stalled (the bound is a fraction of min(horizon, STALL_ROUNDS h_max))."""
    from pathlib import Path

    from scipy.optimize import root

    import certify.automaton.simulator as simulator

    monkeypatch.setattr(simulator, "STALL_ROUNDS", 50)
    system = load_system(Path(__file__).resolve().parents[2] / "systems" / "failing" / "sphere_world_small_k.toml")
    sol = root(lambda x: system.numeric.g(np.array(x)[:, None])[:, 0], (-2.6474, -2.4789), tol=1e-14)
    near = np.array([[1.0, sol.x[0] + 0.05, sol.x[1] - 0.05]])  # slides into the spurious minimum and sits there
    runs = simulate(system, near, Options(horizon=2e9, max_rounds=400))
    assert runs.outcome[0] != Outcome.STALLED
