"""automaton.progress: the closed loop as configured reaches its goal within N switches and time T (a search).

The search (untrusted) proposes the certificate that certify.kernel.progress checks: E from the critical points of
the navigation.morse search (every one but d, each a Krawczyk box grown by eta), a bisection tree over B whose
leaves lie outside B, inside E, inside {phi <= done_phi} or carry a probe heading with |f| > 0 (f = N . c), the phi
bands with their DRIVE rates r_i and alignment drifts L_i, the STEER entry radius w_enter, the STEER and DONE time
bounds, and N, T.  It measures every leaf with the kernel's own rigorous evaluator, so what it proposes is what the
kernel re-derives; the kernel still re-checks all of it from the spec.

With `[body] component = "destination"` the tree follows the coarse tree of certify.engines.interval.component
(the same bisection rule over the same root box): a box inside the coarse leaves of another component is a "c"
leaf, a box inside B's coarse leaves is tagged as above, and any other box may only be "o:j" (else it is split),
so no leaf of B meets a "c" leaf and the spurious critical points of the other components need no tag.
"""

from __future__ import annotations

import copy
import math
import time
from fractions import Fraction
from pathlib import Path

import numpy as np

from certify.engines.interval.bnb import Budget
from certify.obligations.declaration import Obligation, Prover, SearchContext
from certify.verdict import Evidence

PROBES = 128          # probe headings j 2 pi / PROBES (rational approximations)
BANDS = 64            # phi bands: geometric in phi from done_phi to 1/2, then in 1 - phi
FLAT_EDGES = 64       # at most this many more edges 1 - 2^-j where phi is flat (1 - phi tiny far from d, large k)
THETA = Fraction(1, 100)  # the excluded neighbourhood of the antipode of a STEER or DONE target
ETA_SHARE = 16        # eta = (largest side of the root box) / ETA_SHARE
MAX_SIDE_SHARE = 8    # drive leaves are at most (root side) / MAX_SIDE_SHARE wide (tighter drifts)
REFINE_SHARE = 4096   # ... and split while TIGHT fails, down to this share
REFINE_BOXES = 2500   # no new refinement round past this many boxes (a count: the same work on every machine)
REFINE_ROUNDS = 6     # rounds of splitting the leaves that set the bands' worst rate or slope
TIGHT = Fraction(1, 2)  # a drive leaf's lower bound of |f(probe, .)| against its value at the centre
SCREEN_DIMS = 4       # the float screen of a drive leaf looks at its centre and, up to this dim B, its 2^n corners
SCREEN_SLACK = 1e-9   # ... and passes a corner within this share of |f| of the test (float rounding)
PIECES = 16           # with an executor (certify run --executor), subtrees below a frontier of this many boxes
MAX_NODES = 60_000    # boxes the tree may visit (a count: the same work on every machine; unicycle needs ~4,200,
                      # necklace3 ~34,500 with phi_top = 1 - 2^-7)
PHI_TOP = Fraction(1)  # the first phi_top tried (1: no exception at the top of phi)
TOP_STEPS = tuple(range(7, 0, -1))  # then 1 - 2^-j for these j in turn, where a leaf near phi = 1 fails
# (on necklace3 j = 10 exhausts 20,000 boxes; j = 7 closes the tree in ~34,500)
CPU_SHARE = 20.0      # the CPU-time safety cap is --seconds times this: MAX_NODES bounds the work, not the clock
                      # (necklace3: search and kernel re-check ~60 CPU-s together, far under the cap)


def _unknown(reason: str, detail: dict | None = None) -> Evidence:
    return Evidence("interval", None, reason, detail=detail or {})


def _down(x: Fraction, digits: int = 8) -> Fraction:
    """x rounded down to `digits` significant decimal digits (x > 0)."""
    e = math.floor(math.log10(float(x))) - digits + 1
    scale = Fraction(10) ** -e
    return Fraction(math.floor(x * scale)) / scale


def _up(x: Fraction, digits: int = 8) -> Fraction:
    if x == 0:
        return Fraction(0)
    e = math.floor(math.log10(float(x))) - digits + 1
    scale = Fraction(10) ** -e
    return Fraction(math.ceil(x * scale)) / scale


def _band_edges(done_phi: Fraction, phi_top: Fraction = Fraction(1), flat: Fraction | None = None,
                k: int = 1) -> list[Fraction]:
    """Geometric in phi from done_phi to 1/2, then geometric in 1 - phi up to 1 - 1e-6, then 1 - 2^-j (j = 20, 24,
    ..., at most FLAT_EDGES of them) until phi^k > flat (the largest upper bound of phi^k below 1 over the drive
    leaves: the last band then meets only leaves next to the boundary), then 1; with phi_top < 1 the edges below
    phi_top, then phi_top."""
    half = BANDS // 2
    points = [float(done_phi) ** (1 - i / half) * 0.5 ** (i / half) for i in range(half + 1)]
    points += [1 - 0.5 ** (1 - i / half) * 1e-6 ** (i / half) for i in range(1, half + 1)]
    edges = [done_phi]
    for x in points[1:]:
        q = Fraction(x).limit_denominator(10 ** 9)
        if q > edges[-1] and q < 1:
            edges.append(q)
    for j in range(20, 20 + 4 * FLAT_EDGES, 4):
        if flat is None or edges[-1] ** k > flat:
            break
        edges.append(1 - Fraction(1, 2 ** j))
    return [e for e in edges if e < phi_top] + [phi_top]


def probe_grid(m: int, two_pi: float) -> list[tuple[Fraction, ...]]:
    """The probe headings: points of S = T^m on a grid of G per coordinate (G = PROBES for m = 1, else the largest G
    with G^m <= MAX_PROBES), each coordinate j 2 pi / G as a dyadic rational (2^-20)."""
    from certify.kernel.progress import MAX_PROBES

    g = PROBES if m == 1 else max(x for x in range(1, PROBES + 1) if x ** m <= MAX_PROBES)
    axis = [Fraction(round(j * two_pi / g * 2 ** 20), 2 ** 20) for j in range(g)]
    return [tuple(axis[(j // g ** a) % g] for a in range(m)) for j in range(g ** m)]


def _precondition(system) -> str | None:
    if system.steering_space != "circle":
        return "not implemented for an interval of headings (the STEER bound needs a circle)"
    return None


class _Node:
    """A box of the tree: a leaf with its tag (and, for "d", the kernel's numbers), or bisected (tag = coordinate)."""

    __slots__ = ("box", "tag", "values", "kids", "coarse", "phik", "floats")

    def __init__(self, box, coarse: int = 0):
        self.box, self.tag, self.values, self.kids, self.phik, self.floats = box, None, None, (), None, None
        self.coarse = coarse  # the coarse component node equal to or holding this box (-1: none, a mixed box)


class _Tree:
    """Depth-first bisection over B with the kernel's leaf evaluator, then rounds of targeted refinement."""

    def __init__(self, system, spec, tool, grown, powers, budget: Budget, t0: float, root, comps=None, side=None):
        from certify.automaton.plans import TWO_PI, Plans

        self.spec, self.tool, self.grown, self.powers, self.comps = spec, tool, grown, powers, comps
        self.grown_widths = [[float(hi - lo) for lo, hi in g] for g in grown]
        self.budget, self.t0, self.nodes = budget, t0, 0
        self.plans = Plans.from_system(system)
        self.probes = probe_grid(len(spec.steering), TWO_PI)
        self.grid = np.array([[float(x) for x in p] for p in self.probes]).T  # (m, probes)
        self.root, self.side = _Node(root), max(hi - lo for lo, hi in root) if side is None else side  # B's root
        self.phi_top, self.steps, self.corner = PHI_TOP, list(TOP_STEPS), ""

    def lower_top(self, node: _Node, why: str) -> bool:
        """A leaf became too small: when phi > 1 - 2^-j on all of it for a j still in the steps (the first such j,
        in order, and phi_top stays > done_phi), lower phi_top to that, keep the first such failure as the finding
        and say True (the leaf is then an "h" leaf); False when no step makes it one."""
        k = self.spec.k
        for pos, j in enumerate(self.steps):
            top = 1 - Fraction(1, 2 ** j)
            if node.phik is not None and top ** k < node.phik[0] and top ** k > self.powers[0] and top < self.phi_top:
                self.phi_top, self.corner, self.steps = top, self.corner or why, self.steps[pos + 1:]
                return True
        return False

    def _floats(self, nodes: list) -> None:
        """node.floats for each node: the probe heading with the greatest |pi_log| = |g . c| at its centre, and at
        the centre and (up to SCREEN_DIMS) its 2^n corners pi_log for that probe, gamma and the entries e_j (floats,
        one evaluation for all the nodes; the centre may lie outside B, where g = grad log |gamma^k / beta| still
        points along N)."""
        n, m = len(self.spec.body), len(self.spec.entries)
        corners = 2 ** n if n <= SCREEN_DIMS else 0
        points = []
        for node in nodes:
            points.append([float(lo + hi) / 2 for lo, hi in node.box])
            points += [[float(node.box[i][(c >> i) & 1]) for i in range(n)] for c in range(corners)]
        pts = np.array(points).T  # (n, points)
        out = self.plans.body_program(*pts, np.zeros(pts.shape[1]))
        e, de = out[:m], out[m:m + m * n].reshape(m, n, pts.shape[1])
        step, dims = 1 + corners, len(self.grid)
        with np.errstate(all="ignore"):
            g = self.spec.k * out[m + m * n + 1:] / out[m + m * n] - np.sum(de / e[:, None, :], axis=0)
            # every probe at the centres only; then each node's best probe at its centre and corners
            at = np.broadcast_to(self.grid[:, None, :], (dims, len(nodes), self.grid.shape[1]))
            grid = self.plans.contact_grid(at[0] if dims == 1 else at, pts[:, ::step], g[:, ::step])  # (nodes, probes)
            best = [int(np.argmax(np.where(np.isfinite(row), row, -1.0))) for row in np.abs(grid)]
            chosen = np.repeat(self.grid[:, best], step, axis=1)  # (m, points)
            values = self.plans.contact(chosen[0] if dims == 1 else chosen, pts, g)  # (points,)
        for i, node in enumerate(nodes):
            cols = slice(i * step, (i + 1) * step)
            node.floats = (best[i], values[cols], out[m + m * n][cols], e[:, cols])  # kept small: one probe's values

    def _probe(self, node: _Node, near: tuple[int, ...], tight) -> tuple[int, bool]:
        """(the probe heading of node.floats, whether the drive leaf may pass).  False when f(probe, .) of the form
        the kernel takes (g . c with no entry near, else N . c / F = gamma prod_near e_j g . c) changes sign between
        the centre and a corner or falls below tight |f(centre)| there: the kernel's P_lo, a lower bound of |f| over
        the leaf, would fail the same test, so the leaf is split without its rigorous evaluation (a shortcut of the
        search: the tree and the certificate are those of the evaluation, which decides every leaf that is kept)."""
        idx, f, gamma, e = node.floats
        if near:
            with np.errstate(all="ignore"):
                f = f * gamma * np.prod(e[list(near)], axis=0)
        if not np.all(np.isfinite(f)) or f[0] == 0:
            return idx, True
        signed, floor = f[1:] * np.sign(f[0]), float(tight or 0) * abs(f[0])
        return idx, bool(np.all(signed >= floor - SCREEN_SLACK * (np.abs(f[1:]) + abs(f[0]))))

    def _outside_and_ranges(self, leaf) -> tuple[int | None, list | None]:
        """(tool.outside(leaf), tool.level_ranges(leaf)) from one ball evaluation where the SMOOTH balls evaluate
        (outside's ENCLOSE balls are then the same operations on the same balls, so the same answer), else
        (tool.outside(leaf), None); DomainError where outside raises it."""
        from certify.kernel.balls import SMOOTH, DomainError
        from certify.kernel.progress_leaves import ball_range

        tool = self.tool
        if tool.fast:
            try:
                values = tool.evaluate(tool.levels, self.spec.body, leaf, None, SMOOTH)
            except DomainError:
                values = None
            if values is not None:
                return next((j for j in range(tool.m) if values[j] < 0), None), [ball_range(v) for v in values]
        return tool.outside(leaf), None

    def _class(self, node: _Node) -> int:
        """1 when the box lies in B's coarse leaves (or there is no component key), 2 in another component's, 0
        in coarse leaves outside the free space, -1 when it holds coarse leaves of several classes."""
        if self.comps is None:
            return 1
        if node.coarse < 0:
            return -1
        return {1: 0, 2: 1, 4: 2}.get(int(self.comps.mask[node.coarse]), -1)  # mask: bit c for class c

    def _tag(self, node: _Node, width_ok: bool, fine: bool):
        from certify.kernel.balls import DomainError
        from certify.kernel.boxes import CertError
        from certify.kernel.domain import inside_translate
        from certify.kernel.progress_leaves import near_entries

        spec, tool, leaf = self.spec, self.tool, node.box
        cls = self._class(node)
        if cls == 2:
            return "c"
        try:
            j, ranges = self._outside_and_ranges(leaf)
        except DomainError:
            return None
        if j is not None:
            return f"o:{j}"
        if cls != 1:
            return None  # a leaf of B here might meet a "c" leaf
        widths = [float(hi - lo) for lo, hi in leaf]
        for i, g in enumerate(self.grown):  # a leaf twice as wide as E_i on a side is not inside it: not asked
            if all(w <= 2 * v for w, v in zip(widths, self.grown_widths[i])) and inside_translate(leaf, g, spec.periodic):
                return f"e:{i}"
        try:
            ranges = tool.level_ranges(leaf) if ranges is None else ranges
            phik = node.phik = tool.phik(leaf, ranges)
            if phik[1] <= self.powers[0]:
                return "g"
            if phik[0] > self.phi_top ** spec.k:
                return "h"  # above phi_top on all of the leaf: no run from {phi <= phi_top} comes here
            if not width_ok:
                return None
            tight = None if fine else TIGHT
            idx, may_pass = self._probe(node, near_entries(ranges, tool.m), tight)
            if not may_pass:
                return None
            values = tool.drive(leaf, self.probes[idx], ranges, phik, tight)
        except (CertError, DomainError):
            return None
        node.values = values
        return f"d:{idx}"

    def _corner(self, node: _Node) -> str:
        """A note when two or more e_j may vanish on the leaf: at such a corner of B beta and grad beta vanish, so
        N = 0 there, |f| > 0 fails on every leaf that meets it and no band rate r > 0 holds up to phi = 1."""
        from certify.kernel.balls import DomainError, bounds, env

        try:
            levels = self.tool.levels.run(env(self.spec.body, node.box))
        except DomainError:
            return ""
        near = [j for j in range(len(self.spec.entries)) if bounds(levels[j])[0] <= 0 <= bounds(levels[j])[1]]
        if len(near) < 2:
            return ""
        return (f" (a corner of B: e_{near[0]} = e_{near[1]} = 0 may hold there, where beta and grad beta vanish, so "
                "N = 0: no rate r > 0 holds in the band next to phi = 1, and near the corner the alignment turns on "
                "the scale of the distance to it, so the switches from nearby starts are not bounded)")

    def _split(self, node: _Node, floats: bool = True) -> None:
        """Bisect the widest side; the kids' floats in one evaluation (the same pair, so the same floats, whatever
        the order of the search or where it runs)."""
        leaf = node.box
        d = max(range(len(leaf)), key=lambda i: leaf[i][1] - leaf[i][0])
        lo, hi = leaf[d]
        mid = (lo + hi) / 2
        node.tag, node.values = d, None
        kids = (node.coarse, node.coarse)
        if self.comps is not None and node.coarse >= 0 and self.comps.split_dim[node.coarse] >= 0:
            c = node.coarse
            kids = (int(self.comps.left[c]), int(self.comps.right[c])) if self.comps.split_dim[c] == d else (-1, -1)
        node.kids = (_Node(leaf[:d] + ((lo, mid),) + leaf[d + 1:], kids[0]),
                     _Node(leaf[:d] + ((mid, hi),) + leaf[d + 1:], kids[1]))
        if floats:
            self._floats([node.kids[1], node.kids[0]])

    def _step(self, node: _Node, stack: list) -> str | None:
        """Count and classify one node: its tag, or its kids pushed on the stack (or the node itself again, under a
        lower phi_top); the reason to stop, if any."""
        self.nodes += 1
        if self.nodes > min(self.budget.max_boxes, MAX_NODES):
            return f"box budget ({min(self.budget.max_boxes, MAX_NODES)}) exhausted"
        if time.process_time() - self.t0 > self.budget.seconds:
            return f"time cap ({self.budget.seconds:.0f} s) reached"
        if node.floats is None:  # the root's (a split evaluates its two kids' together)
            self._floats([node])
        width = max(hi - lo for lo, hi in node.box)
        tag = self._tag(node, width <= self.side / MAX_SIDE_SHARE, width <= self.side / REFINE_SHARE)
        if tag is not None:
            node.tag = tag
            return None
        if width < self.side / 2 ** 30:
            why = "a leaf became too small: |f| > 0 not certified near " + ", ".join(
                f"{float(lo + hi) / 2:.4g}" for lo, hi in node.box) + self._corner(node)
            if self.lower_top(node, why):
                stack.append(node)  # the same leaf again, under the lower phi_top
                return None
            return why
        self._split(node)
        stack += list(node.kids)
        return None

    def grow(self, nodes: list) -> str | None:
        """Classify the nodes, bisecting every one that takes no tag (depth first)."""
        stack = list(nodes)
        while stack:
            why = self._step(stack.pop(), stack)
            if why:
                return why
        return None

    def grow_pieces(self, run_map, piece: dict) -> str | None | bool:
        """grow([root]) with the subtrees below a frontier of >= PIECES untagged boxes grown by run_map(grow_piece,
        payloads) (anywhere: a process pool, a Dask cluster) and grafted here in order.  A node's tag depends on the
        node and phi_top alone, so while phi_top stays 1 this is the tree of grow, node for node and byte for byte;
        False (the caller then runs grow on a fresh tree) when the frontier or a piece lowered phi_top, stopped or
        failed (a lost worker), or the pieces together exceed the box budget."""
        from certify.obligations.progress_pieces import grow_piece

        level = [self.root]
        while level and len(level) < PIECES:
            below: list = []
            for node in level:
                if self._step(node, below) or self.phi_top != PHI_TOP:
                    return False
            level = below
        if not level:
            return None
        payloads = [dict(piece, box=node.box, floats=node.floats, side=self.side,
                         seconds=self.budget.seconds - (time.process_time() - self.t0)) for node in level]
        try:
            results = list(run_map(grow_piece, payloads))
        except Exception:  # noqa: BLE001 - a lost worker or a failed piece: the whole tree is grown here instead
            return False
        if any(r["stopped"] or r["lowered"] for r in results) or \
                self.nodes + sum(r["nodes"] for r in results) > min(self.budget.max_boxes, MAX_NODES):
            return False
        for node, result in zip(level, results):
            self.graft(node, result["tags"], result["values"])
            self.nodes += result["nodes"]
        return None

    def graft(self, node: _Node, tags: list, values: list) -> None:
        """Rebuild the subtree below node from its tags in preorder (a coordinate: bisected; a string: a leaf tag)
        and the numbers of its drive leaves in the same order (serialise and the drive leaves of grow_piece)."""
        tags_in, values_in, stack = iter(tags), iter(values), [node]
        while stack:
            x = stack.pop()
            tag = next(tags_in)
            if isinstance(tag, int):
                self._split(x, floats=False)
                stack += [x.kids[1], x.kids[0]]
            else:
                x.tag = tag
                if tag.startswith("d:"):
                    x.values = next(values_in)

    def leaves(self) -> list[_Node]:
        out, stack = [], [self.root]
        while stack:
            node = stack.pop()
            if node.kids:
                stack += [node.kids[1], node.kids[0]]
            else:
                out.append(node)
        return out

    def serialise(self) -> list:
        out, stack = [], [self.root]
        while stack:
            node = stack.pop()
            out.append(node.tag)
            if node.kids:
                stack += [node.kids[1], node.kids[0]]
        return out

    def edges(self, done_phi: Fraction) -> list[Fraction]:
        """The band edges for the current leaves (the flat part of phi ends past the largest phi^k below 1)."""
        flat = max((node.values[4] for node in self.leaves() if node.values is not None and node.values[4] < 1),
                   default=None)
        return _band_edges(done_phi, self.phi_top, flat, self.spec.k)

    def bands(self, edges, powers, gap: Fraction):
        """Per band: (coordinate, rate, drift, slope, width) from the drive leaves meeting it, in the coordinate
        (phi, or y = log(beta / gamma^k) below phi = 1) that gives the fewer DRIVE phases, then the shorter time;
        None for an empty band.  Rates are rounded down and drifts, slopes and widths up, as the certificate states
        them."""
        from certify.kernel.progress import band_width, meeting

        meets: list[list] = [[] for _ in range(len(edges) - 1)]
        for node in self.leaves():
            if node.values is not None:
                for i in meeting(powers, node.values[3], node.values[4]):
                    meets[i].append(node.values)
        out = []
        for i, meet in enumerate(meets):
            if not meet:
                out.append(None)
                continue
            drift, best = _up(max(v[1] for v in meet)), None
            for coord, at in (("phi", 0), ("log", 7)):
                if coord == "log" and (edges[i + 1] >= 1 or any(v[7] <= 0 for v in meet)):
                    continue
                rate, slope = _down(min(v[at] for v in meet)), _up(max(v[1] / v[at] for v in meet))
                width = band_width(edges[i], edges[i + 1], coord, self.spec.k)
                score = (int(width * slope // gap), width / rate)
                if best is None or score < best[0]:
                    best = (score, (coord, rate, drift, slope, width))
            out.append(best[1])
        return out

    def refine(self, done_phi: Fraction, gap: Fraction, steer: float) -> str | None:
        """Split the drive leaves that set a band's rate or slope where that band weighs in N or T (the bands up to
        the current phi_top, which a round may lower)."""
        from certify.kernel.progress import meeting

        for _ in range(REFINE_ROUNDS):
            if self.nodes >= REFINE_BOXES:
                return None
            edges = self.edges(done_phi)
            powers = [e ** self.spec.k for e in edges]
            stats = self.bands(edges, powers, gap)
            cost = [0.0 if b is None else float(b[4] * (b[3] / gap + steer * b[3] / gap + 1 / b[1])) for b in stats]
            total = sum(cost)
            marked = []
            for node in self.leaves():
                v = node.values
                if v is None or max(hi - lo for lo, hi in node.box) < self.side / 2 ** 20:
                    continue
                for i in meeting(powers, v[3], v[4]):
                    b = stats[i]
                    rate = None if b is None else v[0] if b[0] == "phi" else v[7]
                    if b is not None and cost[i] > total / 50 and (v[1] >= rate * b[3] / 4 or rate <= 4 * b[1]):
                        marked.append(node)
                        break
            if not marked:
                return None
            for node in marked:
                self._split(node)
            stopped = self.grow([kid for node in marked for kid in node.kids])
            if stopped:
                return stopped
        return None


def search_progress(system, ctx: SearchContext = SearchContext()) -> Evidence:
    """automaton.progress: N and T for the configured automaton, from the morse zeros and a tree over B."""
    from flint import ctx as flint_ctx

    from certify.kernel import PRECISION
    from certify.kernel.balls import DomainError
    from certify.kernel.boxes import CertError
    from certify.kernel.progress import Leaves, progress_bounds, rate_text, stated_dynamics, thresholds, top_text
    from certify.kernel.spec import read_spec
    from certify.obligations.navigation import search_morse

    why = _precondition(system)
    if why:
        return _unknown(why)
    try:
        kernel_spec = read_spec(Path(system.spec_path).read_bytes())
        stated_dynamics(kernel_spec)  # the kernel's own first rules, asked before any search
    except CertError as err:
        return _unknown(f"not stated for these dynamics: {err}")
    budget, t0 = ctx.budget or Budget(), time.process_time()
    morse = search_morse(system, ctx)
    if morse.claim == "REFUTED":
        return _unknown(f"phi has a spurious minimum ({morse.reason}): the automaton can get stuck there, so no "
                        "bound on switches or time holds")
    if morse.claim != "PROVED":
        return _unknown(f"navigation.morse is not proved ({morse.reason}): E needs the certified critical points")
    spec = kernel_spec
    with flint_ctx.workprec(PRECISION):
        try:
            return _search(system, spec, morse.certificate, budget, t0, Leaves, progress_bounds, thresholds,
                           top_text, rate_text, ctx.map)
        except (CertError, DomainError) as err:
            return _unknown(f"the closed loop is not bounded: {err}")


def _search(system, spec, morse, budget, t0, Leaves, progress_bounds, thresholds,
            top_text, rate_text, run_map=None) -> Evidence:
    from certify.kernel.boxes import box
    from certify.kernel.progress import MAX_N, hint_condition, steer_done_times

    th = thresholds(spec)
    n = len(spec.body)
    zeros = [copy.deepcopy(z) for z in morse["zeros"] if z["index"] != 0]  # not shared with navigation.morse's
    root = box(morse["domain"], n, "domain")
    side = max(hi - lo for lo, hi in root)
    eta = Fraction(2) ** -math.ceil(math.log2(ETA_SHARE / side))  # a power of 2, below 1 or not (large workspaces)
    grown = [tuple((Fraction(lo) - eta, Fraction(hi) + eta) for lo, hi in zip(z["box"]["lo"], z["box"]["hi"]))
             for z in zeros]
    tool = Leaves(spec, th["align_leave"])
    gap = th["align_enter"] - th["align_leave"]
    comps = None
    if system.component:
        from certify.engines.interval.component import component_width, components
        from certify.obligations.navigation import _NO_COMPONENT, _maps

        lo, hi = np.array([float(a) for a, _ in root]), np.array([float(b) for _, b in root])
        comps = components(_maps(system), lo, hi, tuple(system.body_periodic), system.destination,
                           component_width(lo, hi), budget)
        if comps is None:
            return _unknown(_NO_COMPONENT)
    powers = [th["done_phi"] ** spec.k]
    tree = _Tree(system, spec, tool, grown, powers, budget, t0, root, comps)
    stopped = None if run_map is None or comps is not None else tree.grow_pieces(run_map, {
        "spec_bytes": Path(system.spec_path).read_bytes(), "spec_name": Path(system.spec_path).name, "grown": grown,
        "powers": powers, "max_boxes": budget.max_boxes})
    if run_map is None or comps is not None or stopped is False:  # in this process, depth first from the root
        tree = _Tree(system, spec, tool, grown, powers, budget, t0, root, comps)
        stopped = tree.grow([tree.root])
    stopped = stopped or tree.refine(th["done_phi"], gap, 10.0)
    detail = {"boxes": tree.nodes, "leaves": len(tree.leaves()), "eta": float(eta), "phi_top": float(tree.phi_top)}
    if tree.corner:
        detail["corner"] = tree.corner
    if stopped:
        return _unknown(f"no certificate: {stopped}", detail)
    phi_top = tree.phi_top
    edges = tree.edges(th["done_phi"])
    powers = [e ** spec.k for e in edges]
    stats = tree.bands(edges, powers, gap)
    coords = ["phi" if b is None else b[0] for b in stats]
    rates = [Fraction(1) if b is None else b[1] for b in stats]
    drifts = [Fraction(0) if b is None else b[2] for b in stats]
    slopes = [Fraction(0) if b is None else b[3] for b in stats]
    widths = [edges[i + 1] - edges[i] if b is None else b[4] for i, b in enumerate(stats)]
    curvature = max((node.values[2] for node in tree.leaves() if node.values is not None), default=Fraction(0))
    dim_s = len(spec.steering)
    w_enter = _down(Fraction(math.sqrt(2 * float(1 - th["align_enter"]) / max(float(curvature) * dim_s, 1e-300))), 6)
    w_enter = min(w_enter, Fraction(1, 2))
    while curvature * dim_s * w_enter ** 2 > 2 * (1 - th["align_enter"]):
        w_enter = w_enter * 99 / 100
    steer, done = (_up(x) for x in steer_done_times(spec, th, w_enter, THETA))
    m, big_n, big_t = progress_bounds(widths, rates, slopes, gap, steer, done)
    big_t = _up(big_t)
    if big_n > MAX_N:
        return _unknown(f"the bounds are too large to state: N = {big_n} switches exceeds {MAX_N} (the least band "
                        f"rate is {float(min(rates)):.3g} in its coordinate)", detail)
    probes = [str(p[0]) if dim_s == 1 else [str(x) for x in p] for p in tree.probes]
    cert = {"domain": copy.deepcopy(morse["domain"]), "tree": tree.serialise(), "probes": probes,
            "zeros": zeros, "eta": str(eta), "pieces": 1, "bands": [str(e) for e in edges],
            "rates": [str(r) for r in rates], "drifts": [str(d) for d in drifts], "slopes": [str(x) for x in slopes],
            "coords": coords,
            "w_enter": str(w_enter),
            "theta": str(THETA), "steer_time": str(steer), "done_time": str(done), "N": big_n, "T": str(big_t),
            "phi_top": str(phi_top)}
    ell = max(drifts)
    phi_rates, log_rates = ([r for r, c in zip(rates, coords) if c == x] for x in ("phi", "log"))
    detail.update({"N": big_n, "T": float(big_t), "r": float(min(phi_rates, default=0)),
                   "r_y": float(min(log_rates, default=0)), "log_bands": len(log_rates), "L": float(ell),
                   "theta": float(THETA),
                   "w_enter": float(w_enter), "steer_time": float(steer), "done_time": float(done),
                   "drive_phases": m, "critical_points_excluded": len(zeros)})
    top = "" if phi_top == 1 else (f"; phi_top = {float(phi_top)} < 1 because the search found near phi = 1: "
                                   f"{tree.corner}")
    return Evidence("interval", "PROVED",
                    f"at most N = {big_n} switches and time T = {float(big_t):.4g} from every start "
                    f"{top_text(phi_top)}outside E "
                    f"(eta = {float(eta):.3g} about {len(zeros)} critical point(s)); {rate_text(rates, coords)}, "
                    f"L = {float(ell):.3g}; excluded: STEER/DONE starts "
                    f"{'' if dim_s == 1 else 'with a steering coordinate '}within theta = {float(THETA)} of the "
                    "antipode of the target" + top + hint_condition(spec), certificate=cert, detail=detail)


DECLARATIONS = (
    Obligation("automaton.progress", "Progress",
               "from every start with b outside certified neighbourhoods E of the critical points other than d "
               "and phi(b) <= phi_top (a dyadic rational <= 1 stated with the verdict; 1 unless B has corners), "
               "the automaton as configured reaches its goal or enters E within N switches and time T", "Q",
               places=(("automaton", None), ("plans", None), ("navigation", None)),
               provers=(Prover("interval", "certify.obligations.progress:search_progress"),),
               cpu_share=CPU_SHARE),
)
