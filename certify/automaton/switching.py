"""The high-level automaton of the paper (4.2): modes DONE, STEER, DRIVE and their guards.

With the alignment ratio a(s, b) = |pi(s, b)| / max_s' |pi(s', b)| (scale-free, so the
log form pi_log gives the same value) and the thresholds of `[automaton]`:

- any mode -> DONE once phi(b) <= done_phi (b moves only in DRIVE, so it is checked
  there and at the start); DONE is finished when DIST(s - n) <= nest_tol (with m steering
  coordinates DIST(s - n) = sum_i DIST(s_i - n_i));
- DRIVE -> STEER when a(s, b) < align_leave;
- STEER -> DRIVE when a(s, b) >= align_enter, steering towards the most promising branch
  z_mu(b): the greatest |pi(z_i(b), b)|, ties (within `TIE`) to the branch nearest s.

align_leave < align_enter is the hysteresis that keeps the automaton from chattering.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from certify.automaton.plans import Branches, nest_angle, wrap_angle

# Branch values this close (relatively) are a tie: the unicycle's two maximisers
# atan2(g) and atan2(g) + pi have equal |pi| up to round-off.
TIE = 1e-9


class Mode(IntEnum):
    DONE = 0
    STEER = 1
    DRIVE = 2


@dataclass(frozen=True)
class Thresholds:
    align_enter: float
    align_leave: float
    log_done_phi: float
    nest_tol: float

    @classmethod
    def from_system(cls, system) -> Thresholds:
        a = system.automaton
        return cls(align_enter=float(a.align_enter), align_leave=float(a.align_leave),
                   log_done_phi=float(np.log(float(a.done_phi))), nest_tol=float(a.nest_tol))

    @property
    def nest_angle(self) -> float:
        """|s - n| at which DIST(s - n) = nest_tol."""
        return nest_angle(self.nest_tol)


def is_done(log_phi: np.ndarray, th: Thresholds) -> np.ndarray:
    """phi(b) <= done_phi, in the log form (no saturation for large k)."""
    return np.asarray(log_phi) <= th.log_done_phi


def leaves_drive(ratio: np.ndarray, th: Thresholds) -> np.ndarray:
    return np.asarray(ratio) < th.align_leave


def enters_drive(ratio: np.ndarray, th: Thresholds) -> np.ndarray:
    return np.asarray(ratio) >= th.align_enter


def initial_mode(log_phi: np.ndarray, ratio: np.ndarray, th: Thresholds) -> np.ndarray:
    """DONE if phi <= done_phi, else DRIVE if already aligned (a >= align_enter), else STEER."""
    return np.where(is_done(log_phi, th), Mode.DONE,
                    np.where(enters_drive(ratio, th), Mode.DRIVE, Mode.STEER)).astype(np.int8)


def choose_branch(s: np.ndarray, branches: Branches, periodic: bool = True) -> np.ndarray:
    """z_mu(b): the branch with the greatest |pi(z_i(b), b)|; a tie goes to the branch nearest s.

    One steering coordinate: s of shape (N,), z of shape (K, N). m of them: s (m, N), z (K, m, N), and
    "nearest" sums the per-coordinate distances |s_i - z_i| (modulo 2 pi on a circle)."""
    value, z = branches.value, branches.z
    best = np.max(value, axis=0)
    tied = value >= best * (1.0 - TIE)
    gap = np.abs(wrap_angle(z - s)) if periodic else np.abs(z - s)
    dist = gap if z.ndim == 2 else np.sum(gap, axis=1)
    dist = np.where(tied & np.isfinite(value), dist, np.inf)
    pick = np.argmin(dist, axis=0)
    if z.ndim == 2:
        return np.take_along_axis(z, pick[None, :], axis=0)[0]
    return np.take_along_axis(z, pick[None, None, :], axis=0)[0]


def nest_distance(w: np.ndarray) -> np.ndarray:
    """DIST(s - n) for offsets w = s - n of shape (m, N): sum_i sin(w_i / 2)^2 (for m = 1 the paper's DIST)."""
    return np.sum(np.sin(np.asarray(w, dtype=float) / 2.0) ** 2, axis=0)
