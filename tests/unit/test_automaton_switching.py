"""The automaton's guards, initial mode and branch choice (with the tie rule)."""

from __future__ import annotations

import numpy as np

from certify.automaton.plans import Branches
from certify.automaton.switching import Mode, Thresholds, choose_branch, enters_drive, initial_mode, is_done, leaves_drive

TH = Thresholds(align_enter=0.99, align_leave=0.9, log_done_phi=float(np.log(1e-3)), nest_tol=1e-4)


def test_thresholds_come_from_the_spec(unicycle, beads):
    th = Thresholds.from_system(beads)
    assert (th.align_enter, th.align_leave, th.nest_tol) == (0.99, 0.5, 1e-4)
    assert th.log_done_phi == np.log(1e-3)
    assert Thresholds.from_system(unicycle).align_leave == 0.9


def test_hysteresis_band_neither_enters_nor_leaves():
    ratio = np.array([0.5, 0.9, 0.95, 0.99, 1.0])
    assert list(leaves_drive(ratio, TH)) == [True, False, False, False, False]
    assert list(enters_drive(ratio, TH)) == [False, False, False, True, True]


def test_done_guard_in_log_form():
    assert list(is_done(np.log([1e-2, 1e-3, 1e-4]), TH)) == [False, True, True]


def test_initial_mode():
    log_phi = np.log([1e-4, 0.5, 0.5, 0.5])
    ratio = np.array([0.0, 0.995, 0.95, 0.1])
    assert list(initial_mode(log_phi, ratio, TH)) == [Mode.DONE, Mode.DRIVE, Mode.STEER, Mode.STEER]


def test_the_greatest_branch_wins_even_when_far():
    z = np.array([[0.1], [3.0]])
    br = Branches(z=z, value=np.array([[1.0], [2.0]]), peak=np.array([2.0]))
    assert choose_branch(np.array([0.1]), br)[0] == 3.0


def test_a_tie_goes_to_the_branch_nearest_the_heading():
    # the unicycle's two maximisers: atan2(g) and atan2(g) + pi, equal up to round-off
    z = np.array([[1.0, 1.0], [1.0 + np.pi, 1.0 + np.pi]])
    value = np.array([[2.0, 2.0], [2.0 * (1 + 1e-13), 2.0 * (1 + 1e-13)]])
    br = Branches(z=z, value=value, peak=value.max(axis=0))
    s = np.array([1.2, 4.0])
    assert np.allclose(choose_branch(s, br), [1.0, 1.0 + np.pi])


def test_tie_distance_is_measured_on_the_circle():
    z = np.array([[0.1], [3.0]])
    br = Branches(z=z, value=np.array([[1.0], [1.0]]), peak=np.array([1.0]))
    # s = 6.2 is 0.18 from 0.1 around the circle, 3.2 from 3.0 on the line
    assert choose_branch(np.array([6.2]), br)[0] == 0.1
    assert choose_branch(np.array([6.2]), br, periodic=False)[0] == 3.0


def test_missing_candidates_are_never_chosen():
    z = np.array([[0.5], [2.0]])
    br = Branches(z=z, value=np.array([[-np.inf], [0.3]]), peak=np.array([0.3]))
    assert choose_branch(np.array([0.5]), br)[0] == 2.0
