"""pysph_heat as the sphverify method ``pysph``, for the scenes bar-steady, slab-robin and
sphere-robin (the entry point ``sphverify.methods`` in this package's pyproject.toml).

sphverify calls ``solve(scene, resolution, options)`` with the resolved scene (``scene.params``:
L or R, k, rho, c_v, H, T_ext, T0, t_end, S), the resolution (particles across the bar or
slab, shells per radius of the ball) and the options below; it gets back a
:class:`sphverify.solution.Solution` with T on the particles (radii for the ball) and each
particle's volume as its weight.
"""

from __future__ import annotations

import math
import time

import numpy as np

from pysph_heat.bodies import ball, ball_mirror, line, wall_mirror
from pysph_heat.solver import KERNELS, Conduction, Mirror, march, steady
from sphverify.methods import Method
from sphverify.expected import Band
from sphverify.solution import Cost, Solution

SCENES = ("bar-steady", "slab-robin", "sphere-robin")


def _defaults(scene) -> dict:
    # the cubic spline at h = 2 spacings: its 1D lattice sum of the second moment,
    # (1/d) sum_j V r_j^2 w(r_j), is exactly one (at h = 1.5 spacings it is 1 - 1.2e-2, a
    # floor on the bar's error); 3D cubic lattice: 1 - 4.9e-5
    base = {"kernel": "cubic", "h_factor": 2.0}
    return base if scene.steady else {**base, "cfl": 0.5}


def _check(scene, options: dict) -> dict:
    if options["kernel"] not in KERNELS:
        raise ValueError(f"pysph: option 'kernel' must be one of {', '.join(KERNELS)}, "
                         f"got {options['kernel']!r}")
    if not options["h_factor"] > 0:
        raise ValueError(f"pysph: option 'h_factor' must be positive, got "
                         f"{options['h_factor']!r}")
    if "cfl" in options and not 0.0 < options["cfl"] <= 1.0:
        raise ValueError(f"pysph: option 'cfl' must lie in (0, 1], got {options['cfl']!r}")
    return options


def _bodies(scene, n: int, h_factor: float, kernel: str):
    """(positions, where T is reported, volumes, h, mirror) of the scene at resolution n."""
    p = scene.params
    support = KERNELS[kernel](dim=1).radius_scale
    if scene.kind == "bar":
        x, V, dx = line(n, 1.0)
        h = h_factor * dx
        mirror = Mirror.join(wall_mirror(x, V, support * h, 0.0, -1, a=-1.0),  # T(0) = 0
                             wall_mirror(x, V, support * h, 1.0, +1, a=-1.0))  # T(1) = 0
        return x, x[:, 0], V, h, mirror
    beta = p["H"] / p["k"]
    if scene.kind == "slab":
        x, V, dx = line(n, p["L"])
        h = h_factor * dx
        mirror = Mirror.join(
            wall_mirror(x, V, support * h, 0.0, -1, a=1.0),  # insulated centre plane
            wall_mirror(x, V, support * h, p["L"], +1, beta=beta, T_ext=p["T_ext"]))
        return x, x[:, 0], V, h, mirror
    x, V, dr = ball(n, p["R"])
    h = h_factor * dr
    return (x, np.linalg.norm(x, axis=1), V, h,
            ball_mirror(x, V, support * h, p["R"], beta, p["T_ext"]))


def solve(scene, resolution: int, options) -> Solution:
    start = time.perf_counter()
    p = scene.params
    x, where, V, h, mirror = _bodies(scene, resolution, options["h_factor"], options["kernel"])
    if scene.steady:  # the bar: T'' = -S, T(0) = T(1) = 0
        op = Conduction(x, V, h, mirror, diffusivity=1.0, kernel=options["kernel"])
        T, steps = steady(op, p["S"])
    else:
        op = Conduction(x, V, h, mirror, diffusivity=p["k"] / (p["rho"] * p["c_v"]),
                        kernel=options["kernel"])
        T, steps = march(op, np.full(len(V), float(p["T0"])), p["t_end"], options["cfl"])
    order = np.argsort(where, kind="stable")
    return Solution(
        scene=scene.name, method="pysph", resolution=resolution, params=dict(p),
        x=where[order], fields={"T": T[order]}, weights=V[order],
        t=math.inf if scene.steady else p["t_end"],
        cost=Cost(wall_s=time.perf_counter() - start, steps=steps, dof=len(V)),
        meta={"h": h, "mirror_particles": len(mirror.parent), "evaluations": op.evaluations},
    )


METHOD = Method(
    name="pysph", solve=solve, defaults=_defaults, check=_check, scenes=SCENES,
    # second order: the mirrors extrapolate T linearly across the wall, O(dx^2); the cubic's
    # 1D lattice moment at h = 2 spacings is exact, so no floor below these sweeps. The
    # bounds on the finest error are the measured ones (README) times about 1.6-1.9
    bands={
        "bar-steady": Band(2.0, 0.2, 3e-4, "l2",
                           "mirror images exact for linear profiles: O(dx^2)"),
        "slab-robin": Band(2.0, 0.2, 3e-5, "l2", "Robin mirrors linear across the wall: O(dx^2)"),
        "sphere-robin": Band(2.0, 0.3, 7e-3, "l2",
                             "O(dr^2) as the slab; the spiral shells' angular disorder widens "
                             "the band"),
    },
    # (full, quick). Explicit Heun steps ~ n^2 on the cooling scenes: the ball at 12 shells
    # (7225 particles) takes about 5 s, at 16 (17 139) 35 s on a shared machine
    resolutions={
        "bar-steady": ((10, 20, 40, 80, 160),) * 2,
        "slab-robin": ((10, 20, 40, 80, 160), (10, 20, 40, 80)),
        "sphere-robin": ((4, 6, 8, 12), (4, 6, 8)),
    },
)
