"""contact.smooth_cover for dim S = 2, the cover_n form: the geared unicycle, the kernel, tampering,
a degenerate steering map that must not prove, and a float cross-check of the certified maximisers."""

from __future__ import annotations

import copy
import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from flint import ctx, fmpq
from scipy.optimize import minimize

from certify import certificates
from certify.engines.contact_cover_n import CoverNModel, CoverNSearch
from certify.engines.subdivision import Deadline
from certify.kernel import PRECISION, check_certificate
from certify.kernel.balls import env
from certify.kernel.boxes import box, leaves
from certify.kernel.contact_cover_n import CoverN, check_cell
from certify.kernel.spec import read_spec
from certify.obligations.contact_cover_n import search_cover_n
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
GEARED = ROOT / "systems" / "geared_unicycle.toml"
PROOF = ROOT / "proofs" / "geared_unicycle" / "contact.smooth_cover.json"


def kernel(system, evidence):
    cert = certificates.envelope(system, "contact.smooth_cover", "PROVED", "interval", evidence, ROOT)
    return check_certificate(cert, Path(system.spec_path).read_bytes())


@pytest.fixture(scope="module")
def geared():
    return load_system(GEARED), json.loads(PROOF.read_text())["evidence"]


def test_the_committed_certificate_is_accepted(geared):  # about 2 CPU-s
    system, ev = geared
    assert ev["form"] == "cover_n" and len(ev["faces"]) == 4
    verdict = kernel(system, ev)
    assert verdict.status == "ACCEPTED", verdict.reason


def test_the_first_cell_is_accepted_on_its_leaf(geared):
    system, ev = geared
    spec = read_spec(Path(system.spec_path).read_bytes())
    cov, face = CoverN(spec), ev["faces"][0]
    root = box(face["domain"], 1, "domain")
    leaf = next(leaf for leaf, text in leaves(face["tree"], root) if text == "c:0")
    base = {cov.vs[face["axis"]]: fmpq(face["sign"])} | env([cov.vs[1 - face["axis"]]], leaf) | env(spec.body, (0, 0))
    with ctx.workprec(PRECISION):
        check_cell(cov, ev["cells"][0], 0, base, box(ev["s_domain"], 2, "s_domain"))


def _first_leaf(tree, tag):
    return next(i for i, t in enumerate(tree) if isinstance(t, str) and t.startswith(tag))


def _mutations(ev):
    """(what, tampered evidence): each breaks one claim; cell 0 is the first one the kernel checks."""
    out = []

    def edit(what, fn):
        bad = copy.deepcopy(ev)
        fn(bad)
        out.append((what, bad))

    def branch(bad):
        return bad["cells"][0]["branches"][0]

    def move_zero(bad):
        z = branch(bad)["zero"]
        for key in ("lo", "hi"):
            z["box"][key][0] = str(Fraction(z["box"][key][0]) + Fraction(1, 4))
        z["m"][0] = str(Fraction(z["m"][0]) + Fraction(1, 4))

    edit("move the zero box", move_zero)
    edit("drop a cover box of S", lambda bad: bad["cells"][0]["tree"].pop(_first_leaf(bad["cells"][0]["tree"], "p:")))
    edit("a piece claimed inside R'", lambda bad: bad["cells"][0]["tree"].__setitem__(
        _first_leaf(bad["cells"][0]["tree"], "p:"), "r:0"))
    edit("shrink R' to R", lambda bad: branch(bad).__setitem__("concave", copy.deepcopy(branch(bad)["zero"]["box"])))
    edit("a singular congruence P", lambda bad: branch(bad).__setitem__("P", [["1", "1"], ["1", "1"]]))
    edit("Y = 0", lambda bad: branch(bad)["zero"].__setitem__("Y", [["0", "0"], ["0", "0"]]))
    edit("lower the S domain below a turn", lambda bad: bad["s_domain"]["hi"].__setitem__(0, "6"))
    edit("lower the direction side of a face", lambda bad: bad["faces"][0]["domain"]["lo"].__setitem__(0, "-1/2"))

    def swap_signs(bad):
        bad["faces"][0]["sign"], bad["faces"][1]["sign"] = bad["faces"][1]["sign"], bad["faces"][0]["sign"]

    edit("change a face sign", swap_signs)
    edit("drop a face", lambda bad: bad["faces"].pop())
    edit("a cell index past the list", lambda bad: bad["faces"][0]["tree"].__setitem__(
        _first_leaf(bad["faces"][0]["tree"], "c:"), f"c:{len(bad['cells'])}"))
    return out


@pytest.mark.parametrize("index", range(11))
def test_every_tampered_certificate_is_rejected(geared, index):
    system, ev = geared
    what, bad = _mutations(ev)[index]
    verdict = kernel(system, bad)
    assert verdict.status == "REJECTED", what


def _spec_with_c(tmp_path, c):
    text = GEARED.read_text().replace('c = ["(2 + cos(gear)) * cos(heading)", "(2 + cos(gear)) * sin(heading)"]', c)
    assert text != GEARED.read_text()
    path = tmp_path / "systems" / "degenerate.toml"
    path.parent.mkdir()
    path.write_text(text.replace('name = "geared_unicycle"', 'name = "degenerate"'))
    return load_system(path)


FLAT_GEAR = 'c = ["cos(heading)", "sin(heading) * (2 + cos(gear)) / 3"]'


def test_a_maximiser_flat_in_the_gear_fails_its_cell(tmp_path):
    # c_x = cos(heading) ignores the gear: where dphi is parallel to e_x, pi ignores the gear
    model = CoverNModel(_spec_with_c(tmp_path, FLAT_GEAR))
    search = CoverNSearch(model, Deadline(120.0))
    zero = np.zeros(2)
    assert search.cell(np.array([1.0, -2.0 ** -8]), np.array([1.0, 2.0 ** -8]), zero, zero) is None
    assert "degenerate maximiser" in search.failure[1] and "eigenvalues of p D_s^2 p -1, -0" in search.failure[1]


@pytest.mark.slow
def test_a_maximiser_flat_in_the_gear_does_not_prove(tmp_path):
    ev = search_cover_n(_spec_with_c(tmp_path, FLAT_GEAR), None, None, Deadline(600.0))
    assert ev.claim is None and "stuck at face v_" in ev.reason, ev.reason


def _maximisers(w, c, grid=96):
    """Dense grid plus BFGS: the global maximisers of |w . c| over the torus (independent of the engine)."""
    t = np.linspace(0, 2 * math.pi, grid, endpoint=False)
    s1, s2 = np.meshgrid(t, t, indexing="ij")
    values = np.abs(np.tensordot(w, c(s1, s2), 1))
    top = values.max()
    out = []
    for i, j in np.argwhere(values >= top - 0.02 * top):
        res = minimize(lambda x: -abs(w @ c(*x)), np.array([t[i], t[j]]), method="BFGS", options={"gtol": 1e-12})
        x = np.mod(res.x, 2 * math.pi)
        if -res.fun > top - 1e-9 and not any(np.max(np.abs(np.angle(np.exp(1j * (x - y))))) < 1e-5 for y in out):
            out.append(x)
    return out


def _hessian(f, x, h=1e-4):
    e = np.eye(len(x)) * h
    return np.array([[(f(x + a + b) - f(x + a - b) - f(x - a + b) + f(x - a - b)) / (4 * h * h) for b in e] for a in e])


def test_the_certified_zero_boxes_hold_the_maximisers_found_by_scipy(geared):
    """At random directions, scipy's global maximisers of |w . c| have a negative definite pi D^2 pi
    (finite differences) and lie in the zero boxes of the cell that covers w / |w|_inf."""
    system, ev = geared

    def c(s1, s2):
        return np.array([(2 + np.cos(s2)) * np.cos(s1), (2 + np.cos(s2)) * np.sin(s1)])

    rng = np.random.default_rng(7)
    for w in rng.normal(size=(6, 2)):
        w = w / np.linalg.norm(w)
        found = _maximisers(w, c)
        assert len(found) == 2  # heading along +-w in top gear
        v = w / np.max(np.abs(w))
        axis = int(np.argmax(np.abs(w)))
        face = next(f for f in ev["faces"] if f["axis"] == axis and f["sign"] == int(np.sign(w[axis])))
        lo, hi = [float(Fraction(x)) for x in face["domain"]["lo"]], [float(Fraction(x)) for x in face["domain"]["hi"]]
        tree, pos = face["tree"], 0
        t = v[1 - axis]
        while isinstance(tree[pos], int):  # walk the bisection tree to the leaf holding t
            mid = (lo[0] + hi[0]) / 2
            left_size = _subtree_size(tree, pos + 1)
            if t <= mid:
                hi[0], pos = mid, pos + 1
            else:
                lo[0], pos = mid, pos + 1 + left_size
        cell = ev["cells"][int(tree[pos].split(":")[1])]
        for x in found:
            p = float(w @ c(*x))
            assert np.linalg.eigvalsh(np.sign(p) * _hessian(lambda y, w=w: w @ c(*y), x)).max() < -0.99  # -diag(3, 1)
            assert any(all(_in_turns(xi, Fraction(lo_), Fraction(hi_))
                           for xi, lo_, hi_ in zip(x, b["zero"]["box"]["lo"], b["zero"]["box"]["hi"]))
                       for b in cell["branches"]), (w, x)


def _subtree_size(tree, pos):
    """The number of items of the subtree starting at pos (pre-order)."""
    need, end = 1, pos
    while need:
        need += 1 if isinstance(tree[end], int) else -1
        end += 1
    return end - pos


def _in_turns(x: float, lo: Fraction, hi: Fraction, tol: float = 1e-6) -> bool:
    """x, shifted by whole turns, lies in [lo - tol, hi + tol]."""
    y = (x - float(lo) + tol) % (2 * math.pi) + float(lo) - tol
    return float(lo) - tol <= y <= float(hi) + tol
