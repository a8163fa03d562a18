"""navigation.morse and navigation.boundary: interval certificates for phi's critical points.

Paper, section 3.1: phi = gamma / (gamma^k + beta)^(1/k) is a navigation function on B
for d when it is smooth, has d as its only minimum, all its critical points are
nondegenerate, and phi = 1 exactly on the boundary of B.  Both checks work from the
critical map N = k beta grad(gamma) - gamma grad(beta) (zeros in int B: d and the
critical points of phi; Hess(phi) a positive multiple of DN there), never from float
values of phi, which saturate for large k.

navigation.morse: the root box is tiled by leaves outside B ("o:j"), leaves where a
component of N excludes 0 ("x:i") and leaves inside Krawczyk boxes ("z:q"), each holding
exactly one nondegenerate zero with its index.  Complete, with d the only minimum and
sum (-1)^index = chi(B) (Poincare-Hopf with the boundary as the top level set): a PROVED
claim.  A certified minimum other than d, or a complete list whose count differs from
chi: a REFUTED claim.  An interior maximum below 1 is allowed and listed.  Anything else
(budget, an isolated zero that no box certifies, unknown chi): UNKNOWN with the reason.

navigation.boundary: leaves "o:j", "n" (inside int B, gamma >= 0) and "b:i" (gamma > 0
and N_i excludes 0, allowed to meet the boundary): gamma >= 0 on B, gamma > 0 on the
boundary, and no critical point near it.

Both trees also use "g:q" leaves (gamma > 0 and grad log(gamma^k / beta) . v < 0 on the
leaf's points inside B, v an integer direction along which every entry that may vanish
grows): they hold corners of B, where two entries vanish and N = 0, which no "x" or "b"
leaf can hold; in int B they close most leaves away from the zeros, where the enclosure of N, a sum of
products of all M entries, is too wide.  "x:i" takes the natural or the mean-value enclosure of N_i.  With
`[body] component = "destination"` the leaves of other components of the free space are
tagged "c" (a coarse tree parts the free space first, certify/engines/interval/component.py),
and a spurious minimum in B is refuted with a chain of free boxes joining it to d.  Without
the key, a minimum in a part of the free space that does not touch d's is reported with
advice to add it (the REFUTED verdict stands: it is true of the free space the spec declared).

These are claims for the kernel (certify.kernel), which alone can make them PROVED.
"""

from __future__ import annotations

import math
import time
from fractions import Fraction

import numpy as np

from certify.engines.interval.bnb import UNDECIDED, Budget, Search, branch_and_bound
from certify.engines.interval.component import Components, component_width, components, interior_path
from certify.engines.interval.critical import (
    TWO_PI,
    CriticalMaps,
    IsolatedZero,
    MorseSearch,
    boundary_classifier,
    clearly_negative,
    float_zeros,
)
from certify.obligations.declaration import Obligation, Prover, SearchContext
from certify.system import entry_names
from certify.verdict import Evidence, Witness

__all__ = ["Budget", "search_morse", "search_boundary"]

# a rational just above 2*pi (2*pi = 6.28318...): root sides of periodic coordinates
TORUS_SIDE = Fraction(101, 16)
_OVERLAP = float(TORUS_SIDE) - TWO_PI
# root boxes of plane coordinates are rounded outward to this grid (exact midpoints)
_GRID = Fraction(1, 1024)
_MAX_ATTEMPTS = 4

_MAPS: dict[int, tuple[object, CriticalMaps]] = {}


def _maps(system) -> CriticalMaps:
    """Compiled once per System object (sympy differentiation and lowering are the slow part)."""
    hit = _MAPS.get(id(system))
    if hit is not None and hit[0] is system:
        return hit[1]
    maps = CriticalMaps(system)
    if len(_MAPS) >= 8:  # a sweep loads many systems: keep only the recent ones
        _MAPS.pop(next(iter(_MAPS)))
    _MAPS[id(system)] = (system, maps)
    return maps


def _unknown(reason: str, detail: dict | None = None) -> Evidence:
    return Evidence(method="interval", claim=None, reason=reason, certificate=None, witness=None,
                    detail=detail or {})


# Work estimate of building N and DN (certify.engines.interval.critical_map: grad beta and its derivatives from
# prefix and suffix products, so linear in M): (operations of the entries and gamma) x (M + 1) x (dim B)^2.
# About 0.012 ms per unit here (a 32-disk sphere world: 44,880 units, 0.55 CPU-s): past the cap the differentiation
# and lowering alone would take about a minute, outside any box budget, so the search is not started.
MAX_MAP_WORK = 4_000_000


def map_work(system) -> int:
    """A deterministic estimate of the work to build N = k beta grad(gamma) - gamma grad(beta) and DN."""
    ops = sum(int(e.count_ops()) + 1 for e in system.obstacles) + int(system.gamma.count_ops()) + 1
    return ops * (len(system.obstacles) + 1) * len(system.body_syms) ** 2


def _precondition(system) -> str | None:
    if system.body_box is None and system.body_space != "torus":
        return "B is not known to be bounded (declare [body] bounds): no root box to subdivide"
    work = map_work(system)
    if work > MAX_MAP_WORK:
        return (f"the obstacle entries and gamma are too large for the interval engine (about {work} operations "
                f"for N and DN, cap {MAX_MAP_WORK}): a work budget, the same on every machine")
    steer = set(system.steer_syms)
    for j, e in enumerate(system.obstacles):
        if e.free_symbols & steer:
            return (f"the obstacle entry {entry_names(system)[j]} depends on a steering coordinate (see "
                    "structure.decoupled_obstacles)")
    if system.gamma.free_symbols & steer:
        return "gamma depends on a steering coordinate (see structure.decoupled_obstacles)"
    return None


def _plane_side(lo: Fraction, hi: Fraction) -> tuple[float, float]:
    a = math.floor(lo / _GRID) * _GRID
    b = math.ceil(hi / _GRID) * _GRID
    return float(a), float(b)


def _choose_seams(system, avoid: list[tuple[float, ...]]) -> list[float]:
    """Per periodic coordinate, a dyadic start s of the root side [s, s + TORUS_SIDE]: d
    must lie well inside the canonical part [s + overlap, s + 2 pi], and the seam band
    stays as far as possible from the zeros in `avoid` (floats)."""
    seams = []
    for i, per in enumerate(system.body_periodic):
        if not per:
            seams.append(0.0)
            continue
        d = float(system.destination[i])
        best, best_score = None, -1.0
        for k in range(-7 * 64, 64 + 1):
            s = k / 64.0
            if not (s + _OVERLAP + 0.05 < d < s + TWO_PI - 0.05):
                continue
            centre = s + _OVERLAP / 2
            score = min((_circ_dist(p[i], centre) for p in avoid), default=math.pi)
            score = min(score, _circ_dist(d, centre))
            if score > best_score + 1e-12:
                best, best_score = s, score
        seams.append(best)
    return seams


def _circ_dist(a: float, b: float) -> float:
    t = (a - b) % TWO_PI
    return min(t, TWO_PI - t)


def _domain(system, seams: list[float]):
    """Root box (floats, exact) and its canonical part (periodic: one period without the seam band)."""
    lo, hi, can_lo, can_hi = [], [], [], []
    for i, per in enumerate(system.body_periodic):
        if per:
            s = seams[i]
            lo.append(s)
            hi.append(s + float(TORUS_SIDE))
            can_lo.append(s + _OVERLAP)
            can_hi.append(s + TWO_PI)
        else:
            a, b = _plane_side(*system.body_box[i])
            lo.append(a)
            hi.append(b)
            can_lo.append(a)
            can_hi.append(b)
    return np.array(lo), np.array(hi), np.array(can_lo), np.array(can_hi)


def _box_json(lo, hi) -> dict:
    return {"lo": [str(Fraction(float(v))) for v in lo], "hi": [str(Fraction(float(v))) for v in hi]}


def _zero_json(z: IsolatedZero) -> dict:
    return {"box": _box_json(z.lo, z.hi), "m": [str(q) for q in z.m],
            "Y": [[str(q) for q in row] for row in z.Y], "index": z.index}


def _kind(index: int, n: int) -> str:
    return "minimum" if index == 0 else ("maximum" if index == n else "saddle")


def _log_phi_values(system, zeros: list[IsolatedZero]) -> list[float]:
    """log phi at the zeros (robust log form; a report detail only, never evidence)."""
    if not zeros:
        return []
    P = np.array([z.centre for z in zeros]).T
    try:
        with np.errstate(all="ignore"):
            return [float(v) for v in np.asarray(system.log_phi(P), dtype=float)]
    except Exception:  # the claims never use phi's float value
        return [float("nan")] * len(zeros)


def _critical_detail(system, zeros: list[IsolatedZero]) -> list[dict]:
    n = len(system.body_syms)
    logs = _log_phi_values(system, zeros)
    out = []
    for z, lp in zip(zeros, logs):
        phi = 0.0 if z.is_destination or not np.isfinite(lp) else float(np.exp(lp))
        out.append({"point": [round(v, 12) for v in z.centre], "index": z.index, "kind": _kind(z.index, n),
                    "phi": round(phi, 12), "log_phi": None if z.is_destination else round(lp, 12),
                    "box_radius": z.radius, "destination": z.is_destination})
    return out


def _fmt_point(system, p) -> str:
    return "(" + ", ".join(system.body_coords) + ") = (" + ", ".join(f"{v:.4f}" for v in p) + ")"


def _undecided_where(system, search: Search, detail: dict) -> str:
    """Where the undecided boxes are: the centres of the largest few (their mean would say nothing)."""
    if not search.undecided_lo.shape[0]:
        return ""
    vol = np.prod(search.undecided_hi - search.undecided_lo, axis=1)
    top = np.argsort(-vol, kind="stable")[:3]
    centres = 0.5 * (search.undecided_lo[top] + search.undecided_hi[top])
    detail["candidates"] = [list(np.round(c, 12)) for c in centres]
    return (f"; {search.undecided_lo.shape[0]} undecided boxes, the largest around "
            + ", ".join(_fmt_point(system, c) for c in centres))


def _search_detail(search: Search) -> dict:
    return {"boxes": search.nodes, "leaves": search.leaves, "tags": search.tag_counts,
            "undecided_volume": search.undecided_volume,
            "domain": {"lo": list(search.root_lo), "hi": list(search.root_hi)}}


def _components(system, maps, lo, hi, budget: Budget) -> Components | None:
    """The coarse B / other-component leaves of `[body] component = "destination"` over the root box."""
    return components(maps, lo, hi, tuple(system.body_periodic), system.destination, component_width(lo, hi),
                      budget)


def _restricted(classify, comps: Components, maps):
    """classify on boxes made of coarse B leaves; "c" on boxes made of other-component leaves; any other box is
    tagged "o:j" when it can be, else split (so no B-leaf meets a "c" leaf)."""
    M = maps.M

    def run(lo, hi):
        st = comps.status(lo, hi)
        tags = np.full(lo.shape[0], UNDECIDED, dtype=object)
        tags[st == 2] = "c"
        ours = st == 1
        if np.any(ours):
            tags[ours] = classify(lo[ours], hi[ours])
        mixed = (st == -1) | (st == 0)  # only "o:j" here: any other tag would make a leaf of B that may touch "c"
        if np.any(mixed):
            e_lo, e_hi = maps.main(lo[mixed], hi[mixed])
            sub = np.full(int(np.sum(mixed)), UNDECIDED, dtype=object)
            for j in reversed(range(M)):
                sub[clearly_negative(e_lo[:, j], e_hi[:, j])] = f"o:{j}"
            tags[mixed] = sub
        return tags

    return run


_NO_COMPONENT = ("[body] component = \"destination\": the component of d could not be parted from the rest of the "
                 "free space (coarse tree over budget, or d on no candidate leaf)")


def _run_morse(system, maps, seams, budget, progress, t0):
    lo, hi, can_lo, can_hi = _domain(system, seams)
    scale = float(np.max(hi - lo))
    state = MorseSearch(maps, lo, hi, tuple(system.body_periodic), can_lo, can_hi, tuple(system.destination), scale)
    classify, state.comps = state.classify, None
    if system.component:
        state.comps = _components(system, maps, lo, hi, budget)
        if state.comps is None:
            return state, None
        state.admit = state.comps.holds
        classify = _restricted(state.classify, state.comps, maps)
    z = state.certify(tuple(system.destination), is_destination=True)
    if z is not None:
        state.add(z)
    else:
        state.failed.append(tuple(float(q) for q in system.destination))
    left = Budget(budget.max_boxes, max(0.0, budget.seconds - (time.process_time() - t0)))
    search = branch_and_bound(lo, hi, classify, left, progress, min_width=np.full(lo.size, scale * 2.0 ** -40))
    return state, search


def _phi_text(phi: float) -> str:
    """phi for a message: 3 significant digits, or 1 - x where phi is that close to 1 (0.999999998 is not 1)."""
    return f"1 - {1 - phi:.2g}" if 0 < 1 - phi < 1e-3 else f"{phi:.3g}"


def search_morse(system, ctx: SearchContext = SearchContext()) -> Evidence:
    """navigation.morse: the complete list of zeros of N in B, certified, with indices (a PROVED result is kept in
    system.proved for automaton.progress, which needs the same zeros)."""
    budget = ctx.budget or Budget()
    key = ("navigation.morse", budget.max_boxes)
    if key in system.proved:
        return system.proved[key]
    evidence = _search_morse(system, ctx, budget)
    if evidence.claim == "PROVED":
        system.proved[key] = evidence
    return evidence


def _search_morse(system, ctx: SearchContext, budget) -> Evidence:
    progress = ctx.progress
    t0 = time.process_time()
    why = _precondition(system)
    if why:
        return _unknown(why)
    maps = _maps(system)
    periodic = tuple(system.body_periodic)
    avoid: list[tuple[float, ...]] = []
    if any(periodic):
        lo0, hi0, _, _ = _domain(system, _choose_seams(system, []))
        avoid = float_zeros(maps, lo0, hi0, periodic)
    for _ in range(_MAX_ATTEMPTS):
        state, search = _run_morse(system, maps, _choose_seams(system, avoid), budget, progress, t0)
        if search is None:
            return _unknown(_NO_COMPONENT)
        if not state.seam_conflicts:
            break
        avoid = avoid + state.seam_conflicts
    return _morse_verdict(system, state, search)


ADVICE_BUDGET = Budget(max_boxes=100_000, seconds=20.0)


def _component_advice(system, state: MorseSearch, point) -> str:
    """Advice, not a verdict: when the free space falls apart at the coarse resolution and `point` is not in the
    part that holds d, say so and name the spec key that makes B the component of d."""
    lo, hi = state.domain_lo, state.domain_hi
    comps = _components(system, _maps(system), lo, hi, ADVICE_BUDGET)
    if comps is None or comps.count < 2 or bool(comps.holds(np.array([point]))[0]):
        return ""
    return (f". This minimum lies in another component of the free space: no path in the free space joins it to d "
            f"(a coarse tree of the free space parts into {comps.count} pieces that do not touch; advice, not a "
            "certificate). If B is meant to be the component of the free space that holds d, add "
            "[body] component = \"destination\" to the spec")


def _past_bounds(system, z) -> bool:
    """A certified zero box wholly past a plane's declared [body] bounds: a zero of N outside B (as the kernel counts
    it; free boxes never cross a face, which check_faces certifies outside the free space)."""
    if not system.body_box_declared or system.component:
        return False
    return any(hi < float(lo_b) or lo > float(hi_b) for lo, hi, (lo_b, hi_b) in zip(z.lo, z.hi, system.body_box))


def _morse_verdict(system, state: MorseSearch, search: Search) -> Evidence:
    n = len(system.body_syms)
    listed = state.zeros
    zeros = [z for z in listed if not _past_bounds(system, z)]  # the zeros in B: what the claim counts
    chi = system.euler_characteristic
    detail = {"critical_points": _critical_detail(system, zeros), **_search_detail(search),
              "euler_characteristic": chi}
    domain = _box_json(search.root_lo, search.root_hi)
    spurious = [q for q, z in enumerate(zeros) if z.index == 0 and not z.is_destination]
    if spurious:
        q = spurious[0]
        z = zeros[q]
        mid = tuple(0.5 * (a + b) for a, b in zip(z.lo, z.hi))
        phi = detail["critical_points"][q]["phi"]
        # the kernel reads euler_characteristic in every form (null when the spec leaves chi unknown)
        cert = {"domain": domain, "tree": [], "zeros": [_zero_json(z)], "reason": "spurious_minimum",
                "euler_characteristic": chi}
        where = ""
        if system.component:
            path = interior_path(state.comps, _maps(system), system.destination, np.array(z.lo), np.array(z.hi))
            if path is None:
                return _unknown(f"a minimum at {_fmt_point(system, mid)} other than d, but no chain of boxes inside "
                                "the free space joining it to d was found (B is the component of d)", detail)
            cert["path"] = [_box_json(a, b) for a, b in path]
            where = f"; a chain of {len(path)} boxes inside the free space joins it to d"
        else:
            where = _component_advice(system, state, mid)
        return Evidence("interval", "REFUTED",
                        f"spurious local minimum at {_fmt_point(system, mid)}, phi = {_phi_text(phi)} "
                        f"(certified: exactly one nondegenerate zero of N of index 0 in a box of radius {z.radius:.2g})"
                        + where,
                        certificate=cert,
                        witness=Witness(mid, tuple(system.body_coords), "minimum",
                                        {"phi": phi, "index": 0, "box_radius": z.radius}),
                        detail=detail)
    if not search.complete:
        where = ""
        if state.failed:
            where = "; no Krawczyk box isolates the zero of N near " + ", ".join(
                _fmt_point(system, p) for p in state.failed[:3]) + " (a degenerate critical point?)"
            detail["candidates"] = [list(p) for p in state.failed]
        else:
            where = _undecided_where(system, search, detail)
        return _unknown(f"{search.reason}: undecided volume {search.undecided_volume:.3g} of the root box{where}",
                        detail)
    dest = [z for z in zeros if z.is_destination]
    if not dest:
        return _unknown("the destination's zero of N was not certified (degenerate minimum at d?)", detail)
    if dest[0].index != 0:
        return _unknown(f"the destination is a critical point of index {dest[0].index}, not a minimum", detail)
    count = sum((-1) ** z.index for z in zeros)
    counts = _count_words(zeros, n)
    cert = {"domain": domain, "tree": search.tree, "zeros": [_zero_json(z) for z in listed]}
    if chi is None:
        return _unknown(f"complete list ({counts}; sum (-1)^index = {count}) but chi(B) is unknown: "
                        "declare [navigation] euler_characteristic", detail)
    cert["euler_characteristic"] = chi
    if count != chi:
        # Poincare-Hopf: with the list certified complete, sum (-1)^index IS chi(B); the declared value is wrong
        detail["euler_characteristic_contradiction"] = {"declared": chi, "certified": count}
        return Evidence("interval", "PROVED",
                        f"{counts}, all nondegenerate; d is the only minimum. WARNING: [navigation] "
                        f"euler_characteristic = {chi} is wrong: the certified complete list gives "
                        f"chi(B) = sum (-1)^index = {count} (Poincare-Hopf); fix the spec",
                        certificate=cert, detail=detail)
    return Evidence("interval", "PROVED",
                    f"{counts}, all nondegenerate; d is the only minimum; sum (-1)^index = {count} = chi(B)",
                    certificate=cert, detail=detail)


def _count_words(zeros: list[IsolatedZero], n: int) -> str:
    kinds = [_kind(z.index, n) for z in zeros]
    parts = []
    for k in ("minimum", "saddle", "maximum"):
        c = kinds.count(k)
        if c:
            plural = {"minimum": "minima", "saddle": "saddles", "maximum": "maxima"}[k]
            parts.append(f"{c} {k if c == 1 else plural}")
    return ", ".join(parts) or "no critical points"


def search_boundary(system, ctx: SearchContext = SearchContext()) -> Evidence:
    """navigation.boundary: gamma >= 0 on B, gamma > 0 and N != 0 on a neighbourhood of the boundary."""
    budget, progress = ctx.budget or Budget(), ctx.progress
    why = _precondition(system)
    if why:
        return _unknown(why)
    maps = _maps(system)
    seams = _choose_seams(system, [])
    lo, hi, _, _ = _domain(system, seams)
    scale = float(np.max(hi - lo))
    classify = boundary_classifier(maps)
    search = branch_and_bound(lo, hi, classify, budget, progress, min_width=np.full(lo.size, scale * 2.0 ** -30))
    if not search.complete and system.component:
        # over the whole free space it failed: B is only the component of d, so try the tree over that component
        comps = _components(system, maps, lo, hi, budget)
        if comps is not None and comps.count > 1:
            search = branch_and_bound(lo, hi, _restricted(classify, comps, maps), budget, progress,
                                      min_width=np.full(lo.size, scale * 2.0 ** -30))
    detail = _search_detail(search)
    if not search.complete:
        where = _undecided_where(system, search, detail)
        return _unknown(f"{search.reason}: undecided volume {search.undecided_volume:.3g} of the root box{where}",
                        detail)
    cert = {"domain": _box_json(search.root_lo, search.root_hi), "tree": search.tree}
    return Evidence("interval", "PROVED",
                    f"gamma >= 0 on B, gamma > 0 on the boundary and no critical point near it ({search.leaves} leaves)",
                    certificate=cert, detail=detail)


DECLARATIONS = (
    Obligation("navigation.destination", "Destination", "d lies in the interior of B (every e_j(d) > 0)", "B",
               places=(("task", "destination"),),
               provers=(Prover("exact", "certify.obligations.structure:search_destination"),)),
    Obligation("navigation.boundary", "Boundary",
               "0 <= phi <= 1 on B, phi = 1 exactly on the boundary, no critical point near the boundary", "B",
               places=(("navigation", "gamma"), ("body", "obstacles"), ("body.sphere_world", None),
                       ("navigation", None)),
               provers=(Prover("interval", "certify.obligations.navigation:search_boundary"),),
               falsifier="certify.obligations.falsify:falsify_boundary"),
    Obligation("navigation.morse", "Morse",
               "every critical point of phi is nondegenerate, d is the only minimum, and the list with its "
               "indices is complete: #min - #saddle + #max = chi(B)", "B",
               places=(("navigation", "k"), ("navigation", None)),
               provers=(Prover("interval", "certify.obligations.navigation:search_morse"),),
               falsifier="certify.obligations.falsify:falsify_morse"),
)
