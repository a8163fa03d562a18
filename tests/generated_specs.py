"""Sphere-world specs of any size, for tests that must not depend on the shipped systems.

A workspace disk of radius R with n obstacle disks on a ring, the destination outside
the ring, coordinate names of any length: the layouts are valid by construction (disks
inside the workspace, pairwise apart, d free).
"""

from __future__ import annotations

import math
from pathlib import Path


def plane_spec(name: str, body: str, destination: str, *, k="2", s: str = "s", coords=("x", "y"),
               delta: str = '"u0"', head: str = "", navigation: str = "", tail: str = "") -> str:
    """The text of a spec steered like the unicycle: s on a circle, b in the plane (one name per coordinate),
    c = (cos s, sin s, 0, ...), U = [-1, 1]^2, nest 0.  `body` is the rest of [body] (obstacles and bounds, or a
    [body.sphere_world] table), `head` the tables before [system], `navigation` more [navigation] lines, `tail`
    the tables after [navigation].  Placeholders such as "{k}" pass through, so the result can be a template."""
    names = ", ".join(f'"{c}"' for c in coords)
    c = ", ".join([f'"cos({s})"', f'"sin({s})"'] + ['"0"'] * (len(coords) - 2))
    return f"""{head}[system]
name = "{name}"

[steering]
coords = ["{s}"]
space = "circle"

[body]
coords = [{names}]
space = "plane"
{body}
[inputs]
u0 = [-1.0, 1.0]
u1 = [-1.0, 1.0]

[dynamics]
c = [{c}]
delta = {delta}

[task]
destination = [{destination}]
nest = [0.0]

[navigation]
k = {k}
{navigation}{tail}"""


DRIVE = """
[plans.drive]
u0 = "v"
u1 = "0"
"""

# a sphere world with {n} disks (str.format fields: n, R, name, s, x, y, disks, dx, k)
TEMPLATE = "# generated: {n} disks in a workspace of radius {R}\n" + plane_spec(
    "{name}", """
[body.sphere_world]
workspace = {{ center = [0.0, 0.0], radius = {R} }}
robot_radius = 0.0
disks = [
{disks}
]
""", "{dx}, 0.0", k="{k}", s="{s}", coords=("{x}", "{y}"), tail="""
[plans]
drive_gain = 1.0
steer_gain = 4.0
nest_gain = 4.0
""" + DRIVE + """
[automaton]
align_enter = 0.99
align_leave = 0.90
done_phi = 1e-3
nest_tol = 1e-4

[simulation]
runs = 20
horizon = 400.0
seed = 0
""")


def sphere_world(folder: Path, name: str, n: int, R: float, k: int = 4,
                 coords: tuple[str, str, str] = ("s", "x", "y")) -> Path:
    """Write folder/<name>.toml: n disks of equal radius on the ring of radius R/2."""
    ring = 0.5 * R
    r = 0.2 * R if n == 1 else 0.35 * ring * 2 * math.sin(math.pi / n) / 2
    rows = []
    for i in range(n):
        a = 2 * math.pi * i / n + math.pi / max(n, 2)
        rows.append(f"  {{ center = [{ring * math.cos(a):.6f}, {ring * math.sin(a):.6f}], radius = {r:.6f} }},")
    s, x, y = coords
    text = TEMPLATE.format(n=n, R=R, name=name, s=s, x=x, y=y, disks="\n".join(rows), dx=0.85 * R, k=k)
    path = Path(folder) / f"{name}.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path
