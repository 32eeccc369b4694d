"""Particle sets of bodies: a ball (a cubic lattice cut to it; the glass ball is
:func:`sphverify.sph.glass.glass_ball`) and a periodic box with a 10:1 contact of particle
masses."""

from __future__ import annotations

import itertools

import numpy as np

from sphverify.sph.kernels import DEFAULT_KERNEL, get_kernel

__all__ = ["ball_lattice", "mass_contact", "true_surface"]


def ball_lattice(n: int, R: float = 1.0) -> tuple[np.ndarray, float]:
    """Cell-centred cubic lattice of spacing :math:`R/n` cut to :math:`|r| < R`; (x, spacing)."""
    if n < 2:
        raise ValueError(f"particles per radius must be at least 2, got {n!r}")
    d = R / n
    g = (np.arange(-n - 1, n + 1) + 0.5) * d
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    return x[np.linalg.norm(x, axis=1) < R], d


def mass_contact(n: int, ratio: float, h_factor: float, kernel: str = DEFAULT_KERNEL):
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
