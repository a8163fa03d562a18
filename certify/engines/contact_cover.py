"""The branch cover search of contact.smooth_cover (paper 3.3): cells of (direction, body) boxes.

Over a cell of (a, y), w = (cos a, sin a) and b = T y, the cover model is
P(sigma; a, y) = w . c(z_anchor(b) + sigma, b), so pi(s, b) = |dphi(b)| P when w is the
direction of dphi(b).  A cell certifies, for every (a, y) in it: a parametric Krawczyk
test in sigma encloses each maximiser of |P| on a branch interval with P D_s^2 P < 0,
and pieces with |P| below the branch value cover the rest of the circle.  The kernel
re-checks every cell (certify/kernel/contact.py); this module only searches.
"""

from __future__ import annotations

import math

import numpy as np
import sympy

from certify.engines.certificate_numbers import dyadic
from certify.engines.interval import arith as A
from certify.engines.interval.backend import IntervalFunction
from certify.engines.subdivision import Deadline
from certify.expr.numeric import run
from certify.expr.program import Program, as_sympy


def covers_circle(groups: dict, shifts: dict, margin: float = 1e-9) -> bool:
    """Float mirror of the kernel's cover test: the spans of each anchor a (groups[a]), merged and shifted by
    the interval shifts[a] = (lo, hi) of z_a - z_primary, keeping what holds for every shift, cover the circle."""
    items = []
    for a, spans in groups.items():
        olo, ohi = shifts[a]
        merged: list = []
        for lo, hi in sorted(spans):
            if merged and lo <= merged[-1][1]:
                merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
            else:
                merged.append((lo, hi))
        items += [(ohi + lo + margin, olo + hi - margin) for lo, hi in merged]
    items = [(l, r) for l, r in items if l <= r]
    if not items:
        return False
    start = min(l for l, _ in items)
    ext = [(l + k * 2 * math.pi + 1e-9 * abs(k), r + k * 2 * math.pi - 1e-9 * abs(k))
           for l, r in items for k in range(-2, 3)]
    cur, target = start, start + 2 * math.pi + margin
    while cur < target:
        best = max((r for l, r in ext if l <= cur), default=None)
        if best is None or best <= cur:
            return False
        cur = best
    return True


def torus_transform(system):
    """b = T y on a torus whose hints are two distinct body coordinates: y0 = b_h, y1 = b_o - b_h."""
    if system.body_space != "torus" or not system.branches or len(system.body_syms) != 2:
        return None
    body = list(system.body_syms)
    if not all(h in body for h in system.branches[:2]) or len(set(system.branches[:2])) != 2:
        return None
    h = body.index(system.branches[0])
    return [[1, 0], [1, 1]] if h == 0 else [[1, 1], [1, 0]]


class CoverModel:
    """P(sigma; a, y) = (cos a, sin a) . c(z_anchor(b) + sigma, b), b = T y, compiled per anchor."""

    def __init__(self, system):
        self.system = system
        s, body = system.steer_syms[0], system.body_syms
        self.alpha, self.sigma = sympy.Symbol("alpha_", real=True), sympy.Symbol("sigma_", real=True)
        self.T = torus_transform(system)
        if self.T is None:
            self.ys = tuple(body)
            bmap = {}
        else:
            self.ys = tuple(sympy.Symbol(f"y{i}_", real=True) for i in range(len(body)))
            bmap = {b: sum(self.T[i][j] * self.ys[j] for j in range(len(body))) for i, b in enumerate(body)}
        self.anchors = list(range(len(system.branches))) if system.branches else [None]
        self.z, self.fns, self.floats = [], [], []
        free = set()
        for a in self.anchors:
            z = sympy.Integer(0) if a is None else as_sympy(system.branches[a])
            self.z.append(z.xreplace(bmap))
            shifted = [as_sympy(cj).xreplace({s: z + self.sigma}).xreplace(bmap) for cj in system.c]
            p = sympy.cos(self.alpha) * shifted[0] + sympy.sin(self.alpha) * shifted[1]
            dp = sympy.diff(p, self.sigma)
            d2p = sympy.diff(dp, self.sigma)
            syms = (self.alpha, self.sigma) + self.ys
            self.fns.append(IntervalFunction([p, dp, d2p], syms))
            self.floats.append(Program.from_sympy([p, dp, d2p], syms))
            free |= p.free_symbols
        free |= set().union(*[as_sympy(za - zp).free_symbols for za in self.z for zp in self.z])
        self.relevant = [1 + j for j, y in enumerate(self.ys) if y in free]
        self.levels = IntervalFunction([as_sympy(e).xreplace(bmap) for e in system.obstacles], self.ys)
        self.offsets = {(a, p): IntervalFunction([self.z[a] - self.z[p]], self.ys)
                        for a in range(len(self.anchors)) for p in range(len(self.anchors))}

    def values(self, a, alpha, sigma, y):
        out = run(self.floats[a], [alpha, sigma, *y])
        return [np.broadcast_to(o, np.broadcast(alpha, sigma).shape) for o in out]

    def enclose(self, a, a_lo, a_hi, s_lo, s_hi, y_lo, y_hi):
        """Enclosures of (P, DP, D2P) over boxes; s_lo, s_hi arrays of k pieces."""
        k = len(s_lo)
        lo = np.column_stack([np.full(k, a_lo), s_lo] + [np.full(k, v) for v in y_lo])
        hi = np.column_stack([np.full(k, a_hi), s_hi] + [np.full(k, v) for v in y_hi])
        return self.fns[a](lo, hi)



class CoverSearch:
    """Batched classification of (alpha, y) boxes into cells of the cover certificate.

    `deadline` is checked between the vectorised stages of a batch: a classification
    that runs out of time raises BudgetExceeded and leaves `cells` unusable."""

    H = (0.5, 0.35, 0.25, 0.15, 0.1, 0.06)
    PARTS = 16
    GRID = 96

    def __init__(self, model: CoverModel, deadline: Deadline | None = None, branch_test=None):
        self.m = model
        self.deadline = deadline if deadline is not None else Deadline()
        # branch_test(lo, hi, branch) -> bool: the kernel's own test of one branch over a box (lo, hi: the box's
        # float ends); the float Krawczyk test below can pass where the kernel's exact enclosures of D_s^2 P are
        # wider, and then the next, narrower [lo, hi] is tried instead of a cell the kernel would reject
        self.branch_test = branch_test
        self.cells: list = []
        self.gaps: list[float] = []

    def _rows(self, a, a_lo, a_hi, s_lo, s_hi, y_lo, y_hi):
        """Enclosures (lo, hi) of (P, DP, D2P) over rows of boxes (all arrays of one length)."""
        lo = np.column_stack([a_lo, s_lo] + [y_lo[:, j] for j in range(y_lo.shape[1])])
        hi = np.column_stack([a_hi, s_hi] + [y_hi[:, j] for j in range(y_hi.shape[1])])
        return self.m.fns[a](lo, hi)

    def classify(self, lo, hi):
        m = self.m
        n = len(lo)
        tags: list = [None] * n
        a_lo, a_hi, y_lo, y_hi = lo[:, 0], hi[:, 0], lo[:, 1:], hi[:, 1:]
        active = np.ones(n, bool)
        if m.relevant and len(m.system.obstacles):
            elo, ehi = m.levels(y_lo, y_hi)
            for i in range(n):
                out = np.flatnonzero(ehi[i] < 0)
                if out.size:
                    tags[i], active[i] = f"o:{int(out[0])}", False
        idx = np.flatnonzero(active)
        if not idx.size:
            return tags
        self.deadline.check()
        branches = self._branches(idx, a_lo, a_hi, y_lo, y_hi)
        keep = [k for k, i in enumerate(idx) if branches[k]]
        if not keep:
            return tags
        idx = idx[keep]
        branches = [branches[k] for k in keep]
        values = np.array([max(level for _, level in brs) for brs in branches])
        levels = values * (1 - 1e-2)  # room for the kernel's own enclosures
        self.deadline.check()
        pieces = self._pieces(idx, a_lo, a_hi, y_lo, y_hi, levels, branches)
        for k, i in enumerate(idx):
            brs = [b for b, _ in branches[k]]
            primary = brs[0][0]
            if pieces[k] is None or not self._covers(brs, pieces[k][0], primary, y_lo[i], y_hi[i]):
                continue
            self.gaps.append(1 - pieces[k][1] / values[k])
            self.cells.append({"primary": primary,
                               "branches": [[b[0]] + [str(v) for v in b[1:5]] + [b[5]] for b in brs],
                               "pieces": [[a, str(lo_), str(hi_)] for a, lo_, hi_ in pieces[k][0]]})
            tags[i] = f"c:{len(self.cells) - 1}"
        return tags

    def _candidates(self, idx, a_lo, a_hi, y_lo, y_hi):
        """Per box: [(anchor, sigma centre)] near the maximisers of |P| at the box centre."""
        m = self.m
        grid = np.linspace(-math.pi, math.pi, 720, endpoint=False)
        ac = 0.5 * (a_lo[idx] + a_hi[idx])
        yc = 0.5 * (y_lo[idx] + y_hi[idx])
        k, g = len(idx), grid.size
        found = [[] for _ in range(k)]
        best = np.zeros(k)
        for a in range(len(m.anchors)):
            self.deadline.check()
            vals = m.values(a, np.repeat(ac, g), np.tile(grid, k), [np.repeat(yc[:, j], g) for j in range(yc.shape[1])])
            ap = np.abs(vals[0]).reshape(k, g)
            best = np.maximum(best, ap.max(axis=1))
            peak = (ap >= np.roll(ap, 1, axis=1)) & (ap >= np.roll(ap, -1, axis=1)) & (ap > 0)
            if m.anchors[a] is not None:
                peak &= np.abs(grid)[None, :] <= 0.35
            for r, c in zip(*np.nonzero(peak)):
                found[r].append((a, float(grid[c]), float(ap[r, c])))
        out = []
        for r in range(k):
            cands = [(a, c) for a, c, v in found[r] if v >= 0.5 * best[r]]
            out.append(self._refine(cands, ac[r], yc[r]))
        return out

    def _refine(self, cands, ac, yc):
        out = []
        for a, c in cands:
            s = c
            for _ in range(12):
                _, dp, d2p = self.m.values(a, np.array([ac]), np.array([s]), [np.array([v]) for v in yc])
                if not (np.isfinite(dp[0]) and np.isfinite(d2p[0]) and d2p[0] != 0):
                    break
                step = float(dp[0] / d2p[0])
                if abs(step) > 0.1:
                    break
                s -= step
                if abs(step) < 1e-13:
                    break
            out.append((a, s if abs(s - c) < 0.2 else c))
        return out

    def _branches(self, idx, a_lo, a_hi, y_lo, y_hi):
        """Per box: [((a, lo, hi, m, Y, parts), level)] for the candidates that pass."""
        m = self.m
        cands = self._candidates(idx, a_lo, a_hi, y_lo, y_hi)
        result = [[] for _ in idx]
        H, parts = self.H, self.PARTS
        for a in range(len(m.anchors)):
            jobs = [(r, c) for r, cs in enumerate(cands) for aa, c in cs if aa == a]
            if not jobs:
                continue
            self.deadline.check()
            rows_s_lo, rows_s_hi, box_of = [], [], []
            meta = []
            for r, c in jobs:
                mid = dyadic(c, 2 ** 20)
                meta.append([])
                for h in H:
                    lo, hi = dyadic(c - h, 2 ** 12), dyadic(c + h, 2 ** 12)
                    edges = [float(lo + (hi - lo) * j / parts) for j in range(parts + 1)]
                    rows_s_lo += edges[:-1]
                    rows_s_hi += edges[1:]
                    box_of += [r] * parts
                    meta[-1].append((lo, hi))
                rows_s_lo.append(float(mid))
                rows_s_hi.append(float(mid))
                box_of.append(r)
                meta[-1].append(mid)
            box_of = np.array(box_of)
            bi = idx[box_of]
            (plo, dlo, d2lo), (phi, dhi, d2hi) = (np.hsplit(x, 3) for x in
                                                  self._rows(a, a_lo[bi], a_hi[bi], np.array(rows_s_lo),
                                                             np.array(rows_s_hi), y_lo[bi], y_hi[bi]))
            plo, phi, dlo, dhi, d2lo, d2hi = (v[:, 0] for v in (plo, phi, dlo, dhi, d2lo, d2hi))
            pos = 0
            for (r, _c), info in zip(jobs, meta):
                mid = info[-1]
                mrow = pos + len(H) * parts
                chosen = None
                for hpos, (lo, hi) in enumerate(info[:-1]):
                    sl = slice(pos + hpos * parts, pos + (hpos + 1) * parts)
                    neg = np.all((plo[sl] > 0) & (d2hi[sl] < 0))
                    posi = np.all((phi[sl] < 0) & (d2lo[sl] > 0))
                    if not (neg or posi):
                        continue
                    d2 = (float(np.min(d2lo[sl])), float(np.max(d2hi[sl])))
                    # Y: the inverse of the middle of D2P's hull keeps 1 - Y D2P small
                    y = dyadic(2.0 / (d2[0] + d2[1]), 2 ** 20)
                    yy, mm = A.rational(y), A.rational(mid)
                    k = A.add(A.sub(mm, A.mul(yy, (dlo[mrow], dhi[mrow]))),
                              A.mul(A.sub(A.point(1.0), A.mul(yy, d2)), A.sub((float(lo), float(hi)), mm)))
                    width = float(hi - lo)
                    if not (k[0] > float(lo) + 0.2 * width and k[1] < float(hi) - 0.2 * width):
                        continue
                    level = min(abs(plo[mrow]), abs(phi[mrow])) if plo[mrow] * phi[mrow] > 0 else 0.0
                    i = idx[r]
                    if level > 0 and (self.branch_test is None or self.branch_test(
                            (a_lo[i], *y_lo[i]), (a_hi[i], *y_hi[i]), (a, lo, hi, mid, y, parts))):
                        chosen = ((a, lo, hi, mid, y, parts), float(level))
                        break
                if chosen is not None:
                    result[r].append(chosen)
                pos = mrow + 1
        return result

    def _pieces(self, idx, a_lo, a_hi, y_lo, y_hi, levels, branches):
        """Per box: ([(a, lo, hi)], largest |P| bound on them): few pieces with |P| < level that,
        with the branches, cover the circle (None when they cannot)."""
        m = self.m
        grid = [dyadic(-math.pi + 2 * math.pi * i / self.GRID, 2 ** 12) for i in range(self.GRID + 1)]
        grid[0], grid[-1] = dyadic(-math.pi - 0.01, 2 ** 12), dyadic(math.pi + 0.01, 2 ** 12)
        base = list(zip(grid[:-1], grid[1:]))
        runs = [[] for _ in idx]  # (anchor, [spans]) contiguous accepted spans
        for a in range(len(m.anchors)):
            spans = [list(base) for _ in idx]
            accepted = [[] for _ in idx]
            for _ in range(3):
                self.deadline.check()
                ok, _top = self._test(a, idx, spans, a_lo, a_hi, y_lo, y_hi, levels)
                for r in range(len(idx)):
                    accepted[r] += [sp for sp, good in zip(spans[r], ok[r]) if good]
                    spans[r] = [half for (lo, hi), good in zip(spans[r], ok[r]) if not good
                                for half in ((lo, (lo + hi) / 2), ((lo + hi) / 2, hi))]
            for r in range(len(idx)):
                cur = []
                for lo, hi in sorted(accepted[r]):
                    if cur and cur[-1][1] == lo:
                        cur.append((lo, hi))
                    else:
                        if cur:
                            runs[r].append((a, cur))
                        cur = [(lo, hi)]
                if cur:
                    runs[r].append((a, cur))
        chosen = [self._select(runs[r], branches[r], y_lo[i], y_hi[i]) for r, i in enumerate(idx)]
        # compress each chosen run into as few spans as still pass (batched halving)
        out = [[[], 0.0] for _ in idx]
        for a in range(len(m.anchors)):
            todo = [[members for aa, members in (chosen[r] or []) if aa == a] for r in range(len(idx))]
            for _ in range(8):
                self.deadline.check()
                spans = [[(span_run[0][0], span_run[-1][1]) for span_run in todo[r]] for r in range(len(idx))]
                ok, top = self._test(a, idx, spans, a_lo, a_hi, y_lo, y_hi, levels)
                nxt = [[] for _ in idx]
                for r in range(len(idx)):
                    for members, span, good, tp in zip(todo[r], spans[r], ok[r], top[r]):
                        if good:
                            out[r][0].append((a, span[0], span[1]))
                            out[r][1] = max(out[r][1], tp)
                        elif len(members) == 1:
                            raise AssertionError("an accepted piece failed its own test")
                        else:
                            half = len(members) // 2
                            nxt[r] += [members[:half], members[half:]]
                todo = nxt
                if not any(todo):
                    break
            for r in range(len(idx)):
                for members in todo[r]:
                    ok, top = self._test(a, idx[r:r + 1], [members], a_lo, a_hi, y_lo, y_hi, levels[r:r + 1])
                    out[r][0] += [(a, lo, hi) for lo, hi in members]
                    out[r][1] = max([out[r][1]] + top[0])
        return [None if chosen[r] is None else out[r] for r in range(len(idx))]

    def _select(self, runs, branches, y_lo, y_hi):
        """A few runs that, with the branches, cover the circle (greedy sweep), or None.

        Spans of one anchor are merged before the anchor's offset is applied, as the
        kernel does, so a branch and the runs beside it count as one unit."""
        primary = branches[0][0][0]
        units = []
        for a in sorted({b[0] for b, _ in branches} | {a for a, _ in runs}):
            items = [((float(b[1]), float(b[2])), None) for b, _ in branches if b[0] == a]
            items += [((float(run[0][0]), float(run[-1][1])), (a, run)) for aa, run in runs if aa == a]
            items.sort(key=lambda x: x[0])
            groups = []
            for (lo, hi), member in items:
                if groups and lo <= groups[-1][1]:
                    groups[-1][1] = max(groups[-1][1], hi)
                    groups[-1][2].append(member)
                else:
                    groups.append([lo, hi, [member]])
            for lo, hi, members in groups:
                units.append((self._guaranteed(a, primary, lo, hi, y_lo, y_hi), [x for x in members if x is not None]))
        units = [(g, u) for g, u in units if g[0] <= g[1]]
        if not units:
            return None
        start = min(g[0] for g, _ in units)
        ext = [((g[0] + k * 2 * math.pi + 1e-9 * abs(k), g[1] + k * 2 * math.pi - 1e-9 * abs(k)), u)
               for g, u in units for k in range(-2, 3)]
        cur, target, picked = start, start + 2 * math.pi + 1e-9, []
        while cur < target:
            best = max(((g[1], u) for g, u in ext if g[0] <= cur), default=None, key=lambda x: x[0])
            if best is None or best[0] <= cur:
                return None
            cur = best[0]
            picked += [x for x in best[1] if x not in picked]
        return picked

    def _guaranteed(self, a, primary, lo, hi, y_lo, y_hi):
        olo, ohi = self.m.offsets[a, primary](y_lo[None, :], y_hi[None, :])
        return float(ohi[0, 0]) + lo + 1e-9, float(olo[0, 0]) + hi - 1e-9

    def _test(self, a, idx, spans, a_lo, a_hi, y_lo, y_hi, levels):
        rows = [(r, lo, hi) for r, sp in enumerate(spans) for lo, hi in sp]
        ok = [[] for _ in idx]
        top = [[] for _ in idx]
        if not rows:
            return ok, top
        rr = np.array([r for r, _, _ in rows])
        bi = idx[rr]
        (plo, _, _), (phi, _, _) = (np.hsplit(x, 3) for x in self._rows(
            a, a_lo[bi], a_hi[bi], np.array([float(lo) for _, lo, _ in rows]),
            np.array([float(hi) for _, _, hi in rows]), y_lo[bi], y_hi[bi]))
        plo, phi = plo[:, 0], phi[:, 0]
        bar = levels[rr]
        good = (phi < bar) & (plo > -bar)
        mag = np.maximum(np.abs(plo), np.abs(phi))
        for j, r in enumerate(rr):
            ok[r].append(bool(good[j]))
            top[r].append(float(mag[j]))
        return ok, top

    def _covers(self, branches, pieces, primary, y_lo, y_hi):
        groups: dict = {}
        for a, lo, hi, *_ in list(branches) + list(pieces):
            groups.setdefault(a, []).append((float(lo), float(hi)))
        shifts = {}
        for a in groups:
            olo, ohi = self.m.offsets[a, primary](y_lo[None, :], y_hi[None, :])
            shifts[a] = (float(olo[0, 0]), float(ohi[0, 0]))
        return covers_circle(groups, shifts)

