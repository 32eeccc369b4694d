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
- Scale-length masses (``law = "scale"``): outside the knee radius :math:`r_k`, where
  :math:`\\rho(r_k) = k\\rho_c`, the mass follows :math:`\\rho L_\\rho^3`, with
  :math:`L_\\rho = \\rho/|d\\rho/dr|` the density's scale length,
  :math:`\\mu(r) = \\min(1, \\max(g(r)/g(r_k), f))`, :math:`g = \\rho L_\\rho^3`, and 1 inside
  :math:`r_k`. Since :math:`h = \\eta (m/\\rho)^{1/3}`, h is then a fixed fraction of
  :math:`L_\\rho` down to the floor: the kernel's smoothing error of a curved profile, about
  :math:`0.1 (h/L_\\rho)^2` (docs/notes/star-masses.md), the same from the knee out, instead of
  growing towards the edge as with :math:`m \\propto \\rho` (uniform h there).
"""

from __future__ import annotations

import numpy as np
from scipy import integrate

from sphverify.sph.glass import glass_ball

__all__ = ["stretched_ball", "glass_resolution", "mass_weight", "density_scale_length",
           "MASS_LAWS"]

#: the variable-mass laws (module doc): m ~ rho below the knee, or m ~ rho L_rho^3 beyond it
MASS_LAWS = ("density", "scale")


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


def density_scale_length(r, rho) -> np.ndarray:
    """L_rho = rho/|d rho/dr| on the samples ``r``, ``rho`` (numpy's gradient): infinite
    where the density is flat, zero where it is zero."""
    slope = np.abs(np.gradient(rho, r))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(slope > 0, rho / slope, np.inf)


def mass_weight(r, rho, knee: float, floor: float, law: str = "density") -> np.ndarray:
    """The relative particle mass mu(r) in [floor, 1] of a variable-mass law (module doc) on
    the samples ``r`` (from the centre), ``rho`` (``rho[0]`` the central density):
    ``"density"``, min(1, max(rho/(knee rho_c), floor)); ``"scale"``, 1 inside the knee
    radius and min(1, max(g/g(r_k), floor)) beyond it, g = rho L_rho^3 with L_rho from the
    samples' gradient (zero where rho is: the floor holds at the edge)."""
    if law == "density":
        return np.minimum(1.0, np.maximum(rho / (knee * rho[0]), floor))
    if law != "scale":
        raise ValueError(f"mass law must be one of {MASS_LAWS}, got {law!r}")
    L = density_scale_length(r, rho)
    with np.errstate(invalid="ignore"):
        g = rho * L**3
    inside = rho > knee * rho[0]
    k = int(np.argmin(inside))          # the first sample at or below the knee density
    if inside[k] or not np.isfinite(g[k]) or not g[k] > 0:
        raise ValueError(f"scale-length masses: no finite density scale length where rho "
                         f"falls to the knee {knee!r} rho_c")
    with np.errstate(invalid="ignore"):
        weight = np.minimum(1.0, np.maximum(np.nan_to_num(g / g[k], nan=0.0), floor))
    weight[inside] = 1.0
    return weight


def stretched_ball(n_particles: int, mass_profile, R: float, *, density=None,
                   floor: float | None = None, knee: float = 1.0, law: str = "density",
                   seed: int = 0, samples: int = 4000):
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
    law : variable masses: ``"density"`` (m ~ rho below the knee) or ``"scale"`` (m ~ rho
        L_rho^3 beyond the knee radius, L_rho the density's scale length on the samples).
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
        weight = mass_weight(r, rho, knee, floor, law)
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
