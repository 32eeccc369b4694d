"""Initial conditions: a relaxed glass ball stretched radially to a given cumulative mass m(r).

A uniform ball holds the fraction :math:`(s/R)^3` of its particles within radius s. Moving each
glass particle radially from s to :math:`r(s)`, with :math:`N(r)/N_\\mathrm{tot} = (s/R)^3`,
gives a particle count profile :math:`N(r)`, while keeping the glass's local order in angle.

- Equal masses: :math:`N(r) \\propto m(r)`, every particle :math:`M/N`.
- Variable masses (``floor`` given): particle mass follows the local density below a knee
  density :math:`k\\rho_c` down to a floor,
  :math:`\\mu(r) = \\min(1, \\max(\\rho(r)/(k\\rho_c), f))`, so particle number density
  follows :math:`\\rho/\\mu`: :math:`\\propto\\rho` (equal masses) where
  :math:`\\rho > k\\rho_c`, uniform between :math:`fk\\rho_c` and :math:`k\\rho_c`,
  :math:`\\propto \\rho/f` below, i.e. :math:`N(r) \\propto \\int_0^r 4\\pi r'^2 \\rho/\\mu\\,
  dr'`, and :math:`m_i \\propto \\mu(r_i)`, scaled so the masses add up to M. The envelope then
  keeps particles it would lose with equal masses. ``knee`` k = 1 is mass proportional to
  density from the centre (the number density uniform in the core, so the core is *coarser*
  than with equal masses, docs/notes/star-masses.md); k < 1 keeps the core's equal masses and resolution.
"""

from __future__ import annotations

import numpy as np
from scipy import integrate

from sphverify.sph.glass import glass_ball

__all__ = ["stretched_ball", "glass_resolution"]


def glass_resolution(n_particles: int) -> int:
    """Particles per radius of a glass ball holding about ``n_particles``."""
    if n_particles < 50:
        raise ValueError(f"a stretched ball needs at least 50 particles, got {n_particles!r}")
    return max(2, int(round((3.0 * n_particles / (4.0 * np.pi)) ** (1.0 / 3.0))))


def _glass_core(n_particles: int, seed: int):
    r"""The ``n_particles`` particles nearest the centre of a relaxed glass ball, positions and
    radii in units of the cut radius: halfway between the last kept particle and the first left out,
    so that :math:`(s/s_\mathrm{cut})^3` is the fraction of the ball within s, as for a ball
    cut at its own radius."""
    if isinstance(n_particles, bool) or not isinstance(n_particles, (int, np.integer)):
        raise ValueError(f"the particle count must be an integer, got {n_particles!r}")
    n_side = glass_resolution(n_particles)
    while True:   # a glass ball of n_side per radius holds about 4 pi n_side^3 / 3 particles
        s, _ = glass_ball(n_side, 1.0, seed=seed)
        if len(s) > n_particles:
            break
        n_side += 1
    radius = np.linalg.norm(s, axis=1)
    order = np.argsort(radius, kind="stable")
    cut = 0.5 * (radius[order[n_particles - 1]] + radius[order[n_particles]])
    keep = order[:n_particles]
    return s[keep] / cut, radius[keep] / cut


def stretched_ball(n_particles: int, mass_profile, R: float, *, density=None,
                   floor: float | None = None, knee: float = 1.0, seed: int = 0,
                   samples: int = 4000):
    """Positions (N, 3) and masses (N,) matching the cumulative mass ``mass_profile(r)``.

    Parameters
    ----------
    n_particles : how many particles: the ``n_particles`` glass particles nearest the centre
        of a glass ball that holds more (so a requested count is the count, as in the paper's
        3544-particle star, instead of a multiple of a whole number of particles per radius
        cubed).
    mass_profile : callable m(r), increasing, m(0) = 0; M = m(R) the total mass.
    R : the radius. density : callable rho(r), needed for variable masses only.
    floor : None for equal masses; else the floor f of the masses, in units of the largest.
    knee : variable masses: the density, in units of the central rho_c, above which masses are
        equal (module doc); 1 makes them proportional to rho from the centre.
    seed : the glass tile's seed.

    Examples
    --------
    >>> x, m = stretched_ball(400, lambda r: r**3, 1.0)    # a uniform unit ball
    >>> round(float(m.sum()), 12), bool(np.linalg.norm(x, axis=1).max() < 1.0)
    (1.0, True)
    """
    if not R > 0:
        raise ValueError(f"radius R must be positive, got {R!r}")
    r = np.linspace(0.0, R, samples)
    cumulative = np.asarray([mass_profile(ri) for ri in r], dtype=float)
    M = float(cumulative[-1])
    if not M > 0:
        raise ValueError(f"total mass M = m(R) must be positive, got {M!r}")
    if np.any(np.diff(cumulative) < 0) or cumulative[0] != 0:
        raise ValueError("mass profile m(r) must start at m(0) = 0 and not decrease")
    if floor is None:
        count, weight = cumulative, None
    else:
        if density is None:
            raise ValueError("variable masses need the density profile rho(r)")
        if not 0 < floor <= 1:
            raise ValueError(f"mass floor must lie in (0, 1], got {floor!r}")
        if not 0 < knee <= 1:
            raise ValueError(f"mass knee (in units of the central density) must lie in (0, 1], "
                             f"got {knee!r}")
        rho = np.asarray([density(ri) for ri in r], dtype=float)
        if np.any(rho < 0) or not rho[0] > 0:
            raise ValueError("density profile must be non-negative with rho(0) > 0")
        weight = np.minimum(1.0, np.maximum(rho / (knee * rho[0]), floor))
        count = integrate.cumulative_trapezoid(4.0 * np.pi * r**2 * rho / weight, r, initial=0)
    s, radius = _glass_core(n_particles, seed)
    target = np.interp(radius**3, count / count[-1], r)
    x = s * (target / radius)[:, None]
    if weight is None:
        m = np.full(len(x), M / len(x))
    else:
        m = np.interp(target, r, weight)
        m *= M / m.sum()
    return x, m
