"""The search for the "cover_n" form of contact.smooth_cover (any dim S, any dim B).

Over a cell (a box of directions v on a face {v_k = sign} of [-1, 1]^n, and of body points when c
depends on b), p(s) = v . c(s, b).  At the cell's centre the global maximisers of |p| over S are found on
a grid and polished by Newton; each becomes a branch: a Krawczyk box R about it for the whole cell, the
largest concave box R' (one sign of p, P^T (sign D^2 p) P diagonally dominant, P the eigenvectors of the
centre Hessian), and then a bisection tree over S whose leaves lie in some R' or have |p| below
L = max inf_R |p|.  Every test here is a float mirror of the kernel's (certify/kernel/contact_cover_n.py)
with room left; the kernel re-checks the certificate, this module only searches.  A cell that fails
(a degenerate maximiser, a box too wide) is split; `failure` keeps the last reason and cell.
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np
import sympy

from certify.engines.certificate_numbers import dyadic
from certify.engines.interval.backend import IntervalFunction
from certify.engines.subdivision import BudgetExceeded, Deadline, subdivide_batched
from certify.expr.numeric import run
from certify.expr.program import Program, as_sympy

S_TURN = 1609 / 256  # a dyadic side > 2 pi for the S tree on a torus
SAFETY = 1e-6
S_BOXES = 4_000  # per S tree
TOTAL_S_BOXES = 1_000_000  # over the whole search, failed S trees included: the search's box budget
CONCAVE = (1.2, 0.9, 0.7, 0.55, 0.42, 0.32, 0.24, 0.18, 0.13, 0.09, 0.06, 0.04, 0.025, 0.015)


def s_root(system) -> tuple[list[float], list[float]]:
    """The root box of the S tree: [0, S_TURN] per angle, or the dyadic hull of an interval S."""
    if system.steering_space == "circle":
        return [0.0] * len(system.steer_syms), [S_TURN] * len(system.steer_syms)
    return ([math.floor(float(lo) * 2 ** 20) / 2 ** 20 for lo, _ in system.steer_box],
            [math.ceil(float(hi) * 2 ** 20) / 2 ** 20 for _, hi in system.steer_box])


class CoverNModel:
    """p = v . c(s, b), grad_s p, D_s^2 p as interval functions and float programs over (v, s, b)."""

    def __init__(self, system):
        self.system, self.n, self.ms = system, len(system.body_syms), len(system.steer_syms)
        self.vs = tuple(sympy.Symbol(f"v{j}_", real=True) for j in range(self.n))
        c = [as_sympy(cj) for cj in system.c]
        p = sum((v * cj for v, cj in zip(self.vs, c)), sympy.Integer(0))
        grad = [sympy.diff(p, s) for s in system.steer_syms]
        hess = [sympy.diff(g, s) for g in grad for s in system.steer_syms]
        syms = self.vs + tuple(system.steer_syms) + tuple(system.body_syms)
        self.p = IntervalFunction([p], syms)
        self.all = IntervalFunction([p] + grad + hess, syms)
        self.floats = Program.from_sympy([p] + grad + hess, syms)
        self.body_dependent = any(cj.free_symbols & set(system.body_syms) for cj in c)
        self.levels = IntervalFunction([as_sympy(e) for e in system.obstacles], system.body_syms)
        self.ts = tuple(sympy.Symbol(f"t{i}_", real=True) for i in range(self.ms))
        at_t = [cj.xreplace(dict(zip(system.steer_syms, self.ts))) for cj in c]
        minus = sympy.Add(*[sympy.Mul(v, sympy.Add(ct, -cs, evaluate=False), evaluate=False)
                            for v, cs, ct in zip(self.vs, c, at_t)], evaluate=False)
        plus = sympy.Add(*[sympy.Mul(v, sympy.Add(ct, cs, evaluate=False), evaluate=False)
                           for v, cs, ct in zip(self.vs, c, at_t)], evaluate=False)
        self.compare = IntervalFunction([minus, plus], self.vs + tuple(system.steer_syms) + self.ts
                                        + tuple(system.body_syms))

    def values(self, v, s_points, b):
        """(p, grad, hess) at the points s_points (k, ms) for one (v, b)."""
        k = len(s_points)
        cols = [np.full(k, x) for x in v] + [s_points[:, i] for i in range(self.ms)] + [np.full(k, x) for x in b]
        out = [np.broadcast_to(np.asarray(o, float), (k,)) for o in run(self.floats, cols)]
        ms = self.ms
        return out[0], np.stack(out[1:1 + ms], 1), np.stack(out[1 + ms:], 1).reshape(k, ms, ms)

    def enclose(self, fn, v_lo, v_hi, s_lo, s_hi, b_lo, b_hi, t=None):
        """Enclosures over rows of S boxes (s_lo, s_hi: (k, ms)) for the parameter box (v, b) (and the point t)."""
        k = len(s_lo)
        mid = [] if t is None else [np.full((k, self.ms), t)]
        lo = np.column_stack([np.full((k, self.n), v_lo), s_lo] + mid + [np.full((k, self.n), b_lo)])
        hi = np.column_stack([np.full((k, self.n), v_hi), s_hi] + mid + [np.full((k, self.n), b_hi)])
        return fn(lo, hi)


class CoverNSearch:
    """Cells of the cover_n certificate, one per accepted leaf of the face trees."""

    GRID = {1: 256, 2: 48, 3: 18, 4: 10}

    def __init__(self, model: CoverNModel, deadline: Deadline):
        self.m, self.deadline = model, deadline
        self.cells: list = []
        self.failure: tuple[str, str] | None = None
        self.s_boxes = 0
        self.s_lo, self.s_hi = (np.array(x) for x in s_root(model.system))
        g = self.GRID.get(model.ms, 6)
        axes = [np.linspace(lo, hi, g, endpoint=model.system.steering_space != "circle")
                for lo, hi in zip(self.s_lo, self.s_hi)]
        if model.system.steering_space == "circle":
            axes = [np.linspace(0.0, 2 * math.pi, g, endpoint=False) for _ in range(model.ms)]
        self.grid = np.array(list(itertools.product(*axes)))
        self.shape, self.circle = (g,) * model.ms, model.system.steering_space == "circle"

    def _fail(self, where: str, reason: str):
        self.failure = (where, reason)
        return None

    def maxima(self, v, b) -> list[np.ndarray]:
        """The near-global local maximisers of |p| at (v, b): grid local maxima polished by Newton."""
        p, _, _ = self.m.values(v, self.grid, b)
        a = np.abs(p).reshape(self.shape)
        top = float(a.max())
        peak = np.ones(self.shape, bool)
        for axis in range(self.m.ms):
            for step in (1, -1):
                peak &= a >= _neighbour(a, axis, step, self.circle)
        out: list[np.ndarray] = []
        for idx in np.argwhere(peak & (a >= 0.5 * top)):
            x = self.grid[np.ravel_multi_index(tuple(idx), self.shape)].copy()
            for _ in range(30):
                _, g, h = self.m.values(v, x[None, :], b)
                try:
                    step = np.linalg.solve(h[0], g[0])
                except np.linalg.LinAlgError:
                    break
                x = x - step
                if np.max(np.abs(step)) < 1e-14:
                    break
            if self.circle:
                x = np.mod(x, 2 * math.pi)
            pv, _, hv = self.m.values(v, x[None, :], b)
            lam = np.linalg.eigvalsh(np.sign(pv[0]) * hv[0])
            if lam.max() > 1e-6 * max(1.0, float(np.abs(lam).max())):
                continue  # Newton found a saddle or a minimum of |p|, not a maximiser
            val = abs(float(pv[0]))
            if val >= 0.7 * top and not any(self._same(x, y) for y in out):
                out.append(x)
        return out

    def _same(self, x, y) -> bool:
        d = np.abs(x - y)
        if self.circle:
            d = np.minimum(d, 2 * math.pi - d)
        return bool(np.max(d) < 1e-6)

    def branch(self, r, v_lo, v_hi, b_lo, b_hi, v_mid, b_mid):
        """A branch {zero, concave, P} about the maximiser r for the cell, its R' (floats) and inf_R |p|."""
        m = self.m
        pr, _, hr = m.values(v_mid, r[None, :], b_mid)
        sign = 1.0 if pr[0] > 0 else -1.0
        lam, vec = np.linalg.eigh(sign * hr[0])
        if not lam.max() < -1e-9 * max(1.0, abs(lam).max()):
            return self._fail("", f"degenerate maximiser at s = ({', '.join(f'{x:.4f}' for x in r)}): "
                              f"eigenvalues of p D_s^2 p {', '.join(f'{x:.3g}' for x in lam)}")
        mq = np.array([float(dyadic(x, 2 ** 30)) for x in r])
        y = np.array([[float(dyadic(x, 2 ** 24)) for x in row] for row in np.linalg.inv(hr[0])])
        pmat = np.array([[float(dyadic(x, 2 ** 16)) for x in row] for row in vec])
        glo, ghi = m.enclose(m.all, v_lo, v_hi, mq[None, :], mq[None, :], b_lo, b_hi)
        ms = m.ms
        fm_mid, fm_rad = (glo[0, 1:1 + ms] + ghi[0, 1:1 + ms]) / 2, (ghi[0, 1:1 + ms] - glo[0, 1:1 + ms]) / 2
        shift = np.abs(y @ fm_mid) + np.abs(y) @ fm_rad
        rho = None
        for factor in (1.5, 3.0, 8.0):
            cand = factor * shift + 1e-12 * (1 + np.abs(mq))
            lo, hi = m.enclose(m.all, v_lo, v_hi, (mq - cand)[None, :], (mq + cand)[None, :], b_lo, b_hi)
            dm = ((lo[0, 1 + ms:] + hi[0, 1 + ms:]) / 2).reshape(ms, ms)
            dr = ((hi[0, 1 + ms:] - lo[0, 1 + ms:]) / 2).reshape(ms, ms)
            cm = np.eye(ms) - y @ dm
            if np.all(np.isfinite(dm)) and np.all(shift + (np.abs(cm) + np.abs(y) @ dr) @ cand < cand * (1 - SAFETY)):
                rho = cand
                break
        if rho is None:
            return self._fail("", "the Krawczyk test fails (the maximiser moves too far over the cell)")
        r_lo, r_hi = mq - rho, mq + rho
        if not self.circle and (np.any(r_lo < self.s_lo) or np.any(r_hi > self.s_hi)):
            return self._fail("", "the maximiser is at the boundary of S")
        for width in CONCAVE:
            c_lo, c_hi = np.minimum(r_lo, mq - width), np.maximum(r_hi, mq + width)
            parts = next((k for k in (1, 2, 4) if self._concave(c_lo, c_hi, k, sign, pmat, v_lo, v_hi, b_lo, b_hi)),
                         None)
            if parts is not None:
                break
        else:
            return self._fail("", "no box about the maximiser is certified concave (p D_s^2 p < 0)")

        cert = {"zero": {"box": {"lo": [q(x) for x in r_lo], "hi": [q(x) for x in r_hi]},
                         "m": [q(x) for x in mq], "Y": [[q(x) for x in row] for row in y]},
                "concave": {"lo": [q(x) for x in c_lo], "hi": [q(x) for x in c_hi]},
                "P": [[q(x) for x in row] for row in pmat], "parts": parts}
        return cert, (c_lo, c_hi), mq, sign

    def _concave(self, c_lo, c_hi, parts: int, sign: float, pmat, v_lo, v_hi, b_lo, b_hi) -> bool:
        """Float mirror of the kernel's test: one sign of p and P^T (sign D^2 p) P diagonally dominant on
        each of the parts^m sub-boxes of [c_lo, c_hi]."""
        m, ms = self.m, self.m.ms
        corners = np.array(list(itertools.product(range(parts), repeat=ms)), float)
        step = (c_hi - c_lo) / parts
        lo, hi = m.enclose(m.all, v_lo, v_hi, c_lo + corners * step, c_lo + (corners + 1) * step, b_lo, b_hi)
        if not (np.all(lo[:, 0] > 0) if sign > 0 else np.all(hi[:, 0] < 0)):
            return False
        for row_lo, row_hi in zip(lo, hi):
            hl, hh = row_lo[1 + ms:].reshape(ms, ms), row_hi[1 + ms:].reshape(ms, ms)
            if sign < 0:
                hl, hh = -hh, -hl
            mid, rad = pmat.T @ ((hl + hh) / 2) @ pmat, np.abs(pmat).T @ ((hh - hl) / 2) @ np.abs(pmat)
            bound = np.abs(mid) + rad
            if not (np.all(np.isfinite(bound)) and all(
                    mid[i, i] + rad[i, i] + sum(bound[i, j] for j in range(ms) if j != i) < -SAFETY * bound.max()
                    for i in range(ms))):
                return False
        return True

    def cell(self, v_lo, v_hi, b_lo, b_hi):
        """The cell dict for the parameter box, or None (the reason in self.failure)."""
        v_mid, b_mid = (v_lo + v_hi) / 2, (b_lo + b_hi) / 2
        found = self.maxima(v_mid, b_mid)
        if not found:
            return self._fail("", "no maximiser of |p| was found")
        branches, boxes = [], []
        for r in found:
            out = self.branch(r, v_lo, v_hi, b_lo, b_hi, v_mid, b_mid)
            if out is None:
                return None
            branches.append(out[0])
            boxes.append(out[1:])

        def classify(lo, hi):
            tags: list = [None] * len(lo)
            for i in range(len(lo)):
                for j, ((c_lo, c_hi), _, _) in enumerate(boxes):
                    if self._inside(lo[i], hi[i], c_lo, c_hi):
                        tags[i] = f"r:{j}"
                        break
            for j, (_, mq, sign) in enumerate(boxes):
                dlo, dhi = self.m.enclose(self.m.compare, v_lo, v_hi, lo, hi, b_lo, b_hi, mq)
                room = SAFETY * (np.abs(dlo) + np.abs(dhi)) + 1e-12
                ok = np.all(dlo > room, axis=1) if sign > 0 else np.all(dhi < -room, axis=1)
                for i in np.flatnonzero(ok):
                    if tags[i] is None:
                        tags[i] = f"p:{j}"
            return tags

        if self.s_boxes > TOTAL_S_BOXES:
            raise BudgetExceeded(f"the budget of {TOTAL_S_BOXES} S-tree boxes ran out", "boxes")
        try:
            tree, nodes = subdivide_batched(list(self.s_lo), list(self.s_hi), classify, list(range(self.m.ms)),
                                        Deadline(self.deadline.seconds, S_BOXES, self.deadline.start))
        except BudgetExceeded as exc:
            if exc.kind == "time":
                raise
            self.s_boxes += S_BOXES
            return self._fail("", f"the S tree needs more than {S_BOXES} boxes (|p| off the branches comes close "
                              "to their value)")
        self.s_boxes += nodes
        return {"branches": branches, "tree": tree}

    def _inside(self, lo, hi, c_lo, c_hi) -> bool:
        for a, b, x, y in zip(lo, hi, c_lo, c_hi):
            shifts = range(-2, 3) if self.circle else (0,)
            if not any(a + 2 * math.pi * k >= x + 1e-9 and b + 2 * math.pi * k <= y - 1e-9 for k in shifts):
                return False
        return True


def q(x: float) -> str:
    """The exact rational of a float, as certificates spell it."""
    return str(Fraction(float(x)))


def _neighbour(a, axis: int, step: int, circle: bool):
    """a shifted by one grid step along axis (periodic on a torus, else padded with -1 < |p|)."""
    if circle:
        return np.roll(a, step, axis)
    out = np.full_like(a, -1.0)
    dst, src = [slice(None)] * a.ndim, [slice(None)] * a.ndim
    dst[axis], src[axis] = (slice(1, None), slice(None, -1)) if step == 1 else (slice(None, -1), slice(1, None))
    out[tuple(dst)] = a[tuple(src)]
    return out
