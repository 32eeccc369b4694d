"""The shooting route: two integrations matched at a fitting point.

DOP853 from the central series at :math:`r_0 = 10^{-4}R` outwards and from the envelope
solution at :math:`r_s = (1 - 10^{-3})R` inwards, matched at :math:`r_f = R/5`; the four
unknowns :math:`\\ln(P_c, T_c, L_s, \\varepsilon_0)` are found by MINPACK's hybrid Powell
method (``scipy.optimize.root``) with a bounded number of evaluations, at every step of the
continuation from Eddington's standard model (:mod:`sphverify.stellar.continuation`).

With the photospheric surface the inward leg starts at :math:`r = R` itself from the
photospheric values (the analytic envelope belongs to the zero conditions only), continued
from the zero-surface model of the same star
(:func:`~sphverify.stellar.continuation.continue_to_photosphere`).
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from scipy.optimize import root

from sphverify.stellar.boundary import R_CENTRE, outer_start
from sphverify.stellar.continuation import continue_from_eddington, continue_to_photosphere
from sphverify.stellar.eddington import eddington_model
from sphverify.stellar.star import star_laws
from sphverify.stellar.structure import central_expansion
from sphverify.stellar.trial import TrialFailed, integrate

__all__ = ["DEPTH_SHOOT", "R_FIT", "MAX_FEV", "LOOSE_RTOL", "shoot", "mismatch",
           "solve_shooting"]

DEPTH_SHOOT = 1.0e-3  # envelope depth (R - r_s)/R where the inward shooting starts
# fitting point, in units of R: outward integration of the transfer equation is unstable
# (perturbations of P/T^4 grow as 1/P), so the outward leg is kept short
R_FIT = 0.2
MAX_FEV = 400         # bound on the shooting route's root-finder evaluations
LOOSE_RTOL = 1e-8     # tolerance along the continuation path; the last solve uses rtol


def shoot(z, params: Mapping[str, float], rtol: float, dense: bool = False,
          surface: str = "zero"):
    """Integrate both legs for the unknowns ``z`` = ln(P_c, T_c, L_s, eps0).

    Returns
    -------
    out, inw, calls
        The outward leg (centre to :data:`R_FIT`), the inward leg (surface to
        :data:`R_FIT`) and their right-hand-side calls.
    """
    laws = star_laws(params, math.exp(z[3]))
    R = params["R"]
    P_c, T_c = math.exp(z[0]), math.exp(z[1])
    r0, r_f = R_CENTRE * R, R_FIT * R
    centre = central_expansion(r0, P_c, T_c, laws)
    r_s, outer = outer_start(z, params, laws, surface, DEPTH_SHOOT)
    out, n_out = integrate(laws, centre, (r0, r_f), rtol, dense)
    inw, n_in = integrate(laws, outer, (r_s, r_f), rtol, dense)
    return out, inw, n_out + n_in


def mismatch(z, params: Mapping[str, float], rtol: float, counter: list,
             surface: str = "zero") -> np.ndarray:
    """Scaled difference of the two legs at the fitting point; ``counter[0]`` counts calls."""
    try:
        out, inw, calls = shoot(z, params, rtol, surface=surface)
    except (TrialFailed, FloatingPointError, ValueError, OverflowError, ZeroDivisionError):
        # an unphysical trial: a large, finite mismatch sends the root finder back
        return np.full(4, 1e3)
    counter[0] += calls
    yo, yi = out.y[:, -1], inw.y[:, -1]
    return np.array([(yo[0] - yi[0]) / params["M"], yo[1] - yi[1],
                     (yo[2] - yi[2]) / math.exp(z[2]), yo[3] - yi[3]])


def _find_root(guess, step_params, tol, counter, surface):
    result = root(mismatch, guess, args=(step_params, tol, counter, surface), method="hybr",
                  options={"xtol": 1e-12, "maxfev": MAX_FEV})
    # a root finder that stops early still returns its last point: only a mismatch near the
    # tolerance counts as converged
    if not np.all(np.isfinite(result.x)) or np.max(np.abs(result.fun)) > 1e2 * tol:
        raise TrialFailed(result.message)
    return result.x


def solve_shooting(params: Mapping[str, float], rtol: float, surface: str = "zero"):
    """Solve the radiative star by shooting.

    Parameters
    ----------
    params : mapping
        Validated parameters (:data:`~sphverify.stellar.DEFAULT_STAR`'s keys).
    rtol : float
        Relative tolerance of the final integrations.
    surface : {"zero", "photosphere"}

    Returns
    -------
    z, laws, pieces, nfev
        ln(P_c, T_c, L_s, eps0), the laws with the eigenvalue, ``(r_lo, r_hi, dense)``
        pieces of the solution and the right-hand-side calls.
    """
    counter = [0]
    last_dt = [1.0]

    def step(step_params, z, previous, dt, final):
        guess = z
        if previous is not None and dt > 0:
            # secant predictor along the continuation path
            z_prev, _ = previous
            guess = z + (z - z_prev) * dt / max(1e-300, last_dt[0])
        last_dt[0] = dt
        tol = rtol if final else max(rtol, LOOSE_RTOL)
        return _find_root(guess, step_params, tol, counter, "zero")

    z = continue_from_eddington(params, step, eddington_model(params), "shooting")
    if surface == "photosphere":
        def photo_step(step_params, zz, final):
            tol = rtol if final else max(rtol, LOOSE_RTOL)
            return _find_root(zz, step_params, tol, counter, surface)

        z = continue_to_photosphere(params, photo_step, z, "shooting")
    out, inw, calls = shoot(z, params, rtol, dense=True, surface=surface)
    laws = star_laws(params, math.exp(z[3]))
    R = params["R"]
    r_s = R if surface == "photosphere" else (1.0 - DEPTH_SHOOT) * R
    pieces = ((R_CENTRE * R, R_FIT * R, out.sol), (R_FIT * R, r_s, inw.sol))
    return z, laws, pieces, counter[0] + calls
