"""The System of the paper's form (1): s' = u1, b' = c(s, b) delta(u0, u1).

Built from a validated Spec: S (steering coordinates), B = {b : e_j(b) >= 0} (obstacle
entries, or the sphere-world sugar), U = U0 x U1, c, delta, the destination d and the
nest n, and the navigation function of (12),
    phi = gamma / (gamma^k + beta)^(1/k),   beta = prod_j e_j,
with its critical map N = k beta grad(gamma) - gamma grad(beta), whose zeros in B are d
and the critical points of phi, and the log-form gradient
    g = grad log(gamma^k / beta) = k grad(gamma) / gamma - sum_j grad(e_j) / e_j,
a positive multiple of grad(phi) away from d.  All expressions are sympy objects built
by the whitelisted parser; floats never enter them.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property
from pathlib import Path

import sympy

from certify.expr.functions import DIST
from certify.expr.parser import ExprError, Scope, make_function, parse_expression
from certify.spec.errors import SpecError
from certify.spec.faces import check_bounds_faces
from certify.spec.loader import Spec, load_spec, steering_input_names
from certify.spec.periodic import check_c_periodic

# A rational just above 2*pi: root boxes of periodic coordinates are [0, TWO_PI_UP].
TWO_PI_UP = Fraction(6283186, 10**6)


@dataclass(frozen=True)
class Plans:
    """DRIVE asks delta = -drive_gain p / (1 + |p|); STEER and DONE: s' = -gain sin(s - target)/2."""

    drive_gain: Fraction
    projection: str
    steer_gain: Fraction
    nest_gain: Fraction
    drive_u0: sympy.Expr
    drive_u1: sympy.Expr  # dim S = 1: u1(v); dim S >= 2: the first coordinate's, drive_u1s[0]
    drive_u1s: tuple[sympy.Expr, ...] = ()  # u1_i(v), one per steering coordinate (all dims)


@dataclass(frozen=True)
class Automaton:
    align_enter: Fraction
    align_leave: Fraction
    done_phi: Fraction
    nest_tol: Fraction


@dataclass(frozen=True)
class Simulation:
    runs: int
    horizon: Fraction
    seed: int


@dataclass(frozen=True, eq=False)
class System:
    name: str
    description: str
    spec: Spec
    steer_syms: tuple[sympy.Symbol, ...]
    body_syms: tuple[sympy.Symbol, ...]
    u0: sympy.Symbol
    u1: sympy.Symbol  # dim S = 1: the symbol u1; dim S >= 2: u1_syms[0]
    v: sympy.Symbol
    steering_space: str  # "circle" (every steering coordinate an angle; spelled "circle" or "torus") or "interval"
    body_space: str
    steer_box: tuple[tuple[Fraction, Fraction], ...]
    body_box: tuple[tuple[Fraction, Fraction], ...] | None
    body_box_declared: bool
    obstacles: tuple[sympy.Expr, ...]
    obstacle_texts: tuple[str, ...]
    gamma: sympy.Expr
    k: int
    destination: tuple[Fraction, ...]
    nest: tuple[Fraction, ...]
    U0: tuple[Fraction, Fraction]
    U1: tuple[Fraction, Fraction]  # dim S = 1: U1; dim S >= 2: the first coordinate's, U1_box[0]
    c: tuple[sympy.Expr, ...]
    delta: sympy.Expr
    branches: tuple[sympy.Expr, ...] | None  # dim S = 1 hints z_i(b); None when dim S >= 2 (see branch_vectors)
    euler_characteristic: int | None
    plans: Plans
    automaton: Automaton
    simulation: Simulation
    # one entry per steering coordinate, for every dim S (dim S = 1: one-tuples of the fields above)
    u1_syms: tuple[sympy.Symbol, ...] = ()  # the steering inputs in delta: (u1,) or (u1_1, ..., u1_m); s_i' = u1_i
    U1_box: tuple[tuple[Fraction, Fraction], ...] = ()  # U1 = product of these intervals
    branch_vectors: tuple[tuple[sympy.Expr, ...], ...] | None = None  # hints z_i(b) in S, one tuple per branch

    # paths and identity -------------------------------------------------------
    @property
    def spec_path(self) -> str:
        return self.spec.path

    @property
    def spec_sha256(self) -> str:
        return self.spec.sha256

    @property
    def body_coords(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.body_syms)

    @property
    def steer_coords(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.steer_syms)

    @property
    def body_periodic(self) -> tuple[bool, ...]:
        return (self.body_space == "torus",) * len(self.body_syms)

    @property
    def component(self) -> str | None:
        """`[body] component`: "destination" when B is the component of the free space that holds d."""
        return self.spec["body"]["component"]

    @property
    def steer_periodic(self) -> tuple[bool, ...]:
        return (self.steering_space == "circle",) * len(self.steer_syms)

    @cached_property
    def proved(self) -> dict:
        """Evidence of searches that PROVED, by (obligation id, box budget): automaton.progress reuses the zeros of
        navigation.morse.  A search is deterministic given its box budget (the CPU cap only stops it), so a reused
        PROVED result is the one a second search would give, and the kernel re-checks whatever uses it."""
        return {}

    # the navigation function's ingredients ------------------------------------
    @cached_property
    def beta(self) -> sympy.Expr:
        return sympy.Mul(*self.obstacles)

    @cached_property
    def grad_gamma(self) -> tuple[sympy.Expr, ...]:
        return tuple(sympy.diff(self.gamma, b) for b in self.body_syms)

    @cached_property
    def grad_obstacles(self) -> tuple[tuple[sympy.Expr, ...], ...]:
        return tuple(tuple(sympy.diff(e, b) for b in self.body_syms) for e in self.obstacles)

    @cached_property
    def grad_beta(self) -> tuple[sympy.Expr, ...]:
        """grad(beta) = sum_j (prod_{l != j} e_l) grad(e_j)."""
        out = []
        for i in range(len(self.body_syms)):
            terms = []
            for j in range(len(self.obstacles)):
                others = sympy.Mul(*[f for l, f in enumerate(self.obstacles) if l != j])
                terms.append(others * self.grad_obstacles[j][i])
            out.append(sympy.Add(*terms))
        return tuple(out)

    @cached_property
    def critical_map(self) -> tuple[sympy.Expr, ...]:
        """N = k beta grad(gamma) - gamma grad(beta)."""
        k = sympy.Integer(self.k)
        return tuple(k * self.beta * gg - self.gamma * gb for gg, gb in zip(self.grad_gamma, self.grad_beta))

    @cached_property
    def log_gradient(self) -> tuple[sympy.Expr, ...]:
        """g = k grad(gamma)/gamma - sum_j grad(e_j)/e_j."""
        k = sympy.Integer(self.k)
        return tuple(k * gg / self.gamma - sympy.Add(*[ge[i] / e for e, ge in zip(self.obstacles, self.grad_obstacles)])
                     for i, gg in enumerate(self.grad_gamma))

    @cached_property
    def numeric(self):
        """Float evaluation of phi, pi and friends (certify.numerics), compiled once."""
        from certify.numerics import NumericSystem

        return NumericSystem(self)

    def log_phi(self, points):
        return self.numeric.log_phi(points)


def load_system(path: str | Path) -> System:
    """Load, validate and build; raise SpecError on anything off-contract, including a spec the kernel's own
    reader refuses (no certificate of it could ever be checked, so nothing runs: exit 2, not fifteen UNKNOWNs)."""
    spec = load_spec(path)
    system = build_system(spec)
    from certify.kernel.spec import SpecError as KernelSpecError
    from certify.kernel.spec import read_spec

    try:
        read_spec(spec.text.encode("utf-8"))
    except KernelSpecError as exc:
        raise SpecError(spec.path, "", f"the kernel's reader refuses this spec: {exc}") from None
    return system


def build_system(spec: Spec) -> System:
    st, bd = spec["steering"], spec["body"]
    steer_syms = tuple(sympy.Symbol(c, real=True) for c in st["coords"])
    body_syms = tuple(sympy.Symbol(c, real=True) for c in bd["coords"])
    u0, v = (sympy.Symbol(n, real=True) for n in ("u0", "v"))
    u1_syms = tuple(sympy.Symbol(n, real=True) for n in steering_input_names(len(steer_syms)))
    u1 = u1_syms[0]
    constants = {k: sympy.Rational(q.numerator, q.denominator) for k, q in spec.constants.items()}

    functions = {}
    for name, text in spec.functions.items():
        try:
            functions[name] = make_function(name, text, Scope(constants=constants, functions=dict(functions)))
        except ExprError as exc:
            raise spec.error("functions", name, exc.message, text) from None

    def scope(*syms):
        return Scope(symbols={s.name: s for s in syms}, constants=constants, functions=functions)

    def parse(text, table, key, sc):
        try:
            return parse_expression(text, sc)
        except ExprError as exc:
            raise spec.error(table, key, exc.message, text) from None

    q_scope = scope(*steer_syms, *body_syms)
    if spec.sphere_world is not None:
        obstacles, texts = _sphere_world_entries(spec, body_syms)
    else:
        texts = tuple(bd["obstacles"])
        obstacles = tuple(parse(t, "body", f"obstacles[{i}]", q_scope) for i, t in enumerate(texts))
    d = spec["task"]["destination"]
    nav = spec["navigation"]
    if nav["gamma"] is not None:
        gamma = parse(nav["gamma"], "navigation", "gamma", q_scope)
    elif bd["space"] == "plane":
        gamma = sympy.Add(*[(b - _rat(di)) ** 2 for b, di in zip(body_syms, d)])
    else:
        gamma = sympy.Add(*[DIST(b - _rat(di)) for b, di in zip(body_syms, d)])

    dyn = spec["dynamics"]
    c = tuple(parse(t, "dynamics", f"c[{i}]", q_scope) for i, t in enumerate(dyn["c"]))
    delta = parse(dyn["delta"], "dynamics", "delta", scope(u0, *u1_syms))
    branches = branch_vectors = None
    if spec["contact"]["branches"] is not None:
        branch_vectors = tuple(
            tuple(parse(t, "contact", f"branches[{i}]" if isinstance(z, str) else f"branches[{i}][{j}]", scope(*body_syms))
                  for j, t in enumerate((z,) if isinstance(z, str) else z))
            for i, z in enumerate(spec["contact"]["branches"]))
        if not branch_vectors:
            raise spec.error("contact", "branches", "an empty list gives no hints; omit the key instead")
        if len(steer_syms) == 1:
            branches = tuple(z[0] for z in branch_vectors)
    drive = spec["plans.drive"]
    texts_u1 = (drive["u1"],) if isinstance(drive["u1"], str) else drive["u1"]
    drive_u1s = tuple(parse(t, "plans.drive", "u1" if isinstance(drive["u1"], str) else f"u1[{i}]", scope(v))
                      for i, t in enumerate(texts_u1))
    plans = Plans(
        drive_gain=spec["plans"]["drive_gain"], projection=spec["plans"]["projection"],
        steer_gain=spec["plans"]["steer_gain"], nest_gain=spec["plans"]["nest_gain"],
        drive_u0=parse(drive["u0"], "plans.drive", "u0", scope(v)),
        drive_u1=drive_u1s[0], drive_u1s=drive_u1s,
    )
    box_u1 = spec["inputs"]["u1"]
    U1_box = tuple(box_u1) if isinstance(box_u1[0], tuple) else (box_u1,)
    auto = spec["automaton"]
    sim = spec["simulation"]

    steering_space = "interval" if st["space"] == "interval" else "circle"
    if steering_space == "circle":
        steer_box = tuple((Fraction(0), TWO_PI_UP) for _ in steer_syms)
    else:
        steer_box = tuple(st["bounds"])
        for i, (n, (lo, hi)) in enumerate(zip(spec["task"]["nest"], steer_box)):
            if not lo <= n <= hi:
                raise spec.error("task", "nest", f"nest coordinate {i} lies outside the steering bounds [{lo}, {hi}]",
                                 float(n))
    declared = False
    if bd["space"] == "torus":
        body_box = tuple((Fraction(0), TWO_PI_UP) for _ in body_syms)
    elif spec.sphere_world is not None:
        ws = spec.sphere_world.workspace
        r = ws.radius - spec.sphere_world.robot_radius
        body_box = tuple((ci - r, ci + r) for ci in ws.center)
    elif bd["bounds"] is not None:
        body_box, declared = tuple(bd["bounds"]), True
    else:
        body_box = None

    system = System(
        name=spec["system"]["name"], description=spec["system"]["description"], spec=spec,
        steer_syms=steer_syms, body_syms=body_syms, u0=u0, u1=u1, v=v,
        steering_space=steering_space, body_space=bd["space"], steer_box=steer_box, body_box=body_box,
        body_box_declared=declared, obstacles=tuple(obstacles), obstacle_texts=tuple(texts), gamma=gamma,
        k=nav["k"], destination=tuple(d), nest=tuple(spec["task"]["nest"]),
        U0=spec["inputs"]["u0"], U1=U1_box[0], c=c, delta=delta, branches=branches,
        euler_characteristic=nav["euler_characteristic"], plans=plans,
        automaton=Automaton(auto["align_enter"], auto["align_leave"], auto["done_phi"], auto["nest_tol"]),
        simulation=Simulation(sim["runs"], sim["horizon"], sim["seed"]),
        u1_syms=u1_syms, U1_box=U1_box, branch_vectors=branch_vectors,
    )
    _check_destination(system)
    check_bounds_faces(system)
    check_c_periodic(system)
    return system


def _rat(q: Fraction) -> sympy.Rational:
    return sympy.Rational(q.numerator, q.denominator)


def _sphere_world_entries(spec: Spec, body_syms) -> tuple[tuple[sympy.Expr, ...], tuple[str, ...]]:
    """e_0 = (R - rho)^2 - |b - c0|^2, e_i = |b - c_i|^2 - (r_i + rho)^2 (paper 3.2.1, corrected)."""
    sw = spec.sphere_world
    rho = _rat(sw.robot_radius)

    def dist2(center):
        return sympy.Add(*[(b - _rat(ci)) ** 2 for b, ci in zip(body_syms, center)])

    entries = [(_rat(sw.workspace.radius) - rho) ** 2 - dist2(sw.workspace.center)]
    entries += [dist2(d.center) - (_rat(d.radius) + rho) ** 2 for d in sw.disks]
    return tuple(entries), tuple(str(e) for e in entries)


def _check_destination(system: System) -> None:
    """A destination outside the interior of B is a spec error (the obligation re-checks it rigorously).

    Each entry is evaluated with arb balls on its lowered program, never by sympy substitution: an
    entry may be undefined or complex at d (a fractional power of a negative number), and sympy's
    folding of an arbitrary constant is not bounded work.
    """
    from certify.engines.arb_eval import ArbDomainError, run_arb
    from certify.expr.program import LoweringError, Program

    point = list(system.destination)
    shown = [float(q) for q in system.destination]
    for j, e in enumerate(system.obstacles):
        if e.free_symbols - set(system.body_syms):
            continue  # depends on s: structure.decoupled_obstacles is refuted instead
        try:
            ball = run_arb(Program.from_sympy([e], system.body_syms, cse=False), point, prec=128)[0]
        except (ArbDomainError, LoweringError, ArithmeticError, ValueError) as exc:
            raise system.spec.error("task", "destination", f"the obstacle entry {entry_names(system)[j]} is not a real number there "
                                    f"({str(exc)[:80]}); it must be > 0", shown) from None
        if ball > 0:
            continue
        if ball.is_finite() and ball <= 0:
            value = f"{float(ball.mid()):.4g}"
        else:
            value = "not decidedly positive" if ball.is_finite() else "not finite"
            value = f"{value} ({ball.str(5, radius=True)[:60]})"
        raise system.spec.error("task", "destination", f"lies outside the interior of B "
                                f"(the obstacle entry {entry_names(system)[j]} is {value} there; it must be > 0)", shown)


def entry_names(system) -> list[str]:
    """What the spec calls each obstacle entry e_j: the workspace and disks[i] of a sphere world
    (e_0 is the workspace, e_{i+1} the disk disks[i]), else the [body] obstacles[j] expressions."""
    if system.spec.sphere_world is not None:
        return ["workspace"] + [f"disks[{i}]" for i in range(len(system.obstacle_texts) - 1)]
    return [f"obstacles[{j}]" for j in range(len(system.obstacle_texts))]
