"""The component of the free space that holds d, in floats, for drawing simulation starts in it.

When a spec says `[body] component = "destination"`, B is the connected component of the
free space {every e_j > 0} that contains d; the kernel certifies that notion from the
certificate's leaves.  The simulator only needs to draw starts in B, so it labels the
cells of a uniform grid over B's window (a cell counts as free when its centre is; cells
sharing a face are joined; on a torus the opposite faces of the window are joined too)
and keeps the points whose cell, or a face neighbour of it, has the label of d's cell.
A passage narrower than a cell can split a component, and an obstacle thinner than a cell
can join two: a start drawn in the wrong component then shows up as a failed run, never
as a success.  Floats prove nothing: this module serves simulation only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# About this many grid cells in all: 100 per coordinate in dim 3, 31 in dim 4.
CELLS = 1_000_000
MAX_SIDE = 256


@dataclass(frozen=True, eq=False)
class Component:
    """Grid labels of the free space: `labels` (0 outside), `target` the label of d's cell."""

    inside: object
    lo: np.ndarray
    width: np.ndarray
    labels: np.ndarray
    target: int
    periodic: bool

    def cells(self, B: np.ndarray) -> np.ndarray:
        """Cell indices (n, N) of points B (n, N): modulo the grid on a torus, clipped to it in the plane."""
        side = np.array(self.labels.shape)[:, None]
        idx = np.floor((np.asarray(B, dtype=float) - self.lo[:, None]) / self.width[:, None]).astype(np.int64)
        return np.mod(idx, side) if self.periodic else np.clip(idx, 0, side - 1)

    def _in_target(self, idx: np.ndarray) -> np.ndarray:
        hit = self.labels[tuple(idx)] == self.target
        side = np.array(self.labels.shape)[:, None]
        for axis in range(idx.shape[0]):
            for step in (-1, 1):
                moved = idx.copy()
                moved[axis] += step
                moved = np.mod(moved, side) if self.periodic else np.clip(moved, 0, side - 1)
                hit |= self.labels[tuple(moved)] == self.target
        return hit

    def contains(self, B: np.ndarray) -> np.ndarray:
        """Whether each point of B (n, N) is free and in the component of d (in the grid's sense)."""
        B = np.asarray(B, dtype=float)
        free = np.asarray(self.inside(B), dtype=bool)
        out = np.zeros(B.shape[1], dtype=bool)
        if np.any(free):
            out[free] = self._in_target(self.cells(B[:, free]))
        return out


def destination_component(system, cells: int = CELLS) -> Component:
    """The grid component of d for `system` (see the module docstring)."""
    from scipy import ndimage

    from certify.automaton.figures import body_window

    n = len(system.body_syms)
    side = int(min(MAX_SIDE, max(4, round(cells ** (1.0 / n)))))
    window = body_window(system)
    lo = np.array([a for a, _ in window])
    width = np.array([(b - a) / side for a, b in window])
    axes = [lo[i] + (np.arange(side) + 0.5) * width[i] for i in range(n)]
    centres = np.stack([a.reshape(-1) for a in np.meshgrid(*axes, indexing="ij")])
    inside = system.numeric.inside
    free = np.asarray(inside(centres), dtype=bool).reshape((side,) * n)
    labels, count = ndimage.label(free)
    periodic = system.body_space == "torus"
    if periodic:
        labels = _join_periodic_faces(labels, count)
    comp = Component(inside=inside, lo=lo, width=width, labels=labels, target=0, periodic=periodic)
    d = np.array([[float(x)] for x in system.destination])
    own = labels[tuple(comp.cells(d))][0]
    if own == 0:
        # d's cell centre is not free: take the label of a free face neighbour
        idx = comp.cells(d)
        for axis in range(n):
            for step in (-1, 1):
                moved = idx.copy()
                moved[axis] += step
                moved = np.mod(moved, side) if periodic else np.clip(moved, 0, side - 1)
                own = own or labels[tuple(moved)][0]
    if own == 0:
        raise ValueError(f"{system.name}: no free grid cell near the destination d; the component of d cannot "
                         "be sampled")
    return Component(inside=inside, lo=lo, width=width, labels=labels, target=int(own), periodic=periodic)


def _join_periodic_faces(labels: np.ndarray, count: int) -> np.ndarray:
    """Merge the labels of free cells on opposite faces of the window (the torus glues them)."""
    parent = np.arange(count + 1)

    def root(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = int(parent[a])
        return a

    for axis in range(labels.ndim):
        first = np.take(labels, 0, axis=axis).reshape(-1)
        last = np.take(labels, -1, axis=axis).reshape(-1)
        for a, b in set(zip(first.tolist(), last.tolist())):
            if a and b:
                ra, rb = root(a), root(b)
                if ra != rb:
                    parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([root(a) for a in range(count + 1)])
    return roots[labels]
