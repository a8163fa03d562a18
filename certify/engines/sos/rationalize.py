"""From floating Gram matrices to exact ones: rounding, then exact affine projection.

The rounded unknowns x_r (Gram entries in face coordinates, equality multipliers) miss
the coefficient equations A x = b by a small residual r = b - A x_r.  The exact
correction x = x_r + A^T (A A^T)^{-1} r (Peyrl and Parrilo) satisfies them exactly; when
the floating solution is well inside the PSD cone (it was centred, and known zeros were
factored out by facial reduction) the correction is far smaller than its least
eigenvalue and every exact Gram matrix stays PSD.  The PSD test is the kernel's.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import flint

from certify.engines.sos.program import Constraint
from certify.kernel import poly as P
from certify.kernel.sos import is_psd

DENOMINATORS = (2**12, 2**20, 2**30, 2**44)


@dataclass(frozen=True)
class ExactBlock:
    multiplier: tuple[int, ...]
    basis: tuple[tuple[int, ...], ...]
    gram: tuple[tuple[Fraction, ...], ...]   # monomial Gram matrix Q = V R V^T


@dataclass(frozen=True)
class ExactCertificate:
    blocks: tuple[ExactBlock, ...]
    lambdas: tuple[dict, ...]


def _columns(con: Constraint):
    """Exact columns of A: (kind, block or equality index, entry) -> polynomial."""
    n = len(con.coords)
    cols = []
    for bi, block in enumerate(con.blocks):
        g = P.constant(1, n)
        for i in block.multiplier:
            g = P.mul(g, con.inequalities[i])
        if block.face is None:
            polys = [{m: Fraction(1)} for m in block.basis]
        else:
            r = len(block.face[0])
            polys = [{m: block.face[i][a] for i, m in enumerate(block.basis) if block.face[i][a]} for a in range(r)]
        for a in range(len(polys)):
            for c in range(a, len(polys)):
                prod = P.mul(P.mul(polys[a], polys[c]), g)
                cols.append((("R", bi, a, c), P.scale(prod, 2) if a != c else prod))
    for j, (h, monos) in enumerate(zip(con.equalities, con.lambda_bases)):
        for k, u in enumerate(monos):
            cols.append((("L", j, k), P.mul({u: Fraction(1)}, h)))
    return cols


def _round(x: float, den: int) -> Fraction:
    return Fraction(round(x * den), den)


def exact_certificate(con: Constraint, target: dict, grams, lambdas) -> tuple[ExactCertificate | None, str]:
    """Round and project; (certificate, "") with every Gram PSD exactly, or (None, why not)."""
    cols = _columns(con)
    rows: dict = {}
    for _, poly in cols:
        for m in poly:
            rows.setdefault(m, len(rows))
    missing = [m for m in target if m not in rows]
    if missing:
        return None, f"the target has monomial {list(missing[0])} that no Gram block or multiplier can produce"
    col_entries = [[(rows[m], c) for m, c in poly.items()] for _, poly in cols]
    gram_of = {}
    for key, _ in cols:
        if key[0] == "R":
            _, bi, a, c = key
            gram_of[key] = float(grams[bi][a][c])
        else:
            _, j, k = key
            gram_of[key] = float(lambdas[j][k])
    m_rows = len(rows)
    gram_matrix = None
    last = "no rounding tried"
    for den in DENOMINATORS:
        x = [_round(gram_of[key], den) for key, _ in cols]
        resid = [Fraction(0)] * m_rows
        for m, c in target.items():
            resid[rows[m]] += c
        for xv, entries in zip(x, col_entries):
            if xv:
                for r, c in entries:
                    resid[r] -= c * xv
        if any(resid):
            if gram_matrix is None:
                gram_matrix = _normal_matrix(col_entries, m_rows)
            y = _solve(gram_matrix, resid)
            if y is None:
                return None, "the coefficient equations have no exact solution near the rounded point"
            for k, entries in enumerate(col_entries):
                delta = sum((c * y[r] for r, c in entries), Fraction(0))
                if delta:
                    x[k] += delta
        cert, why = _assemble(con, cols, x)
        if cert is not None:
            return cert, ""
        last = why
    return None, last


def _normal_matrix(col_entries, m_rows):
    acc: dict = {}
    for entries in col_entries:
        for r1, c1 in entries:
            for r2, c2 in entries:
                if r2 >= r1:
                    acc[(r1, r2)] = acc.get((r1, r2), 0) + c1 * c2
    mat = flint.fmpq_mat(m_rows, m_rows)
    for (r1, r2), v in acc.items():
        q = flint.fmpq(v.numerator, v.denominator)
        mat[r1, r2] = q
        mat[r2, r1] = q
    return mat


def _solve(mat, resid):
    m = len(resid)
    rhs = flint.fmpq_mat(m, 1, [flint.fmpq(v.numerator, v.denominator) for v in resid])
    try:
        sol = mat.solve(rhs)
        return [Fraction(int(sol[i, 0].p), int(sol[i, 0].q)) for i in range(m)]
    except ZeroDivisionError:
        pass
    # Dependent equations: a particular solution from the reduced row echelon form.
    aug = flint.fmpq_mat(m, m + 1)
    for i in range(m):
        for j in range(m):
            aug[i, j] = mat[i, j]
        aug[i, m] = rhs[i, 0]
    red, rank = aug.rref()
    y = [Fraction(0)] * m
    for i in range(rank):
        lead = next(j for j in range(m + 1) if red[i, j] != 0)
        if lead == m:
            return None
        y[lead] = Fraction(int(red[i, m].p), int(red[i, m].q))
    return y


def _assemble(con: Constraint, cols, x) -> tuple[ExactCertificate | None, str]:
    values = {key: v for (key, _), v in zip(cols, x)}
    blocks = []
    for bi, block in enumerate(con.blocks):
        r = block.size
        rmat = [[Fraction(0)] * r for _ in range(r)]
        for a in range(r):
            for c in range(a, r):
                rmat[a][c] = rmat[c][a] = values[("R", bi, a, c)]
        if not is_psd(rmat):
            return None, f"Gram block {bi} is not PSD after exact projection (the SDP solution is too close to the boundary)"
        if block.face is None:
            q = rmat
        else:
            v = block.face
            vr = [[sum((v[i][a] * rmat[a][c] for a in range(r)), Fraction(0)) for c in range(r)] for i in range(len(v))]
            q = [[sum((vr[i][c] * v[j][c] for c in range(r)), Fraction(0)) for j in range(len(v))] for i in range(len(v))]
        blocks.append(ExactBlock(block.multiplier, block.basis, tuple(tuple(row) for row in q)))
    lams = []
    for j, monos in enumerate(con.lambda_bases):
        lams.append({u: values[("L", j, k)] for k, u in enumerate(monos) if values[("L", j, k)]})
    return ExactCertificate(tuple(blocks), tuple(lams)), ""

