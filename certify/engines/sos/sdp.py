"""SOS programs as semidefinite programs in cvxpy, solved by Clarabel; solver statuses mapped totally.

All coefficient-matching equations of a program form ONE sparse linear map
A @ [vec(R_1), ..., vec(R_B), lambda, t, mu] == b.  Targets, multipliers and equalities
are scaled to unit largest coefficient before solving and the solution is scaled back.
Nothing here proves anything: only status "optimal" is passed on, to be rounded and
checked exactly; every other outcome is a reason for UNKNOWN.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from certify.engines.sos.program import Block, Constraint, Program
from certify.kernel import poly as P

CENTER_CAP = 1.0


@dataclass(frozen=True)
class Solution:
    """A solver outcome; `ok` only for status "optimal"."""

    ok: bool
    status: str
    reason: str
    decisions: tuple[float, ...] = ()
    grams: tuple[tuple[np.ndarray, ...], ...] = ()     # per constraint, per block: R (face coordinates)
    lambdas: tuple[tuple[np.ndarray, ...], ...] = ()   # per constraint, per equality: coefficients
    objective: float | None = None
    center: float | None = None
    build_seconds: float = 0.0
    solve_seconds: float = 0.0


def _scale(p: dict) -> float:
    m = max((abs(float(c)) for c in p.values()), default=1.0)
    return 1.0 / m if m > 0 else 1.0


def _multiplier(con: Constraint, block: Block) -> dict:
    n = len(con.coords)
    g = P.constant(1, n)
    for i in block.multiplier:
        g = P.mul(g, con.inequalities[i])
    return g


class _Layout:
    """Rows (one per monomial of one constraint) and the sparse triplets of A."""

    def __init__(self):
        self.rows: dict = {}
        self.r, self.c, self.v = [], [], []

    def row(self, key) -> int:
        idx = self.rows.get(key)
        if idx is None:
            idx = self.rows[key] = len(self.rows)
        return idx

    def put(self, row: int, col: int, val: float):
        self.r.append(row)
        self.c.append(col)
        self.v.append(val)


def build_and_solve(program: Program, mode: str = "optimize", fixed=None, objective_bound=None,
                    verbose: bool = False) -> Solution:
    """mode "optimize": minimise the objective (t free); mode "center": maximise mu with
    every R_b - mu I PSD (t fixed to `fixed`, or free with objective <= objective_bound)."""
    start = time.perf_counter()
    lay = _Layout()
    col = 0
    block_cols: list[list[tuple[int, int, np.ndarray | None]]] = []
    scales = []
    center_terms = []  # (row, value) contributions of mu
    blocks_meta = []
    for ci, con in enumerate(program.constraints):
        s = min(_scale(t) for t in con.target if t) if any(con.target) else 1.0
        scales.append(s)
        cols = []
        for block in con.blocks:
            g = _multiplier(con, block)
            sg = _scale(g)
            nb = len(block.basis)
            trip_r, trip_c, trip_v = [], [], []
            for i, zi in enumerate(block.basis):
                for j, zj in enumerate(block.basis):
                    for mg, cg in g.items():
                        key = (ci, tuple(a + b + c for a, b, c in zip(zi, zj, mg)))
                        trip_r.append(lay.row(key))
                        trip_c.append(i + j * nb)
                        trip_v.append(float(cg) * sg)
            a_q = sp.csc_matrix((trip_v, (trip_r, trip_c)), shape=(len(lay.rows), nb * nb))
            if block.face is not None:
                v = sp.csc_matrix(np.array([[float(x) for x in row] for row in block.face]))
                a_q = a_q @ sp.kron(v, v, format="csc")  # sparse: nnz(V)^2 entries, not (side * rank)^2
                r = v.shape[1]
            else:
                r = nb
            a_q = a_q.tocoo()
            for rr, cc, vv in zip(a_q.row, a_q.col, a_q.data):
                lay.put(int(rr), col + int(cc), float(vv))
            diag = [i + i * r for i in range(r)]
            eye = a_q.tocsc()[:, diag].sum(axis=1)
            center_terms.append(np.asarray(eye).ravel())
            cols.append((col, r, None))
            blocks_meta.append((ci, sg))
            col += r * r
        block_cols.append(cols)
    lam_cols = []
    for ci, con in enumerate(program.constraints):
        per = []
        for h, monos in zip(con.equalities, con.lambda_bases):
            sh = _scale(h)
            per.append((col, len(monos), sh))
            for k, u in enumerate(monos):
                for mh, chv in h.items():
                    lay.put(lay.row((ci, tuple(a + b for a, b in zip(u, mh)))), col + k, float(chv) * sh)
            col += len(monos)
        lam_cols.append(per)
    t_col = col
    nt = program.decisions
    rhs_extra: dict[int, float] = {}
    for ci, con in enumerate(program.constraints):
        s = scales[ci]
        for k, part in enumerate(con.target[1:]):
            for m, c in part.items():
                row = lay.row((ci, m))
                if fixed is None:
                    lay.put(row, t_col + k, -float(c) * s)
                else:
                    rhs_extra[row] = rhs_extra.get(row, 0.0) + float(fixed[k]) * float(c) * s
    free_t = nt if fixed is None else 0
    col += free_t
    mu_col = col
    if mode == "center":
        col += len(center_terms)
    for ci, con in enumerate(program.constraints):
        for m in con.target[0]:
            lay.row((ci, m))
    m_rows = len(lay.rows)
    b = np.zeros(m_rows)
    for ci, con in enumerate(program.constraints):
        for m, c in con.target[0].items():
            b[lay.row((ci, m))] += float(c) * scales[ci]
    for row, val in rhs_extra.items():
        b[row] += val
    if mode == "center":
        for bi, eye in enumerate(center_terms):
            for rr in np.nonzero(eye)[0]:
                lay.put(int(rr), mu_col + bi, float(eye[rr]))
    a = sp.csr_matrix((lay.v, (lay.r, lay.c)), shape=(m_rows, col))

    if col == 0:
        ok = not np.any(b)
        return Solution(ok, "optimal" if ok else "infeasible",
                        "optimal" if ok else "no Gram block or multiplier is left to match the target",
                        tuple(float(v) for v in (fixed or ())), tuple(() for _ in program.constraints),
                        tuple(() for _ in program.constraints), build_seconds=time.perf_counter() - start)
    grams = []
    pieces = []
    for cols in block_cols:
        for (_c0, r, _) in cols:
            var = cp.Variable((r, r), PSD=True)
            grams.append(var)
            pieces.append(cp.vec(var, order="F"))
    n_free = col - sum(r * r for cols in block_cols for (_, r, _) in cols)
    free = cp.Variable(n_free) if n_free else None
    if free is not None:
        pieces.append(free)
    x = cp.hstack(pieces) if len(pieces) > 1 else pieces[0]
    constraints = [a @ x == b]
    offset = sum(r * r for cols in block_cols for (_, r, _) in cols)
    t_var = free[t_col - offset:t_col - offset + free_t] if free_t else None
    mu = free[mu_col - offset:mu_col - offset + len(center_terms)] if mode == "center" else None
    if mode == "center" and not len(center_terms):
        mode, mu = "optimize", None
    if mode == "center":
        # A common floor mu0 balances the blocks; the mean lets the others move inside when one
        # block is forced onto the boundary (mu0 = 0).
        mu0 = cp.Variable()
        constraints += [mu <= CENTER_CAP, mu >= mu0, mu0 >= 0]
        if t_var is not None and objective_bound is not None and program.objective is not None:
            constraints.append(np.array([float(c) for c in program.objective]) @ t_var <= objective_bound)
        problem = cp.Problem(cp.Maximize(mu0 + 0.1 * cp.sum(mu) / len(center_terms)), constraints)
    else:
        if t_var is None or program.objective is None:
            problem = cp.Problem(cp.Minimize(0), constraints)
        else:
            problem = cp.Problem(cp.Minimize(np.array([float(c) for c in program.objective]) @ t_var), constraints)
    built = time.perf_counter()
    try:
        problem.solve(solver=cp.CLARABEL, verbose=verbose)
    except cp.error.SolverError as exc:
        return Solution(False, "solver_error", f"solver error: {str(exc)[:200]}",
                        build_seconds=time.perf_counter() - start)
    except Exception as exc:  # cvxpy raises a zoo of types on degenerate inputs
        return Solution(False, "solver_error", f"solver error ({type(exc).__name__}): {str(exc)[:200]}",
                        build_seconds=time.perf_counter() - start)
    done = time.perf_counter()
    # cvxpy's own compile time belongs to construction, the rest of the call to the solver.
    compile_s = float(getattr(problem, "compilation_time", 0.0) or 0.0)
    built, status = built + compile_s, problem.status
    if status != cp.OPTIMAL:
        return Solution(False, str(status), f"solver status {status!r}", build_seconds=built - start,
                        solve_seconds=done - built)

    # Undo the scaling: Q_true = Q' * s_g / s, lambda_true = lambda' * s_h / s.
    out_grams, gi = [], 0
    for ci, cols in enumerate(block_cols):
        per = []
        for _ in cols:
            _, sg = blocks_meta[gi]
            val = np.array(grams[gi].value, dtype=float)
            if mode == "center":
                val = val + float(mu.value[gi]) * np.eye(val.shape[0])
            per.append((val + val.T) / 2 * sg / scales[ci])
            gi += 1
        out_grams.append(tuple(per))
    xval = np.asarray(free.value if free is not None else [], dtype=float)
    out_lams = []
    for ci, per in enumerate(lam_cols):
        out_lams.append(tuple(xval[c0 - offset:c0 - offset + k] * sh / scales[ci] for (c0, k, sh) in per))
    decisions = tuple(float(v) for v in (t_var.value if t_var is not None else (fixed or ())))
    return Solution(True, "optimal", "optimal", decisions, tuple(out_grams), tuple(out_lams),
                    objective=float(problem.value) if problem.value is not None else None,
                    center=float(min(mu.value)) if mu is not None and len(center_terms) else None,
                    build_seconds=built - start, solve_seconds=done - built)
