"""Pictures of a simulation: trajectories over phi's contours, the mode timeline and phi(t).

Rendered with matplotlib's Agg canvas (no pyplot state), PNG and SVG, byte-for-byte
deterministic: a fixed svg.hashsalt and no dates or software stamps in the metadata.
phi comes from the log form (finite for large k); obstacles are the zero sets of the
obstacle entries e_j; critical points are shown only when a certificate lists them.
An uncertified simulation says UNCERTIFIED in every picture.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from certify.automaton.switching import Mode

MODE_COLORS = {Mode.DRIVE: "#1f77b4", Mode.STEER: "#ff7f0e", Mode.DONE: "#2ca02c"}
INDEX_MARKERS = {0: ("o", "minimum"), 1: ("X", "saddle"), 2: ("^", "maximum")}
RC = {"svg.hashsalt": "certify-simulation", "svg.fonttype": "path", "path.simplify": False}


def _figure(width=6.4, height=5.2):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _label(fig, certified: bool) -> None:
    if not certified:
        fig.text(0.5, 0.5, "UNCERTIFIED", fontsize=48, color="red", alpha=0.18, ha="center", va="center",
                 rotation=30, transform=fig.transFigure)


def _title(system, what: str, certified: bool) -> str:
    tag = "" if certified else "  [UNCERTIFIED]"
    return f"{system.name}: {what}{tag}"


def accessible_svg(text: str, title: str) -> str:
    """The SVG with role="img", an aria-label and a <title> (what a screen reader says), once."""
    import html
    import re

    m = re.search(r"<svg\b[^>]*>", text)
    if m is None or "aria-label=" in m.group(0):
        return text
    label = html.escape(title, quote=True)
    tag = m.group(0)[:-1].rstrip("/") + f' role="img" aria-label="{label}">'
    return text[:m.start()] + tag + f"<title>{label}</title>" + text[m.end():]


TITLES = {"simulation-trajectories": "Trajectories of the body over phi's contours",
          "simulation-modes": "Mode timeline: DRIVE, STEER and DONE over time",
          "simulation-phi": "phi along the runs",
          "simulation-projections": "Trajectories of the body projected on pairs of body coordinates",
          "simulation-necklace": "Beads on the circle along the runs: start, end and destination",
          "simulation-body": "The body coordinate along the runs"}
BEAD_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")


def _save(fig, out: Path, stem: str, title: str) -> list[Path]:
    import io

    import matplotlib

    paths = []
    with matplotlib.rc_context(RC):
        path = out / f"{stem}.png"
        fig.savefig(path, format="png", metadata={"Software": None})
        paths.append(path)
        buf = io.StringIO()
        fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None})
        path = out / f"{stem}.svg"
        path.write_text(accessible_svg(buf.getvalue(), title), encoding="utf-8")
        paths.append(path)
    return paths


def body_window(system) -> list[tuple[float, float]]:
    """The window every picture of B uses (simulation and report alike): the body box, and on
    the torus one period [lo, lo + 2 pi) from the lower end of each coordinate's box."""
    if system.body_space == "torus":
        los = [float(lo) for lo, _ in system.body_box] if system.body_box else [0.0] * len(system.body_syms)
        return [(lo, lo + 2 * np.pi) for lo in los]
    return [(float(lo), float(hi)) for lo, hi in system.body_box]


def wrap_into_window(system, values: np.ndarray, axis: int) -> np.ndarray:
    """Coordinate `axis` of torus points moved into body_window (unchanged in the plane)."""
    if system.body_space != "torus":
        return values
    lo = body_window(system)[axis][0]
    return np.mod(np.asarray(values, dtype=float) - lo, 2 * np.pi) + lo


def trajectories_figure(system, runs, certified: bool, critical_points=(), grid: int = 160):
    """Body trajectories of the recorded runs over the contours of phi (two body coordinates)."""
    (x0, x1), (y0, y1) = body_window(system)
    xs, ys = np.linspace(x0, x1, grid), np.linspace(y0, y1, grid)
    X, Y = np.meshgrid(xs, ys)
    B = np.vstack([X.ravel(), Y.ravel()])
    numeric = system.numeric
    lp = numeric.log_phi(B)
    e = numeric.parts(B)["e"]
    with np.errstate(all="ignore"):
        depth = np.log10(-np.expm1(lp))  # log10(1 - phi): phi crowds towards 1 away from d
    depth = np.ma.masked_invalid(np.where(np.all(e >= 0, axis=0) & (lp < 0), depth, np.nan).reshape(X.shape))
    fig = _figure()
    ax = fig.add_subplot(1, 1, 1)
    levels = phi_levels(depth.compressed())  # the report's levels: distinct bands, distinct labels
    if levels.size >= 2:
        cs = ax.contourf(X, Y, depth, levels=levels, cmap="Greys_r", alpha=0.55, extend="min")
        bar = fig.colorbar(cs, ax=ax)
        ticks = levels[:: max(1, levels.size // 8)]
        bar.set_ticks(ticks, labels=phi_tick_labels(ticks))
        bar.set_label("phi (colour: log10(1 - phi))")
        bar.ax.invert_yaxis()
    for j in range(e.shape[0]):
        ax.contour(X, Y, e[j].reshape(X.shape), levels=[0.0], colors="black", linewidths=1.4)
    periodic = system.body_space == "torus"
    first = 2 + getattr(runs, "steer_dim", 1)
    for traj in runs.trajectories:
        if traj.shape[0] < 1 or traj.shape[1] < first + 3:
            continue
        bx, by = traj[:, first], traj[:, first + 1]
        if periodic:
            bx, by = wrap_into_window(system, bx, 0), wrap_into_window(system, by, 1)
        # b moves only in DRIVE; break the line where it wraps around the torus
        if periodic:
            jump = np.zeros(len(bx), dtype=bool)
            jump[1:] = (np.abs(np.diff(bx)) > np.pi) | (np.abs(np.diff(by)) > np.pi)
            bx, by = np.where(jump, np.nan, bx), np.where(jump, np.nan, by)
        ax.plot(bx, by, color=MODE_COLORS[Mode.DRIVE], linewidth=0.9, alpha=0.85)
        ax.plot(bx[:1], by[:1], "o", color="#d62728", markersize=3.5)
    d = [float(wrap_into_window(system, float(q), i)) for i, q in enumerate(system.destination)]
    ax.plot([d[0]], [d[1]], "*", color="gold", markeredgecolor="black", markersize=14, label="destination d", zorder=6)
    shown = set()
    for point, index in critical_points:
        if len(point) != 2:
            continue
        point = [float(wrap_into_window(system, x, i)) for i, x in enumerate(point)]
        marker, name = INDEX_MARKERS.get(index, ("s", f"index {index}"))
        ax.plot([point[0]], [point[1]], marker, color="#9467bd", markeredgecolor="black", markersize=8,
                label=None if name in shown else f"critical point: {name}")
        shown.add(name)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel(system.body_coords[0])
    ax.set_ylabel(system.body_coords[1])
    fig.legend(loc="outside lower center", ncols=3, fontsize=7, frameon=False)
    ax.set_title(_title(system, f"{len(runs.trajectories)} trajectories (starts in red)", certified), fontsize=10)
    _label(fig, certified)
    return fig


def body_pairs(n: int, limit: int = 6) -> list[tuple[int, int]]:
    """The pairs of body coordinates a picture shows: every pair up to `limit` of them, else neighbours."""
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    return pairs if len(pairs) <= limit else [(i, i + 1) for i in range(min(n - 1, limit))]


def _body_columns(runs, traj) -> np.ndarray:
    """The body coordinates of one recorded trajectory: rows over time, one column per coordinate."""
    first = 2 + getattr(runs, "steer_dim", 1)
    return traj[:, first:-1]


def _broken(system, values: np.ndarray) -> np.ndarray:
    """Torus coordinates moved into the window, with NaN where the path wraps (so no line crosses the picture)."""
    out = np.array(values, dtype=float)
    if system.body_space != "torus":
        return out
    for i in range(out.shape[1]):
        out[:, i] = wrap_into_window(system, out[:, i], i)
    jump = np.zeros(out.shape[0], dtype=bool)
    jump[1:] = np.any(np.abs(np.diff(out, axis=0)) > np.pi, axis=1)
    out[jump] = np.nan
    return out


def projections_figure(system, runs, certified: bool, critical_points=()):
    """dim B >= 3: the recorded body trajectories projected on pairs (b_i, b_j), with d and the certified
    critical points projected alike (a projection, not a slice: phi depends on every coordinate), and in a
    sphere world the shadows of its balls."""
    n = len(system.body_syms)
    pairs = body_pairs(n)
    cols = min(3, len(pairs))
    rows = -(-len(pairs) // cols)
    fig = _figure(3.3 * cols + 0.4, 3.3 * rows + 0.9)
    window = body_window(system)
    d = [float(wrap_into_window(system, float(q), i)) for i, q in enumerate(system.destination)]
    crit = [([float(wrap_into_window(system, x, i)) for i, x in enumerate(p)], index)
            for p, index in critical_points if len(p) == n]
    for k, (i, j) in enumerate(pairs):
        ax = fig.add_subplot(rows, cols, k + 1)
        _ball_shadows(ax, system, i, j)
        for traj in runs.trajectories:
            if traj.shape[0] < 1:
                continue
            b = _broken(system, _body_columns(runs, traj))
            ax.plot(b[:, i], b[:, j], color=MODE_COLORS[Mode.DRIVE], linewidth=0.8, alpha=0.8)
            ax.plot(b[:1, i], b[:1, j], "o", color="#d62728", markersize=3)
        shown = set()
        for point, index in crit:
            marker, name = INDEX_MARKERS.get(index, ("s", f"index {index}"))
            ax.plot([point[i]], [point[j]], marker, color="#9467bd", markeredgecolor="black", markersize=6,
                    label=None if (k or name in shown) else f"critical point: {name}")
            shown.add(name)
        ax.plot([d[i]], [d[j]], "*", color="gold", markeredgecolor="black", markersize=12,
                label="destination d" if k == 0 else None, zorder=6)
        ax.set_xlim(*window[i])
        ax.set_ylim(*window[j])
        ax.set_aspect("equal")
        ax.set_xlabel(system.body_coords[i], fontsize=8)
        ax.set_ylabel(system.body_coords[j], fontsize=8)
        ax.tick_params(labelsize=7)
    fig.legend(loc="outside lower center", ncols=4, fontsize=7, frameon=False)
    fig.suptitle(_title(system, f"{len(runs.trajectories)} trajectories projected on pairs of body coordinates "
                                "(starts in red)", certified), fontsize=10)
    _label(fig, certified)
    return fig


def _ball_shadows(ax, system, i: int, j: int) -> None:
    """A sphere world: the shadows on the (b_i, b_j) plane of the balls (grey discs, dilated by the robot's
    radius) and of the workspace ball (its outline): a point whose projection is outside a shadow is clear."""
    world = getattr(system.spec, "sphere_world", None)
    if world is None:
        return
    from matplotlib.patches import Circle

    grow = float(world.robot_radius)
    ws = world.workspace
    ax.add_patch(Circle((float(ws.center[i]), float(ws.center[j])), float(ws.radius) - grow, fill=False,
                        edgecolor="black", linewidth=1.0))
    for k, disk in enumerate(world.disks):
        ax.add_patch(Circle((float(disk.center[i]), float(disk.center[j])), float(disk.radius) + grow,
                            facecolor="#bdbdbd", edgecolor="#616161", linewidth=0.8, alpha=0.6,
                            label="shadow of an obstacle ball" if (k == 0 and (i, j) == (0, 1)) else None))


def necklace_figure(system, runs, certified: bool, panels: int = 4):
    """A torus B (beads on a necklace): per recorded run, every bead's angle over time on a polar picture,
    the radius growing with time from the start (hollow circle, inner ring) to the end (disc, outer ring);
    stars outside the ring are the destination d; grey, the steering angle when S is a circle."""
    shown = [(k, traj) for k, traj in enumerate(runs.trajectories) if traj.shape[0] >= 2][:panels]
    cols = min(2, max(1, len(shown)))
    rows = max(1, -(-len(shown) // cols))
    fig = _figure(3.6 * cols + 0.4, 3.7 * rows + 0.9)
    m = getattr(runs, "steer_dim", 1)
    d = [float(q) for q in system.destination]
    for p, (k, traj) in enumerate(shown):
        ax = fig.add_subplot(rows, cols, p + 1, projection="polar")
        t = traj[:, 0]
        span = float(t[-1] - t[0]) or 1.0
        radius = 0.25 + 0.75 * (t - t[0]) / span
        if system.steering_space != "interval" and m == 1:
            ax.plot(np.unwrap(traj[:, 2]), radius, color="#9e9e9e", linewidth=0.6,
                    label=f"steering {system.steer_coords[0]}" if p == 0 else None)
        b = _body_columns(runs, traj)
        for i in range(b.shape[1]):
            color = BEAD_COLORS[i % len(BEAD_COLORS)]
            ax.plot(np.unwrap(b[:, i]), radius, color=color, linewidth=1.2,
                    label=system.body_coords[i] if p == 0 else None)
            ax.plot([b[0, i]], [radius[0]], "o", markerfacecolor="white", markeredgecolor=color, markersize=6)
            ax.plot([b[-1, i]], [radius[-1]], "o", color=color, markeredgecolor="black", markersize=6)
            ax.plot([d[i]], [1.12], "*", color=color, markeredgecolor="black", markersize=11, clip_on=False)
        ax.set_ylim(0.0, 1.15)
        ax.set_yticks([])
        ax.set_xticks(np.linspace(0, 2 * np.pi, 8, endpoint=False))
        ax.tick_params(labelsize=6)
        ax.set_title(f"run {k}: t = {t[0]:.3g} to {t[-1]:.3g}", fontsize=8)
    fig.legend(loc="outside lower center", ncols=min(6, len(system.body_syms) + 1), fontsize=7, frameon=False)
    fig.suptitle(_title(system, "beads on the circle (radius: time; hollow: start, disc: end, star: d)",
                        certified), fontsize=10)
    _label(fig, certified)
    return fig


def _over_time(runs, values, starts: bool = False):
    """A figure with one curve values(traj) over t per recorded run (the starts as red dots if asked)."""
    fig = _figure(7.2, 4.4)
    ax = fig.add_subplot(1, 1, 1)
    for traj in runs.trajectories:
        if traj.shape[0] < 1:
            continue
        y = values(traj)
        ax.plot(traj[:, 0], y, linewidth=0.9)
        if starts:
            ax.plot(traj[:1, 0], y[:1], "o", color="#d62728", markersize=3)
    return fig, ax


def body_time_figure(system, runs, certified: bool):
    """dim B = 1: b(t) of the recorded runs (on a circle moved into the window, broken where it wraps), with d."""
    fig, ax = _over_time(runs, lambda traj: _broken(system, _body_columns(runs, traj))[:, 0], starts=True)
    d = float(wrap_into_window(system, float(system.destination[0]), 0))
    ax.axhline(d, color="gold", linestyle="--", linewidth=1.2, label="destination d")
    if system.body_space == "torus":
        ax.axhline(d + 2 * np.pi, color="gold", linestyle="--", linewidth=1.2)  # the same point of the circle
    ax.set_ylim(*body_window(system)[0])
    ax.set_xlabel("t")
    ax.set_ylabel(system.body_coords[0])
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title(_title(system, f"{system.body_coords[0]} along {len(runs.trajectories)} runs (starts in red)",
                        certified), fontsize=10)
    _label(fig, certified)
    return fig


def modes_figure(system, runs, certified: bool):
    """One row per recorded run: the mode held over time."""
    fig = _figure(7.2, 0.35 * max(len(runs.trajectories), 4) + 1.4)
    ax = fig.add_subplot(1, 1, 1)
    for row, traj in enumerate(runs.trajectories):
        if traj.shape[0] < 2:
            continue
        t, mode = traj[:, 0], traj[:, 1].astype(int)
        # the segment from sample i - 1 to sample i is spent in mode[i]; merge equal neighbours
        change = np.flatnonzero(np.diff(mode[1:]) != 0) + 1
        edges = np.concatenate([[0], change, [len(t) - 1]])
        for a, b in zip(edges[:-1], edges[1:]):
            if t[b] > t[a]:
                ax.broken_barh([(t[a], t[b] - t[a])], (row - 0.4, 0.8), facecolors=MODE_COLORS[Mode(int(mode[a + 1]))])
    for m, color in MODE_COLORS.items():
        ax.plot([], [], color=color, linewidth=6, label=m.name)
    ax.set_yticks(range(len(runs.trajectories)))
    ax.set_yticklabels([f"run {i}" for i in range(len(runs.trajectories))], fontsize=7)
    ax.set_xlabel("t")
    ax.legend(loc="lower right", fontsize=7, ncols=3)
    ax.set_title(_title(system, "mode timeline", certified), fontsize=10)
    _label(fig, certified)
    return fig


def phi_figure(system, runs, certified: bool):
    """phi(b(t)) of the recorded runs on a log scale, with the DONE threshold."""
    fig, ax = _over_time(runs, lambda traj: np.exp(traj[:, -1]))
    ax.axhline(float(system.automaton.done_phi), color="#2ca02c", linestyle="--", linewidth=1, label="done_phi")
    ax.set_yscale("log")
    ax.set_xlabel("t")
    ax.set_ylabel("phi(b(t))")
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title(_title(system, "phi along the runs", certified), fontsize=10)
    _label(fig, certified)
    return fig


def write_figures(system, runs, out: Path, certified: bool, critical_points=()) -> list[Path]:
    """simulation-{modes,phi}.{png,svg} under `out`, with simulation-trajectories (dim B = 2, the paper's
    pictures), simulation-projections (dim B >= 3) or simulation-body (dim B = 1), and simulation-necklace
    for a torus of dim B != 2; returns the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    n = len(system.body_syms)
    if n == 2 and (system.body_box is not None or system.body_space == "torus"):
        paths += _save(trajectories_figure(system, runs, certified, critical_points), out, "simulation-trajectories",
                       _title(system, TITLES["simulation-trajectories"], certified))
    if n >= 3:
        paths += _save(projections_figure(system, runs, certified, critical_points), out, "simulation-projections",
                       _title(system, TITLES["simulation-projections"], certified))
    if n == 1:
        paths += _save(body_time_figure(system, runs, certified), out, "simulation-body",
                       _title(system, TITLES["simulation-body"], certified))
    if n != 2 and system.body_space == "torus":
        paths += _save(necklace_figure(system, runs, certified), out, "simulation-necklace",
                       _title(system, TITLES["simulation-necklace"], certified))
    for stem, draw in (("simulation-modes", modes_figure), ("simulation-phi", phi_figure)):
        paths += _save(draw(system, runs, certified), out, stem, _title(system, TITLES[stem], certified))
    return paths


def phi_levels(depth: np.ndarray, count: int = 16) -> np.ndarray:
    """Contour levels of log10(1 - phi) over B, evenly spaced from near its 2% quantile (phi
    close to 1, where phi crowds for large k; the few grid points closer still share the
    lowest band) to 0 (phi = 0 at d), so that every band is distinct and none is a sliver."""
    depth = depth[np.isfinite(depth)]
    if depth.size == 0:
        return np.zeros(0)
    lo = float(np.floor(np.quantile(depth, 0.02) * 4) / 4)
    if lo >= 0:
        return np.zeros(0)
    return np.linspace(lo, 0.0, count + 1)


def phi_tick_labels(ticks) -> list[str]:
    """phi = 1 - 10^t in words that differ from each other: decimals while four of them do,
    then "1 - 1e-06" (1 - phi in scientific notation)."""
    phis = [1.0 - 10.0 ** float(t) for t in ticks]
    for decimals in range(1, 5):
        labels = [f"{p:.{decimals}f}" for p in phis]
        rounded_up = any(p < 1 and float(label) >= 1 for p, label in zip(phis, labels))
        if len(set(labels)) == len(labels) and not rounded_up:
            return labels
    return ["0" if float(t) == 0 else f"1 - {10.0 ** float(t):.2g}" for t in ticks]
