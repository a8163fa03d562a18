"""The kernel's own reading of a spec file (numbers exact as written): e_j, gamma, k, d, U, delta, c, chi(B)."""

from __future__ import annotations

import hashlib
import re
import tomllib
from dataclasses import dataclass
from fractions import Fraction

from certify.kernel.boxes import CertError
from certify.kernel.calculus import add, call, num, power, sub
from certify.kernel.expr import ExprError, Node, parse

_NAME = re.compile(r"[A-Za-z_][A-Za-z_0-9]*")


class SpecError(ValueError):
    """A spec the kernel cannot read; no certificate about it is accepted."""


@dataclass(frozen=True)
class SphereWorld:
    """Workspace disk (center, radius), disks [(center, radius)], robot radius rho."""

    center: tuple[Fraction, ...]
    radius: Fraction
    disks: tuple[tuple[tuple[Fraction, ...], Fraction], ...]
    robot_radius: Fraction


@dataclass(frozen=True)
class KernelSpec:
    """A spec as the kernel reads it; `toml` is the whole file (numbers exact)."""

    name: str
    sha256: str
    constants: dict
    functions: dict
    steering: tuple[str, ...]
    steering_space: str  # "circle" (every coordinate an angle: spelled "circle" or "torus") or "interval"
    steering_bounds: tuple[tuple[Fraction, Fraction], ...] | None  # S for an "interval" space, None on a circle
    body: tuple[str, ...]
    body_space: str
    entries: tuple[Node, ...]
    sphere_world: SphereWorld | None
    bounds: tuple[tuple[Fraction, Fraction], ...] | None
    gamma: Node
    k: int
    destination: tuple[Fraction, ...]
    nest: tuple[Fraction, ...]
    u0: tuple[Fraction, Fraction]
    u1_box: tuple[tuple[Fraction, Fraction], ...]  # U1 = the product of one interval per steering coordinate
    c: tuple[Node, ...]
    delta: Node
    chi: int | None
    toml: dict
    component: str | None = None  # "destination": B is the component of the free space that holds d

    @property
    def periodic(self) -> bool:
        return self.body_space == "torus"

    @property
    def u1(self) -> tuple[Fraction, Fraction]:
        """U1 = [lo, hi] of a claim stated for one steering coordinate (CertError when dim S >= 2)."""
        self.steering_coordinate()
        return self.u1_box[0]

    @property
    def inputs(self) -> tuple[str, ...]:
        """The names of delta's inputs: u0, then u1 (dim S = 1) or u1_1, ..., u1_m (s_i' = u1_i)."""
        return ("u0",) + steering_inputs(len(self.steering))

    def parse(self, text: str, variables, where: str = "expression") -> Node:
        """Another of the spec's expressions, with its constants and functions (CertError if unreadable)."""
        try:
            return parse(text, set(variables), self.constants, self.functions)
        except ExprError as err:
            raise CertError("spec", f"{where}: {err}") from None

    def in_steering(self, values) -> bool:
        """Every (lo, hi) range (or rational point) of steering values lies in S (always on a circle)."""
        if self.steering_bounds is None:
            return True
        return all(lo <= v_lo and v_hi <= hi for (lo, hi), (v_lo, v_hi) in zip(
            self.steering_bounds, ((v, v) if not isinstance(v, tuple) else v for v in values)))

    def steering_coordinate(self) -> str:
        if len(self.steering) != 1:
            raise CertError("spec", f"the claim is stated for one steering coordinate, the spec has {len(self.steering)}")
        return self.steering[0]

    def plans(self) -> dict:
        table = self.toml.get("plans", {})
        if not isinstance(table, dict):
            raise CertError("plans", "[plans] is not a table")
        return table

    def gain(self, key: str) -> Fraction:
        """[plans] key, exact, > 0 (default 1)."""
        value = self.plans().get(key, 1)
        if not (type(value) is int or isinstance(value, Fraction)) or value <= 0:
            raise CertError("plans", f"[plans] {key} = {value!r:.40} is not an exact number > 0")
        return Fraction(value)

    def branches(self) -> tuple[Node, ...]:
        """The [contact] branches z_i(b) of one steering coordinate (empty when absent)."""
        self.steering_coordinate()
        return tuple(z[0] for z in self.branch_vectors())

    def branch_vectors(self) -> tuple[tuple[Node, ...], ...]:
        """The [contact] branches z_i(b) in S, one expression per steering coordinate each (empty when absent):
        a list of expressions when dim S = 1, a list of lists of dim S expressions (or, when dim S = 1, of one)."""
        table = self.toml.get("contact", {})
        texts = table.get("branches", []) if isinstance(table, dict) else None
        ns = len(self.steering)
        if not isinstance(texts, list):
            raise CertError("contact", f"[contact] branches = {_shown(texts)} is not a list")
        out: list[tuple[Node, ...]] = []
        for z in texts:
            parts = [z] if isinstance(z, str) and ns == 1 else z
            if not isinstance(parts, list) or len(parts) != ns or not all(isinstance(t, str) for t in parts):
                raise CertError("contact", f"[contact] branches[{len(out)}] = {_shown(z)} is not {ns} expression(s), "
                                "one per steering coordinate")
            out.append(tuple(self.parse(t, self.body, "[contact] branches") for t in parts))
        return tuple(out)

    def drive_inputs(self) -> tuple[Node, tuple[Node, ...]]:
        """[plans.drive]: u0(v) and the steering inputs u1_i(v), one per steering coordinate (a string when
        dim S = 1, a list of dim S strings otherwise; a one-element list also when dim S = 1)."""
        drive, ns = self.plans().get("drive"), len(self.steering)
        if not isinstance(drive, dict) or not isinstance(drive.get("u0"), str):
            raise CertError("plans", "[plans.drive] u0 must be an expression in v")
        u1 = drive.get("u1")
        parts = [u1] if isinstance(u1, str) and ns == 1 else u1
        if not isinstance(parts, list) or len(parts) != ns or not all(isinstance(t, str) for t in parts):
            raise CertError("plans", f"[plans.drive] u1 = {_shown(u1)} is not {ns} expression(s) in v, one per "
                            "steering coordinate")
        return (self.parse(drive["u0"], {"v"}, "[plans.drive] u0"),
                tuple(self.parse(t, {"v"}, "[plans.drive] u1") for t in parts))


def steering_inputs(ns: int) -> tuple[str, ...]:
    """u1 when dim S = 1, else u1_1, ..., u1_m: the input u1_i drives s_i (s_i' = u1_i)."""
    return ("u1",) if ns == 1 else tuple(f"u1_{i + 1}" for i in range(ns))


def _shown(value) -> str:
    """A spec value as written (numbers exact, e.g. 1/2), cut at 60 characters."""
    def show(v):
        return "[" + ", ".join(show(x) for x in v) + "]" if isinstance(v, list) else repr(v) if isinstance(v, str) \
            else str(v)
    text = show(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _input_box(value, ns: int) -> tuple[tuple[Fraction, Fraction], ...]:
    """[inputs] u1: [lo, hi] when dim S = 1, or one [lo, hi] per steering coordinate (a list holding any list);
    lo < hi in each."""
    if isinstance(value, list) and value and any(isinstance(v, list) for v in value):
        if len(value) != ns:
            raise SpecError(f"[inputs] u1 = {_shown(value)}: expected one [lo, hi] per steering coordinate ({ns}), "
                            f"got {len(value)}")
        return tuple(_interval(v, f"[inputs] u1[{i}]", strict=True) for i, v in enumerate(value))
    if ns != 1:
        raise SpecError(f"[inputs] u1 = {_shown(value)}: expected [[lo, hi], ...], one per steering coordinate ({ns})")
    return (_interval(value, "[inputs] u1", strict=True),)


def _table(doc: dict, name: str, required: bool = True) -> dict:
    value = doc.get(name, None if required else {})
    if not isinstance(value, dict):
        raise SpecError(f"[{name}] is missing or not a table")
    return value


def _number(value, where: str) -> Fraction:
    if type(value) is int or isinstance(value, Fraction):
        return Fraction(value)
    raise SpecError(f"{where} = {_shown(value)}: expected a number")


def _numbers(value, where: str, n: int | None = None) -> tuple[Fraction, ...]:
    if not isinstance(value, list) or (n is not None and len(value) != n):
        raise SpecError(f"{where} = {_shown(value)}: expected a list of {n if n is not None else ''} numbers"
                        .replace("  ", " "))
    return tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(value))


def _names(value, where: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not value or not all(isinstance(v, str) and _NAME.fullmatch(v) for v in value):
        raise SpecError(f"{where}: expected a non-empty list of names")
    if len(set(value)) != len(value):
        raise SpecError(f"{where}: repeated name")
    return tuple(value)


def _interval(value, where: str, strict: bool = False) -> tuple[Fraction, Fraction]:
    lo, hi = _numbers(value, where, 2)
    if lo > hi or (strict and lo == hi):
        raise SpecError(f"{where} = [{lo}, {hi}]: {'empty interval' if lo > hi else 'needs lo < hi'}")
    return lo, hi


def _expr(text, where: str, variables, constants, functions) -> Node:
    try:
        return parse(text, set(variables), constants, functions)
    except ExprError as err:
        raise SpecError(f"{where}: {err}") from None


class _NonFinite(str):
    """A nan or inf in the TOML text; read_spec refuses the spec naming its key, so none escapes the reader."""


def _refuse_non_finite(value, where: str, depth: int = 0) -> None:
    """Refuse the first nan/inf, named as `[table] key[i]` (`[body] sphere_world.workspace.radius`)."""
    if isinstance(value, _NonFinite):
        raise SpecError(f"{where} = {str(value)[:40]}: non-finite number")
    if isinstance(value, dict):
        for key, item in value.items():
            _refuse_non_finite(item, f"[{key}]" if depth == 0 else f"{where} {key}" if depth == 1 else f"{where}.{key}",
                               depth + 1)
    elif isinstance(value, list):
        for i, item in enumerate(value):
            _refuse_non_finite(item, f"{where}[{i}]", depth + 1)


_EXPONENT = re.compile(r"[eE]([+-]?[0-9_]+)$")


def number_text_problem(text: str) -> str | None:
    """Why a TOML float's text is not read (longer than 400 characters, or an exponent beyond 400), else None:
    Fraction("1e-99999999") builds 10^99999999, so length and exponent are bounded before converting."""
    exponent = _EXPONENT.search(text)
    if len(text) > 400 or (exponent and abs(int(exponent.group(1).replace("_", ""))) > 400):
        return f"number {text[:40]!r} is too long or its exponent exceeds 400"
    return None


def _float(text: str) -> Fraction | str:
    problem = number_text_problem(text)
    if problem:
        raise SpecError(problem)
    try:
        return Fraction(text.replace("_", ""))
    except ValueError:
        return _NonFinite(text)  # refused by read_spec with the key that holds it


def _sum(terms) -> Node:
    out: Node | None = None
    for term in terms:
        out = term if out is None else add(out, term)
    if out is None:
        raise SpecError("an empty sum (no body coordinates)")
    return out


def _squared_distance(coords, point) -> Node:
    return _sum(power(sub(("var", name), num(p)), num(2)) for name, p in zip(coords, point))


def _sphere_world(table: dict, n: int) -> SphereWorld:
    ws, disks = table.get("workspace"), []
    if not isinstance(ws, dict):
        raise SpecError("[body.sphere_world] workspace: expected {center, radius}")
    for i, disk in enumerate(table.get("disks", [])):
        if not isinstance(disk, dict):
            raise SpecError(f"[body.sphere_world] disks[{i}]: expected {{center, radius}}")
        disks.append((_numbers(disk.get("center"), f"[body.sphere_world] disks[{i}].center", n),
                      _number(disk.get("radius"), f"[body.sphere_world] disks[{i}].radius")))
    rho = _number(table.get("robot_radius", 0), "[body.sphere_world] robot_radius")
    world = SphereWorld(_numbers(ws.get("center"), "[body.sphere_world] workspace.center", n),
                        _number(ws.get("radius"), "[body.sphere_world] workspace.radius"),
                        tuple(disks), rho)
    if world.radius - rho <= 0 or rho < 0 or any(r + rho <= 0 for _, r in disks):
        raise SpecError(f"[body.sphere_world]: radii (workspace {world.radius}, disks {[str(r) for _, r in disks]}, "
                        f"robot_radius {rho}) must stay positive after the robot radius")
    return world


def _squared(u, v) -> Fraction:
    return sum(((a - b) ** 2 for a, b in zip(u, v)), Fraction(0))


def sphere_chi(world: SphereWorld) -> int | None:
    """chi(B) = 1 + (-1)^(n-1) M (a ball in R^n with M disjoint ball-shaped holes: 1 - M in the plane,
    1 + M in R^3) when the dilated disks lie strictly inside the shrunk workspace and are pairwise
    disjoint (decided exactly on squared distances); None (unknown) otherwise."""
    rho, reach = world.robot_radius, world.radius - world.robot_radius
    for i, (center, r) in enumerate(world.disks):
        if reach - r - rho <= 0 or _squared(center, world.center) >= (reach - r - rho) ** 2:
            return None
        if any(_squared(center, other) <= (r + s + 2 * rho) ** 2 for other, s in world.disks[:i]):
            return None
    return 1 + (-1) ** (len(world.center) - 1) * len(world.disks)


def sphere_entries(world: SphereWorld, coords) -> tuple[Node, ...]:
    """e_0 = (R - rho)^2 - |b - c0|^2, e_i = |b - c_i|^2 - (r_i + rho)^2."""
    rho = world.robot_radius
    return (sub(num((world.radius - rho) ** 2), _squared_distance(coords, world.center)),) + tuple(
        sub(_squared_distance(coords, center), num((radius + rho) ** 2)) for center, radius in world.disks)


def read_spec(data: bytes) -> KernelSpec:
    """Read spec bytes (UTF-8 TOML); raise SpecError for anything the kernel cannot use."""
    try:
        doc = tomllib.loads(data.decode("utf-8"), parse_float=_float)
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise SpecError(f"not a TOML file: {err}") from None
    except RecursionError:  # tomllib recurses once per nested array or inline table
        raise SpecError("not a TOML file for a spec: values nest too deeply") from None
    try:
        _refuse_non_finite(doc, "")
    except RecursionError:  # dotted keys a.b.c... nest tables without recursion in tomllib
        raise SpecError("not a TOML file for a spec: tables nest too deeply") from None
    name = _table(doc, "system").get("name")
    if not isinstance(name, str) or not re.fullmatch(r"[a-z0-9_-]+", name):
        raise SpecError("[system] name: expected [a-z0-9_-]+")
    constants = {key: _number(value, f"[constants] {key}") for key, value in _table(doc, "constants", False).items()}
    functions: dict = {}
    for key, text in _table(doc, "functions", False).items():
        if not _NAME.fullmatch(key):
            raise SpecError(f"[functions] {key}: not a name")
        functions[key] = ("x", _expr(text, f"[functions] {key}", {"x"}, constants, dict(functions)))
    steering_t, body_t, task, nav = (_table(doc, t) for t in ("steering", "body", "task", "navigation"))
    steering, body = _names(steering_t.get("coords"), "[steering] coords"), _names(body_t.get("coords"), "[body] coords")
    space, component = body_t.get("space"), body_t.get("component")
    if component not in (None, "destination"):
        raise SpecError(f"[body] component = {component!r:.40}: expected \"destination\"")
    if space not in ("plane", "torus"):
        raise SpecError("[body] space: expected \"plane\" or \"torus\"")
    if set(steering) & set(body):
        raise SpecError("a coordinate is both steering and body")
    steering_space, steering_bounds = steering_t.get("space"), steering_t.get("bounds")
    if steering_space not in ("circle", "torus", "interval") or (steering_space == "interval") != (steering_bounds is not None):
        raise SpecError("[steering] space: expected \"circle\" or \"torus\", or \"interval\" with bounds")
    steering_space = "interval" if steering_space == "interval" else "circle"
    if steering_bounds is not None:
        if not isinstance(steering_bounds, list) or len(steering_bounds) != len(steering):
            raise SpecError(f"[steering] bounds = {_shown(steering_bounds)}: expected one [lo, hi] per steering "
                            f"coordinate ({len(steering)})")
        steering_bounds = tuple(_interval(b, f"[steering] bounds[{i}]", strict=True)
                                for i, b in enumerate(steering_bounds))
    n, q = len(body), set(steering) | set(body)
    destination = _numbers(task.get("destination"), "[task] destination", n)
    world, chi = None, nav.get("euler_characteristic")
    if "sphere_world" in body_t:
        if "obstacles" in body_t or space != "plane":
            raise SpecError("[body.sphere_world] is for a plane without `obstacles`")
        world = _sphere_world(body_t["sphere_world"], n)
        entries = sphere_entries(world, body)
        computed = sphere_chi(world)
        if computed is not None and n == 1 and component is not None:
            computed = 1  # in R^1 the free space is M + 1 intervals; the component of d is one of them
        if chi is not None and chi != computed:
            raise SpecError(f"[navigation] euler_characteristic = {chi!r:.20} differs from chi(B) = {computed} "
                            "of the sphere world")
        chi = computed
    else:
        texts = body_t.get("obstacles")
        if not isinstance(texts, list) or not texts:
            raise SpecError("[body] obstacles: expected a non-empty list of expressions")
        entries = tuple(_expr(t, f"[body] obstacles[{j}]", q, constants, functions) for j, t in enumerate(texts))
    bounds = body_t.get("bounds")
    if bounds is not None:
        if not isinstance(bounds, list) or len(bounds) != n:
            raise SpecError("[body] bounds: expected one [lo, hi] per body coordinate")
        bounds = tuple(_interval(b, f"[body] bounds[{i}]") for i, b in enumerate(bounds))
    if "gamma" in nav:
        gamma = _expr(nav["gamma"], "[navigation] gamma", q, constants, functions)
    elif space == "plane":
        gamma = _squared_distance(body, destination)
    else:
        gamma = _sum(call("DIST", sub(("var", b), num(d))) for b, d in zip(body, destination))
    k = nav.get("k")
    if type(k) is not int or k < 1:
        raise SpecError("[navigation] k: expected an integer >= 1")
    if chi is not None and type(chi) is not int:
        raise SpecError("[navigation] euler_characteristic: expected an integer")
    nest = _numbers(task.get("nest"), "[task] nest", len(steering))
    if steering_bounds is not None and not all(lo <= x <= hi for (lo, hi), x in zip(steering_bounds, nest)):
        raise SpecError("[task] nest: n is not in S = [steering] bounds")
    inputs, dyn = _table(doc, "inputs"), _table(doc, "dynamics")
    c_texts = dyn.get("c")
    if not isinstance(c_texts, list) or len(c_texts) != n:
        raise SpecError("[dynamics] c: expected one expression per body coordinate")
    return KernelSpec(
        name=name, sha256=hashlib.sha256(data).hexdigest(), constants=constants, functions=functions,
        steering=steering, steering_space=steering_space, steering_bounds=steering_bounds, body=body, body_space=space,
        entries=entries, sphere_world=world, bounds=bounds, gamma=gamma, k=k, destination=destination,
        nest=nest,
        u0=_interval(inputs.get("u0"), "[inputs] u0"), u1_box=_input_box(inputs.get("u1"), len(steering)),
        c=tuple(_expr(t, f"[dynamics] c[{i}]", q, constants, functions) for i, t in enumerate(c_texts)),
        delta=_expr(dyn.get("delta"), "[dynamics] delta", {"u0"} | set(steering_inputs(len(steering))), constants,
                    functions),
        chi=chi, toml=doc, component=component)
