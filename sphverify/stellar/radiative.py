"""The radiative star: the four structure equations solved as a two-point eigenvalue problem.

Boundary conditions (Kippenhahn, Weigert & Weiss 2012, section 11.1): :math:`m = L = 0` at
:math:`r = 0`; :math:`m = M` and at :math:`r = R` either :math:`P = T = 0` (``surface="zero"``,
the default) or the photosphere of an Eddington grey atmosphere (``surface="photosphere"``:
:math:`P = 2g/(3\\kappa)`, :math:`T^4 = L/(4\\pi R^2\\sigma)`; see
:func:`~sphverify.stellar.structure.photosphere`). Four first-order equations with five
conditions fix, for given :math:`M`, :math:`R` and material laws, one eigenvalue: here the
energy-generation constant :math:`\\varepsilon_0`, with the central pressure and temperature
and the surface luminosity as the other unknowns. In these units the only constant
combination that matters is :math:`\\varepsilon_0\\kappa_0/\\sigma` (homology): changing
:math:`\\sigma/\\kappa_0` rescales :math:`L` and :math:`\\varepsilon_0` and leaves
:math:`\\rho, P, T` unchanged.

Two routes, sharing only the boundary expansions (:mod:`sphverify.stellar.boundary`), both
continued from Eddington's standard model (:mod:`sphverify.stellar.continuation`):

``"shooting"``
    DOP853 from the centre and from the surface, matched at a fitting point by a root finder
    (:mod:`sphverify.stellar.shooting`).
``"bvp"``
    ``scipy.integrate.solve_bvp`` on the whole interior (:mod:`sphverify.stellar.collocation`).

The photospheric surface is offered by the shooting route only. A photospheric model exists
only for an optically thick star: with the default :math:`\\sigma = \\kappa_0 = 1`,
:math:`T_{eff}/T_c \\approx 0.2` and the continuation finds no model below
:math:`\\sigma = \\kappa_0 \\approx 1.9`; :math:`\\sigma = \\kappa_0 = 10^8` (the same
zero-surface model) gives :math:`T_{eff}/T_c = 2\\times 10^{-3}`.

Radiation pressure (``a_rad > 0``, Eddington 1926, chapter VI; Kippenhahn et al. 2012, chapter
13) enters through the density :math:`\\rho = \\mu(P - a_{rad}T^4/3)/(\\mathcal{R}T)` in
every equation, the central expansion and the envelope; the continuation then starts from
Eddington's standard model with radiation, :math:`\\beta` from his quartic
(:func:`~sphverify.stellar.eddington.eddington_beta`).

Units: :math:`G = M = R = k_B/m_H = 1` by default (see
:func:`~sphverify.stellar.diagnostics.unit_conversions`).
"""

from __future__ import annotations

import time
from functools import lru_cache

import numpy as np

from sphverify.stellar.collocation import solve_collocation
from sphverify.stellar.profile import DenseProfile, assemble
from sphverify.stellar.shooting import solve_shooting
from sphverify.stellar.star import DEFAULT_STAR, SURFACES, RadiativeStar, validate

__all__ = ["radiative_star", "solve_radiative_star"]

ROUTES = {"shooting": solve_shooting, "bvp": solve_collocation}
#: default and tightest tolerance of each route: tighter requests exhaust solve_bvp's mesh in
#: double precision, and DOP853 resets a tolerance below 100 machine epsilon
DEFAULT_RTOL = {"shooting": 1e-12, "bvp": 1e-9}
LOWEST_RTOL = {"shooting": 1e-13, "bvp": 1e-9}


def radiative_star(M: float = 1.0, R: float = 1.0, *, route: str = "shooting",
                   rtol: float | None = None, n_points: int = 401, surface: str = "zero",
                   **laws: float) -> RadiativeStar:
    """Solve the structure of a radiative star of mass ``M`` and radius ``R``.

    Results are cached on the arguments (the models are deterministic and take seconds), so
    the returned arrays are read-only. See :func:`solve_radiative_star` for the parameters.

    Examples
    --------
    The default star (Kramers opacity, :math:`\\varepsilon \\propto \\rho T^4`) is radiative
    throughout, with the luminosity of :data:`~sphverify.stellar.DEFAULT_STAR`'s note:

    >>> star = radiative_star()
    >>> star.radiative_throughout, round(star.L_s, 4)
    (True, 0.0124)
    """
    return _cached_star(float(M) if _is_number(M) else M, float(R) if _is_number(R) else R,
                        route, rtol, n_points, surface, tuple(sorted(laws.items())))


def _is_number(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value,
                                                                                        bool)


@lru_cache(maxsize=32)
def _cached_star(M, R, route, rtol, n_points, surface, laws):
    return solve_radiative_star(M, R, route=route, rtol=rtol, n_points=n_points,
                                surface=surface, **dict(laws))


def solve_radiative_star(M: float = 1.0, R: float = 1.0, *, route: str = "shooting",
                         rtol: float | None = None, n_points: int = 401,
                         surface: str = "zero", **laws: float) -> RadiativeStar:
    """Solve the structure of a radiative star of mass ``M`` and radius ``R``.

    Parameters
    ----------
    M, R : float
        Mass and radius (units: G = M = R = 1 by default).
    route : {"shooting", "bvp"}
        Shooting with a fitting point, or ``scipy.integrate.solve_bvp``.
    rtol : float, optional
        Relative tolerance of the integrator (shooting; default 1e-12, in [1e-13, 1e-3]) or
        of the collocation residual (bvp; default 1e-9, in [1e-9, 1e-3]: tighter requests
        exhaust solve_bvp's mesh in double precision).
    n_points : int
        Number of grid points from the centre to the surface, at least 3.
    surface : {"zero", "photosphere"}
        Surface conditions at :math:`r = R`: :math:`P = T = 0` (default), or the Eddington grey
        photosphere :math:`P = 2GM/(3R^2\\kappa)`, :math:`T^4 = L/(4\\pi R^2\\sigma)`
        (:func:`~sphverify.stellar.structure.photosphere`); shooting route only, and for an
        optically thick star (see the module docstring).
    **laws : float
        Any of ``G, mu, gas_constant, sigma, kappa0, a, b, lam, nu, a_rad`` (see
        :data:`~sphverify.stellar.DEFAULT_STAR`): opacity :math:`\\kappa_0\\rho^a T^b`, energy
        generation :math:`\\varepsilon_0\\rho^\\lambda T^\\nu`, ideal gas of mean molecular
        weight ``mu`` plus radiation pressure :math:`a_{rad}T^4/3` (``a_rad = 0``, the
        default, is none; :math:`a_{rad} = 4\\sigma/c` in the same units).

    Returns
    -------
    RadiativeStar
        Profiles, radiative against adiabatic gradient, the eigenvalue ``eps0``.

    Raises
    ------
    ValueError
        For a non-positive or non-finite ``M``, ``R``, constant, a negative ``a_rad``, an
        unknown law name, route or surface.
    StructureError
        (a ValueError) when the parameters admit no radiative-zero model or the iteration
        finds none within its bounded number of trials.
    """
    start = time.perf_counter()
    unknown = set(laws) - set(DEFAULT_STAR)
    if unknown:
        raise ValueError(f"radiative star: unknown parameters {sorted(unknown)}; known: "
                         f"{sorted(set(DEFAULT_STAR) - {'M', 'R'})}")
    if route not in ROUTES:
        raise ValueError(f"radiative star: route must be 'shooting' or 'bvp', got {route!r}")
    if surface not in SURFACES:
        raise ValueError(f"radiative star: surface must be one of {SURFACES}, got {surface!r}")
    if surface == "photosphere" and route != "shooting":
        raise ValueError(f"radiative star: surface 'photosphere' is offered by the shooting "
                         f"route only, got route {route!r}")
    lowest = LOWEST_RTOL[route]
    if rtol is None:
        rtol = DEFAULT_RTOL[route]
    if not (lowest <= rtol <= 1e-3):
        raise ValueError(f"radiative star: rtol of the {route} route must lie in "
                         f"[{lowest}, 1e-3], got {rtol!r}")
    if isinstance(n_points, bool) or not isinstance(n_points, int) or n_points < 3:
        raise ValueError(f"radiative star: n_points must be an integer >= 3, got {n_points!r}")
    params = dict(DEFAULT_STAR)
    params.update(laws)
    params.update(M=M, R=R)
    validate(params)
    params = {k: float(v) for k, v in params.items()}
    z, law, pieces, nfev = ROUTES[route](params, rtol, surface)
    profile = DenseProfile(z, law, pieces, params)
    return assemble(z, law, profile, params, route, surface, nfev, n_points,
                    time.perf_counter() - start)
