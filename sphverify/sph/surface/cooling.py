"""Cooling laws of Brookshaw's (1994) surface term, per unit volume.

The term :math:`\\rho\\,\\dot u = -\\Lambda` spreads the flux of the boundary condition over the
surface layer, :math:`\\Lambda = q F(T)/h`, which reproduces the boundary condition when
:math:`\\int q\\, dz = h` across the layer (Brookshaw 1994, eq. 22; the calibration of q is in
:mod:`sphverify.sph.surface.calibration`). :math:`F` is the black-body flux
:math:`\\sigma (T^4 - T_{ext}^4)` (default), the Robin flux :math:`H (T - T_{ext})`, or the paper's
own :math:`q' k T/h^2` (Brookshaw 1994, eq. 18).
"""

from __future__ import annotations

import numpy as np

from sphverify import physics

__all__ = ["SURFACE_LAWS", "radiative_cooling", "robin_cooling", "paper_cooling"]

#: cooling laws of the surface term: black body (default), Robin (linear), the paper's q k T/h^2
SURFACE_LAWS = ("radiative", "robin", "paper")


def radiative_cooling(T, q, h, sigma: float, T_ext: float) -> np.ndarray:
    """Cooling rate per unit volume :math:`q\\, \\sigma (T^4 - T_{ext}^4)/h` (Brookshaw 1994,
    with q calibrated by eq. 22)."""
    return np.asarray(q) * physics.radiative_flux(T, sigma, T_ext) / h


def robin_cooling(T, q, h, H: float, T_ext: float) -> np.ndarray:
    """Linear law :math:`q\\, H (T - T_{ext})/h`: the SPH form of Newton cooling
    :math:`-k\\, \\partial_n T = H (T - T_{ext})`."""
    return np.asarray(q) * physics.robin_flux(T, H, T_ext) / h


def paper_cooling(T, q, h, k) -> np.ndarray:
    """Brookshaw's own form :math:`q' k T/h^2` (1994, eq. 18), :math:`q' = \\tfrac{3}{16} q`.

    With :math:`k = 16\\sigma T^3/(3\\kappa\\rho)` and :math:`\\kappa\\rho h = 1` it equals
    :math:`q\\sigma T^4/h`; the factor 3/16 is the constant the paper absorbs in q. It has no
    ambient term: a cold surrounding (:math:`T_{ext} = 0`) is assumed.
    """
    T = physics.check_temperature(T)
    k = np.asarray(k, dtype=float)
    if np.any(~(k >= 0)):
        raise ValueError(f"conductivity k must be non-negative, got {k[~(k >= 0)].flat[0]!r}")
    return 3.0 / 16.0 * np.asarray(q) * k * T / h**2
