"""The flat-maximum refutation of contact.smooth_cover (paper 3.3): a certified counterexample.

At a point b of B where the only maximiser s0 = z_anchor(b) of |pi(., b)| has
D_s^j pi(s0, b) = 0 for 1 <= j < order and D_s^order pi(s0, b) != 0 with order >= 4 even,
pi D_s^2 pi = 0 at the maximiser: it is not a nondegenerate branch, so no smooth contact
cover exists.  The certificate gives b, the order, a radius about s0 on which pi
D_s^order pi < 0, and pieces covering the rest of the circle with |pi| < |pi(s0, b)|;
the kernel re-derives all of it (the engine keeps the first candidate it accepts).
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import sympy

from certify.engines.arb_eval import arb_float, run_arb, sign_of
from certify.engines.certificate_numbers import SAFETY, dyadic
from certify.engines.interval import arith as A
from certify.engines.interval.backend import IntervalFunction
from certify.engines.subdivision import Deadline
from certify.expr.numeric import run
from certify.expr.program import Program, as_sympy
from certify.obligations.contact_domain import interior_samples
from certify.verdict import Evidence, Witness

RADII = tuple(Fraction(1, 2 ** j) for j in range(2, 8))  # 1/4 .. 1/128 about s0
MAX_PIECES = 2000


def flat_candidate(system, samples: int = 64, deadline: Deadline | None = None):
    """(b, anchor): a sample b whose maximiser of |pi_log| is flat (pi D^2 pi / pi^2 ~ 0) at a
    hint, if any (floats: a guess for refute_flat, never evidence)."""
    if not system.branches:
        return None
    deadline = deadline if deadline is not None else Deadline()
    pts = interior_samples(system, samples)
    if pts is None or pts.shape[1] == 0:
        return None
    ns = system.numeric
    g = ns.g(pts)
    ok = np.all(np.isfinite(g), axis=0) & (np.sqrt(np.sum(g * g, axis=0)) > 1e-6)
    best = None
    hints = [Program.from_sympy([z], system.body_syms) for z in system.branches]
    for i in np.flatnonzero(ok):
        if deadline.expired():
            raise deadline.exceeded(f"the search for a flat maximiser (sample {i} of {pts.shape[1]})")
        b = pts[:, i:i + 1]
        heads = [float(run(h, list(b))[0][0]) for h in hints]
        vals = [ns.pi_log_derivatives(np.array([[h]]), b, g[:, i:i + 1]) for h in heads]
        mags = [abs(float(v[0][0])) for v in vals]
        top = int(np.argmax(mags))
        others = sorted(mags)[-2] if len(mags) > 1 else 0.0
        s_star, value, _ = ns.contact_max(b, g=g[:, i:i + 1])
        if mags[top] < 0.999 * float(value[0]) or others > 0.8 * mags[top]:
            continue
        p, _, d2p = vals[top]
        curvature = float(p[0] * d2p[0] / max(p[0] ** 2, 1e-300))
        if abs(curvature) < 1e-9:
            gap = mags[top] - others
            if best is None or gap > best[0]:
                best = (gap, b[:, 0], top)
    return None if best is None else (best[1], best[2])


def _cover_rest(enclose, c_fn, s0, radius, level, deadline: Deadline):
    """Absolute intervals covering the circle outside [s0 - radius, s0 + radius] with |pi| < |pi(s0)|."""
    two_pi = Fraction(2 * 314159266, 10 ** 8)  # a rational just above 2 pi
    start, end = s0 + radius, s0 - radius + two_pi
    pieces, stack = [], [(start, end)]
    while stack:
        lo, hi = stack.pop()
        if len(pieces) > MAX_PIECES or hi - lo < Fraction(1, 2 ** 16):
            return None
        if deadline.expired():
            raise deadline.exceeded(f"the pieces of the circle away from s0 = {float(s0):.4f} (radius {radius}; "
                                    f"{len(stack) + 1} intervals open)")
        plo, phi = enclose(c_fn, np.array([float(lo)]), np.array([float(hi)]))
        if phi[0] < level * (1 - SAFETY) and plo[0] > -level * (1 - SAFETY):
            pieces.append([str(lo), str(hi)])
        else:
            mid = (lo + hi) / 2
            stack += [(mid, hi), (lo, mid)]
    return pieces


def kernel_accepts(system, evidence) -> bool:
    """Whether the trusted checker accepts the refutation (the engine keeps the first that it does)."""
    # imported on use: a candidate refutation is the only thing an engine shows the kernel
    from flint import ctx

    from certify.kernel import PRECISION
    from certify.kernel import contact as kernel_contact
    from certify.kernel.spec import read_spec

    cert = {"verdict": "REFUTED", "obligation": "contact.smooth_cover", "evidence": evidence}
    try:
        with ctx.workprec(PRECISION):
            kernel_contact.check_smooth_cover(cert, read_spec(Path(system.spec_path).read_bytes()))
    except Exception:  # a rejection of any kind: try the next candidate
        return False
    return True


def refute_flat(system, b_float, anchor, deadline: Deadline | None = None):
    """A REFUTED Evidence with a certificate the kernel accepts, at the rational point nearest
    b_float, or None.  Raises BudgetExceeded when `deadline` passes first."""
    deadline = deadline if deadline is not None else Deadline()
    s, body = system.steer_syms[0], system.body_syms
    b = [dyadic(float(x), 2 ** 20) for x in b_float]
    subs = {sym: sympy.Rational(q.numerator, q.denominator) for sym, q in zip(body, b)}
    s0 = as_sympy(system.branches[anchor]).xreplace(subs)
    if not s0.is_Rational:
        return None
    s0 = Fraction(int(s0.p), int(s0.q))
    derivs = [list(system.c)]
    for _ in range(8):
        derivs.append([sympy.diff(cj, s) for cj in derivs[-1]])
    g_prog = Program.from_sympy(list(system.log_gradient), body)
    try:
        g = run_arb(g_prog, b)
    except ValueError:
        return None
    order = None
    for j in range(1, 9):
        vals = run_arb(Program.from_sympy(derivs[j], (s,) + body), [s0] + b)
        if any(sign_of(v) is None for v in vals):
            return None
        if any(sign_of(v) != 0 for v in vals):
            order = j
            break
    if order is None or order % 2 or order < 4:
        return None
    c0 = run_arb(Program.from_sympy(derivs[0], (s,) + body), [s0] + b)
    p0 = sum(gi * ci for gi, ci in zip(g, c0))
    if sign_of(p0) not in (1, -1):
        return None
    sign, level = sign_of(p0), abs(arb_float(p0))
    gf = np.array([arb_float(v) for v in g])
    c_fn = IntervalFunction(derivs[0], (s,) + body)
    dm_fn = IntervalFunction(derivs[order], (s,) + body)
    bl = np.array([float(x) for x in b])

    def enclose(fn, lo, hi):
        k = len(lo)
        los = np.column_stack([lo] + [np.full(k, v) for v in bl])
        his = np.column_stack([hi] + [np.full(k, v) for v in bl])
        clo, chi = fn(los, his)
        tlo, thi = np.zeros(k), np.zeros(k)
        for j, gj in enumerate(gf):
            plo, phi = A.mul((np.full(k, gj), np.full(k, gj)), (clo[:, j], chi[:, j]))
            tlo, thi = A.add((tlo, thi), (plo, phi))
        pad = 1e-9 * np.abs(gf).sum()
        return tlo - pad, thi + pad

    cert = None
    for radius in RADII:
        if deadline.expired():
            raise deadline.exceeded(f"the refutation at b = ({', '.join(f'{float(q):.4f}' for q in b)}), "
                                    f"radii {radius} and below")
        lo, hi = np.array([float(s0 - radius)]), np.array([float(s0 + radius)])
        dlo, dhi = enclose(dm_fn, lo, hi)
        plo, phi = enclose(c_fn, lo, hi)
        signed_dm_hi = dhi[0] if sign > 0 else -dlo[0]
        signed_p_lo = plo[0] if sign > 0 else -phi[0]
        if not (signed_dm_hi < 0 and signed_p_lo > -level * (1 - SAFETY)):
            continue
        pieces = _cover_rest(enclose, c_fn, s0, radius, level, deadline)
        if pieces is None:
            continue
        candidate = {"reason": "flat", "point": [str(q) for q in b], "anchor": anchor, "s0": None, "order": order,
                     "radius": str(radius), "pieces": pieces}
        if kernel_accepts(system, candidate):
            cert = candidate
            break
    if cert is None:
        return None
    where = ", ".join(f"{float(q):.4f}" for q in b)
    witness = Witness((float(s0),) + tuple(float(q) for q in b), system.steer_coords + system.body_coords,
                      "flat_contact", {"order": order, "pi_log": arb_float(p0)})
    return Evidence("interval", "REFUTED", f"at b = ({where}) the only maximiser of |pi(., b)| is "
                    f"{system.steer_coords[0]} = {float(s0):.4f}, where D_s^2 pi = 0 (first nonzero derivative "
                    f"of order {order}): Smooth Contact Cover fails", certificate=cert, witness=witness,
                    detail={"order": order, "point": [float(q) for q in b], "s0": float(s0)})
