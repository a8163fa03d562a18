"""Benchmark: the vectorised simulator against per-trajectory scipy solve_ivp with events.

Both run the same automaton with the same tolerances: the baseline integrates each run
alone, mode by mode, with solve_ivp (RK45) and terminal events for the guards, STEER and
DONE saturated to U1 as the automaton applies them; the vectorised simulator integrates
all runs together.  The fair baseline (log projection only) has a plain scalar DRIVE
right-hand side and scalar guards (math on floats, compiled once with sympy.lambdify):
log phi for DONE, pi(s, b) = g(b) . c(s, b) for the alignment; the alignment's
denominator max_s |pi(., b)| is the automaton's own (the spec's branches, else its grid
and Newton refinement, called on one column), computed once per STEER phase (b does not
move there) and at every guard evaluation in DRIVE.  For reference, the unfair baseline
calls the vectorised field and guards one column at a time.  The baseline is timed on a
subsample of the same starts and compared per run; the printed ratio is baseline CPU
seconds per run / vectorised CPU seconds per run, measured in this one process.  No
assertion is made on time.

    python benchmarks/bench_simulate.py [--runs 10000] [--baseline-runs 40] [SPEC ...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from certify.automaton import Options, Plans, sample_starts, simulate
from certify.automaton.plans import TWO_PI, wrap_angle
from certify.automaton.switching import Thresholds, choose_branch
from certify.system import load_system


def _scalar_modules():
    import math

    def bump(x):
        return math.exp(1.0 - 1.0 / (1.0 - x)) if x < 1.0 else 0.0

    return [{"bump": bump, "DIST": lambda x: (1.0 - math.cos(x)) / 2.0}, "math"]


def scalar_guards(system, plans: Plans):
    """The automaton's guards with scalar float math: (log phi(b), pi(s, b), max_s |pi(., b)|)."""
    import sympy

    scalar, k = _scalar_modules(), sympy.Integer(system.k)
    args = list(system.steer_syms) + list(system.body_syms)
    log_phi = sympy.log(system.gamma) - sympy.log(system.gamma ** k + system.beta) / k
    lp_fn = sympy.lambdify(list(system.body_syms), log_phi, modules=scalar)
    pi_fn = sympy.lambdify(args, sum(g * c for g, c in zip(system.log_gradient, system.c)), modules=scalar)

    def peak(b):
        col = np.asarray(b, dtype=float).reshape(-1, 1)
        return float(plans.peak(col, plans.body(col).g)[0])

    return (lambda b: float(lp_fn(*b))), (lambda s, b: float(pi_fn(s, *b))), peak


def scalar_drive_field(system):
    """q -> q' under DRIVE as plain float math: the fair scalar right-hand side (log projection)."""
    import math

    import sympy

    scalar = _scalar_modules()
    args = list(system.steer_syms) + list(system.body_syms)
    g_fn = sympy.lambdify(args, list(system.log_gradient), modules=scalar)
    c_fn = sympy.lambdify(args, list(system.c), modules=scalar)
    u_fn = sympy.lambdify([system.v], [system.plans.drive_u0, system.plans.drive_u1], modules=scalar)
    d_fn = sympy.lambdify([system.u0, system.u1], system.delta, modules=scalar)
    gain = float(system.plans.drive_gain)

    def field(_t, q):
        gq, cq = g_fn(*q), c_fn(*q)
        p = sum(x * y for x, y in zip(gq, cq))
        u0, u1 = u_fn(-gain * p / (1.0 + math.fabs(p)))
        d = d_fn(u0, u1)
        return [u1] + [ci * d for ci in cq]

    return field


def baseline_run(plans: Plans, th: Thresholds, start: np.ndarray, horizon: float, tol,
                 drive=None, guards=None) -> tuple[bool, float]:
    """One run of the automaton with solve_ivp per mode; returns (reached (n, d), time).

    drive and guards (scalar_drive_field, scalar_guards) make the fair baseline; None: the vectorised
    field and guards one column at a time."""
    y = start.astype(float).copy()
    t = 0.0
    lo, hi = plans.u1

    def col(v):
        return np.asarray(v, dtype=float).reshape(-1, 1)

    def ratio_at(s, b):
        bv = plans.body(col(b))
        return float(plans.alignment(plans.contact(np.array([s]), col(b), bv.g), plans.peak(col(b), bv.g))[0])

    def log_phi(b):
        return float(plans.body(col(b)).log_phi[0])

    if guards is not None:
        log_phi, pi, peak = guards

        def ratio_at(s, b, top=None):  # noqa: F811 - the scalar guard replaces the one-column one
            top = peak(b) if top is None else top
            return min(abs(pi(s, b)) / top, 1.0) if top > 0 else 0.0

    mode = "DONE" if log_phi(y[1:]) <= th.log_done_phi else ("DRIVE" if ratio_at(y[0], y[1:]) >= th.align_enter
                                                             else "STEER")
    while t < horizon:
        if mode == "DONE":
            def f(_t, s):
                return [min(max(-plans.nest_gain * np.sin(s[0] - plans.nest) / 2, lo), hi)]

            def nested(_t, s):
                return np.sin((s[0] - plans.nest) / 2) ** 2 - th.nest_tol
            nested.terminal, nested.direction = True, -1
            if nested(0, y[:1]) <= 0:
                return True, t
            sol = solve_ivp(f, (t, horizon), y[:1], rtol=tol.rtol, atol=tol.atol, events=[nested])
            return bool(sol.status == 1), float(sol.t[-1])
        if mode == "STEER":
            b = y[1:]
            bv = plans.body(col(b))
            z = float(choose_branch(np.array([y[0]]), plans.branches(col(b), bv.g), plans.periodic_s)[0])

            def f(_t, s, z=z):
                return [min(max(-plans.steer_gain * np.sin(s[0] - z) / 2, lo), hi)]

            if guards is not None:
                top = peak(b)  # b is fixed during STEER: its peak once

                def aligned(_t, s, b=b, top=top):
                    return ratio_at(s[0], b, top) - th.align_enter
            else:
                def aligned(_t, s, b=b):
                    return ratio_at(s[0], b) - th.align_enter
            aligned.terminal, aligned.direction = True, 1
            sol = solve_ivp(f, (t, horizon), y[:1], rtol=tol.rtol, atol=tol.atol, events=[aligned])
            if sol.status != 1:
                return False, horizon
            t, y[0] = float(sol.t[-1]), float(sol.y[0, -1]) + 1e-12 * np.sign(wrap_angle(z - sol.y[0, -1]))
            mode = "DRIVE"
            continue

        def f(_t, q):
            if drive is not None:
                return drive(_t, q)
            dY, _, _ = plans.drive_field(col(q))
            return dY[:, 0]

        def done(_t, q):
            return log_phi(q[1:]) - th.log_done_phi
        done.terminal, done.direction = True, -1

        def leave(_t, q):
            return ratio_at(q[0], q[1:]) - th.align_leave
        leave.terminal, leave.direction = True, -1
        sol = solve_ivp(f, (t, horizon), y, rtol=tol.rtol, atol=tol.atol, max_step=tol.h_max, events=[done, leave])
        if sol.status != 1:
            return False, horizon
        t, y = float(sol.t[-1]), sol.y[:, -1].copy()
        mode = "DONE" if len(sol.t_events[0]) else "STEER"
        if plans.periodic_s:
            y[0] = np.mod(y[0], TWO_PI)
    return False, horizon


def bench(path: str, runs: int, baseline_runs: int, seed: int) -> None:
    system = load_system(path)
    plans = Plans.from_system(system)
    th = Thresholds.from_system(system)
    options = Options(horizon=float(system.simulation.horizon))
    starts = sample_starts(system, runs, seed)

    t0 = time.process_time()
    result = simulate(system, starts, options, plans=plans)
    vec = time.process_time() - t0
    ok = result.outcome == 1
    per_vec = vec / runs
    print(f"{system.name}: vectorised {runs} runs in {vec:.2f} CPU-s ({1e3 * per_vec:.3f} ms/run), "
          f"success {ok.mean():.4f}, phi rises {int(result.phi_rises.sum())}, "
          f"zero-length modes {sum(result.zero_length.values())}")
    fair = system.plans.projection == "log"
    scalar_field = scalar_drive_field(system) if fair else None
    guards = scalar_guards(system, plans) if fair else None
    for label, drive, guard in (("scalar right-hand side and guards (fair)", scalar_field, guards),
                                ("vectorised field and guards one column at a time (unfair)", None, None)):
        if label.startswith("scalar") and drive is None:
            continue
        t0 = time.process_time()
        base = [baseline_run(plans, th, starts[i], options.horizon, options.tolerances, drive, guard)
                for i in range(baseline_runs)]
        scalar = time.process_time() - t0
        agree = sum(int(b[0] == bool(ok[i])) for i, b in enumerate(base))
        per_base = scalar / baseline_runs
        print(f"{system.name}: solve_ivp, {label}: {baseline_runs} runs in {scalar:.2f} CPU-s "
              f"({1e3 * per_base:.1f} ms/run), success {np.mean([b[0] for b in base]):.4f}, outcome agrees on "
              f"{agree}/{baseline_runs}; speed-up per run = {per_base / per_vec:.1f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("specs", nargs="*", default=["systems/unicycle.toml", "systems/beads.toml"])
    parser.add_argument("--runs", type=int, default=10_000)
    parser.add_argument("--baseline-runs", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for path in args.specs:
        bench(path, args.runs, args.baseline_runs, args.seed)


if __name__ == "__main__":
    main()
