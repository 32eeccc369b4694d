"""Where the integrations start: the outer boundary states of a radiative star.

The structure equations are singular at both ends, so neither route integrates from
:math:`r = 0` or (for the zero surface) from :math:`r = R`. At the centre they start from the
series :func:`~sphverify.stellar.structure.central_expansion` at :data:`R_CENTRE`; at the
surface from the radiative-zero envelope solution a little below :math:`R`
(:func:`envelope_state`), or, for the photospheric surface, from the grey photosphere at
:math:`R` itself (:func:`photospheric_state`). Both routes and the dense profile share these.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from sphverify.stellar.structure import (
    StarLaws,
    envelope,
    envelope_mass_and_luminosity,
    photosphere,
)
from sphverify.stellar.trial import integrate

__all__ = ["R_CENTRE", "ENVELOPE_REFINE", "ENVELOPE_RTOL", "envelope_state",
           "photospheric_state", "outer_start"]

R_CENTRE = 1.0e-4     # start of the central series, in units of R (next term O(r^4) ~ 1e-16)
ENVELOPE_REFINE = 1e-2  # with radiation: depth of the envelope start relative to r_s's depth
ENVELOPE_RTOL = 1e-12   # tolerance of the integration from there to r_s


def envelope_state(r_s: float, z, params: Mapping[str, float], laws: StarLaws) -> np.ndarray:
    """(m, ln P, L, ln T) at r_s from the envelope solution with its first-order mass and
    luminosity corrections.

    With radiation pressure the envelope formula is a local approximation (constant
    :math:`\\beta`), so it is applied :data:`ENVELOPE_REFINE` times closer to the surface and
    the structure equations are integrated inwards from there to ``r_s``: the error of the
    envelope's :math:`P`-:math:`T` relation decays inwards as (depth ratio)^(2 n_e + 2), about
    1e-17 over the factor 100, and what is left is confined to the thinner outer layer.

    Parameters
    ----------
    r_s : float
        Radius of the state, below ``R``.
    z : array_like
        The unknowns :math:`\\ln(P_c, T_c, L_s, \\varepsilon_0)`; only ``L_s`` enters.
    params : mapping
        The star's parameters (``M``, ``R``).
    laws : StarLaws
    """
    M, R, L_s = params["M"], params["R"], math.exp(z[2])
    start = r_s if laws.a_rad == 0.0 else R - ENVELOPE_REFINE * (R - r_s)
    P, T = envelope(start, M, R, L_s, laws)
    dm, dL = envelope_mass_and_luminosity(start, M, R, L_s, laws)
    state = np.array([M - dm, math.log(float(P)), L_s - dL, math.log(float(T))])
    if laws.a_rad == 0.0:
        return state
    sol, _ = integrate(laws, state, (start, r_s), ENVELOPE_RTOL, False)
    return sol.y[:, -1]


def photospheric_state(z, params: Mapping[str, float], laws: StarLaws) -> np.ndarray:
    """(m, ln P, L, ln T) at r = R from the grey photosphere for the luminosity exp(z[2])."""
    M, R, L_s = params["M"], params["R"], math.exp(z[2])
    P, T = photosphere(M, R, L_s, laws)
    return np.array([M, math.log(P), L_s, math.log(T)])


def outer_start(z, params: Mapping[str, float], laws: StarLaws, surface: str,
                depth: float) -> tuple[float, np.ndarray]:
    """Radius and state where the inward integration starts: the envelope solution at the
    given depth (zero surface) or the photosphere at R itself."""
    if surface == "photosphere":
        return params["R"], photospheric_state(z, params, laws)
    r_s = (1.0 - depth) * params["R"]
    return r_s, envelope_state(r_s, z, params, laws)
