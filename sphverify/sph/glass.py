"""A glass: particles relaxed in a periodic box until their summation density is uniform to a
stated tolerance, and bodies cut from it.

A glass relaxed inside the body itself never settles: at a free surface the colour function's
gradient does not vanish, so the longer it relaxes the more it packs a crust and empties the
interior (docs/notes/sphere-convergence.md). A periodic box has no surface. The box (a *tile* of
``cells**3`` particles) is relaxed once by particle shifting,
:math:`\\delta\\mathbf r_i = -\\beta h^2 \\sum_j V_j \\nabla_i W_{ij}` (Lind et al. 2012,
*J. Comput. Phys.* 231, 1499: particles move down the gradient of the particle concentration),
until the rms deviation of the summation density from its mean is below ``tolerance``
(2.5e-3 by default); copies
of the tile, scaled to the body's spacing, are stacked and cut to the body.

Examples
--------
>>> tile = relaxed_tile(8, tolerance=0.02)
>>> tile.x.shape, tile.scatter <= 0.02
((512, 3), True)
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from sphverify.sph.kernels import DEFAULT_KERNEL, H_FACTOR, get_kernel

__all__ = ["GlassTile", "GlassNotRelaxed", "relaxed_tile", "glass_ball"]

#: initial shift coefficient beta of the relaxation (dimensionless, times h^2); it is cut by
#: SHIFT_CUT whenever the scatter rises, so the relaxation settles instead of drifting
SHIFT = 0.2
SHIFT_CUT = 0.7
#: largest move per iteration, in spacings (keeps the relaxation from overshooting)
MAX_MOVE = 0.1


class GlassNotRelaxed(FloatingPointError):
    """The relaxation did not reach its density tolerance within its iteration budget.

    A "did not converge" error, like :class:`sphverify.sph.implicit.ImplicitSolveError`."""


@dataclass(frozen=True)
class GlassTile:
    """A periodic unit box of relaxed particles.

    Attributes
    ----------
    x : positions in [0, 1)^3, shape (cells**3, 3).
    scatter : rms of :math:`\\rho_i/\\bar\\rho - 1` over the tile (summation density with
        particle volumes 1/N and :math:`h` = ``h_factor`` spacings).
    mean : :math:`\\bar\\rho` in units of :math:`N/\\mathrm{box}` (the lattice's value there is
        the kernel's lattice sum, near 1).
    iterations : relaxation iterations taken; ``history`` the scatter after each.
    """

    x: np.ndarray
    scatter: float
    mean: float
    iterations: int
    history: tuple[float, ...]


def _pairs(x, reach):
    tree = cKDTree(x, boxsize=1.0)
    pairs = tree.query_pairs(reach, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    dx = x[i] - x[j]
    dx -= np.round(dx)  # minimum image in the unit box
    return i, j, dx


def _density_and_shift(x, h, kernel, volume):
    """Summation density (volumes ``volume``) and :math:`\\sum_j V_j \\nabla_i W_{ij}`."""
    i, j, dx = _pairs(x, kernel.support * h)
    r = np.linalg.norm(dx, axis=1)
    n = len(x)
    w = kernel.w(r, h, 3)
    rho = volume * (np.bincount(i, w, n) + np.bincount(j, w, n) + kernel.w(np.zeros(1), h, 3)[0])
    grad = (volume * kernel.dwdr(r, h, 3) / np.maximum(r, 1e-300))[:, None] * dx
    concentration_gradient = np.zeros_like(x)
    for axis in range(3):
        concentration_gradient[:, axis] = (np.bincount(i, grad[:, axis], n)
                                           - np.bincount(j, grad[:, axis], n))
    return rho, concentration_gradient


@functools.lru_cache(maxsize=16)
def relaxed_tile(cells: int = 16, *, kernel: str = DEFAULT_KERNEL, h_factor: float = H_FACTOR,
                 seed: int = 0, tolerance: float = 2.5e-3,
                 max_iterations: int = 1000) -> GlassTile:
    """``cells**3`` seeded random particles in the periodic unit box, relaxed until the rms of
    their summation density's deviation from its mean is at most ``tolerance``. The shifting
    bottoms out near 2e-3 (1.7-2.0e-3 for 6^3 to 16^3 particles and seeds 0-2, cubic kernel,
    h = 1.5 spacings), hence the default 2.5e-3.

    Raises :class:`GlassNotRelaxed`, with the scatter history, if ``max_iterations`` do not
    reach it.
    """
    if cells < 4:
        raise ValueError(f"a glass tile needs at least 4 cells a side, got {cells!r}")
    if not 0.0 < tolerance < 1.0:
        raise ValueError(f"density tolerance must lie in (0, 1), got {tolerance!r}")
    spec = get_kernel(kernel)
    N = cells**3
    d = 1.0 / cells
    h = h_factor * d
    x = np.random.default_rng(seed).uniform(size=(N, 3))
    history, beta = [], SHIFT
    for iteration in range(max_iterations + 1):
        rho, gradient = _density_and_shift(x, h, spec, 1.0 / N)
        mean = float(rho.mean())
        history.append(float(np.sqrt(np.mean((rho / mean - 1.0) ** 2))))
        if history[-1] <= tolerance:
            return GlassTile(x, history[-1], mean, iteration, tuple(history))
        if len(history) > 1 and history[-1] > history[-2]:
            beta *= SHIFT_CUT
        shift = -beta * h * h * gradient
        move = np.linalg.norm(shift, axis=1, keepdims=True)
        x = (x + shift * np.minimum(1.0, MAX_MOVE * d / np.maximum(move, 1e-300))) % 1.0
    raise GlassNotRelaxed(
        f"glass tile of {N} particles: density scatter {history[-1]:.2e} after "
        f"{max_iterations} iterations, tolerance {tolerance:.2e} (scatter every 100 "
        f"iterations: {', '.join(f'{s:.2e}' for s in history[::100])})")


def glass_ball(n: int, R: float = 1.0, *, kernel: str = DEFAULT_KERNEL, h_factor: float = H_FACTOR,
               seed: int = 0, cells: int = 16,
               tolerance: float = 2.5e-3) -> tuple[np.ndarray, float]:
    """A ball of radius R cut from stacked copies of a relaxed glass tile at spacing R/n:
    (x, spacing). The tile is relaxed once per (kernel, h_factor, seed, cells, tolerance)."""
    if n < 2:
        raise ValueError(f"particles per radius must be at least 2, got {n!r}")
    tile = relaxed_tile(cells, kernel=kernel, h_factor=h_factor, seed=seed,
                        tolerance=tolerance)
    d = R / n
    side = cells * d
    copies = int(np.ceil(R / side))
    offsets = np.arange(-copies, copies) * side
    corners = np.stack(np.meshgrid(offsets, offsets, offsets, indexing="ij"), -1).reshape(-1, 3)
    x = (corners[:, None, :] + tile.x[None, :, :] * side).reshape(-1, 3)
    return x[np.linalg.norm(x, axis=1) < R], d
