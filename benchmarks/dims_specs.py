"""Specs of any dimension for the dimension benchmarks and the held-out tests: n-bead necklaces and sphere worlds.

necklace(beads, destination, k): beads t1..tn on a circle, pairwise obstacle entries DIST(ti - tj) - rho^2, a
rotating arm r pushing them (the paper's bead example with more beads); with component = True, B is the component
of the free space that holds d (the beads in the cyclic order of d), chi(B) = 0 (a circle of rotations times a
simplex of gaps).  ball_world(n, balls, destination, k): a ball of radius R in R^n with ball obstacles, a vehicle
steered on a circle in the first two coordinates (only the navigation obligations are meant for it).
"""

from __future__ import annotations

import math

SKELETON = """[system]
name = "{name}"
description = "{description}"
{head}
[steering]
coords = ["{steer}"]
space = "circle"

[body]
coords = [{coords}]
space = "{space}"
{body}
[inputs]
u0 = [{u0_lo}, 1.0]
u1 = [-1.0, 1.0]

[dynamics]
c = [{c}]
delta = "{delta}"

[task]
destination = [{destination}]
nest = [{nest}]

[navigation]
k = {k}
{tail}"""

NECKLACE_HEAD = """
[constants]
rho = {rho}
eps = 0.05

[functions]
xi = "bump(x / eps)"
"""

NECKLACE_TAIL = """{chi}
[contact]
branches = [{coords}]

[plans]
drive_gain = 1.0
steer_gain = 4.0
nest_gain = 4.0

[plans.drive]
u0 = "1"
u1 = "v"
"""


def necklace(beads: int, destination, k: int = 2, rho: float = 0.5, component: bool = True,
             name: str | None = None) -> str:
    names = [f"t{i + 1}" for i in range(beads)]
    pairs = [(i, j) for i in range(beads) for j in range(i + 1, beads)]
    coords = ", ".join(f'"{t}"' for t in names)
    obstacles = ", ".join(f'"DIST({names[i]} - {names[j]}) - rho^2"' for i, j in pairs)
    return SKELETON.format(
        name=name or f"necklace{beads}", description=f"Rotating arm placing {beads} beads on a necklace",
        head=NECKLACE_HEAD.format(rho=rho), steer="r", coords=coords, space="torus",
        body=('component = "destination"\n' if component else "") + f"obstacles = [{obstacles}]\n", u0_lo="0.0",
        c=", ".join(f'"xi(DIST(r - {t}))"' for t in names), delta="u0 * u1",
        destination=", ".join(repr(float(v)) for v in destination), nest=repr(float(destination[0]) + math.pi / beads),
        k=k, tail=NECKLACE_TAIL.format(chi="euler_characteristic = 0\n" if component else "", coords=coords))


BALLS_BODY = """
[body.sphere_world]
workspace = {{ center = [{origin}], radius = {R} }}
robot_radius = 0.0
disks = [
{balls}
]
"""

DRIVE = """
[plans.drive]
u0 = "v"
u1 = "0"
"""


def ball_world(n: int, balls, destination, k: int = 4, R: float = 5.0, name: str | None = None) -> str:
    """balls: [(center (n numbers), radius)]; the heading moves the first two coordinates only."""
    names = ["x", "y", "z", "w"][:n] if n <= 4 else [f"x{i}" for i in range(n)]
    c = ['"cos(s)"', '"sin(s)"'] + ['"0"'] * (n - 2)
    body = BALLS_BODY.format(
        origin=", ".join(["0.0"] * n), R=R,
        balls=",\n".join(f"  {{ center = [{', '.join(repr(float(v)) for v in ctr)}], radius = {float(r)!r} }}"
                         for ctr, r in balls))
    return SKELETON.format(
        name=name or f"balls{n}d", description=f"A ball world in R^{n}", head="", steer="s",
        coords=", ".join(f'"{x}"' for x in names), space="plane", body=body, u0_lo="-1.0", c=", ".join(c),
        delta="u0", destination=", ".join(repr(float(v)) for v in destination), nest="0.0", k=k, tail=DRIVE)
