"""The report's pictures: matplotlib figures rendered to deterministic inline SVG markup.

Every picture is drawn from floats and proves nothing: it locates what the certificates
and witnesses say (critical points, failing points, boxes of a branch and bound).
"""

from __future__ import annotations

import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure

from certify.automaton.figures import TITLES as SIMULATION_TITLES
from certify.automaton.figures import accessible_svg, body_window, phi_levels, phi_tick_labels
from certify.report.facts import CriticalPoint
from certify.report.tree import DecodedTree, tag_family

# Colours shared with the report's CSS: PROVED green, REFUTED red, UNKNOWN amber, N/A grey.
RED, GREEN, AMBER, GREY = "#c62828", "#2e7d32", "#ef8f00", "#757575"
INDEX_STYLE = {0: ("o", GREEN), 1: ("X", AMBER), 2: ("^", "#6a1b9a")}
TAG_COLOURS = {"o": "#cfcfcf", "x": "#90caf9", "z": "#ef5350", "b": "#80cbc4", "n": "#c5e1a5", "*": "#b39ddb"}
TAG_NAMES = {"o": "outside B (some e_j < 0)", "x": "a component of N excludes 0", "z": "inside a Krawczyk zero box",
             "b": "gamma > 0 and N excludes 0 (near the boundary)", "n": "inside B with gamma >= 0",
             "*": "several tags (drawn coarser)"}


@dataclass(frozen=True)
class Picture:
    """One figure of the report: anchor, title, caption (text) and SVG markup (generated, trusted)."""

    key: str
    title: str
    caption: str
    svg: str


@dataclass(frozen=True)
class Mark:
    """A point to locate on a plot: a witness or an input witness, labelled by its obligation."""

    label: str
    point: tuple[float, ...]


def _svg(fig: Figure, key: str, title: str) -> str:
    """SVG markup for inline use: no prolog, no metadata, ids prefixed so figures never collide,
    and a <title> with an aria-label for screen readers."""
    buf = io.StringIO()
    # A fixed salt per figure makes matplotlib's generated ids (clip paths, markers) repeatable.
    with matplotlib.rc_context({"svg.hashsalt": f"certify-{key}", "svg.fonttype": "none"}):
        fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None, "Format": None, "Type": None})
    return inline_svg(accessible_svg(buf.getvalue(), title), key)


_PROLOG = re.compile(r"<\?xml[^>]*\?>|<!DOCTYPE[^>]*>|<!--.*?-->|<metadata>.*?</metadata>", re.S)
_UNSAFE = re.compile(r"<script|<foreignObject|javascript:|\son[a-z]+\s*=|(?:href|src)\s*=\s*[\"']\s*(?:[a-z]+:)?//"
                     r"|<image\b(?![^>]*href=[\"']data:image/png)", re.I)


def inline_svg(text: str, prefix: str) -> str:
    """Strip the XML prolog and metadata and prefix every id (and its references) with `prefix`."""
    text = _PROLOG.sub("", text).strip()
    text = re.sub(r'\sid="([^"]+)"', lambda m: f' id="{prefix}-{m.group(1)}"', text)
    text = re.sub(r"url\(#([^)]+)\)", lambda m: f"url(#{prefix}-{m.group(1)})", text)
    text = re.sub(r'href="#([^"]+)"', lambda m: f'href="#{prefix}-{m.group(1)}"', text)
    return text


def simulation_title(path: Path) -> str:
    """The heading of a simulation picture: what it shows, not its file name."""
    return SIMULATION_TITLES.get(path.stem, path.stem.replace("simulation-", "").replace("-", " ").capitalize())


def external_svg(path: Path, key: str) -> tuple[str | None, str]:
    """A simulation picture for inline embedding, or (None, why it is not shown)."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"{path.name} cannot be read ({type(exc).__name__})"
    if "<svg" not in text:
        return None, f"{path.name} is not an SVG file"
    if _UNSAFE.search(text):
        return None, f"{path.name} refers to external resources or scripts and is not embedded"
    return inline_svg(accessible_svg(text, "Simulation: " + simulation_title(path)), key), ""


def _figure(width: float, height: float) -> Figure:
    # constrained layout keeps the colour bar's label, the axis labels and the legend below the
    # axes inside the figure and apart from each other, whatever the spec's coordinate names
    return Figure(figsize=(width, height), layout="constrained")


def _legend(fig: Figure, ncol: int) -> None:
    if fig.axes and fig.axes[0].get_legend_handles_labels()[0]:
        fig.legend(loc="outside lower center", ncols=ncol, fontsize=7, frameon=False)


def _body_grid(system, n: int):
    (x0, x1), (y0, y1) = body_window(system)
    xs, ys = np.linspace(x0, x1, n), np.linspace(y0, y1, n)
    X, Y = np.meshgrid(xs, ys)
    return xs, ys, X, Y, np.vstack([X.ravel(), Y.ravel()])


def _wrap(system, point):
    """A point of the torus moved into the plotted window [lo, lo + 2*pi) of each coordinate."""
    if system.body_space != "torus":
        return tuple(point)
    return tuple(float(np.mod(x - lo, 2 * math.pi) + lo) for x, (lo, _) in zip(point, body_window(system)))


def _limits(ax, xs, ys):
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(ys[0], ys[-1])


def _frame(ax, system, title: str):
    names = system.body_coords
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal")
    ax.set_facecolor("#e0e0e0")


def _boundary(ax, system, X, Y, pts):
    """The zero level of every obstacle entry e_j: the boundary of B."""
    e = system.numeric.parts(pts)["e"]
    for j in range(e.shape[0]):
        E = e[j].reshape(X.shape)
        if np.nanmin(E) < 0 < np.nanmax(E):
            ax.contour(X, Y, E, levels=[0.0], colors="black", linewidths=1.2)


def _destination(ax, system):
    d = _wrap(system, [float(q) for q in system.destination])
    ax.plot([d[0]], [d[1]], marker="*", markersize=14, color="gold", markeredgecolor="black", linestyle="none",
            label="destination d", clip_on=False, zorder=5)


def _marks(ax, marks: list[Mark], system=None):
    for i, m in enumerate(marks):
        if system is not None:
            m = Mark(m.label, _wrap(system, m.point))
        ax.plot([m.point[0]], [m.point[1]], marker="x", markersize=12, markeredgewidth=3, color=RED, linestyle="none",
                label="REFUTED witness" if i == 0 else None, clip_on=False, zorder=6)
        ax.annotate(m.label, (m.point[0], m.point[1]), xytext=(6, 6), textcoords="offset points", fontsize=8,
                    color=RED, fontweight="bold")


def phi_contours(system, points: list[CriticalPoint], certified: bool, marks: list[Mark],
                 candidates: list[tuple[float, ...]], grid: int = 121) -> Picture:
    """Contours of phi (from the log form, finite for every k) with B's boundary and the critical points."""
    xs, ys, X, Y, pts = _body_grid(system, grid)
    lp = system.numeric.log_phi(pts)
    inside_b = np.all(system.numeric.parts(pts)["e"] >= 0, axis=0)
    with np.errstate(all="ignore"):
        # 1 - phi = -expm1(log phi), accurate where phi is within 1e-16 of 1 (large k)
        depth = np.log10(-np.expm1(lp))
    depth = np.ma.masked_invalid(np.where(inside_b & (lp < 0), depth, np.nan).reshape(X.shape))
    fig = _figure(6.4, 5.8)
    ax = fig.add_subplot()
    _frame(ax, system, f"phi = gamma / (gamma^k + beta)^(1/k), k = {system.k}")
    levels = phi_levels(depth.compressed())
    if levels.size >= 2:
        cs = ax.contourf(X, Y, depth, levels=levels, cmap="viridis_r", extend="min")
        bar = fig.colorbar(cs, ax=ax, shrink=0.85)
        ticks = levels[:: max(1, levels.size // 8)]
        bar.set_ticks(ticks, labels=phi_tick_labels(ticks))
        bar.set_label("phi (colour: log10(1 - phi))")
        bar.ax.invert_yaxis()  # phi grows upwards, towards 1 on the boundary
    _boundary(ax, system, X, Y, pts)
    _destination(ax, system)
    for p in points:
        p = CriticalPoint(_wrap(system, p.point), p.index, p.kind, p.phi)
        marker, colour = INDEX_STYLE.get(p.index, ("s", "black"))
        ax.plot([p.point[0]], [p.point[1]], marker=marker, markersize=9, color=colour, markeredgecolor="black",
                linestyle="none", clip_on=False, zorder=5)
        ax.annotate(f"{p.index}" if p.index is not None else "?", (p.point[0], p.point[1]), xytext=(5, -11),
                    textcoords="offset points", fontsize=8, color="black", fontweight="bold")
    for i, c in enumerate(candidates):
        c = _wrap(system, c)
        ax.plot([c[0]], [c[1]], marker="o", markersize=11, markerfacecolor="none", markeredgecolor=RED,
                markeredgewidth=1.5, linestyle="none", label="uncertified candidate minimum" if i == 0 else None)
    _marks(ax, marks, system)
    _limits(ax, xs, ys)
    for index, (marker, colour) in sorted(INDEX_STYLE.items()):
        ax.plot([], [], marker=marker, color=colour, markeredgecolor="black", linestyle="none",
                label=f"index {index} ({['minimum', 'saddle', 'maximum'][index]})")
    _legend(fig, 3)
    n = len(points)
    if n:
        which = "certified by navigation.morse" if certified else "listed by navigation.morse, not certified"
        crit = f"{n} zeros of N ({which}) are marked with their Morse index."
    else:
        crit = "No critical points are marked: navigation.morse listed none in this run."
    caption = (f"phi over B on a {grid} x {grid} grid (floats, for orientation only). Black: the boundary of B "
               f"(e_j = 0); grey: outside B; star: the destination d. {crit}")
    title = "Navigation function phi and its critical points"
    return Picture("phi", title, caption, _svg(fig, f"{system.name}-phi", f"{system.name}: {title}"))


def _hint_values(system, pts):
    from certify.expr.numeric import Compiled
    from certify.expr.program import Program

    prog = Compiled(Program.from_sympy(list(system.branches), system.body_syms))
    return np.atleast_2d(prog(*pts))


def contact_branches(system, grid: int = 61) -> Picture | None:
    """The contact set C_phi(b): argmax over s of |pi(s, b)| (one steering coordinate) over B."""
    if len(system.steer_syms) != 1:
        return None
    xs, ys, X, Y, pts = _body_grid(system, grid)
    ns = system.numeric
    inside = ns.inside(pts)
    g = ns.g(pts[:, inside])
    ok = np.all(np.isfinite(g), axis=0)
    s_star = np.full(pts.shape[1], np.nan)
    idx = np.flatnonzero(inside)[ok]
    if idx.size:
        s, _, _ = ns.contact_max(pts[:, idx], grid=96, g=g[:, ok])
        s_star[idx] = s
    circle = system.steering_space == "circle"
    lo, hi = (float(v) for v in system.steer_box[0])
    tied = 0.0
    if circle:
        s_star = np.mod(s_star - lo, 2 * math.pi) + lo
        hi = lo + 2 * math.pi
        if idx.size:
            # pi(s + pi, b) = -pi(s, b) when c(s + pi) = -c(s) (the unicycle): both branches tie, and
            # the grid picks one at random; show the one in [lo, lo + pi) so the picture is stable.
            p0 = np.abs(ns.pi_log(s_star[idx][None, :], pts[:, idx], g[:, ok]))
            p1 = np.abs(ns.pi_log(s_star[idx][None, :] + math.pi, pts[:, idx], g[:, ok]))
            tie = np.abs(p0 - p1) <= 1e-9 * np.maximum(p0, 1e-300)
            tied = float(np.mean(tie))
            if tied >= 0.99:
                s_star[idx] = np.mod(s_star[idx] - lo, math.pi) + lo
                hi = lo + math.pi
            else:
                tied = 0.0
    S = s_star.reshape(X.shape)
    fig = _figure(6.4, 5.8)
    ax = fig.add_subplot()
    name = system.steer_coords[0]
    _frame(ax, system, f"contact branch: argmax over {name} of |pi({name}, b)|")
    dx, dy = (xs[1] - xs[0]) / 2, (ys[1] - ys[0]) / 2
    im = ax.imshow(np.ma.masked_invalid(S), origin="lower", extent=(xs[0] - dx, xs[-1] + dx, ys[0] - dy, ys[-1] + dy),
                   cmap="twilight" if circle else "viridis", vmin=lo, vmax=hi, interpolation="nearest")
    bar = fig.colorbar(im, ax=ax, shrink=0.85)
    period = " (mod pi)" if circle and hi - lo < 4 else (" (periodic)" if circle else "")
    bar.set_label(f"{name} maximising |pi|{period}")
    lines = circle and system.body_space == "plane" and len(system.body_syms) == 2
    if lines:
        # A heading in the plane: the branch pair s*, s* + pi is one line, drawn without arrow heads.
        step = max(1, grid // 14)
        sel = (slice(None, None, step), slice(None, None, step))
        U, V = np.cos(S[sel]), np.sin(S[sel])
        ax.quiver(X[sel], Y[sel], U, V, angles="xy", pivot="middle", headwidth=1, headlength=0, headaxislength=0,
                  scale=22, width=0.004, color="white")
    _boundary(ax, system, X, Y, pts)
    _destination(ax, system)
    ax.set_xlim(xs[0] - dx, xs[-1] + dx)
    ax.set_ylim(ys[0] - dy, ys[-1] + dy)
    _legend(fig, 3)
    hint = ""
    if system.branches is not None:
        try:
            z = _hint_values(system, pts[:, idx]) if idx.size else None
        except (ValueError, ArithmeticError):
            z = None
        if z is not None and z.size:
            d = np.abs(np.mod(z - s_star[idx][None, :] + math.pi, 2 * math.pi) - math.pi) if circle else \
                np.abs(z - s_star[idx][None, :])
            near = np.argmin(d, axis=0)
            share = ", ".join(f"z_{i + 1}: {np.mean(near == i):.0%}" for i in range(z.shape[0]))
            hint = f" The nearest [contact] branches hint per grid point: {share} of B."
    tie = (f" {name} and {name} + pi tie everywhere (pi only changes sign), so {name} is shown modulo pi."
           if tied > 0 else "")
    if lines:
        tie += f" White lines: the direction (cos {name}, sin {name}) of the maximiser."
    caption = (f"For each b on a {grid} x {grid} grid, the {name} maximising |pi_log({name}, b)| "
               "(a positive multiple of |pi|, same contact set), by grid search and Newton refinement in floats."
               f"{tie}{hint}")
    return Picture("contact", "Contact branches", caption,
                   _svg(fig, f"{system.name}-contact", f"{system.name}: contact branches"))


def driving_map(system, marks: list[Mark], witnesses: dict[str, tuple[float, ...]], grid: int = 61) -> Picture:
    """delta(u0, u1) over U = U0 x U1, with its zero level and the input witnesses; with dim S >= 2, over U0 and the
    first steering input's interval, the others held at the middle of theirs (the slice is named in the caption)."""
    (a0, b0), (a1, b1) = [(float(a), float(b)) for a, b in (system.U0, system.U1)]
    held = [float(lo + hi) / 2 for lo, hi in system.U1_box[1:]]  # the other steering inputs, dim S >= 2
    pad0, pad1 = (b0 - a0) * 0.02 or 0.05, (b1 - a1) * 0.02 or 0.05
    u0 = np.linspace(a0, b0, grid) if b0 > a0 else np.array([a0 - pad0, a0 + pad0])
    u1 = np.linspace(a1, b1, grid) if b1 > a1 else np.array([a1 - pad1, a1 + pad1])
    U0, U1 = np.meshgrid(u0, u1)
    with np.errstate(all="ignore"):
        rest = [np.full(U0.size, h) for h in held]
        D = np.asarray(system.numeric.delta(U0.ravel(), U1.ravel(), *rest), dtype=float).reshape(U0.shape)
    D = np.ma.masked_invalid(D)
    fig = _figure(6.0, 4.8)
    ax = fig.add_subplot()
    ax.set_xlabel("u0")
    ax.set_ylabel("u1" if not held else "u1_1")
    ax.set_title("driving map delta(u0, u1) over U" if not held else "driving map delta over U0 x U1_1", fontsize=10)
    vals = D.compressed()
    if vals.size and np.ptp(vals) > 0:
        lo, hi = float(vals.min()), float(vals.max())
        norm = TwoSlopeNorm(0.0, lo, hi) if lo < 0 < hi else None
        cs = ax.contourf(U0, U1, D, levels=21, cmap="RdBu_r", norm=norm)
        fig.colorbar(cs, ax=ax, shrink=0.85).set_label("delta")
        if lo < 0 < hi:
            ax.contour(U0, U1, D, levels=[0.0], colors="black", linewidths=1.2)
    else:
        const = f"{float(vals[0]):.4g}" if vals.size else "undefined"
        ax.text(0.5, 0.5, f"delta is constant ({const}) on U", transform=ax.transAxes, ha="center")
    for label, point in sorted(witnesses.items()):
        x, y = point[0], point[1]  # (u0, u1) or, with dim S >= 2, (u0, u1_1) of (u0, u1_1, ..., u1_m)
        ax.plot([x], [y], marker="D", markersize=8, color="gold", markeredgecolor="black", linestyle="none",
                clip_on=False, zorder=5)
        ax.annotate(label, (x, y), xytext=(6, 4), textcoords="offset points", fontsize=8)
    _marks(ax, marks)
    _legend(fig, 3)
    extra = " Diamonds: the witnesses u+ and u- of the driving range certificate." if witnesses else ""
    caption = ("delta over the input box U on a grid (floats). Black: delta = 0. Decoupled Inputs asks delta = 0 on "
               "the line u0 = 0; Full Driving Range asks both signs to be reached." + extra
               + (f" With dim S = {len(held) + 1} the picture is the slice u1_2, ... = "
                  f"{', '.join(f'{h:.4g}' for h in held)} (the middle of their intervals); the witnesses are drawn at "
                  "their (u0, u1_1)." if held else ""))
    return Picture("delta", "Driving map delta", caption,
                   _svg(fig, f"{system.name}-delta", f"{system.name}: driving map delta over U"))


def boxes(system, decoded: DecodedTree, max_rects: int = 4000) -> Picture:
    """Where the branch and bound spent its boxes: the certificate's leaves coloured by tag."""
    leaves = decoded.leaves
    rects = [(tuple(float(v) for v in l.lo), tuple(float(v) for v in l.hi), tag_family(l.tag)) for l in leaves]
    coarse = ""
    if len(rects) > max_rects:
        rects = _coarsen(decoded, max_rects)
        coarse = f" The tree has {len(leaves)} leaves; they are drawn merged into {len(rects)} coarser boxes."
    fig = _figure(6.4, 6.0)
    ax = fig.add_subplot()
    _frame(ax, system, f"{decoded.obligation}: {len(leaves)} leaves of the certificate's tree")
    ax.set_facecolor("white")
    by_tag: dict[str, list] = {}
    count: dict[str, int] = {}
    for lo, hi, fam in rects:
        fam = fam if fam in TAG_COLOURS else "*"
        by_tag.setdefault(fam, []).extend(_in_window(system, lo, hi))
        count[fam] = count.get(fam, 0) + 1
    thin = 0.15 if len(rects) > 800 else 0.4
    for fam, polys in sorted(by_tag.items()):
        ax.add_collection(PolyCollection(polys, facecolors=TAG_COLOURS[fam], edgecolors="#555555", linewidths=thin,
                                         label=f"{fam}: {TAG_NAMES[fam]} ({count[fam]})"))
    for z in decoded.zeros:
        polys = _in_window(system, [float(v) for v in z.lo], [float(v) for v in z.hi])
        ax.add_collection(PolyCollection(polys, facecolors="none", edgecolors=RED, linewidths=1.2))
        for poly in polys:
            ax.annotate(f"index {z.index}", ((poly[0][0] + poly[1][0]) / 2, poly[2][1]), xytext=(0, 3),
                        textcoords="offset points", ha="center", fontsize=7, color=RED)
    if system.body_space == "torus":
        (x0, x1), (y0, y1) = body_window(system)
    else:
        (x0, y0), (x1, y1) = [float(v) for v in decoded.domain_lo[:2]], [float(v) for v in decoded.domain_hi[:2]]
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    _destination(ax, system)
    _legend(fig, 2)
    counts = ", ".join(f"{n} {fam}" for fam, n in decoded.counts().items())
    caption = (f"The leaves of the subdivision tree in the certificate of {decoded.obligation} ({counts}); red "
               f"outlines: Krawczyk boxes, each holding exactly one zero of N.{coarse}")
    torus = (" On the torus the root box is longer than one period; its leaves are drawn shifted by multiples of "
             "2 pi into the window of the other pictures.") if system.body_space == "torus" else ""
    title = f"Branch and bound: {decoded.obligation}"
    return Picture(f"boxes-{decoded.obligation}", title, caption + torus,
                   _svg(fig, f"{system.name}-boxes-{decoded.obligation}", f"{system.name}: {title}"))


def _in_window(system, lo, hi) -> list[list[tuple[float, float]]]:
    """The rectangle [lo, hi] as polygons; on the torus, each copy shifted by multiples of 2 pi that
    meets body_window (clipped to it), so every picture of B shows the same window."""
    if system.body_space != "torus":
        return [[(lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])]]
    (x0, x1), (y0, y1) = body_window(system)
    out = []
    for i in (-1, 0, 1):
        for j in (-1, 0, 1):
            a = max(lo[0] + 2 * math.pi * i, x0), max(lo[1] + 2 * math.pi * j, y0)
            b = min(hi[0] + 2 * math.pi * i, x1), min(hi[1] + 2 * math.pi * j, y1)
            if a[0] < b[0] and a[1] < b[1]:
                out.append([(a[0], a[1]), (b[0], a[1]), (b[0], b[1]), (a[0], b[1])])
    return out


def _coarsen(decoded: DecodedTree, max_rects: int):
    """Merge deep leaves into a uniform grid of cells so that at most about `max_rects` rectangles are drawn."""
    lo = np.array([float(v) for v in decoded.domain_lo[:2]])
    hi = np.array([float(v) for v in decoded.domain_hi[:2]])
    side = max(1, int(math.sqrt(max_rects)))
    cells: dict[tuple[int, int], str] = {}
    big = []
    width = (hi - lo) / side
    for leaf in decoded.leaves:
        llo = np.array([float(v) for v in leaf.lo[:2]])
        lhi = np.array([float(v) for v in leaf.hi[:2]])
        fam = tag_family(leaf.tag)
        if np.all(lhi - llo >= width * 0.999):
            big.append((tuple(llo), tuple(lhi), fam))
            continue
        # Every cell the leaf overlaps takes its tag, so thin leaves leave no holes.
        i0, j0 = np.clip(np.floor((llo - lo) / width + 1e-9).astype(int), 0, side - 1)
        i1, j1 = np.clip(np.ceil((lhi - lo) / width - 1e-9).astype(int) - 1, 0, side - 1)
        for i in range(int(i0), int(max(i0, i1)) + 1):
            for j in range(int(j0), int(max(j0, j1)) + 1):
                prev = cells.get((i, j))
                cells[(i, j)] = fam if prev in (None, fam) else "*"
    rects = list(big)
    for (i, j), fam in sorted(cells.items()):
        clo = lo + width * np.array([i, j])
        rects.append((tuple(clo), tuple(clo + width), fam))
    return rects
