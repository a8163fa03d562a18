"""The separated-grippers search of contact.smooth_cover (any dim B, S a circle): cells over body boxes.

A cell (certify/kernel/contact_separated.py states and checks the claim) needs, on a box of y (b = T y):
per anchor a an arc about z_a(b) where only one component c_i of c is nonzero, strictly concave in
|c_i| with a Krawczyk-certified zero of D_s c_i; pieces with sum_j |c_j| below the smallest arc value;
and a cover of the circle.  Nothing here depends on the direction of dphi, so the boxes range over
the free space only (no direction coordinate): dim B body coordinates, of which those that c and the
anchors' offsets mention are split.  This module only searches; the kernel re-checks every cell.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import sympy

from certify.engines.certificate_numbers import dyadic
from certify.engines.contact_cover import covers_circle
from certify.engines.interval import arith as A
from certify.engines.interval.backend import IntervalFunction
from certify.engines.subdivision import Deadline
from certify.expr.program import as_sympy

ARC_HALF_WIDTHS = (0.15, 0.1, 0.06, 0.03)
ARC_PARTS = (1, 2, 4, 8, 16)
MARGIN = 1e-3  # relative room between the pieces' bound and L, for the kernel's own enclosures


def torus_transform_n(system):
    """b = T y on a torus: y0 = b_h for the first hint's coordinate h, y_k = b_(k-th other) - b_h."""
    body = list(system.body_syms)
    if system.body_space != "torus" or not system.branches or system.branches[0] not in body:
        return None
    h, n = body.index(system.branches[0]), len(body)
    others = [i for i in range(n) if i != h]
    rows = [[0] * n for _ in range(n)]
    rows[h][0] = 1
    for k, i in enumerate(others, start=1):
        rows[i][0], rows[i][k] = 1, 1
    return rows


class SeparatedModel:
    """c, D_s c, D_s^2 c at s = z_a(b) + sigma over (sigma, y), per anchor a, and the arcs' components."""

    def __init__(self, system):
        self.system = system
        s, body, n = system.steer_syms[0], system.body_syms, len(system.body_syms)
        self.n = n
        self.sigma = sympy.Symbol("sigma_", real=True)
        self.T = torus_transform_n(system)
        if self.T is None:
            self.ys, bmap = tuple(body), {}
        else:
            self.ys = tuple(sympy.Symbol(f"y{i}_", real=True) for i in range(n))
            bmap = {b: sum(self.T[i][j] * self.ys[j] for j in range(n)) for i, b in enumerate(body)}
        self.anchors = list(range(len(system.branches)))
        self.z = [as_sympy(system.branches[a]).xreplace(bmap) for a in self.anchors]
        self.fns, self.values, free = [], [], set()
        for z in self.z:
            rows = [as_sympy(cj).xreplace({s: z + self.sigma}).xreplace(bmap) for cj in system.c]
            d1 = [sympy.diff(r, self.sigma) for r in rows]
            d2 = [sympy.diff(r, self.sigma) for r in d1]
            self.fns.append(IntervalFunction(rows + d1 + d2, (self.sigma,) + self.ys))
            self.values.append(IntervalFunction(rows, (self.sigma,) + self.ys))
            free |= set().union(*[r.free_symbols for r in rows])
        free |= set().union(*[(za - zp).free_symbols for za in self.z for zp in self.z])  # sympy expressions already
        self.relevant = [j for j, y in enumerate(self.ys) if y in free]
        self.levels = IntervalFunction([as_sympy(e).xreplace(bmap) for e in system.obstacles], self.ys)
        self.offsets = IntervalFunction([za - self.z[0] for za in self.z], self.ys)

    def rows(self, a, s_lo, s_hi, y_lo, y_hi, values_only: bool = False):
        """Enclosures (lo, hi), arrays (k, 3n), of (c, D_s c, D_s^2 c) over k (sigma, y) boxes (k, n: c only)."""
        lo = np.column_stack([s_lo] + [y_lo[:, j] for j in range(y_lo.shape[1])])
        hi = np.column_stack([s_hi] + [y_hi[:, j] for j in range(y_hi.shape[1])])
        return (self.values if values_only else self.fns)[a](lo, hi)


class SeparatedSearch:
    """Classification of y boxes into cells of the separated cover certificate ("c:i"), "o:j" or None,
    batched over the boxes of a chunk."""

    GRID = 128

    def __init__(self, model: SeparatedModel, deadline: Deadline | None = None):
        self.m = model
        self.deadline = deadline if deadline is not None else Deadline()
        self.cells: list = []
        self.levels: list[float] = []

    def classify(self, lo, hi):
        m = self.m
        tags: list = [None] * len(lo)
        active = np.ones(len(lo), bool)
        if len(m.system.obstacles):
            _, ehi = m.levels(lo, hi)
            for i in range(len(lo)):
                out = np.flatnonzero(ehi[i] < 0)
                if out.size:
                    tags[i], active[i] = f"o:{int(out[0])}", False
        idx = np.flatnonzero(active)
        arcs: list = [[] for _ in idx]
        best: list = [{} for _ in idx]
        for a in m.anchors:
            self.deadline.check()
            for r, found in enumerate(self._arcs(a, lo[idx], hi[idx])):
                if found is not None:
                    arcs[r].append(found[0])
                    best[r][found[0][1]] = max(best[r].get(found[0][1], 0.0), found[1])
        keep = [r for r in range(len(idx)) if len(arcs[r]) == len(m.anchors) and set(best[r]) == set(range(m.n))]
        if not keep:
            return tags
        idx, arcs, best = idx[keep], [arcs[r] for r in keep], [best[r] for r in keep]
        bars = np.array([min(b.values()) * (1 - MARGIN) for b in best])
        pieces: list = [[] for _ in idx]
        for a in m.anchors:
            self.deadline.check()
            for r, found in enumerate(self._pieces(a, [x[a] for x in arcs], lo[idx], hi[idx], bars)):
                pieces[r] += found
        for r, i in enumerate(idx):
            if self._covers(arcs[r], pieces[r], lo[i:i + 1], hi[i:i + 1]):
                kept = self._prune(arcs[r], pieces[r], lo[i:i + 1], hi[i:i + 1])
                self.cells.append({"primary": 0, "arcs": arcs[r], "pieces": kept})
                self.levels.append(min(best[r].values()))
                tags[i] = f"c:{len(self.cells) - 1}"
        return tags

    def _arcs(self, a, y_lo, y_hi):
        """Per box: (arc [a, i, lo, hi, m, Y, parts], level) for anchor a, or None."""
        m, n, k = self.m, self.m.n, len(y_lo)
        out: list = [None] * k
        mid = Fraction(0)
        for h in ARC_HALF_WIDTHS:
            todo = [r for r in range(k) if out[r] is None]
            if not todo:
                break
            lo, hi = -dyadic(h, 2 ** 12), dyadic(h, 2 ** 12)
            t = np.array(todo)
            clo, chi = m.rows(a, np.full(len(t), float(lo)), np.full(len(t), float(hi)), y_lo[t], y_hi[t], True)
            live = (clo != 0) | (chi != 0)
            single = [(r, int(np.flatnonzero(live[q])[0])) for q, r in enumerate(todo) if live[q].sum() == 1]
            if not single:
                continue
            rs = np.array([r for r, _ in single])
            mlo, mhi = m.rows(a, np.full(len(rs), float(mid)), np.full(len(rs), float(mid)), y_lo[rs], y_hi[rs])
            for parts in ARC_PARTS:
                pending = [(q, r, i) for q, (r, i) in enumerate(single) if out[r] is None]
                if not pending:
                    break
                edges = [float(lo + (hi - lo) * j / parts) for j in range(parts + 1)]
                pr = np.array([r for _, r, _ in pending])
                rlo, rhi = m.rows(a, np.tile(edges[:-1], len(pr)), np.tile(edges[1:], len(pr)),
                                  np.repeat(y_lo[pr], parts, 0), np.repeat(y_hi[pr], parts, 0))
                for pos, (q, r, i) in enumerate(pending):
                    sl = slice(pos * parts, (pos + 1) * parts)
                    p_lo, p_hi, d2_lo, d2_hi = rlo[sl, i], rhi[sl, i], rlo[sl, 2 * n + i], rhi[sl, 2 * n + i]
                    if not (np.all((p_lo > 0) & (d2_hi < 0)) or np.all((p_hi < 0) & (d2_lo > 0))):
                        continue
                    d2 = (float(np.min(d2_lo)), float(np.max(d2_hi)))
                    y = dyadic(2.0 / (d2[0] + d2[1]), 2 ** 20)
                    yy, mm = A.rational(y), A.rational(mid)
                    kk = A.add(A.sub(mm, A.mul(yy, (mlo[q, n + i], mhi[q, n + i]))),
                               A.mul(A.sub(A.point(1.0), A.mul(yy, d2)), A.sub((float(lo), float(hi)), mm)))
                    width = float(hi - lo)
                    if not (kk[0] > float(lo) + 0.05 * width and kk[1] < float(hi) - 0.05 * width):
                        continue
                    level = min(abs(mlo[q, i]), abs(mhi[q, i])) if mlo[q, i] * mhi[q, i] > 0 else 0.0
                    if level > 0:
                        out[r] = ([a, i, str(lo), str(hi), str(mid), str(y), parts], float(level))
        return out

    def _test(self, a, spans, y_lo, y_hi, bars):
        """spans: per box a list of (lo, hi); returns per box a list of bools (sum_j |c_j| < bar)."""
        rows = [(r, lo, hi) for r, sp in enumerate(spans) for lo, hi in sp]
        ok: list = [[] for _ in spans]
        if not rows:
            return ok
        rr = np.array([r for r, _, _ in rows])
        rlo, rhi = self.m.rows(a, np.array([float(lo) for _, lo, _ in rows]), np.array([float(hi) for _, _, hi in rows]),
                               y_lo[rr], y_hi[rr], True)
        total = np.sum(np.maximum(np.abs(rlo), np.abs(rhi)), axis=1)
        good = np.isfinite(total) & (total < bars[rr])
        for j, r in enumerate(rr):
            ok[r].append(bool(good[j]))
        return ok

    def _pieces(self, a, arcs, y_lo, y_hi, bars):
        """Per box: pieces [a, lo, hi] in the frame of anchor a over the grid of the turn after its arc,
        consecutive accepted grid intervals merged while the merged piece still passes."""
        k = len(y_lo)
        turn = dyadic(2 * math.pi + 0.01, 2 ** 12)
        grids = []
        for arc in arcs:
            lo, hi = Fraction(arc[2]), Fraction(arc[3])
            grids.append([hi + (lo + turn - hi) * j / self.GRID for j in range(self.GRID + 1)])
        half = self.GRID // 2  # the second half of the turn, written a turn lower: left of the arc
        spans = [list(zip(g[:half], g[1:half + 1])) + [(lo - turn, hi - turn) for lo, hi in zip(g[half:-1], g[half + 1:])]
                 for g in grids]
        ok = self._test(a, spans, y_lo, y_hi, bars)
        todo = []
        for r in range(k):
            runs, cur = [], []
            for j, (span, good) in enumerate(zip(spans[r], ok[r])):
                if cur and (not good or j == half):
                    runs.append(cur)
                    cur = []
                if good:
                    cur.append(span)
            if cur:
                runs.append(cur)
            todo.append(runs)
        out: list = [[] for _ in range(k)]
        while any(todo):
            merged = [[(run[0][0], run[-1][1]) for run in todo[r]] for r in range(k)]
            ok = self._test(a, merged, y_lo, y_hi, bars)
            nxt: list = [[] for _ in range(k)]
            for r in range(k):
                for run, span, good in zip(todo[r], merged[r], ok[r]):
                    if good:
                        out[r].append([a, str(span[0]), str(span[1])])
                    elif len(run) > 1:  # the halves are shorter runs (a run of one passed the grid test)
                        nxt[r] += [run[:len(run) // 2], run[len(run) // 2:]]
            todo = nxt
        return out

    def _prune(self, arcs, pieces, y_lo, y_hi):
        """The pieces without those the cover does not need (each neighbour of a gap grows across it),
        dropped shortest first while the rest still covers with room (fewer pieces for the kernel)."""
        kept = list(pieces)
        for piece in sorted(pieces, key=lambda p: float(Fraction(p[2]) - Fraction(p[1]))):
            trial = [p for p in kept if p is not piece]
            if self._covers(arcs, trial, y_lo, y_hi, margin=1e-6):
                kept = trial
        return kept

    def _covers(self, arcs, pieces, y_lo, y_hi, margin: float = 1e-9):
        olo, ohi = self.m.offsets(y_lo, y_hi)
        groups: dict = {}
        for a, lo, hi in [(x[0], x[2], x[3]) for x in arcs] + pieces:
            groups.setdefault(a, []).append((float(Fraction(lo)), float(Fraction(hi))))
        return covers_circle(groups, {a: (olo[0, a], ohi[0, a]) for a in groups}, margin)
