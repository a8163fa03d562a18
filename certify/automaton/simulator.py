"""Monte Carlo simulation of the hierarchical controller: many starts on Q = S x B at once.

The paper's claim (4.2): the automaton brings almost every initial state (s, b) to the
goal (n, d).  A run succeeds when it reaches DONE (phi(b) <= done_phi) and then
DIST(s - n) <= nest_tol before the horizon.  DRIVE is integrated by vectorised
Dormand-Prince steps with guards located by bisection inside the step (the state after
a switch lies on the far side of the guard, so hysteresis is never bypassed); STEER
and DONE keep b fixed and use the exact flow of s' = -gain sin(s - target) / 2 saturated
to U1 (the input the automaton applies; with m steering coordinates s_i' = sat_i(-gain
sin(s_i - target_i) / 2), each coordinate on its own exact scalar flow, all for the same
time), their guards located by bisection along that flow.  Every accepted DRIVE step checks that b
stays in the free space and that phi did not rise.  Floats prove nothing: a simulation
is evidence about behaviour, never a certificate.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from certify.automaton.integrator import Tolerances, dp_step, next_step_size
from certify.automaton.plans import TWO_PI, Plans, nest_angle, rotate, rotation_time, wrap_angle
from certify.automaton.switching import (
    Mode,
    Thresholds,
    choose_branch,
    enters_drive,
    initial_mode,
    is_done,
    leaves_drive,
    nest_distance,
)


class Outcome(IntEnum):
    RUNNING = 0
    REACHED = 1
    HORIZON = 2
    SADDLE = 3
    LEFT_B = 4
    BUDGET = 5
    MINIMUM = 6
    CRITICAL = 7
    STALLED = 8


# Runs that reach the horizon where phi has no gradient are named by the kind of critical
# point they sit at (the signs of the Hessian's eigenvalues there), never guessed.
REASONS = {Outcome.HORIZON: "horizon reached", Outcome.SADDLE: "stopped at a saddle of phi",
           Outcome.MINIMUM: "stopped at a local minimum of phi other than d",
           Outcome.CRITICAL: "stopped at a critical point of phi (a maximum, or degenerate)",
           Outcome.LEFT_B: "left B", Outcome.BUDGET: "round budget exhausted",
           Outcome.STALLED: "stalled (its clock stopped: a DRIVE field that is not smooth there, or chattering)"}

# A rise of log phi by more than this (times 1 + |log phi|) over one DRIVE step is not round-off.
RISE_TOL = 1e-12
# |g| = |grad log(gamma^k / beta)| below this at the horizon: the run sits at a critical point of phi.
SADDLE_TOL = 1e-3
BISECTIONS = 48
# A mode that lasts at most this (relative to 1 + t) counts as zero-length.
ZERO_LENGTH = 1e-12
STEER_SAMPLES = 257
# A run whose last STALL_ROUNDS rounds (each one DRIVE step, or one closed-form STEER or DONE) moved its clock by
# less than STALL_FRACTION of min(horizon, STALL_ROUNDS h_max) (what those rounds could move it at most: steps
# are capped at h_max, whatever the horizon) has stalled: steps that small for that long come from a field
# that is not smooth where the run is (it slides along a kink of gamma, say), not from a smooth DRIVE field,
# whose steps are bounded below away from the guards.  It ends there, with its own outcome, instead of
# spending the round budget one tiny step per round.
STALL_ROUNDS = 1000
STALL_FRACTION = 1e-6


@dataclass(frozen=True)
class Options:
    horizon: float = 400.0
    tolerances: Tolerances = Tolerances()
    record: int = 16           # runs whose trajectories are kept for the pictures
    max_rounds: int = 2_000_000
    thresholds: Thresholds | None = None  # None: the spec's [automaton] table


@dataclass(frozen=True)
class Runs:
    """Per-run results of one simulation (arrays over runs, in start order)."""

    coords: tuple[str, ...]
    starts: np.ndarray          # (N, m + n): s then b
    finals: np.ndarray          # (N, m + n)
    outcome: np.ndarray         # Outcome codes
    time: np.ndarray            # time of success, or of the end of the run
    switches: np.ndarray        # mode transitions per run
    phi_rises: np.ndarray       # accepted DRIVE steps per run where phi rose beyond round-off
    zero_length: dict           # mode name -> count of modes left at the instant they were entered
    drive_steps: int
    rejected_steps: int
    guard_residual: float       # worst |a - align_leave| at a located DRIVE -> STEER switch
    trajectories: tuple = field(default=())  # per recorded run: columns t, mode, s (m), b (n), log_phi
    steer_dim: int = 1          # m = dim S: the trajectory columns 2 .. 2 + m hold s


def sample_starts(system, runs: int, seed: int, component: bool | None = None) -> np.ndarray:
    """Starts uniform on Q = S x B: s uniform on S, b uniform in B by rejection in B's root box.

    When B is the component of the free space that holds d (`[body] component = "destination"`, or
    component=True), points of the other components are rejected too (certify.automaton.component)."""
    if system.body_box is None:
        raise ValueError(f"{system.name}: B has no root box to sample from (declare [body] bounds)")
    rng = np.random.default_rng(seed)
    plans_box = [(0.0, TWO_PI)] * len(system.body_syms) if system.body_space == "torus" else \
        [(float(lo), float(hi)) for lo, hi in system.body_box]
    m = len(system.steer_syms)
    if system.steering_space != "interval":
        s_lo, s_hi = np.zeros((m, 1)), np.full((m, 1), TWO_PI)
    else:
        s_lo = np.array([[float(lo)] for lo, _ in system.steer_box])
        s_hi = np.array([[float(hi)] for _, hi in system.steer_box])
    inside = system.numeric.inside
    if component if component is not None else wants_component(system):
        from certify.automaton.component import destination_component

        inside = destination_component(system).contains
    kept: list[np.ndarray] = []
    count = 0
    lo = np.array([a for a, _ in plans_box])
    hi = np.array([b for _, b in plans_box])
    for _ in range(10_000):
        batch = max(64, 2 * (runs - count))
        B = lo[:, None] + (hi - lo)[:, None] * rng.random((len(lo), batch))
        B = B[:, inside(B)]
        kept.append(B)
        count += B.shape[1]
        if count >= runs:
            break
    else:
        raise ValueError(f"{system.name}: rejection sampling found too few points of B in its root box")
    B = np.concatenate(kept, axis=1)[:, :runs]
    S = s_lo + (s_hi - s_lo) * rng.random((m, runs))
    return np.vstack([S, B]).T.copy()


def wants_component(system) -> bool:
    """Whether the spec says B is the component of the free space that holds d."""
    try:
        return system.spec["body"].get("component") == "destination"
    except (KeyError, TypeError, AttributeError):
        return False


class _Recorder:
    """Keeps the trajectories of the first few runs (for the pictures)."""

    def __init__(self, count: int):
        self.rows: list[list] = [[] for _ in range(count)]
        self.count = count

    def add(self, idx: np.ndarray, t: np.ndarray, mode, Y: np.ndarray, lp: np.ndarray) -> None:
        sel = idx < self.count
        if not np.any(sel):
            return
        mode = np.broadcast_to(mode, idx.shape)
        for j in np.flatnonzero(sel):
            self.rows[idx[j]].append((float(t[j]), int(mode[j]), *map(float, Y[:, j]), float(lp[j])))

    def arrays(self) -> tuple:
        out = []
        for rows in self.rows:
            a = np.array(rows, dtype=float).reshape(-1, len(rows[0]) if rows else 3)
            out.append(a)
        return tuple(out)


@dataclass(eq=False)
class _Fleet:
    """Every run's state, one column per run: the automaton's mode, the clock, the integrator's memory."""

    plans: Plans
    th: Thresholds
    tol: Tolerances
    horizon: float
    Y: np.ndarray                 # (m + n, N): s then b
    t: np.ndarray
    h: np.ndarray                 # the next DRIVE step size
    lp: np.ndarray                # log phi(b)
    mode: np.ndarray
    outcome: np.ndarray
    end_time: np.ndarray
    switches: np.ndarray
    rises: np.ndarray
    mode_start: np.ndarray
    fsal: np.ndarray              # the field at Y (first-same-as-last), valid where fsal_ok
    fsal_ok: np.ndarray
    rec: _Recorder
    zero_length: dict = field(default_factory=lambda: {m.name: 0 for m in Mode})
    counters: dict = field(default_factory=lambda: {"drive_steps": 0, "rejected": 0, "residual": 0.0})
    window_rounds: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))  # rounds since window_t
    window_t: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def switch(self, idx, new_mode) -> None:
        # a mode left at the instant it was entered is the chattering that hysteresis prevents
        short = idx[self.t[idx] - self.mode_start[idx] <= ZERO_LENGTH * (1.0 + self.t[idx])]
        for m in Mode:
            self.zero_length[m.name] += int(np.sum(self.mode[short] == m))
        self.mode_start[idx] = self.t[idx]
        self.switches[idx] += 1
        self.mode[idx] = new_mode
        self.fsal_ok[idx] = False

    def finish(self, idx, code, when) -> None:
        self.outcome[idx] = code
        self.end_time[idx] = when


def _start(system, starts: np.ndarray, options: Options, plans: Plans) -> _Fleet:
    """Every run at its start: outside B it has left B; else the mode the guards give (initial_mode)."""
    th = options.thresholds or Thresholds.from_system(system)
    N = starts.shape[0]
    Y = starts.T.astype(float).copy()
    m = plans.m
    body = plans.body(Y[m:])
    outcome = np.full(N, Outcome.RUNNING, dtype=np.int8)
    outcome[~body.inside] = Outcome.LEFT_B
    ratio = plans.alignment(plans.contact(Y[:m], Y[m:], body.g), plans.branches(Y[m:], body.g).peak)
    fleet = _Fleet(plans=plans, th=th, tol=options.tolerances, horizon=float(options.horizon), Y=Y, t=np.zeros(N),
                   h=np.full(N, options.tolerances.h_initial), lp=body.log_phi.copy(),
                   mode=initial_mode(body.log_phi, ratio, th), outcome=outcome, end_time=np.zeros(N),
                   switches=np.zeros(N, dtype=np.int64), rises=np.zeros(N, dtype=np.int64), mode_start=np.zeros(N),
                   fsal=np.zeros_like(Y), fsal_ok=np.zeros(N, dtype=bool), rec=_Recorder(min(options.record, N)))
    fleet.window_rounds, fleet.window_t = np.zeros(N, dtype=np.int64), np.zeros(N)
    fleet.rec.add(np.arange(N), fleet.t, fleet.mode, Y, fleet.lp)
    return fleet


def _offsets(plans: Plans, S, target):
    """w = s - target per steering coordinate (wrapped into [-pi, pi) on a circle)."""
    return wrap_angle(S - target) if plans.periodic_s else S - target


def _place(plans: Plans, target, w):
    """The steering value target + w (modulo 2 pi on a circle)."""
    return np.mod(target + w, TWO_PI) if plans.periodic_s else target + w


def _resolve_done(f: _Fleet, idx) -> None:
    """DONE: the exact flow towards n; success when DIST(s - n) <= nest_tol in time."""
    plans, Y, m = f.plans, f.Y, f.plans.m
    if m == 1:
        w0 = _offsets(plans, Y[0, idx], plans.nest)
        w1 = np.sign(w0) * np.minimum(np.abs(w0), f.th.nest_angle)
        dt = rotation_time(w0, w1, plans.nest_gain, plans.u1)
    else:
        w0 = _offsets(plans, Y[:m, idx], plans.nest)
        dt = _nest_time(f, w0)
        w1 = rotate(w0, plans.nest_gain, np.where(np.isfinite(dt), dt, 0.0), plans.u1)
    ok = f.t[idx] + dt <= f.horizon
    dt = np.where(ok, dt, f.horizon - f.t[idx])
    w_end = np.where(ok, w1, rotate(w0, plans.nest_gain, dt, plans.u1))
    _record_rotation(f.rec, idx, f.t, w0, w_end, plans.nest, plans.nest_gain, Mode.DONE, Y, f.lp, plans.u1, m=m)
    if m == 1:
        Y[0, idx] = _place(plans, plans.nest, w_end)
    else:
        Y[:m, idx] = _place(plans, plans.nest, w_end)
    f.t[idx] += dt
    f.finish(idx[ok], Outcome.REACHED, f.t[idx[ok]])
    f.finish(idx[~ok], Outcome.HORIZON, f.t[idx[~ok]])


def _nest_time(f: _Fleet, w0):
    """m >= 2: the first time at which DIST(w(t)) = sum_i sin(w_i(t) / 2)^2 <= nest_tol along the exact
    per-coordinate DONE flow (each term falls monotonically, so the crossing is bisected in t; +inf if never)."""
    plans, m = f.plans, f.plans.m
    # by the time every |w_i| is at most the angle of nest_tol / m, the sum is at most nest_tol
    w1 = np.sign(w0) * np.minimum(np.abs(w0), nest_angle(f.th.nest_tol / m))
    hi = np.max(rotation_time(w0, w1, plans.nest_gain, plans.u1), axis=0)
    lo = np.zeros_like(hi)
    finite = np.isfinite(hi)
    hi_f = np.where(finite, hi, 0.0)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi_f)
        there = nest_distance(rotate(w0, plans.nest_gain, mid, plans.u1)) <= f.th.nest_tol
        hi_f = np.where(there, mid, hi_f)
        lo = np.where(there, lo, mid)
    return np.where(finite, hi_f, np.inf)


def _flow(plans: Plans, w0, gain: float, lam):
    """m >= 2: the exact STEER flow at 'progress' lam in [0, 1] (shape (N, G)): time t = T (-log lam), with T
    the time the slowest coordinate takes to shrink its offset by the factor e; lam = 0 is t = infinity."""
    T = np.max(rotation_time(w0, w0 / np.e, gain, plans.u1), axis=0)  # (N,)
    T = np.where(np.isfinite(T) & (T > 0), T, 1.0)
    with np.errstate(divide="ignore"):
        t = T[:, None] * -np.log(lam)
    W = rotate(w0[:, :, None], gain, t[None, :, :], tuple(np.asarray(u)[..., None] for u in plans.u1))
    return W, t


def _steer_target(f: _Fleet, w0, z, B, g, peak):
    """The w = s - z at which the STEER flow from w0 first reaches align_enter (bisected), and whether it does."""
    frac = 1.0 - np.linspace(0.0, 1.0, STEER_SAMPLES)
    W = w0[:, None] * frac[None, :]
    r = f.plans.alignment(f.plans.contact_grid(z[:, None] + W, B, g), peak[:, None])
    ok = enters_drive(r, f.th)
    found = ok.any(axis=1)
    first = np.argmax(ok, axis=1)
    lo = W[np.arange(w0.size), np.maximum(first - 1, 0)]
    hi = W[np.arange(w0.size), first]
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        passed = enters_drive(f.plans.alignment(f.plans.contact(z + mid, B, g), peak), f.th)
        hi = np.where(passed, mid, hi)
        lo = np.where(passed, lo, mid)
    return np.where(found & (first > 0), hi, np.where(found, w0, 0.0)), found


def _steer_target_vector(f: _Fleet, w0, z, B, g, peak):
    """m >= 2: as _steer_target, along the exact per-coordinate flow parametrised by its progress (_flow);
    also returns the time the flow takes to get there (+inf when it never does)."""
    plans, N = f.plans, w0.shape[1]
    lam = np.broadcast_to(1.0 - np.linspace(0.0, 1.0, STEER_SAMPLES), (N, STEER_SAMPLES))
    W, _ = _flow(plans, w0, plans.steer_gain, lam)
    r = plans.alignment(plans.contact_grid(z[:, :, None] + W, B, g), peak[:, None])
    ok = enters_drive(r, f.th)
    found = ok.any(axis=1)
    first = np.argmax(ok, axis=1)
    rows = np.arange(N)
    lo, hi = lam[rows, np.maximum(first - 1, 0)], lam[rows, first]
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        Wm = _flow(plans, w0, plans.steer_gain, mid[:, None])[0][:, :, 0]
        passed = enters_drive(plans.alignment(plans.contact(z + Wm, B, g), peak), f.th)
        hi = np.where(passed, mid, hi)
        lo = np.where(passed, lo, mid)
    lam_end = np.where(found & (first > 0), hi, np.where(found, 1.0, 0.0))
    W, t = _flow(plans, w0, plans.steer_gain, lam_end[:, None])
    return W[:, :, 0], found, t[:, 0]


def _resolve_steer(f: _Fleet, idx) -> None:
    """STEER: b fixed; the exact flow towards z_mu(b) until the alignment reaches align_enter, then DRIVE."""
    plans, Y, m = f.plans, f.Y, f.plans.m
    B = Y[m:, idx]
    S = Y[0, idx] if m == 1 else Y[:m, idx]
    bv = plans.body(B)
    branches = plans.branches(B, bv.g)
    z = choose_branch(S, branches, plans.periodic_s)
    w0 = _offsets(plans, S, z)
    if m == 1:
        w1, found = _steer_target(f, w0, z, B, bv.g, branches.peak)
        dt = rotation_time(w0, w1, plans.steer_gain, plans.u1)
    else:
        w1, found, dt = _steer_target_vector(f, w0, z, B, bv.g, branches.peak)
    ok = found & (f.t[idx] + dt <= f.horizon)
    dt_run = np.where(ok, dt, f.horizon - f.t[idx])
    w_end = np.where(ok, w1, rotate(w0, plans.steer_gain, dt_run, plans.u1))
    _record_rotation(f.rec, idx, f.t, w0, w_end, z, plans.steer_gain, Mode.STEER, Y, f.lp, plans.u1, m=m)
    if m == 1:
        Y[0, idx] = _place(plans, z, w_end)
    else:
        Y[:m, idx] = _place(plans, z, w_end)
    f.t[idx] += dt_run
    go = idx[ok]
    f.switch(go, Mode.DRIVE)
    f.rec.add(go, f.t[go], Mode.DRIVE, Y[:, go], f.lp[go])
    stop = idx[~ok]
    f.finish(stop, Outcome.HORIZON, f.t[stop])


def _drive_guards(f: _Fleet, Yx, bv, pi):
    """(enter DONE, leave DRIVE for STEER, left B, alignment ratio) at states Yx under DRIVE."""
    ratio = f.plans.alignment(pi, f.plans.peak(Yx[f.plans.m:], bv.g))
    return is_done(bv.log_phi, f.th), leaves_drive(ratio, f.th), ~bv.inside, ratio


def _guard_value(f: _Fleet, Yx):
    """min of the DRIVE guards' margins: > 0 while DRIVE goes on, <= 0 once a guard holds."""
    m = f.plans.m
    bv = f.plans.body(Yx[m:])
    ratio = f.plans.alignment(f.plans.contact(Yx[:m], Yx[m:], bv.g), f.plans.peak(Yx[m:], bv.g))
    value = np.minimum(ratio - f.th.align_leave, bv.log_phi - f.th.log_done_phi)
    return np.where(bv.inside & np.isfinite(value), value, -1.0)


def _drive_step(f: _Fleet, idx):
    """One Dormand-Prince step of DRIVE for the runs idx: (the step, the accepted ones); runs stuck outside B end."""
    Y0 = f.Y[:, idx]
    need = ~f.fsal_ok[idx]
    if np.any(need):
        f.fsal[:, idx[need]] = f.plans.drive_field(Y0[:, need])[0]
        f.fsal_ok[idx[need]] = True
    hh = np.minimum(f.h[idx], f.horizon - f.t[idx])
    st = dp_step(f.plans.drive_field, Y0, f.fsal[:, idx], hh, f.tol)
    floor = hh <= f.tol.h_min
    # at the smallest step a finite error is accepted; a stage outside B there means b has left B
    accept = (st.error <= 1.0) | (floor & np.isfinite(st.error))
    stuck = floor & ~np.isfinite(st.error)
    f.counters["drive_steps"] += int(np.sum(accept))
    f.counters["rejected"] += int(np.sum(~accept))
    f.h[idx] = np.maximum(next_step_size(hh, st.error, f.tol), f.tol.h_min)
    if np.any(stuck):
        f.finish(idx[stuck], Outcome.LEFT_B, f.t[idx[stuck]])
    return st, hh, accept


def _locate_guards(f: _Fleet, st, accept, done, leave, out, Y_new, lp_new, ha) -> None:
    """Where a guard fired inside the step, move the end of the step back to the guard (bisection in theta)."""
    fired = np.flatnonzero(done | leave | out)
    sub = st.take(np.flatnonzero(accept)[fired])
    theta = _locate(lambda Yx: _guard_value(f, Yx), sub)
    Yf = sub.dense(theta)
    m = f.plans.m
    bf = f.plans.body(Yf[m:])
    df, _, of, rf = _drive_guards(f, Yf, bf, f.plans.contact(Yf[:m], Yf[m:], bf.g))
    # the located state has margin <= 0: a guard's boundary belongs to the switch
    lf = ~df & ~of
    Y_new[:, fired] = Yf
    lp_new[fired] = bf.log_phi
    ha[fired] = ha[fired] * theta
    done[fired], leave[fired], out[fired] = df, lf, of
    if np.any(lf & ~df):
        f.counters["residual"] = max(f.counters["residual"], float(np.max(np.abs(rf[lf & ~df] - f.th.align_leave))))


def _advance_drive(f: _Fleet, idx) -> None:
    """DRIVE for the runs idx: one step, its guards located, phi's rises counted, the switches made."""
    st, hh, accept = _drive_step(f, idx)
    if not np.any(accept):
        return
    a_idx = idx[accept]
    bv, pi = st.extra
    done, leave, out, _ = _drive_guards(f, st.Y[:, accept], _take(bv, accept), pi[accept])
    lp_new = bv.log_phi[accept].copy()
    Y_new = st.Y[:, accept].copy()
    ha = hh[accept].copy()
    if np.any(done | leave | out):
        _locate_guards(f, st, accept, done, leave, out, Y_new, lp_new, ha)
    f.rises[a_idx] += lp_new - f.lp[a_idx] > RISE_TOL * (1.0 + np.abs(f.lp[a_idx]))
    f.Y[:, a_idx] = Y_new
    if f.plans.periodic_s:
        f.Y[:f.plans.m, a_idx] = np.mod(f.Y[:f.plans.m, a_idx], TWO_PI)
    f.t[a_idx] += ha
    f.lp[a_idx] = lp_new
    f.fsal[:, a_idx] = st.K_end[:, accept]
    f.rec.add(a_idx, f.t[a_idx], Mode.DRIVE, f.Y[:, a_idx], f.lp[a_idx])
    left = a_idx[out]
    f.finish(left, Outcome.LEFT_B, f.t[left])
    f.switch(a_idx[done & ~out], Mode.DONE)
    f.switch(a_idx[leave & ~done & ~out], Mode.STEER)
    # a DRIVE that reached its end before the horizon keeps running; one at the horizon stops
    at_end = a_idx[(f.mode[a_idx] == Mode.DRIVE) & (f.t[a_idx] >= f.horizon) & (f.outcome[a_idx] == Outcome.RUNNING)]
    f.finish(at_end, Outcome.HORIZON, f.t[at_end])


def _round(f: _Fleet) -> None:
    """One round of the automaton: DONE and STEER resolved in closed form, one DRIVE step for the others;
    then the runs whose clock stopped advancing end as stalled (_end_stalls)."""
    running = np.flatnonzero(f.outcome == Outcome.RUNNING)
    for m, action in ((Mode.DONE, _resolve_done), (Mode.STEER, _resolve_steer)):
        idx = np.flatnonzero((f.outcome == Outcome.RUNNING) & (f.mode == m))
        if idx.size:
            action(f, idx)
    idx = np.flatnonzero((f.outcome == Outcome.RUNNING) & (f.mode == Mode.DRIVE))
    if idx.size:
        _advance_drive(f, idx)
    _end_stalls(f, running)


def _end_stalls(f: _Fleet, idx) -> None:
    """Count the round for the runs idx; a run whose last STALL_ROUNDS rounds moved its clock by less than
    STALL_FRACTION of min(horizon, STALL_ROUNDS h_max) (and is still running) ends as STALLED."""
    f.window_rounds[idx] += 1
    full = idx[f.window_rounds[idx] >= STALL_ROUNDS]
    if not full.size:
        return
    least = STALL_FRACTION * min(f.horizon, STALL_ROUNDS * f.tol.h_max)
    stalled = full[(f.outcome[full] == Outcome.RUNNING) & (f.t[full] - f.window_t[full] < least)]
    f.finish(stalled, Outcome.STALLED, f.t[stalled])
    f.window_rounds[full], f.window_t[full] = 0, f.t[full]


def _classify_stalls(f: _Fleet) -> None:
    """A run that ran out of time where phi has no gradient sits at a critical point of phi: which kind."""
    hz = np.flatnonzero(f.outcome == Outcome.HORIZON)
    if hz.size:
        m = f.plans.m
        gnorm = np.linalg.norm(f.plans.body(f.Y[m:, hz]).g, axis=0)
        stuck = hz[gnorm < SADDLE_TOL]
        if stuck.size:
            f.outcome[stuck] = critical_kind(f.plans, f.Y[m:, stuck])


def critical_kind(plans: Plans, B: np.ndarray) -> np.ndarray:
    """Outcome.MINIMUM, SADDLE or CRITICAL for body points B (n, N) near critical points of phi.

    The Hessian of log(gamma^k / beta) by central differences of its gradient g; at a
    critical point it is a positive multiple of phi's (phi is an increasing function of
    gamma^k / beta), so the signs of its eigenvalues give the kind of the critical point.
    """
    B = np.asarray(B, dtype=float)
    n, N = B.shape
    H = np.empty((N, n, n))
    for j in range(n):
        h = 1e-5 * (1.0 + np.abs(B[j]))
        up, down = B.copy(), B.copy()
        up[j] += h
        down[j] -= h
        H[:, :, j] = ((plans.body(up).g - plans.body(down).g) / (2 * h)).T
    H = 0.5 * (H + np.swapaxes(H, 1, 2))
    out = np.full(N, int(Outcome.CRITICAL))
    good = np.all(np.isfinite(H), axis=(1, 2))
    if np.any(good):
        eig = np.linalg.eigvalsh(H[good])
        tol = 1e-6 * np.max(np.abs(eig), axis=1, keepdims=True)
        neg, pos = np.sum(eig < -tol, axis=1), np.sum(eig > tol, axis=1)
        kind = np.where(pos == n, int(Outcome.MINIMUM),
                        np.where((neg > 0) & (pos > 0) & (neg + pos == n), int(Outcome.SADDLE), int(Outcome.CRITICAL)))
        out[good] = kind
    return out


def simulate(system, starts: np.ndarray, options: Options = Options(),
             progress: Callable[[int, int], None] | None = None, plans: Plans | None = None) -> Runs:
    """Run the automaton from every start (rows of `starts`: s then b) up to the horizon.

    The steps: `_start` (modes from the guards), then rounds of `_round` (`_resolve_done`, `_resolve_steer`,
    `_advance_drive`) until every run has ended or `max_rounds` is spent, then `_classify_stalls`."""
    plans = plans or Plans.from_system(system)
    if plans.steering_moves_body() > 0:
        raise ValueError(f"{system.name}: delta(0, u1) is not 0 on U1, so STEER and DONE would move b "
                         f"(inputs.decoupled fails); the automaton cannot be simulated")
    f = _start(system, starts, options, plans)
    N = starts.shape[0]
    for _ in range(options.max_rounds):
        if not np.any(f.outcome == Outcome.RUNNING):
            break
        _round(f)
        if progress is not None:
            progress(int(np.sum(f.outcome != Outcome.RUNNING)), N)
    else:
        still = np.flatnonzero(f.outcome == Outcome.RUNNING)
        f.finish(still, Outcome.BUDGET, f.t[still])
    _classify_stalls(f)
    return Runs(coords=tuple(system.steer_coords) + tuple(system.body_coords), starts=starts.copy(),
                finals=f.Y.T.copy(), outcome=f.outcome, time=f.end_time, switches=f.switches, phi_rises=f.rises,
                zero_length=f.zero_length, drive_steps=f.counters["drive_steps"],
                rejected_steps=f.counters["rejected"], guard_residual=f.counters["residual"],
                trajectories=f.rec.arrays(), steer_dim=plans.m)


def _take(bv, mask):
    from certify.automaton.plans import BodyValues

    return BodyValues(e=bv.e[:, mask], inside=bv.inside[mask], g=bv.g[:, mask], log_phi=bv.log_phi[mask],
                      one_minus_F=bv.one_minus_F[mask])


def _locate(guard_value, step, tol_value: float = 1e-12, tol_theta: float = 1e-15, iterations: int = 80):
    """The first guard crossing inside a DRIVE step, on the step's continuous extension.

    guard_value(Y) is positive while no guard holds and <= 0 once one does (a minimum of
    the guards' margins, so continuous; the guards' boundaries count as holding, which
    differs from the strict DRIVE guard a < align_leave only on a set of measure zero);
    it is > 0 at the step's start (theta = 0) and <= 0 at its end (theta = 1).  Illinois regula falsi with a bisection fallback keeps
    a bracket [lo, hi]; the returned fraction is hi, on the far side of the guard, within
    tol_value of it (or the bracket is narrower than tol_theta).
    """
    N = step.h.shape[0]
    lo, hi = np.zeros(N), np.ones(N)
    g_lo = guard_value(step.Y0)
    g_hi = guard_value(step.Y)
    side = np.zeros(N, dtype=np.int8)
    for _ in range(iterations):
        open_ = ((hi - lo) > tol_theta) & (g_hi < -tol_value)
        if not np.any(open_):
            break
        with np.errstate(all="ignore"):
            c = hi - g_hi * (hi - lo) / (g_hi - g_lo)
        bad = ~np.isfinite(c) | (c <= lo) | (c >= hi)
        c = np.where(bad, 0.5 * (lo + hi), c)
        c = np.where(open_, c, hi)
        g_c = guard_value(step.dense(c))
        fired = g_c <= 0
        # Illinois: halve the stale end's value when the same end is kept twice
        g_lo = np.where(fired & (side == 1), 0.5 * g_lo, g_lo)
        g_hi = np.where(~fired & (side == -1), 0.5 * g_hi, g_hi)
        hi, g_hi = np.where(open_ & fired, c, hi), np.where(open_ & fired, g_c, g_hi)
        lo, g_lo = np.where(open_ & ~fired, c, lo), np.where(open_ & ~fired, g_c, g_lo)
        side = np.where(fired, 1, -1).astype(np.int8)
    return hi


def _record_rotation(rec, idx, t, w0, w_end, target, gain, mode, Y, lp, u1=None, points: int = 12, m: int = 1):
    """Record a STEER or DONE segment (b fixed) as samples of the exact (saturated) flow, per coordinate when m > 1."""
    sel = np.flatnonzero(idx < rec.count)
    if not sel.size:
        return
    if m == 1:
        w0, w_end = w0[None, :], w_end[None, :]
        target = np.broadcast_to(target, idx.shape)[None, :]
        u1 = None if u1 is None else tuple(np.full((1, 1), float(u)) for u in u1)
    else:
        target = np.broadcast_to(target, w0.shape)
    for j in sel:
        lo_hi = None if u1 is None else tuple(np.asarray(u)[:, 0] for u in u1)
        times = rotation_time(w0[:, j], w_end[:, j], gain, lo_hi)
        times = np.where(np.isfinite(times), times, 0.0)
        total = float(np.max(times))
        for tau in np.linspace(0.0, total, points)[1:] if total > 0 else ():
            w = rotate(w0[:, j], gain, tau, lo_hi)
            yy = Y[:, idx[j]].copy()
            yy[:m] = target[:, j] + w
            rec.rows[idx[j]].append((float(t[idx[j]] + tau), int(mode), *map(float, yy), float(lp[idx[j]])))
