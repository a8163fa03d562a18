"""Vectorised Dormand-Prince 5(4) steps with one step size per trajectory (the DRIVE flow).

Every trajectory of a batch takes its own step h_i; the error estimate is the standard
embedded 4th-order difference, measured in a mixed absolute/relative norm per trajectory.
A stage that leaves the interior of B evaluates to NaN, which makes the step's error
NaN: the step is rejected and retried with a smaller h.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# The Dormand-Prince tableau (Hairer, Norsett, Wanner, Solving ODEs I, II.5).
A = (
    (),
    (1 / 5,),
    (3 / 40, 9 / 40),
    (44 / 45, -56 / 15, 32 / 9),
    (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
    (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
)
# 5th-order weights minus the embedded 4th-order weights.
E = (71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40)


@dataclass(frozen=True)
class Tolerances:
    rtol: float = 1e-8
    atol: float = 1e-10
    h_initial: float = 1e-2
    h_max: float = 1.0
    h_min: float = 1e-12


# The continuous extension of order 4 (the coefficients scipy's RK45 uses): the state at
# a fraction theta of the step is Y0 + h sum_i K_i (P_i . (theta, theta^2, theta^3, theta^4)).
P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])


@dataclass(frozen=True)
class Step:
    """One attempted step per trajectory: the new state, the stages and the error norm."""

    Y0: np.ndarray
    Y: np.ndarray
    K: tuple
    h: np.ndarray
    error: np.ndarray
    extra: tuple

    @property
    def K_end(self) -> np.ndarray:
        return self.K[6]

    def take(self, mask) -> Step:
        return Step(Y0=self.Y0[:, mask], Y=self.Y[:, mask], K=tuple(k[:, mask] for k in self.K), h=self.h[mask],
                    error=self.error[mask], extra=())

    def dense(self, theta: np.ndarray) -> np.ndarray:
        """The state at the fraction theta (shape (N,)) of the step, by the continuous extension."""
        powers = np.stack([theta, theta ** 2, theta ** 3, theta ** 4])  # (4, N)
        weights = P @ powers  # (7, N)
        return self.Y0 + self.h * sum(w * k for w, k in zip(weights, self.K))


def dp_step(field, Y0: np.ndarray, K1: np.ndarray, h: np.ndarray, tol: Tolerances) -> Step:
    """A Dormand-Prince step of length h (shape (N,)) from Y0 (shape (d, N)) with K1 = field(Y0).

    `field(Y)` returns (dY, *extra); the extra values at the new state (the last stage,
    first-same-as-last) are handed back so that guards need no further evaluation.
    """
    K = [K1]
    extra = ()
    for i in range(1, 7):
        Yi = Y0 + h * sum(a * k for a, k in zip(A[i], K) if a != 0.0)
        out = field(Yi)
        K.append(out[0])
        extra = out[1:]
    Y1 = Yi  # the last stage is the 5th-order solution
    err = h * sum(e * k for e, k in zip(E, K) if e != 0.0)
    scale = tol.atol + tol.rtol * np.maximum(np.abs(Y0), np.abs(Y1))
    with np.errstate(all="ignore"):
        norm = np.sqrt(np.mean((err / scale) ** 2, axis=0))
    norm = np.where(np.isfinite(norm), norm, np.inf)
    return Step(Y0=Y0, Y=Y1, K=tuple(K), h=np.asarray(h, dtype=float), error=norm, extra=extra)


def next_step_size(h: np.ndarray, error: np.ndarray, tol: Tolerances) -> np.ndarray:
    """The usual controller h * 0.9 * error^(-1/5), bounded in [h/5, 5h] and by h_max; 1/4 after a NaN."""
    with np.errstate(divide="ignore", invalid="ignore"):
        factor = np.where(error > 0, 0.9 * error ** -0.2, 5.0)
    factor = np.where(np.isfinite(error), np.clip(factor, 0.2, 5.0), 0.25)
    return np.minimum(h * factor, tol.h_max)
