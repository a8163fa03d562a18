"""automaton.progress: certified bounds N (mode switches) and T (time) for the closed loop as the spec configures it.

Notation: N = k beta grad(gamma) - gamma grad(beta), W = gamma^k + beta; on a leaf f(s, b) = N(b) . c(s, b) / F(b),
F the product of the e_j within a factor 4 on the leaf (each > 0 there; progress_leaves states the forms, F = 1 when
none is, and f = g . c = pi_log when all are).  In int B with gamma > 0, pi = F f / (k W^(1 + 1/k)) and pi_log =
N . c / (gamma beta): positive multiples of f, so the alignment is a(s, b) = |f(s, b)| / P(b), P(b) = max_s |f(s, b)|
whatever the positive factor.  A "d:i" leaf has P >= |f(s_i, b)| >= P_lo > 0 (probe s_i).

- Rate: DRIVE sets delta = v = -drive_gain p / (1 + |p|) (plan.drive.realizes re-derived here), so with
  a >= align_leave = lam: |pi| >= X_phi and |pi_log| >= X_log from |f| >= lam P_lo, so -d/dt phi = gain |pi| |p| /
  (1 + |p|) >= gain X_phi X_p / (1 + X_p) and d/dt y >= gain X_log X_p / (1 + X_p), X_p the bound of the projection's
  p (pi_log for "log", pi for "phi"), every quantity bounded over the leaf and B (each e_j >= 0).
- Drift: |d/dt a| <= (sum_a |f_sa| |u1_a(v)| + 2 sum_i |f_bi| |c_i| |v|) / P_lo (s over S, s_a' = u1_a(v) the
  DRIVE inputs of [plans.drive], a < m = dim S; P is a max over s, Lipschitz in b), |v| <= gain p_hi / (1 + p_hi)
  with p_hi >= |p| over S and the leaf (slow where pi is small, near saddles).
- STEER (b fixed) steers to z_mu(b) in C_phi(b), a maximiser z of |f(., b)| over the torus S (paper 4.1.2):
  grad_s f(z) = 0, so a(z + w) >= 1 - K |w|^2 / 2 with K >= max over S x leaf of the infinity norm of f's s-Hessian
  (>= its spectral norm) over P_lo, and |w|^2 <= m max_a w_a^2: a >= align_enter once every |w_a| <= w_enter,
  K m w_enter^2 <= 2 (1 - align_enter).  Each coordinate turns by w_a' = sat_a(-(gain/2) sin w_a), |w_a| never
  rising, which takes at most (2 / gain) log(1 / (tan(theta / 2) tan(w1 / 2))) + pi / cap from |w_a0| <= pi - theta
  to |w1| (cap = min(-lo_a, hi_a) of U1's a-th interval; the least over a bounds them all); DONE likewise to
  sin^2(w_a / 2) <= nest_tol / m, so sum_a DIST(w_a) <= nest_tol.
- Count: the phi bands [l_i, l_i+1] (l_0 = done_phi, the last phi_top) each carry a coordinate x_i: phi itself
  (width w_i = l_i+1 - l_i, the leaf's rate r of -d/dt phi) or y = log(beta / gamma^k) (phi^k = 1 / (1 + e^y), so the
  band is y in [y(l_i+1), y(l_i)], width w_i >= log(psi(l_i) / psi(l_i+1)) with psi(l) = 1 / l^k - 1, l_i+1 < 1, and
  the leaf's rate r_y of d/dt y).  Band i has rate r_i, drift L_i and slope rho_i >= L / r in its coordinate on every
  leaf meeting it.  Along DRIVE |da/dx_i| <= L / r of the current leaf, so a complete DRIVE phase (a falls by
  gap = align_enter - align_leave, ending in STEER) inside band i moves x_i by >= gap / rho_i (it lasts >= gap / L_i);
  DRIVE spends at most w_i / r_i in band i, and phi never rises (y never falls), so at most one phase crosses each
  inner edge: m = sum_i floor(w_i rho_i / gap) + (bands - 1) complete phases, N = 2 m + 2 switches,
  T = sum_i w_i / r_i + (m + 1) T_steer + T_done.  (Where gamma^k >> beta phi is flat, 1 - phi ~ beta / (k gamma^k),
  and the rate of phi is as small as 1 - phi; the rate of y is not: there the y bands keep N and T small.)

E is the union of the boxes of the listed zeros (Krawczyk re-checked: one critical point each, of index >= 1,
never a minimum) grown by eta.  The claim: from every (s, b), b in B outside E with phi(b) <= phi_top, the
automaton reaches DONE's goal or enters E after at most N switches and within time T, unless a STEER or DONE phase
starts with some steering coordinate s_a within theta of the antipode of its target's.

The exception at the top (phi_top < 1; phi_top = 1 is none): STEER and DONE fix b (decoupled, re-checked) and DRIVE
gives d/dt phi = pi delta(v) = -gain pi p / (1 + |p|) <= 0 (p = pi or pi_log, of the sign of pi), so phi never rises
and {phi <= phi_top} is invariant: a run from there never meets an "h" leaf (phi^k > phi_top^k on all of it, from the
lower bound of gamma^k / (gamma^k + beta)), and a drive leaf is held to the bands only where its phi range meets
them.  Where two e_j vanish together (a corner of B) beta and grad beta vanish, so N = 0 with phi = 1: no rate r > 0
holds next to phi = 1 there, and the search lowers phi_top below 1 (it reports the corner).

With `[body] component = "destination"` the tree may also hold "c" leaves (other components of the free space):
certify.kernel.component checks that no other leaf meets one and that d lies in a leaf other than "o:j" and "c",
so the union of the remaining leaves' free points is a union of components holding B, and every bound above is
re-derived on all of it (a claim over B, exactly as in navigation).  Without the key a "c" leaf is rejected.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from fractions import Fraction

from certify.kernel.balls import DomainError, Tape
from certify.kernel.boxes import CertError, box, evidence, integer, leaves, rational
from certify.kernel.calculus import add, call, div, mul, num
from certify.kernel.component import check_component
from certify.kernel.domain import c_not_periodic_in, check_domain, headings_periodic, inside_translate, point_in_box
from certify.kernel.exact import decoupled, saturation_keeps_sign, zero_in_u0
from certify.kernel.navigation import _read_zero, check_zero, navigation_field
from certify.kernel.plans import _realizes
from certify.kernel.progress_leaves import BITS, Leaves, _hi, outward

__all__ = ["BITS", "Leaves", "check_progress", "hint_condition", "outward", "progress_bounds",
           "rotation_bound", "stated_dynamics", "steer_done_times", "thresholds"]

DEFAULTS = {"align_enter": Fraction(99, 100), "align_leave": Fraction(9, 10), "done_phi": Fraction(1, 1000),
            "nest_tol": Fraction(1, 10000)}
MAX_BANDS, MAX_PROBES = 256, 1024
PROVED_KEYS = {"domain", "tree", "probes", "zeros", "eta", "pieces", "bands", "rates", "drifts", "slopes", "w_enter",
               "theta", "steer_time", "done_time", "N", "T", "phi_top", "coords"}
MAX_N = 2 ** 62  # the format's bound on N
COORDS = ("phi", "log")  # a band's coordinate: phi, or y = log(beta / gamma^k)


def thresholds(spec) -> dict[str, Fraction]:
    """[automaton] align_enter, align_leave, done_phi, nest_tol, exact (the loader's defaults when absent)."""
    table = spec.toml.get("automaton", {})
    out = {}
    for key, default in DEFAULTS.items():
        value = table.get(key, default) if isinstance(table, dict) else None
        if not (type(value) is int or isinstance(value, Fraction)):
            raise CertError("automaton", f"[automaton] {key} = {value!r:.40} is not an exact number")
        out[key] = Fraction(value)
    if not (0 < out["align_leave"] < out["align_enter"] <= 1 and 0 < out["done_phi"] < 1 and 0 < out["nest_tol"] < 1):
        raise CertError("automaton", "[automaton] needs 0 < align_leave < align_enter <= 1, 0 < done_phi < 1, "
                        "0 < nest_tol < 1")
    return out


def rotation_bound(gain: Fraction, cap: Fraction, theta: Fraction, tan_half_target) -> Fraction:
    """An upper bound of the time w' = sat(-(gain/2) sin w) (|w'| capped at >= cap) takes from |w0| <= pi - theta to
    |w| <= w1, tan(w1 / 2) = tan_half_target (a node): (2 / gain) log(1 / (tan(theta/2) tan(w1/2))) + pi / cap."""
    t = add(mul(num(2 / gain), call("log", div(num(1), mul(call("tan", num(theta / 2)), tan_half_target)))),
            div(("pi",), num(cap)))
    return _hi(Tape([t], ()).run({})[0])


def band_width(lo: Fraction, hi: Fraction, coord: str, k: int) -> Fraction:
    """An upper bound of the width of the band lo <= phi <= hi in its coordinate: hi - lo for phi; for y =
    log(beta / gamma^k), log(psi(lo) / psi(hi)) with psi(l) = 1 / l^k - 1 (needs 0 < lo < hi < 1)."""
    if coord == "phi":
        return hi - lo
    if not 0 < lo < hi < 1:
        raise CertError("progress", f"a log band needs 0 < lo < hi < 1 (the band [{lo}, {hi}])")
    p_lo, p_hi = lo ** k, hi ** k
    ratio = (1 - p_lo) * p_hi / (p_lo * (1 - p_hi))
    return _hi(Tape([call("log", num(ratio))], ()).run({})[0])


def meeting(powers, lower: Fraction, upper: Fraction) -> range:
    """The bands i (between powers[i] and powers[i + 1], rising) that meet [lower, upper]: exactly those with
    powers[i] <= upper and powers[i + 1] >= lower."""
    return range(max(bisect_left(powers, lower) - 1, 0), min(bisect_right(powers, upper), len(powers) - 1))


def progress_bounds(widths, rates, slopes, gap: Fraction, steer: Fraction, done: Fraction) -> tuple[int, int, Fraction]:
    """(m, N, T) from the bands' widths (each in the band's coordinate), rates and slopes: m complete DRIVE phases,
    N = 2 m + 2 switches, T the time (exact)."""
    m = len(rates) - 1
    t_drive = Fraction(0)
    for w, r, rho in zip(widths, rates, slopes):
        m += int(w * rho // gap)
        t_drive += w / r
    return m, 2 * m + 2, t_drive + (m + 1) * steer + done


def top_text(phi_top: Fraction) -> str:
    """"" when phi_top = 1 (no exception), else "with phi <= 0.9921875 " (exact: a dyadic phi_top prints exactly)."""
    if phi_top == 1:
        return ""
    shown = repr(float(phi_top))
    return f"with phi <= {shown if Fraction(shown) == phi_top else phi_top} "


def stated_dynamics(spec) -> None:
    """The dynamics the claim is stated for (CertError otherwise; the search asks first, to say why): S a torus of
    headings and c visibly 2 pi-periodic in every steering coordinate (and in every body coordinate on a torus B),
    since the STEER argument needs grad_s f = 0 at a maximiser of |f(., b)| over S and every bound over [0, 2 pi]^m
    (and over B's root box) must hold at the points a run reaches (calculus.periodic, syntactic); every interval of U1
    a neighbourhood of 0 (saturation keeps the sign of STEER and DONE); u0 = 0 an input that fixes b."""
    if spec.steering_bounds is not None:
        raise CertError("progress", "the STEER bound needs a circle of headings (an interval S is not handled)")
    why = ("the bounds over one turn do not hold where a run goes (and a maximiser of |pi(., b)| at the seam need not "
           "be critical)")
    headings_periodic(spec, "domain", why)
    name = c_not_periodic_in(spec, spec.body) if spec.periodic else None
    if name is not None:
        raise CertError("domain", f"c is not visibly 2*pi-periodic in {name}: {why}")
    saturation_keeps_sign(spec)
    if not zero_in_u0(spec):
        raise CertError("decoupled", f"0 is not in U0 = [{spec.u0[0]}, {spec.u0[1]}]: u0 = 0 (STEER, DONE) is not an input")
    if not decoupled(spec):
        raise CertError("decoupled", "delta(0, u1) does not enclose exactly to 0 over U1: STEER and DONE move b")


def steer_done_times(spec, th, w_enter: Fraction, theta: Fraction) -> tuple[Fraction, Fraction]:
    """Upper bounds of a STEER phase (every |w_a| from <= pi - theta to <= w_enter) and of DONE (every sin^2(w_a / 2)
    to <= nest_tol / m, so sum_a DIST(w_a) <= nest_tol): the coordinates turn at once, each at least as fast as at
    the least cap min(-lo_a, hi_a) of U1, so the scalar bound with that cap holds for all of them."""
    cap = min(min(-lo, hi) for lo, hi in spec.u1_box)
    steer = rotation_bound(spec.gain("steer_gain"), cap, theta, call("tan", num(w_enter / 2)))
    tol = th["nest_tol"] / len(spec.steering)
    return steer, rotation_bound(spec.gain("nest_gain"), cap, theta, call("sqrt", num(tol / (1 - tol))))


def _probe(raw, dim_s: int, i: int) -> tuple[Fraction, ...]:
    """probes[i]: a rational (dim S = 1) or a list of dim S rationals, a point of S."""
    if dim_s == 1:  # one encoding only: a rational
        return (rational(raw, f"probes[{i}]"),)
    if not isinstance(raw, list) or len(raw) != dim_s:
        raise CertError("format", f"probes[{i}]: expected a list of {dim_s} rationals (a point of S)")
    return tuple(rational(x, f"probes[{i}][{a}]") for a, x in enumerate(raw))


def _numbers(ev, key: str, count: int) -> list[Fraction]:
    raw = ev[key]
    if not isinstance(raw, list) or len(raw) != count:
        raise CertError("format", f"{key}: expected a list of {count} rationals")
    return [rational(x, f"{key}[{i}]") for i, x in enumerate(raw)]


def check_progress(cert: dict, spec) -> str:
    """automaton.progress PROVED: the tree over B ("o:j" outside, "e:i" inside E_i, "g" phi <= done_phi, "h" phi > phi_top,
    "d:i" a drive leaf with probe i, "c" another component with `[body] component`), the bands from done_phi to
    phi_top, their rates and drifts dominated, w_enter, the STEER/DONE times, N and T."""
    ev = evidence(cert, PROVED_KEYS)
    stated_dynamics(spec)
    th = thresholds(spec)
    gap, n, dim_s = th["align_enter"] - th["align_leave"], len(spec.body), len(spec.steering)
    _realizes(spec, ev["pieces"])  # delta(u0(v), u1(v)) = v and u(v) in U for |v| <= drive_gain
    eta = rational(ev["eta"], "eta")
    if not isinstance(ev["zeros"], list) or len(ev["zeros"]) > 256 or not isinstance(ev["probes"], list) or not (
            1 <= len(ev["probes"]) <= MAX_PROBES):
        raise CertError("format", f"zeros: at most 256; probes: 1 to {MAX_PROBES} points of S")
    probes = [_probe(x, dim_s, i) for i, x in enumerate(ev["probes"])]
    zeros = [_read_zero(raw, q, n) for q, raw in enumerate(ev["zeros"])]
    field = navigation_field(spec)
    grown = []
    for q, z in enumerate(zeros):
        _, positive = check_zero(field, spec, z, q)
        if z.index == 0 or not positive or point_in_box(spec, z.box, spec.destination) != "no":
            raise CertError("progress", f"zeros[{q}] is a minimum or may hold d: E may only hold critical points "
                            "of index >= 1 (a spurious minimum can trap the automaton)")
        grown.append(tuple((lo - eta, hi + eta) for lo, hi in z.box))
    if eta <= 0:
        raise CertError("progress", "eta must be > 0")
    if not isinstance(ev["bands"], list) or not 2 <= len(ev["bands"]) <= MAX_BANDS + 1:
        raise CertError("format", f"bands: expected 2 to {MAX_BANDS + 1} edges")
    phi_top = rational(ev["phi_top"], "phi_top")
    if not th["done_phi"] < phi_top <= 1:
        raise CertError("progress", f"phi_top = {phi_top} is not in (done_phi, 1]")
    edges = [rational(x, f"bands[{i}]") for i, x in enumerate(ev["bands"])]
    if edges[0] != th["done_phi"] or edges[-1] != phi_top or any(a >= b for a, b in zip(edges, edges[1:])):
        raise CertError("progress", "bands must rise strictly from done_phi to phi_top")
    rates, drifts, slopes = (_numbers(ev, key, len(edges) - 1) for key in ("rates", "drifts", "slopes"))
    coords = ev["coords"]
    if not isinstance(coords, list) or len(coords) != len(edges) - 1 or any(c not in COORDS for c in coords):
        raise CertError("format", f"coords: expected a list of {len(edges) - 1} of {COORDS}")
    widths = [band_width(lo, hi, c, spec.k) for lo, hi, c in zip(edges, edges[1:], coords)]
    if any(r <= 0 for r in rates) or any(x < 0 for x in drifts + slopes):
        raise CertError("progress", "every band rate must be > 0, every drift and slope >= 0")
    root = box(ev["domain"], n, "domain")
    check_domain(spec, root)
    rebuilt = leaves(ev["tree"], root, "oed|gh" + ("c" if spec.component else ""))
    tool = Leaves(spec, th["align_leave"])
    powers = [e ** spec.k for e in edges]
    curvature = Fraction(0)
    for pos, (leaf, kind, idx) in enumerate(rebuilt):
        try:
            if kind == "o":
                # the first e_j certified < 0 over all entries (the search's own test, so the same fallback)
                if not (idx < len(spec.entries) and tool.outside(leaf) == idx):
                    raise CertError("tree", f"e_{idx} is not certified < 0")
            elif kind == "e":
                if not (idx < len(grown) and inside_translate(leaf, grown[idx], spec.periodic)):
                    raise CertError("tree", f"not inside E_{idx} (zeros[{idx}].box grown by eta)")
            elif kind == "c":
                continue  # another component of the free space: check_component below
            elif kind == "g":
                if not tool.phik(leaf)[1] <= powers[0]:
                    raise CertError("tree", "phi <= done_phi is not certified")
            elif kind == "h":
                if not tool.phik(leaf)[0] > powers[-1]:
                    raise CertError("tree", f"phi > phi_top = {phi_top} is not certified")
            else:
                if idx >= len(probes):
                    raise CertError("tree", f"no probe {idx}")
                rate_phi, drift, k_leaf, lower, upper, _, _, rate_y = tool.drive(leaf, probes[idx])
                curvature = max(curvature, k_leaf)
                for i in meeting(powers, lower, upper):
                    rate = rate_phi if coords[i] == "phi" else rate_y
                    if rates[i] > rate or drifts[i] < drift or slopes[i] * rate < drift:
                        raise CertError("progress", f"band {i} ({coords[i]}): rate {rates[i]} > {float(rate):.6g}, "
                                        f"drift {drifts[i]} < {float(drift):.6g} or slope {slopes[i]} < L / r "
                                        "re-derived on this leaf")
        except CertError as err:
            raise CertError(err.rule, f"leaf {pos} ({kind}{'' if idx is None else f':{idx}'}): {err}") from None
        except DomainError as err:
            raise CertError("tree", f"leaf {pos}: domain error: {err}") from None
    if spec.component:
        check_component(spec, [(leaf, kind) for leaf, kind, _ in rebuilt], root)
    w_enter, theta = rational(ev["w_enter"], "w_enter"), rational(ev["theta"], "theta")
    if not (0 < w_enter < 1 and 0 < theta < 1 and curvature * dim_s * w_enter ** 2 <= 2 * (1 - th["align_enter"])):
        raise CertError("progress", f"w_enter = {w_enter} fails 1 - K m w^2 / 2 >= align_enter (m = dim S = {dim_s}) "
                        f"with the re-derived K = {float(curvature):.6g} (or w_enter, theta not in (0, 1))")
    steer, done = steer_done_times(spec, th, w_enter, theta)
    claimed = rational(ev["steer_time"], "steer_time"), rational(ev["done_time"], "done_time")
    if claimed[0] < steer or claimed[1] < done:
        raise CertError("progress", f"steer_time or done_time below the re-derived bounds {float(steer):.6g}, "
                        f"{float(done):.6g}")
    _, big_n, big_t = progress_bounds(widths, rates, slopes, gap, claimed[0], claimed[1])
    N = integer(ev["N"], 0, MAX_N, "N")
    T = rational(ev["T"], "T")
    if N < big_n or T < big_t:
        raise CertError("progress", f"N = {N}, T = {float(T):.6g} below the bounds {big_n}, {float(big_t):.6g} "
                        "that follow from the bands")
    return (f"N = {N} switches, T = {float(T):.6g} from every start {top_text(phi_top)}outside E (eta = {eta}, {len(zeros)} critical "
            f"points) unless a STEER/DONE phase starts {'' if dim_s == 1 else 'with a coordinate '}within theta = {theta} of "
            f"its antipode; {rate_text(rates, coords)}, "
            f"L = {float(max(drifts)):.4g}, {len(rebuilt)} leaves{hint_condition(spec)}")


def hint_condition(spec) -> str:
    """The condition the claim carries when the spec names [contact] branches: the automaton then steers to the best
    of them and measures its alignment against it, and the argument above needs that to be a maximiser of |pi(., b)|
    over S, which contact.smooth_cover's branch form proves (not re-derived here: a whole cover per b)."""
    if not spec.branch_vectors():
        return ""
    return ("; STEER's targets are the spec's [contact] branches: the bounds hold where the best of them is a "
            "maximiser of |pi(., b)| over S, which contact.smooth_cover proves")


def rate_text(rates, coords) -> str:
    """"r = 0.0123" (the least rate of the phi bands) and "r_y = 0.5" (of the log bands), those present."""
    parts = []
    for coord, name in (("phi", "r"), ("log", "r_y")):
        mine = [r for r, c in zip(rates, coords) if c == coord]
        if mine:
            parts.append(f"{name} = {float(min(mine)):.4g}")
    return ", ".join(parts)
