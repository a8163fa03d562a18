"""Complete Contact and Smooth Contact Cover (paper 3.3): the engines' entry points.

Both claims are certified for every direction w of dphi(b), so neither needs phi:
pi(s, b) = dphi(b) c(s, b) = |dphi(b)| w . c(s, b) with w = dphi / |dphi|.

contact.complete (certify.obligations.contact_gramian): a discrete contact Gramian
sum_i c(z_i(b), b) c(z_i(b), b)^T >= kappa2 I on B.

contact.smooth_cover for dim S >= 2: the "vertical" refutation (gimbal lock), else the cover_n
certificate over the faces of the direction cube (certify.obligations.contact_cover_n).

contact.smooth_cover (dim S = 1, dim B = 2, here): over cells of (a, b), w = (cos a, sin a), every
maximiser of |pi(., b)| is a nondegenerate branch (pi D_s^2 pi < 0) and |pi| stays below
the branch value elsewhere (certify.engines.contact_cover).  A maximiser that is flat
(D_s^2 pi = 0 at the only maximiser, for instance a gripper bump flat at 0) gives a
rigorous REFUTED certificate instead (certify.obligations.contact_flat).

Budget.seconds bounds each call as a whole and Budget.max_boxes each subdivision; a
budget that runs out gives Evidence with claim None, naming the budget and what was
left undecided.
"""

from __future__ import annotations

import numpy as np

from certify.engines.certificate_numbers import dyadic, rational_strings
from certify.engines.contact_cover import CoverModel, CoverSearch
from certify.engines.contact_separated import SeparatedModel, SeparatedSearch
from certify.engines.subdivision import BudgetExceeded, Deadline, subdivide, subdivide_batched
from certify.obligations.contact_cover_n import search_cover_n
from certify.obligations.contact_domain import body_root
from certify.obligations.contact_endpoint import refute_endpoint
from certify.obligations.contact_flat import flat_candidate, refute_flat
from certify.obligations.contact_gramian import search_complete
from certify.obligations.contact_vertical import refute_vertical
from certify.obligations.declaration import Obligation, Prover, SearchContext
from certify.system import TWO_PI_UP
from certify.verdict import Evidence

# certify.obligations.brockett builds its trees with these
__all__ = ["BudgetExceeded", "Deadline", "search_complete", "search_smooth_cover", "dyadic", "subdivide",
           "subdivide_batched"]


def search_smooth_cover(system, ctx: SearchContext = SearchContext()) -> Evidence:
    """contact.smooth_cover: certified for every direction of dphi, or refuted at a flat maximiser."""
    budget, progress = ctx.budget, ctx.progress
    if len(system.steer_syms) == 1 and system.steering_space == "interval":
        refuted = refute_endpoint(system)
        if refuted is not None:
            return refuted
        return Evidence("interval", None, "on an interval S only the refutation at an end of S is implemented "
                        "(no maximiser of |pi| at an end of S with D_s pi != 0 was found)")
    if len(system.steer_syms) >= 2:
        try:
            refuted = refute_vertical(system, Deadline.of(budget))
        except BudgetExceeded as exc:
            return Evidence("interval", None, f"dim S >= 2: no refutation found before the budget ran out: {exc}")
        if refuted is not None:
            return refuted
        return search_cover_n(system, budget, progress, Deadline.of(budget))
    if len(system.steer_syms) != 1 or system.steering_space != "circle":
        return Evidence("interval", None, "smooth contact cover is implemented for one circular steering coordinate")
    steer = set(system.steer_syms)
    if any(getattr(e, "free_symbols", set()) & steer for e in system.obstacles):
        return Evidence("interval", None, "the obstacles depend on the steering coordinate "
                        "(structure.decoupled_obstacles fails), so B is not a set of body points")
    deadline = Deadline.of(budget)
    flat = None
    try:
        flat = flat_candidate(system, deadline=deadline)
        if flat is not None:
            refuted = refute_flat(system, *flat, deadline=deadline)
            if refuted is not None:
                return refuted
    except BudgetExceeded as exc:
        return _undecided(f"no refutation or cover certificate: {exc}", budget, deadline, exc, {})
    if flat is not None:
        where = ", ".join(f"{x:.4f}" for x in flat[0])
        return Evidence("interval", None, f"the maximiser of |pi(., b)| is flat at the sample b = ({where}) "
                        "(pi D_s^2 pi ~ 0 there), so no cover exists to certify, but the refutation was not certified")
    if len(system.body_syms) != 2:
        return search_separated(system, budget, progress, deadline)
    model = CoverModel(system)
    search = CoverSearch(model, deadline, _kernel_branch_test(system, model))
    dims = [0] + model.relevant
    root_lo = [0.0] + ([0.0] * len(model.ys) if model.T is not None else [])
    root_hi = [float(TWO_PI_UP)] + ([float(TWO_PI_UP)] * len(model.ys) if model.T is not None else [])
    if model.relevant and model.T is None:
        root = body_root(system)
        if root is None:
            return Evidence("interval", None, "B is not known to be bounded: declare [body] bounds")
        root_lo, root_hi = [0.0] + root[0], [float(TWO_PI_UP)] + root[1]
    elif not model.relevant:
        root_lo, root_hi = [0.0], [float(TWO_PI_UP)]

    def classify(lo, hi):
        if not model.relevant:
            lo = np.hstack([lo, np.zeros((len(lo), len(model.ys)))])
            hi = np.hstack([hi, np.zeros((len(hi), len(model.ys)))])
        return search.classify(lo, hi)

    try:
        tree, nodes = subdivide_batched(root_lo, root_hi, classify, dims, budget, progress, deadline)
    except BudgetExceeded as exc:
        names = ", ".join(["alpha"] + [str(y).rstrip("_") for y in model.ys][:len(root_lo) - 1])
        return _undecided(f"no cover certificate over the ({names}) root box: {exc}", budget, deadline, exc,
                          {"cells_found": len(search.cells)})
    margin = min(search.gaps) if search.gaps else 0.0
    cert = {"anchors": model.anchors, "transform": model.T,
            "domain": {"lo": rational_strings(root_lo), "hi": rational_strings(root_hi)}, "tree": tree,
            "cells": search.cells}
    leaves = sum(isinstance(t, str) for t in tree)
    detail = {"cells": len(search.cells), "leaves": leaves, "boxes": nodes, "margin": round(float(margin), 6),
              "excluded": [], "seconds": round(deadline.elapsed(), 3),
              "note": "certified for every direction of dphi, so no neighbourhood of E_phi is excluded"}
    return Evidence("interval", "PROVED", f"every maximiser of |pi(., b)| is a nondegenerate branch for every b in B "
                    f"outside E_phi ({len(search.cells)} cells; |pi| off the branches stays below "
                    f"{1 - margin:.3f} of the branch value)", certificate=cert, detail=detail)


def _kernel_branch_test(system, model):
    """The kernel's test of one branch of a cell (certify.kernel.contact.branch_level) over a box of the search, as
    the kernel will see it: the box's float ends are the tree's dyadic ends exactly (bisection of the root), over
    alpha and, for a cover that depends on b, the body coordinates.  None when the kernel cannot read the spec (its
    re-check then says why)."""
    from fractions import Fraction
    from pathlib import Path

    from flint import ctx as flint_ctx

    from certify.kernel import PRECISION
    from certify.kernel.balls import DomainError, env
    from certify.kernel.boxes import CertError
    from certify.kernel.contact import ALPHA, _Cover, branch_level
    from certify.kernel.spec import SpecError, read_spec

    try:
        with flint_ctx.workprec(PRECISION):
            cover = _Cover(read_spec(Path(system.spec_path).read_bytes()), model.anchors, model.T)
    except (CertError, SpecError, DomainError, OSError):
        return None
    width = 1 + (len(cover.ys) if cover.body_dependent else 0)

    def test(lo, hi, branch) -> bool:
        leaf = tuple((Fraction(float(a)), Fraction(float(b))) for a, b in zip(lo[:width], hi[:width]))
        a, b_lo, b_hi, m, y, parts = branch
        try:
            with flint_ctx.workprec(PRECISION):
                branch_level(cover, env((ALPHA,) + cover.ys, leaf),
                             (a, Fraction(b_lo), Fraction(b_hi), Fraction(m), Fraction(y), parts), "")
        except (CertError, DomainError, ValueError, ArithmeticError):
            return False
        return True
    return test


def search_separated(system, budget, progress, deadline: Deadline) -> Evidence:
    """The separated form (any dim B): cells over body boxes where each gripper acts alone on an arc."""
    if not system.branches:
        return Evidence("interval", None, f"with one heading and dim B = {len(system.body_syms)} the only cover form is "
                        "the separated one (c with one gripper per body coordinate, each acting on an arc of S), which "
                        "needs [contact] branches, a heading per gripper; this spec names none, so no method applies "
                        "(the plane cover is for dim B = 2, cover_n for dim S >= 2)")
    model = SeparatedModel(system)
    search = SeparatedSearch(model, deadline)
    n = len(model.ys)
    if model.T is not None:
        root_lo, root_hi = [0.0] * n, [float(TWO_PI_UP)] * n
    else:
        root = body_root(system)
        if root is None:
            return Evidence("interval", None, "B is not known to be bounded: declare [body] bounds")
        root_lo, root_hi = root
    try:
        tree, nodes = subdivide_batched(root_lo, root_hi, search.classify, model.relevant, budget, progress, deadline)
    except BudgetExceeded as exc:
        names = ", ".join(str(y).rstrip("_") for y in model.ys)
        return _undecided(f"no separated cover certificate over the ({names}) root box (no cell where each "
                          f"gripper acts alone on an arc was found on part of it): {exc}", budget, deadline, exc,
                          {"cells_found": len(search.cells)})
    cert = {"form": "separated", "anchors": model.anchors, "transform": model.T,
            "domain": {"lo": rational_strings(root_lo), "hi": rational_strings(root_hi)}, "tree": tree,
            "cells": search.cells}
    leaves = sum(isinstance(t, str) for t in tree)
    level = min(search.levels) if search.levels else 0.0
    detail = {"cells": len(search.cells), "leaves": leaves, "boxes": nodes, "level": round(float(level), 6),
              "excluded": [], "seconds": round(deadline.elapsed(), 3),
              "note": "certified for every direction of dphi over the free space, so no neighbourhood of E_phi "
                      "is excluded"}
    return Evidence("interval", "PROVED", f"at every b of the free space the grippers act one at a time: every "
                    f"maximiser of |pi(., b)| is the strict maximum of one gripper's arc ({len(search.cells)} cells, "
                    f"max |pi(., b)| >= {level:.3f} max_i |D_i phi|)", certificate=cert, detail=detail)


def _undecided(reason: str, budget, deadline: Deadline, exc: BudgetExceeded, detail: dict) -> Evidence:
    """UNKNOWN evidence for a run stopped by a budget: the reason and what was left open."""
    limits = {"seconds": deadline.seconds, "max_boxes": int(getattr(budget, "max_boxes", deadline.max_boxes))}
    detail = detail | {"budget": limits, "ran_out": exc.kind}
    if exc.undecided is not None:
        detail |= {"undecided_boxes": exc.undecided, "undecided_fraction": round(float(exc.fraction), 6)}
    return Evidence("interval", None, reason, detail=detail)


DECLARATIONS = (
    Obligation("contact.complete", "Complete Contact", "for every b not in E_phi some s has pi(s, b) != 0", "B",
               places=(("dynamics", "c"),),
               provers=(Prover("interval", "certify.obligations.contact_gramian:search_complete"),),
               falsifier="certify.obligations.falsify:falsify_contact_complete"),
    Obligation("contact.smooth_cover", "Smooth Contact Cover",
               "for every b not in E_phi some r in C_phi(b) has D_s pi(r, b) = 0 and pi * D_s^2 pi < 0", "B",
               places=(("contact", "branches"), ("dynamics", "c")),
               provers=(Prover("interval", "certify.obligations.contact:search_smooth_cover"),),
               falsifier="certify.obligations.falsify:falsify_smooth_cover"),
)
