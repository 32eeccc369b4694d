"""heatsph as the sphverify method ``heatsph``, for the scenes bar-steady, slab-robin and
sphere-robin (the entry point ``sphverify.methods`` in this package's pyproject.toml).

sphverify calls ``solve(scene, resolution, options)``: ``scene.params`` holds the resolved
physical parameters (L, R, k, rho, c_v, H, T0, T_ext, t_end, S, ...), ``resolution`` is the
number of particles across the bar or slab, or per radius of the ball, and ``options`` the
resolved options below. It returns a :class:`sphverify.solution.Solution` with the temperature
on the particles (radii for the ball) and each particle's volume as its weight.
"""

from __future__ import annotations

import math
import time

import numpy as np

from heatsph.bodies import ball, ball_mirror, line, wall_mirror
from heatsph.solver import Mirror, conduction_matrix, march_bdf2, steady
from sphverify.methods import Method
from sphverify.expected import Band
from sphverify.solution import Cost, Solution

SCENES = ("bar-steady", "slab-robin", "sphere-robin")


def _defaults(scene) -> dict:
    # h = 1.2 spacings: the 1D lattice sum of the kernel's second moment is 1 + 9.0e-5
    base = {"h_factor": 1.2}
    return base if scene.steady else {**base, "steps": 400}


def _check(scene, options: dict) -> dict:
    if not options["h_factor"] > 0:
        raise ValueError(f"heatsph: option 'h_factor' must be positive, got {options['h_factor']!r}")
    if options.get("steps", 1) < 1:
        raise ValueError(f"heatsph: option 'steps' must be at least 1, got {options['steps']!r}")
    return options


def _bodies(scene, n: int, h_factor: float):
    p = scene.params
    if scene.kind == "bar":
        x, V, dx = line(n, 1.0)
        h = h_factor * dx
        mirror = Mirror.join(wall_mirror(x, V, h, 0.0, -1, a=-1.0),  # T(0) = 0
                             wall_mirror(x, V, h, 1.0, +1, a=-1.0))  # T(1) = 0
        return x, x[:, 0], V, h, mirror
    beta = p["H"] / p["k"]
    if scene.kind == "slab":
        x, V, dx = line(n, p["L"])
        h = h_factor * dx
        mirror = Mirror.join(wall_mirror(x, V, h, 0.0, -1, a=1.0),  # insulated centre
                             wall_mirror(x, V, h, p["L"], +1, beta=beta, T_ext=p["T_ext"]))
        return x, x[:, 0], V, h, mirror
    x, V, dx = ball(n, p["R"])
    h = h_factor * dx
    return x, np.linalg.norm(x, axis=1), V, h, ball_mirror(x, V, h, p["R"], beta, p["T_ext"])


def solve(scene, resolution: int, options) -> Solution:
    start = time.perf_counter()
    p = scene.params
    x, where, V, h, mirror = _bodies(scene, resolution, options["h_factor"])
    if scene.steady:  # the bar: T'' = -S
        A, f = conduction_matrix(x, V, h, mirror, diffusivity=1.0)
        T, steps = steady(A, f, np.full(len(V), p["S"])), 0
    else:
        A, f = conduction_matrix(x, V, h, mirror, diffusivity=p["k"] / (p["rho"] * p["c_v"]))
        steps = options["steps"]
        T = march_bdf2(A, f, np.full(len(V), p["T0"]), p["t_end"], steps)
    order = np.argsort(where, kind="stable")
    return Solution(
        scene=scene.name, method="heatsph", resolution=resolution, params=dict(p),
        x=where[order], fields={"T": T[order]}, weights=V[order],
        t=math.inf if scene.steady else p["t_end"],
        cost=Cost(wall_s=time.perf_counter() - start, steps=steps, dof=len(V)),
        meta={"h": h, "mirror_particles": len(mirror.parent)},
    )


METHOD = Method(
    name="heatsph", solve=solve, defaults=_defaults, check=_check, scenes=SCENES,
    # second order: the mirrors' linear extrapolation across the wall, O(dx^2), down to a
    # floor (on the Robin slab about 1.2e-5 to 1.7e-5 at 160 and 320 particles, where the
    # finest pair's order falls to 0.8 and below): the slab's sweep stops at 40, above the
    # floor, and its bound is the 80-particle one moved to 40 by the order, 5e-5 x 2^2
    bands={
        "bar-steady": Band(2.0, 0.3, 5e-4, "l2", "mirror images exact for linear profiles: O(dx^2)"),
        "slab-robin": Band(2.0, 0.3, 2e-4, "l2", "Robin mirrors linear across the wall: O(dx^2)"),
        "sphere-robin": Band(2.0, 0.4, 6e-3, "l2",
                             "O(dr^2) as the slab; the spiral shells' angular disorder widens "
                             "the band"),
    },
    # (full, quick) sweeps, the same: every run is cheap. The ball's sparse LU fills in:
    # 8 shells (2136 particles) take 1.5-3 s, 12 shells (7225) 54 s
    resolutions={
        "bar-steady": ((10, 20, 40, 80),) * 2,
        "slab-robin": ((10, 20, 40),) * 2,
        "sphere-robin": ((4, 6, 8),) * 2,
    },
)
