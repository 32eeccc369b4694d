"""Checks and conversions of a solved radiative star.

:func:`structure_residuals` measures how well a model's dense profile satisfies the four
structure equations, independently of the route that produced it; :func:`unit_conversions`
turns its code units into CGS.

Units: :math:`G = M = R = k_B/m_H = 1` by default; then time is in units of
:math:`\\sqrt{R^3/(G M)}`, pressure :math:`G M^2/R^4`, temperature :math:`G M m_H/(k_B R)`
(times :math:`\\mu` when :math:`\\mu \\ne 1` enters through the gas law), luminosity
:math:`G^{3/2} M^{5/2} R^{-5/2}`; :math:`\\sigma` and :math:`\\kappa_0` are numbers in those
units.
"""

from __future__ import annotations

import math

import numpy as np

from sphverify.stellar.star import RadiativeStar, star_laws
from sphverify.stellar.structure import energy_generation, opacity

__all__ = ["structure_residuals", "unit_conversions"]


def structure_residuals(star: RadiativeStar, r=None) -> dict[str, float]:
    """Residuals of the four structure equations on a star's dense profile.

    Each derivative is a fourth-order central difference of the returned profile (step
    :math:`10^{-4} R`); each residual is normalised by the largest magnitude of its
    right-hand side over the points, e.g.
    :math:`\\max|dP/dr + G m\\rho/r^2| / \\max|G m\\rho/r^2|`.

    Parameters
    ----------
    star : RadiativeStar
    r : array_like, optional
        Radii in :math:`[2h, R - 2h]`; by default the interior grid points of ``star``.

    Returns
    -------
    dict
        ``mass``, ``hydrostatic``, ``energy`` and ``radiative`` residuals.

    Examples
    --------
    >>> from sphverify.stellar import radiative_star
    >>> residuals = structure_residuals(radiative_star(n_points=41))
    >>> sorted(residuals), max(residuals.values()) < 1e-6
    (['energy', 'hydrostatic', 'mass', 'radiative'], True)
    """
    R = star.params["R"]
    h = 1e-4 * R
    if r is None:
        r = star.r[(star.r >= 2 * h) & (star.r <= R - 2 * h)]
    r = np.asarray(r, dtype=float)
    laws = star_laws(star.params, star.eps0)
    stencil = ((-2, 1.0), (-1, -8.0), (1, 8.0), (2, -1.0))
    values = star.profile(r)
    shifted = [(w, star.profile(r + k * h)) for k, w in stencil]

    def derivative(name):
        return sum(w * p[name] for w, p in shifted) / (12.0 * h)

    rho, T, m, L = values["rho"], values["T"], values["m"], values["L"]
    rhs = {
        "mass": 4.0 * math.pi * r**2 * rho,
        "hydrostatic": -laws.G * m * rho / r**2,
        "energy": 4.0 * math.pi * r**2 * rho * energy_generation(laws, rho, T),
        "radiative": -3.0 * opacity(laws, rho, T) * rho * L
        / (64.0 * math.pi * laws.sigma * r**2 * T**3),
    }
    names = {"mass": "m", "hydrostatic": "P", "energy": "L", "radiative": "T"}
    return {key: float(np.max(np.abs(derivative(names[key]) - value))
                       / np.max(np.abs(value))) for key, value in rhs.items()}


def unit_conversions(M_cgs: float, R_cgs: float, G_cgs: float = 6.674e-8,
                     k_over_mH_cgs: float = 8.254e7) -> dict[str, float]:
    """CGS value of one code unit of each quantity, for a star of mass ``M_cgs`` (g) and
    radius ``R_cgs`` (cm) in units :math:`G = M = R = k_B/m_H = 1`.

    Parameters
    ----------
    M_cgs, R_cgs : float
        Mass (g) and radius (cm).
    G_cgs : float
        Gravitational constant (cm^3 g^-1 s^-2).
    k_over_mH_cgs : float
        :math:`k_B/m_H` (erg g^-1 K^-1).

    Returns
    -------
    dict
        ``time`` :math:`\\sqrt{R^3/GM}` (s), ``density`` :math:`M/R^3`, ``pressure``
        :math:`GM^2/R^4`, ``temperature`` :math:`GM/(R\\,k_B/m_H)` (K), ``luminosity``
        :math:`G^{3/2}M^{5/2}R^{-5/2}` (erg/s).

    Examples
    --------
    >>> units = unit_conversions(1.989e33, 6.957e10)   # the Sun
    >>> f"{units['time']:.3g} s, {units['temperature']:.2g} K, {units['luminosity']:.2g} erg/s"
    '1.59e+03 s, 2.3e+07 K, 2.4e+45 erg/s'
    """
    return {
        "time": math.sqrt(R_cgs**3 / (G_cgs * M_cgs)),
        "density": M_cgs / R_cgs**3,
        "pressure": G_cgs * M_cgs**2 / R_cgs**4,
        "temperature": G_cgs * M_cgs / (R_cgs * k_over_mH_cgs),
        "luminosity": G_cgs**1.5 * M_cgs**2.5 / R_cgs**2.5,
    }
