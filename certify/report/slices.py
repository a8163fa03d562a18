"""The report's pictures of B when dim B >= 3: slices of phi through d, and beads on the circle for a torus.

A slice fixes every body coordinate but two at d's value and draws phi on the plane that is
left; the critical points of navigation.morse are drawn projected on it (a filled marker
when the point lies on the slice, within SLICE_TOL in each fixed coordinate; hollow, with
the fixed coordinates' values, when it lies off it).  On a torus each critical point is
also drawn as what it is physically: beads on the circle.  Floats, for orientation only.
"""

from __future__ import annotations

import math

import numpy as np

from certify.automaton.figures import BEAD_COLORS, body_pairs, body_window, phi_levels, phi_tick_labels
from certify.report.facts import CriticalPoint
from certify.report.figures import INDEX_STYLE, RED, Picture, _svg

SLICE_TOL = 1e-6


def _wrap(system, point) -> tuple[float, ...]:
    if system.body_space != "torus":
        return tuple(float(x) for x in point)
    return tuple(float(np.mod(x - lo, 2 * math.pi) + lo) for x, (lo, _) in zip(point, body_window(system)))


def _slice_points(system, i: int, j: int, grid: int):
    window = body_window(system)
    xs, ys = np.linspace(*window[i], grid), np.linspace(*window[j], grid)
    X, Y = np.meshgrid(xs, ys)
    pts = np.repeat(np.array([[float(q)] for q in system.destination]), X.size, axis=1)
    pts[i], pts[j] = X.ravel(), Y.ravel()
    return xs, ys, X, Y, pts


def _style(index: int | None, n: int) -> tuple[str, str]:
    """The marker of a critical point of index `index` in dim n: the planar minimum, saddle and maximum styles."""
    if index is None:
        return "s", "black"
    return INDEX_STYLE[0 if index == 0 else 2 if index == n else 1]


def kind_name(index: int | None, n: int) -> str:
    if index is None:
        return "critical point"
    return "minimum" if index == 0 else "maximum" if index == n else "saddle"


def phi_slices(system, points: list[CriticalPoint], certified: bool, marks=(), grid: int = 81) -> Picture:
    """phi on the planes through d spanned by pairs of body coordinates, with the critical points projected
    and the witnesses of refuted claims (`marks`, figures.Mark) projected alike as red crosses."""
    from certify.report.figures import _figure

    n = len(system.body_syms)
    pairs = body_pairs(n)
    cols = min(3, len(pairs))
    rows = -(-len(pairs) // cols)
    fig = _figure(3.4 * cols + 0.8, 3.3 * rows + 1.0)
    d = _wrap(system, system.destination)
    crit = [CriticalPoint(_wrap(system, p.point), p.index, p.kind, p.phi) for p in points if len(p.point) == n]
    numeric = system.numeric
    depth_all, panels = [], []
    for i, j in pairs:
        xs, ys, X, Y, pts = _slice_points(system, i, j, grid)
        lp = numeric.log_phi(pts)
        e = numeric.parts(pts)["e"]
        with np.errstate(all="ignore"):
            depth = np.log10(-np.expm1(lp))
        depth = np.where(np.all(e >= 0, axis=0) & (lp < 0), depth, np.nan).reshape(X.shape)
        depth_all.append(depth[np.isfinite(depth)])
        panels.append((i, j, xs, ys, X, Y, e, depth))
    levels = phi_levels(np.concatenate(depth_all)) if depth_all else np.zeros(0)
    cs = None
    on_slice: set[int] = set()
    for k, (i, j, xs, ys, X, Y, e, depth) in enumerate(panels):
        ax = fig.add_subplot(rows, cols, k + 1)
        ax.set_facecolor("#e0e0e0")
        if levels.size >= 2:
            cs = ax.contourf(X, Y, np.ma.masked_invalid(depth), levels=levels, cmap="viridis_r", extend="min")
        for row in e:
            E = row.reshape(X.shape)
            if np.nanmin(E) < 0 < np.nanmax(E):
                ax.contour(X, Y, E, levels=[0.0], colors="black", linewidths=1.0)
        fixed = [a for a in range(n) if a not in (i, j)]
        for q, p in enumerate(crit):
            marker, colour = _style(p.index, n)
            on = all(abs(p.point[a] - d[a]) <= SLICE_TOL for a in fixed)
            if on:
                on_slice.add(q)
            ax.plot([p.point[i]], [p.point[j]], marker=marker, markersize=8, linestyle="none", zorder=5,
                    markerfacecolor=colour if on else "none", markeredgecolor="black" if on else colour,
                    markeredgewidth=1.0 if on else 1.6, clip_on=False)
            ax.annotate(f"{p.index}" if p.index is not None else "?", (p.point[i], p.point[j]), xytext=(4, -10),
                        textcoords="offset points", fontsize=7, fontweight="bold")
        for q, mark in enumerate(marks):
            w = _wrap(system, mark.point)
            ax.plot([w[i]], [w[j]], marker="x", markersize=10, markeredgewidth=2.5, color=RED, linestyle="none",
                    label="REFUTED witness" if q == 0 and k == 0 else None, clip_on=False, zorder=7)
            ax.annotate(mark.label, (w[i], w[j]), xytext=(5, 5), textcoords="offset points", fontsize=7, color=RED)
        ax.plot([d[i]], [d[j]], marker="*", markersize=13, color="gold", markeredgecolor="black", linestyle="none",
                zorder=6, clip_on=False)
        ax.set_xlim(xs[0], xs[-1])
        ax.set_ylim(ys[0], ys[-1])
        ax.set_aspect("equal")
        names = system.body_coords
        ax.set_xlabel(names[i], fontsize=8)
        ax.set_ylabel(names[j], fontsize=8)
        ax.tick_params(labelsize=7)
        at = ", ".join(f"{names[a]} = {d[a]:.3g}" for a in fixed)
        ax.set_title(f"slice {at}", fontsize=8)
    if cs is not None:
        bar = fig.colorbar(cs, ax=fig.axes, shrink=0.8)
        ticks = levels[:: max(1, levels.size // 8)]
        bar.set_ticks(ticks, labels=phi_tick_labels(ticks))
        bar.set_label("phi (colour: log10(1 - phi))")
        bar.ax.invert_yaxis()
    ax0 = fig.axes[0]
    for index in sorted({p.index for p in crit if p.index is not None}):
        marker, colour = _style(index, n)
        ax0.plot([], [], marker=marker, color=colour, markeredgecolor="black", linestyle="none",
                 label=f"index {index}: {kind_name(index, n)}")
    ax0.plot([], [], marker="*", color="gold", markeredgecolor="black", linestyle="none", label="destination d")
    fig.legend(loc="outside lower center", ncols=4, fontsize=7, frameon=False)
    fig.suptitle(f"phi = gamma / (gamma^k + beta)^(1/k), k = {system.k}: slices through d", fontsize=10)
    which = "certified by navigation.morse" if certified else "listed by navigation.morse, not certified"
    crit_text = (f"{len(crit)} critical points ({which}) are drawn projected on every slice with their Morse index: "
                 f"filled where the point lies on the slice, hollow where it lies off it ({len(on_slice)} of them "
                 "lie on at least one slice)."
                 if crit else "No critical points are marked: navigation.morse listed none in this run.")
    caption = (f"phi on {len(pairs)} planes through the destination d (every other body coordinate fixed at d's "
               f"value), each on a {grid} x {grid} grid (floats, for orientation only). Black: where the slice meets "
               f"the boundary of B (e_j = 0); grey: outside B; star: d. {crit_text}")
    if marks:
        caption += (f" Red crosses: the {len(marks)} witness{'es' if len(marks) != 1 else ''} of refuted claims, "
                    "projected on every slice.")
    title = "Navigation function phi: slices through d, with its critical points"
    return Picture("phi-slices", title, caption, _svg(fig, f"{system.name}-phi-slices", f"{system.name}: {title}"))


def bead_configurations(system, points: list[CriticalPoint], certified: bool, limit: int = 8) -> Picture:
    """A torus B: the destination d and every critical point drawn as beads on the circle (one panel each)."""
    from certify.report.figures import _figure

    n = len(system.body_syms)
    configs = [("destination d", tuple(float(q) for q in system.destination), None)]
    configs += [(f"index {p.index}: {kind_name(p.index, n)}" + (f", phi = {p.phi:.3g}" if p.phi is not None else ""),
                 p.point, p.index) for p in points if len(p.point) == n][:limit]
    cols = min(4, len(configs))
    rows = -(-len(configs) // cols)
    fig = _figure(2.6 * cols + 0.2, 2.8 * rows + 0.8)
    theta = np.linspace(0.0, 2 * math.pi, 241)
    nest = float(system.nest[0]) if system.steering_space != "interval" and len(system.steer_syms) == 1 else None
    for k, (label, point, _) in enumerate(configs):
        ax = fig.add_subplot(rows, cols, k + 1)
        ax.plot(np.cos(theta), np.sin(theta), color="#9e9e9e", linewidth=1.0)
        if k == 0 and nest is not None:
            ax.plot([0, 0.8 * math.cos(nest)], [0, 0.8 * math.sin(nest)], color="#616161", linewidth=2,
                    label=f"arm at the nest n ({system.steer_coords[0]} = {nest:.3g})")
        for i, angle in enumerate(point):
            colour = BEAD_COLORS[i % len(BEAD_COLORS)]
            ax.plot([math.cos(angle)], [math.sin(angle)], "o", markersize=11, color=colour, markeredgecolor="black",
                    label=system.body_coords[i] if k == 0 else None)
            ax.annotate(system.body_coords[i], (1.22 * math.cos(angle), 1.22 * math.sin(angle)), ha="center",
                        va="center", fontsize=7)
        ax.set_xlim(-1.45, 1.45)
        ax.set_ylim(-1.45, 1.45)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(label, fontsize=8)
    fig.legend(loc="outside lower center", ncols=min(6, n + 1), fontsize=7, frameon=False)
    fig.suptitle("Beads on the circle: the destination and the critical points of phi", fontsize=10)
    which = "certified by navigation.morse" if certified else "listed by navigation.morse, not certified"
    more = len([p for p in points if len(p.point) == n]) - (len(configs) - 1)
    caption = ("Each body coordinate of the torus B is the angle of a bead on the circle. The first panel is the "
               "destination d" + (" with the arm at the nest n" if nest is not None else "") + "; the others are the "
               f"critical points of phi ({which}), each with its Morse index." +
               (f" {more} more are not drawn." if more > 0 else ""))
    title = "Beads on the circle: destination and critical points"
    return Picture("beads-circle", title, caption, _svg(fig, f"{system.name}-beads-circle", f"{system.name}: {title}"))


def phi_line(system, points: list[CriticalPoint], certified: bool, marks=(), grid: int = 801) -> Picture:
    """dim B = 1: phi over the body window, with the critical points and the witnesses of refuted claims."""
    from certify.report.figures import _figure

    (lo, hi), = body_window(system)
    xs = np.linspace(lo, hi, grid)
    pts = xs[None, :]
    lp = system.numeric.log_phi(pts)
    inside = np.all(system.numeric.parts(pts)["e"] >= 0, axis=0)
    phi = np.where(inside, np.exp(lp), np.nan)
    fig = _figure(6.4, 3.6)
    ax = fig.add_subplot()
    ax.plot(xs, phi, color="#1f77b4", linewidth=1.4, label="phi")
    ax.fill_between(xs, 0, 1, where=~inside, color="#e0e0e0", step="mid", label="outside B")
    for p in points:
        if len(p.point) != 1:
            continue
        x = _wrap(system, p.point)[0]
        marker, colour = _style(p.index, 1)
        value = float(np.exp(system.numeric.log_phi(np.array([[x]]))[0]))
        ax.plot([x], [value], marker=marker, markersize=9, color=colour, markeredgecolor="black", linestyle="none",
                label=f"index {p.index}: {kind_name(p.index, 1)}", zorder=5)
    for mark in marks:
        x = _wrap(system, mark.point)[0]
        ax.axvline(x, color=RED, linewidth=1.5, label=f"REFUTED witness: {mark.label}")
    d = _wrap(system, system.destination)[0]
    ax.plot([d], [0.0], marker="*", markersize=13, color="gold", markeredgecolor="black", linestyle="none",
            label="destination d", zorder=6, clip_on=False)
    ax.set_xlim(lo, hi)
    ax.set_ylim(0.0, 1.02)
    ax.set_xlabel(system.body_coords[0])
    ax.set_ylabel("phi")
    ax.set_title(f"phi = gamma / (gamma^k + beta)^(1/k), k = {system.k}", fontsize=10)
    handles, labels = ax.get_legend_handles_labels()
    keep = {label: h for h, label in zip(handles, labels)}
    ax.legend(keep.values(), keep.keys(), loc="upper right", fontsize=7)
    which = "certified by navigation.morse" if certified else "listed by navigation.morse, not certified"
    crit = f"{len(points)} critical points ({which}) are marked with their Morse index." if points else \
        "No critical points are marked: navigation.morse listed none in this run."
    caption = (f"phi over B on {grid} points (floats, for orientation only); grey: outside B; star: the destination "
               f"d. {crit}")
    title = "Navigation function phi and its critical points"
    return Picture("phi", title, caption, _svg(fig, f"{system.name}-phi", f"{system.name}: {title}"))
