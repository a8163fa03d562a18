"""contact.smooth_cover for dim S >= 2: the "cover_n" certificate over the faces of the direction cube.

Claim of a PROVED result (certify/kernel/contact_cover_n.py re-checks it): for every b of B and every
direction of dphi(b), every global maximiser r of |pi(., b)| over S has D_s pi(r, b) = 0 and
pi D_s^2 pi(r, b) negative definite.  The face trees are grown here (certify.engines.contact_cover_n
proposes each cell); the box budget is a count (FACE_BOXES per face, S_BOXES per S tree, cells no
narrower than MIN_WIDTH), so the verdict and the bytes do not depend on the machine.  A budget that runs
out gives UNKNOWN naming the last cell that failed and why (a degenerate maximiser: gimbal lock).
"""

from __future__ import annotations

import numpy as np

from certify.engines.certificate_numbers import rational_strings
from certify.engines.contact_cover_n import CoverNModel, CoverNSearch, s_root
from certify.engines.subdivision import BudgetExceeded, Deadline, subdivide
from certify.expr.program import as_sympy
from certify.obligations.contact_domain import body_root
from certify.verdict import Evidence

FACE_BOXES = 4096
MIN_WIDTH = 2.0 ** -9


def search_cover_n(system, budget, progress, deadline: Deadline) -> Evidence:
    """PROVED with a cover_n certificate, or UNKNOWN naming the cell where the search stuck."""
    model = CoverNModel(system)
    n = model.n
    search = CoverNSearch(model, deadline)
    body_lo, body_hi = [0.0] * n, [0.0] * n
    if model.body_dependent:
        root = body_root(system)
        if root is None:
            return Evidence("interval", None, "c depends on b and B is not known to be bounded: declare [body] bounds")
        body_lo, body_hi = root
    faces, leaves = [], 0
    for axis in range(n):
        for sign in (1, -1):
            where = f"face v_{system.body_coords[axis]} = {sign:+d}"

            def classify(lo, hi, axis=axis, sign=sign, where=where):
                v_lo, v_hi = np.insert(lo[:n - 1], axis, sign), np.insert(hi[:n - 1], axis, sign)
                b_lo = lo[n - 1:] if model.body_dependent else np.array(body_lo)
                b_hi = hi[n - 1:] if model.body_dependent else np.array(body_hi)
                if model.body_dependent and len(system.obstacles):
                    elo, ehi = model.levels(b_lo[None, :], b_hi[None, :])
                    out = [j for j in range(len(system.obstacles)) if ehi[0, j] < 0]
                    if out:
                        return f"o:{out[0]}"
                cell = search.cell(v_lo.astype(float), v_hi.astype(float), b_lo, b_hi)
                if cell is not None:
                    search.cells.append(cell)
                    return f"c:{len(search.cells) - 1}"
                place = ", ".join(f"v_{system.body_coords[j]} in [{v_lo[j]:.4g}, {v_hi[j]:.4g}]"
                                  for j in range(n) if j != axis)
                if model.body_dependent:
                    place += ", " + ", ".join(f"{b} in [{a:.4g}, {c:.4g}]" for b, a, c in
                                              zip(system.body_coords, b_lo, b_hi))
                search.failure = (f"{where}, {place}", search.failure[1] if search.failure else "no reason")
                if float(np.max(hi - lo)) / 2 < MIN_WIDTH:
                    raise BudgetExceeded(f"a cell narrower than {MIN_WIDTH:g} failed", "boxes")
                return None

            lo = [-1.0] * (n - 1) + (list(body_lo) if model.body_dependent else [])
            hi = [1.0] * (n - 1) + (list(body_hi) if model.body_dependent else [])
            moving = set().union(*[as_sympy(cj).free_symbols for cj in system.c])
            dims = list(range(n - 1)) + [n - 1 + j for j, b in enumerate(system.body_syms)
                                         if model.body_dependent and b in moving]
            try:
                if dims:
                    tree, _ = subdivide(lo, hi, classify, dims, _Boxes(min(FACE_BOXES, _max(budget))), progress,
                                        deadline)
                else:
                    tag = classify(np.array(lo), np.array(hi))
                    if tag is None:
                        raise BudgetExceeded("the only cell failed", "boxes")
                    tree = [tag]
            except BudgetExceeded as exc:
                stuck = "" if search.failure is None else f"; stuck at {search.failure[0]}: {search.failure[1]}"
                return Evidence("interval", None, f"dim S = {model.ms}: no cover_n certificate ({exc}){stuck}",
                                detail={"cells_found": len(search.cells), "ran_out": exc.kind,
                                        "stuck": None if search.failure is None else list(search.failure)})
            faces.append({"axis": axis, "sign": sign,
                          "domain": {"lo": rational_strings(lo), "hi": rational_strings(hi)}, "tree": tree})
            leaves += sum(isinstance(t, str) for t in tree)
    s_lo, s_hi = s_root(system)
    cert = {"form": "cover_n", "s_domain": {"lo": rational_strings(s_lo), "hi": rational_strings(s_hi)},
            "faces": faces, "cells": search.cells}
    s_leaves = sum(sum(isinstance(t, str) for t in c["tree"]) for c in search.cells)
    detail = {"cells": len(search.cells), "leaves": leaves, "s_leaves": s_leaves, "excluded": [],
              "seconds": round(deadline.elapsed(), 3),
              "note": "certified for every direction of dphi, so no neighbourhood of E_phi is excluded"}
    return Evidence("interval", "PROVED", f"for every direction of dphi every global maximiser of |pi(., b)| over "
                    f"S is a nondegenerate critical point with pi D_s^2 pi < 0 ({len(search.cells)} cells on "
                    f"{2 * n} faces of the direction cube, {s_leaves} S-leaves)", certificate=cert, detail=detail)


class _Boxes:
    """A budget of `max_boxes` boxes (the deadline stays the caller's)."""

    def __init__(self, max_boxes: int):
        self.max_boxes = max_boxes


def _max(budget) -> int:
    return int(getattr(budget, "max_boxes", FACE_BOXES))
