"""Particle sets and their mirror particles: a bar or slab on [0, L] (1D), a ball of radius R.

Each real particle within the kernel's support of a boundary gets one image across it; the
image's temperature is an affine map of its parent's (:class:`pysph_heat.solver.Mirror`).
"""

from __future__ import annotations

import numpy as np

from pysph_heat.solver import Mirror

__all__ = ["line", "wall_mirror", "robin_image", "ball", "ball_mirror"]


def line(n: int, L: float):
    """``n`` particles at the cell centres of [0, L]: positions (n, 1), volumes, spacing."""
    dx = L / n
    return ((np.arange(n) + 0.5) * dx)[:, None], np.full(n, dx), dx


def robin_image(s, beta: float, T_ext: float):
    """(a, b) of the image at depth -s beyond a wall for a particle at depth s below it,
    under -k dT/dn = H (T_wall - T_ext), beta = H / k.

    T taken linear across the wall, T_wall = T + s g and T_image = T + 2 s g, with the
    outward gradient g fixed by the Robin law, g = -beta (T + s g - T_ext), gives
    T_image = (1 - s beta)/(1 + s beta) T + 2 s beta T_ext / (1 + s beta): exact for profiles
    linear near the wall, so the boundary error is O(s^2).
    """
    s = np.asarray(s, dtype=float)
    sb = s * beta
    return (1.0 - sb) / (1.0 + sb), 2.0 * sb * T_ext / (1.0 + sb)


def wall_mirror(x, volume, reach: float, wall: float, side: int, *, a=None, beta=None,
                T_ext=0.0) -> Mirror:
    """Images across the wall at ``wall`` (``side`` -1: the wall is on the left, +1 on the
    right) of the particles within ``reach`` of it; T_image = a T (``a`` given) or the Robin
    image (``beta`` = H / k given)."""
    depth = side * (wall - x[:, 0])
    near = np.flatnonzero(depth < reach)
    if beta is None:
        a, b = a, 0.0
    else:
        a, b = robin_image(depth[near], beta, T_ext)
    return Mirror(2.0 * wall - x[near], volume[near], near, a, b)


def _spiral(count: int) -> np.ndarray:
    """``count`` nearly evenly spread unit vectors on the golden-angle spiral."""
    k = np.arange(count) + 0.5
    z = 1.0 - 2.0 * k / count
    phi = np.pi * (3.0 - np.sqrt(5.0)) * k
    rho = np.sqrt(1.0 - z * z)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


def ball(n: int, R: float):
    """``n`` shells of thickness dr = R/n at radii (k + 1/2) dr, shell k holding about
    4 pi r_k^2 / dr^2 particles on a golden-angle spiral, each with the shell's volume over
    its count: positions (N, 3), volumes, dr. Shells make the surface smooth, so the radial
    mirror images continue the layering outside it."""
    dr = R / n
    x, volume = [], []
    for k in range(n):
        r = (k + 0.5) * dr
        count = max(1, int(round(4.0 * np.pi * r * r / dr**2)))
        shell = 4.0 * np.pi / 3.0 * (((k + 1) * dr) ** 3 - (k * dr) ** 3)
        x.append(r * _spiral(count))
        volume.append(np.full(count, shell / count))
    return np.concatenate(x), np.concatenate(volume), dr


def ball_mirror(x, volume, reach: float, R: float, beta: float, T_ext: float) -> Mirror:
    """Radial images across r = R of the particles within ``reach`` of it: depth s = R - r
    maps to radius R + s, the volume scaled by the shells' area ratio ((R + s)/r)^2, the
    temperature by the Robin map."""
    r = np.linalg.norm(x, axis=1)
    near = np.flatnonzero(R - r < reach)
    s = R - r[near]
    stretch = (R + s) / r[near]
    a, b = robin_image(s, beta, T_ext)
    return Mirror(x[near] * stretch[:, None], volume[near] * stretch**2, near, a, b)
