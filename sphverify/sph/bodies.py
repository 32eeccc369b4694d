"""Particle sets of bodies: a ball (cubic lattice cut to it, or a relaxed glass) and a
periodic box with a 10:1 contact of particle masses."""

from __future__ import annotations

import itertools

import numpy as np

from sphverify.sph.kernels import get_kernel
from sphverify.sph.surface import surface_vector

__all__ = ["ball_lattice", "ball_glass", "mass_contact", "true_surface"]


def ball_lattice(n: int, R: float = 1.0) -> tuple[np.ndarray, float]:
    """Cell-centred cubic lattice of spacing :math:`R/n` cut to :math:`|r| < R`; (x, spacing)."""
    if n < 2:
        raise ValueError(f"particles per radius must be at least 2, got {n!r}")
    d = R / n
    g = (np.arange(-n - 1, n + 1) + 0.5) * d
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    return x[np.linalg.norm(x, axis=1) < R], d


def ball_glass(n: int, R: float = 1.0, *, seed: int = 0, iterations: int = 60,
               kernel: str = "cubic", h_factor: float = 1.5) -> tuple[np.ndarray, float]:
    """A relaxed, glass-like ball of :math:`N = \\mathrm{round}(\\tfrac{4\\pi}{3} n^3)` particles.

    Seeded uniform random points are shifted down the colour-function gradient
    (:math:`\\delta\\mathbf r = -\\alpha h\\,\\mathbf n^{(2)}`, a particle-shifting relaxation)
    and kept within :math:`R - \\Delta/2`, so the outer layer settles on a sphere half a
    spacing inside R, like the lattice's. Returns (x, mean spacing :math:`(V/N)^{1/3}`).
    """
    N = int(round(4.0 / 3.0 * np.pi * n**3))
    d = R * (4.0 / 3.0 * np.pi / N) ** (1.0 / 3.0)
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(N, 3))
    x = u / np.linalg.norm(u, axis=1, keepdims=True) * (R - 0.5 * d) * rng.uniform(size=(N, 1)) ** (1 / 3)
    h = h_factor * d
    for _ in range(iterations):
        shift = -0.1 * h * surface_vector(x, d**3, h, form="colour-gradient", kernel=kernel)
        step = np.linalg.norm(shift, axis=1, keepdims=True)
        x = x + shift * np.minimum(1.0, 0.2 * d / np.where(step > 0, step, 1.0))
        r = np.linalg.norm(x, axis=1, keepdims=True)
        x = np.where(r > R - 0.5 * d, x * (R - 0.5 * d) / r, x)  # confine to the ball
    return x, d


def mass_contact(n: int, ratio: float, h_factor: float, kernel: str = "cubic"):
    """A unit periodic box of :math:`n^3` lattice sites, masses ``ratio`` : 1 across the plane
    :math:`x = 1/2` (and, by periodicity, :math:`x = 0`): variable-mass particles of a 10:1
    density contact. Returns (x with periodic images, masses, number of real, h, spacing)."""
    d = 1.0 / n
    h = h_factor * d
    g = (np.arange(n) + 0.5) * d
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    m = np.where(x[:, 0] < 0.5, ratio, 1.0) * d**3
    reach = 1.01 * get_kernel(kernel).support * h
    parts, masses = [x], [m]
    for shift in itertools.product((-1.0, 0.0, 1.0), repeat=3):
        if shift == (0.0, 0.0, 0.0):
            continue
        y = x + np.array(shift)
        keep = np.all((y > -reach) & (y < 1.0 + reach), axis=1)
        parts.append(y[keep])
        masses.append(m[keep])
    return np.concatenate(parts), np.concatenate(masses), len(x), h, d


def true_surface(x, d, R):
    """The true surface particles of a ball: within one spacing of :math:`|r| = R`."""
    return (R - np.linalg.norm(x, axis=1)) < d
