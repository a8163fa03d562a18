"""Falsification by sampling: the fast first pass over every analytic obligation.

Each function searches for a counterexample and returns Evidence with claim "REFUTED"
only when the witness was re-evaluated rigorously (arb at an exact rational point) and
the claim fails there for certain; otherwise claim None and a reason in words
("sampling found no counterexample in N points", or the candidate, not yet certified).
Sampling never claims PROVED.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from certify.engines import sampling
from certify.engines.arb_eval import arb_float, run_arb, sign_of
from certify.expr.program import Program
from certify.obligations.declaration import SearchContext
from certify.verdict import Evidence, Witness


def _exact(p) -> list[Fraction]:
    return [Fraction(float(x)) for x in p]


def _interior_samples(system, n, seed):
    ns = system.numeric
    if system.body_box is None:
        return None
    pts = sampling.sobol(system.body_box, n, seed)
    return pts[:, ns.inside(pts)]


def _no_box(method="sampling"):
    return Evidence(method, None, "B is not known to be bounded: declare [body] bounds to sample and certify it")


def falsify_morse(system, ctx: SearchContext) -> Evidence:
    """Candidate spurious minima: many descents on psi = log(gamma^k / beta) from Sobol starts."""
    samples, seed = ctx.samples, ctx.seed
    if system.body_box is None:
        return _no_box()
    ns = system.numeric
    starts = _interior_samples(system, min(samples, 4096), seed)
    if starts is None or starts.shape[1] == 0:
        return Evidence("sampling", None, "sampling found no interior point of B")
    ends = sampling.descend(ns, starts, system.body_box, system.body_periodic)
    d = np.array([float(q) for q in system.destination])
    width = max(float(b - a) for a, b in system.body_box)
    reps = sampling.cluster(ends, 1e-3 * width, system.body_periodic)
    candidates = []
    for p in reps:
        if sampling.periodic_distance(p, d, system.body_periodic) < 1e-3 * width:
            continue
        g = ns.g(p[:, None])[:, 0]
        H = sampling.hessian_fd(ns, p)
        eig = np.linalg.eigvalsh(H)
        if np.all(eig > 0) and np.linalg.norm(g) < 1e-5 * (1 + np.abs(eig).max()):
            candidates.append((p, float(np.exp(ns.log_phi(p[:, None])[0]))))
    if candidates:
        p, phi = candidates[0]
        where = ", ".join(f"{x:.4f}" for x in p)
        return Evidence("sampling", None, f"candidate spurious minimum near ({where}), phi = {phi:.4g}, "
                        "not yet certified", detail={"candidates": [[float(x) for x in c[0]] for c in candidates]})
    return Evidence("sampling", None, f"sampling found no spurious minimum in {starts.shape[1]} descents")


def falsify_boundary(system, ctx: SearchContext) -> Evidence:
    samples, seed = ctx.samples, ctx.seed
    if system.body_box is None:
        return _no_box()
    pts = _interior_samples(system, samples, seed)
    if pts is None or pts.shape[1] == 0:
        return Evidence("sampling", None, "sampling found no interior point of B")
    gamma = system.numeric.parts(pts)["gamma"]
    bad = np.flatnonzero(gamma < 0)
    if bad.size:
        i = int(bad[np.argmin(gamma[bad])])
        point = _exact(pts[:, i])
        val = run_arb(Program.from_sympy([system.gamma], system.body_syms), point)[0]
        if sign_of(val) == -1 and _certainly_in_B(system, point):
            return Evidence("interval", "REFUTED", f"gamma = {arb_float(val):.4g} < 0 at a sampled point of B, "
                            "so phi < 0 there", certificate={"point": [str(q) for q in point]},
                            witness=Witness(tuple(float(q) for q in point), system.body_coords, "gamma_negative",
                                            {"gamma": arb_float(val)}))
    return Evidence("sampling", None, f"sampling found no counterexample in {pts.shape[1]} points")


def falsify_contact_complete(system, ctx: SearchContext) -> Evidence:
    samples, seed = ctx.samples, ctx.seed
    pts = _interior_samples(system, min(samples, 4096), seed)
    if pts is None or pts.shape[1] == 0:
        return _no_box() if system.body_box is None else Evidence("sampling", None, "no interior sample")
    ns = system.numeric
    if len(system.steer_syms) != 1:
        pts = pts[:, :1024]
    g = ns.g(pts)
    norm = np.sqrt(np.sum(g * g, axis=0))
    ok = np.isfinite(norm) & (norm > 0)
    pts, g, norm = pts[:, ok], g[:, ok], norm[ok]
    best = ns.contact_max(pts, g=g)[1] if len(system.steer_syms) == 1 else steering_grid_max(system, pts, g)
    ratio = best / norm
    i = int(np.argmin(ratio))
    detail = {"min_ratio": float(ratio[i]), "at": [float(x) for x in pts[:, i]]}
    if ratio[i] < 1e-9:
        return Evidence("sampling", None, f"candidate: max over s of |pi| is ~0 at b = ({_fmt(pts[:, i])}) "
                        "although grad phi != 0, not yet certified", detail=detail)
    return Evidence("sampling", None, f"sampling found no counterexample in {pts.shape[1]} points "
                    f"(smallest max_s |pi| / |g| = {ratio[i]:.3g})", detail=detail)


def steering_grid_max(system, pts, g, per_axis: int = 16):
    """max over a product grid of S (per_axis points a coordinate) of |g . c(s, b)| at each sample b (floats)."""
    from certify.expr.numeric import run

    prog = Program.from_sympy(list(system.c), tuple(system.steer_syms) + tuple(system.body_syms))
    axes = [np.linspace(float(lo), float(hi), per_axis, endpoint=system.steering_space == "interval")
            for lo, hi in system.steer_box]
    grid = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")])
    best = np.zeros(pts.shape[1])
    for q in range(grid.shape[1]):
        c = run(prog, [np.full(pts.shape[1], x) for x in grid[:, q]] + list(pts))
        pi = sum(gi * np.broadcast_to(ci, pts.shape[1]) for gi, ci in zip(g, c))
        best = np.maximum(best, np.abs(pi))
    return best


def falsify_smooth_cover(system, ctx: SearchContext) -> Evidence:
    samples, seed = ctx.samples, ctx.seed
    pts = _interior_samples(system, min(samples, 4096), seed)
    if pts is None or pts.shape[1] == 0:
        return _no_box() if system.body_box is None else Evidence("sampling", None, "no interior sample")
    if len(system.steer_syms) != 1:
        return Evidence("sampling", None, f"no sampling pass for dim S = {len(system.steer_syms)} (its falsifier "
                        "samples one steering coordinate); the cover_n proof search decides")
    ns = system.numeric
    g = ns.g(pts)
    s_star, best, _ = ns.contact_max(pts, g=g)
    p, dp, d2p = ns.pi_log_derivatives(s_star[None, :], pts, g)
    scale = np.maximum(np.abs(p), 1e-300)
    with np.errstate(all="ignore"):  # 0/0 where pi vanishes to the last bit: nan, never a maximum
        curvature = p * d2p / scale ** 2  # dimensionless: < 0 at a strict maximum of |pi|
    curvature = np.where(np.isfinite(curvature), curvature, -np.inf)
    i = int(np.argmax(curvature))
    detail = {"max_curvature": float(curvature[i]), "at": [float(s_star[i])] + [float(x) for x in pts[:, i]]}
    if curvature[i] > -1e-9:
        return Evidence("sampling", None, f"candidate: the maximiser of |pi| at b = ({_fmt(pts[:, i])}), "
                        f"s = {s_star[i]:.4f} is flat or not a strict maximum (pi D_s^2 pi / pi^2 = "
                        f"{curvature[i]:.3g}), not yet certified", detail=detail)
    return Evidence("sampling", None, f"sampling found no counterexample in {pts.shape[1]} points "
                    f"(largest pi D_s^2 pi / pi^2 at the maximiser = {curvature[i]:.3g})", detail=detail)


def falsify_drive_decrease(system, ctx: SearchContext) -> Evidence:
    """d/dt phi = dphi . c * delta(p(q)) under DRIVE, sampled on Q."""
    samples, seed = ctx.samples, ctx.seed
    if system.body_box is None:
        return _no_box()
    box = list(system.steer_box) + list(system.body_box)
    pts = sampling.sobol(box, samples, seed)
    m = len(system.steer_syms)
    S, B = pts[:m], pts[m:]
    ns = system.numeric
    keep = ns.inside(B)
    S, B = S[:, keep], B[:, keep]
    pi = np.sum(ns.grad_phi(B) * ns.c_parts(S, B)[0], axis=0)
    p = ns.projection(S, B)
    v = -float(system.plans.drive_gain) * p / (1 + np.abs(p))
    inputs = [_np_expr(e, system.v, v) for e in (system.plans.drive_u0, *system.plans.drive_u1s)]
    boxes = [(float(lo), float(hi)) for lo, hi in (system.U0, *system.U1_box)]
    applied = ns.delta(*(np.clip(u, lo, hi) for u, (lo, hi) in zip(inputs, boxes)))  # as the automaton applies them
    rate, sign = pi * applied, ns.pi_log(S, B) * applied  # pi = h pi_log, h > 0: pi_log keeps the sign for large k
    finite_rate = np.where(np.isfinite(rate) & (sign > 0), rate, -np.inf) if sign.size else rate
    i = int(np.argmax(finite_rate)) if sign.size and np.max(finite_rate) > 0 else (
        int(np.argmax(np.where(np.isfinite(sign), sign, -np.inf))) if sign.size else 0)
    if sign.size and sign[i] > 0:
        point = [str(Fraction(float(x))) for x in pts[:, keep][:, i]]
        return Evidence("exact", "REFUTED", f"phi rises under DRIVE at ({_fmt(pts[:, keep][:, i])}): "
                        f"d/dt phi = {rate[i]:.3g} (pi_log delta = {sign[i]:.3g} > 0; a sampled point, re-checked by "
                        "the kernel)",
                        certificate={"point": point},
                        witness=Witness(tuple(float(x) for x in pts[:, keep][:, i]),
                                        tuple(system.steer_coords) + tuple(system.body_coords), "phi_rises",
                                        {"rate": float(rate[i])}))
    return Evidence("sampling", None, f"sampling found no counterexample in {B.shape[1]} points of Q")


def _gain_decrease(system, which: str, samples: int) -> Evidence:
    """STEER / DONE: d/dt DIST(s - t) = -gain sin^2(s - t) / 4 for s' = -gain sin(s - t) / 2."""
    gain = float(system.plans.steer_gain if which == "steer" else system.plans.nest_gain)
    s = np.linspace(-np.pi, np.pi, max(samples, 16))
    rate = 0.5 * np.sin(s) * (-gain * np.sin(s) / 2)
    bad = (rate > 0) | ((rate == 0) & (np.abs(np.sin(s)) > 1e-12))
    asked = gain / 2  # the largest |u1_i| the plan requests
    inside = all(-asked >= float(lo) and asked <= float(hi) for lo, hi in system.U1_box)
    detail = {f"{which}_max_u1": asked, f"{which}_inputs_in_U": inside}
    shown = " x ".join(f"[{float(lo):g}, {float(hi):g}]" for lo, hi in system.U1_box)
    if np.any(bad):
        return Evidence("sampling", None, "candidate: no decrease somewhere, not yet certified", detail=detail)
    note = "" if detail[f"{which}_inputs_in_U"] else (
        f"; note: the plan asks |u1| up to {asked:g}, outside U1 = {shown} (it saturates; "
        "the decrease claim is about the plan as written)")
    return Evidence("sampling", None, f"sampling found no counterexample in {s.size} points{note}", detail=detail)


def falsify_brockett(system, ctx: SearchContext) -> Evidence:
    return Evidence("sampling", None, "sampling does not decide the Brockett obstruction; it needs a witness "
                    "velocity and a certified distance bound")


def _certainly_in_B(system, point) -> bool:
    """Every obstacle entry is certainly >= 0 at the exact point (arb): the witness lies in B."""
    try:
        values = run_arb(Program.from_sympy(list(system.obstacles), system.body_syms), point)
    except ValueError:
        return False
    return all(sign_of(v) in (0, 1) for v in values)


def _np_expr(expr, sym, values):
    from certify.expr.numeric import run

    return run(Program.from_sympy([expr], (sym,)), [values])[0]


def _fmt(p) -> str:
    return ", ".join(f"{float(x):.4f}" for x in p)


def falsify_steer_decrease(system, ctx: SearchContext) -> Evidence:
    return _gain_decrease(system, "steer", ctx.samples)


def falsify_done_decrease(system, ctx: SearchContext) -> Evidence:
    return _gain_decrease(system, "done", ctx.samples)
