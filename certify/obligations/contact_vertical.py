"""The "vertical" refutation of contact.smooth_cover: dphi parallel to e_v where c_v ignores a steering angle.

If D_{s_i} c_v = 0 identically (a heading by yaw and pitch: c_z = sin(pitch) ignores the yaw), then at every b
of int B where dphi(b) is a nonzero multiple of e_v, pi(s, b) = D_v phi(b) c_v(s, b) does not depend on s_i
and D_s^2 pi is singular at every maximiser (gimbal lock).  Such points form curves; at a fixed rational
height b_v = z0 they are isolated zeros of the other components of N = k beta grad(gamma) - gamma
grad(beta), found here by multi-start Newton and handed to the kernel as a Krawczyk box
(certify/kernel/contact_vertical.py).  Floats only propose; the engine keeps the first box the kernel accepts.
"""

from __future__ import annotations

import numpy as np
import sympy

from certify.engines.certificate_numbers import dyadic
from certify.engines.interval.critical_map import critical_program
from certify.engines.subdivision import Deadline
from certify.expr.numeric import run
from certify.obligations.contact_flat import kernel_accepts
from certify.verdict import Evidence, Witness

HEIGHTS = 9
STARTS = 8
RADII = (2.0 ** -8, 2.0 ** -12, 2.0 ** -16, 2.0 ** -20)


def locked_pairs(system) -> list[tuple[int, int]]:
    """(i, v): c_v does not depend on the steering coordinate s_i while some other c_j does."""
    out = []
    for i, s in enumerate(system.steer_syms):
        moving = [j for j, cj in enumerate(system.c) if sympy.simplify(sympy.diff(cj, s)) != 0]
        out += [(i, v) for v in range(len(system.c)) if v not in moving and moving]
    return out


def _newton(f, x0, steps: int = 40):
    """A zero of f (R^k -> R^k) from x0 by Newton with a finite-difference Jacobian, or None."""
    x = np.array(x0, float)
    for _ in range(steps):
        fx = f(x)
        if not np.all(np.isfinite(fx)):
            return None
        if np.max(np.abs(fx)) < 1e-13 * (1 + np.max(np.abs(x))):
            return x
        h = 1e-7 * (1 + np.abs(x))
        jac = np.column_stack([(f(x + h[j] * e) - fx) / h[j] for j, e in enumerate(np.eye(len(x)))])
        try:
            step = np.linalg.solve(jac, fx)
        except np.linalg.LinAlgError:
            return None
        x = x - step
        if np.max(np.abs(step)) < 1e-14 * (1 + np.max(np.abs(x))):
            return x
    return None


def refute_vertical(system, deadline: Deadline | None = None):
    """A REFUTED Evidence at a point where dphi is vertical for a locked pair (i, v), or None."""
    deadline = deadline if deadline is not None else Deadline()
    pairs, n = locked_pairs(system), len(system.body_syms)
    if not pairs or n < 2 or system.body_box is None or getattr(system, "component", None):
        return None
    crit = critical_program(system, "Nge")  # N, gamma, the entries: shared products, linear in M
    box = [(float(a), float(b)) for a, b in system.body_box]
    for i, v in pairs:
        others = [j for j in range(n) if j != v]
        lo, hi = box[v]
        for z0 in [dyadic(lo + (hi - lo) * (k + 1) / (HEIGHTS + 1), 2 ** 8) for k in range(HEIGHTS)]:
            if deadline.expired():
                raise deadline.exceeded("the search for a point where dphi is vertical")

            def values(x, z0=z0, v=v):
                b = list(x)
                b.insert(v, float(z0))
                return np.array([float(np.asarray(o).reshape(-1)[0]) for o in run(crit, [np.array([t]) for t in b])])

            def f(x, values=values, others=others):
                return values(x)[others]

            grid = np.meshgrid(*[np.linspace(box[j][0], box[j][1], STARTS + 2)[1:-1] for j in others], indexing="ij")
            for x0 in np.stack([g.ravel() for g in grid], axis=1):
                root = _newton(f, x0)
                if root is None:
                    continue
                vals = values(root)
                if not (vals[n] > 1e-6 and np.all(vals[n + 1:] > 1e-6) and abs(vals[v]) > 1e-9 * np.max(np.abs(vals[:n]))):
                    continue
                found = _certify(system, i, v, z0, root, f)
                if found is not None:
                    return found
    return None


def _certify(system, i, v, z0, root, f):
    m = [dyadic(float(x), 2 ** 40) for x in root]
    mf = np.array([float(x) for x in m])
    h = 1e-7 * (1 + np.abs(mf))
    fm = f(mf)
    jac = np.column_stack([(f(mf + h[j] * e) - fm) / h[j] for j, e in enumerate(np.eye(len(mf)))])
    try:
        y = np.linalg.inv(jac)
    except np.linalg.LinAlgError:
        return None
    ys = [[str(dyadic(float(x), 2 ** 30)) for x in row] for row in y]
    for r in RADII:
        rr = r * (1 + float(np.max(np.abs(mf))))
        evidence = {"reason": "vertical", "yaw": i, "vertical": v, "height": str(z0),
                    "box": {"lo": [str(q - dyadic(rr, 2 ** 40)) for q in m], "hi": [str(q + dyadic(rr, 2 ** 40)) for q in m]},
                    "m": [str(q) for q in m], "Y": ys}
        if kernel_accepts(system, evidence):
            point = [float(q) for q in m]
            point.insert(v, float(z0))
            s_name, v_name = system.steer_coords[i], system.body_coords[v]
            where = ", ".join(f"{x:.4f}" for x in point)
            witness = Witness(tuple(0.0 for _ in system.steer_syms) + tuple(point),
                              system.steer_coords + system.body_coords, "vertical_gradient",
                              {"yaw": s_name, "vertical": v_name})
            return Evidence("interval", "REFUTED", f"at b = ({where}) dphi is parallel to e_{v_name} and nonzero, "
                            f"and c_{v_name} does not depend on {s_name}: pi(., b) ignores {s_name}, so D_s^2 pi "
                            "is singular at every maximiser (gimbal lock): Smooth Contact Cover fails",
                            certificate=evidence, witness=witness,
                            detail={"point": point, "yaw": s_name, "vertical": v_name, "radius": rr})
    return None
