"""A solved radiative star's profiles: dense in radius, and on the returned grid.

A route returns its unknowns and the dense pieces of its integration; :class:`DenseProfile`
joins them with the central series inside :math:`r_0` and the envelope solution outside the
last piece, and :func:`assemble` samples it on a uniform grid, adding the centre and surface
rows, where some laws only have limits.
"""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np

from sphverify.stellar.boundary import envelope_state
from sphverify.stellar.star import RadiativeStar
from sphverify.stellar.structure import (
    adiabatic_gradient,
    central_expansion,
    density,
    energy_generation,
    envelope_index,
    gas_pressure_fraction,
    opacity,
    photosphere,
    radiative_gradient,
)

__all__ = ["DenseProfile", "assemble"]


class DenseProfile:
    """Dense (m, P, L, T, rho) from the centre series, the integrated pieces and the
    envelope.

    Parameters
    ----------
    z : array_like
        ln(P_c, T_c, L_s, eps0).
    laws : StarLaws
        The laws with the eigenvalue.
    pieces : sequence of (r_lo, r_hi, callable)
        Dense outputs of the integration, in order from the centre.
    params : mapping
        The star's parameters.
    """

    def __init__(self, z, laws, pieces, params):
        self.z, self.laws, self.pieces, self.params = z, laws, pieces, params
        self.r0 = pieces[0][0]
        self.r_s = pieces[-1][1]

    def __call__(self, r):
        R = self.params["R"]
        r = np.atleast_1d(np.asarray(r, dtype=float))
        if np.any(r <= 0) or np.any(r >= R):
            raise ValueError(f"dense profile defined on (0, R={R}), got radii outside it")
        y = np.empty((4, r.size))
        inner = r <= self.r0
        for i in np.flatnonzero(inner):
            y[:, i] = central_expansion(r[i], math.exp(self.z[0]), math.exp(self.z[1]),
                                        self.laws)
        for lo, hi, sol in self.pieces:
            sel = (r > lo) & (r <= hi)
            if np.any(sel):
                y[:, sel] = sol(r[sel])
        outer = r > self.r_s
        for i in np.flatnonzero(outer):
            y[:, i] = envelope_state(r[i], self.z, self.params, self.laws)
        P, T = np.exp(y[1]), np.exp(y[3])
        return {"m": y[0], "P": P, "L": y[2], "T": T, "rho": density(self.laws, P, T)}


def assemble(z, laws, profile, params, route, surface, nfev, n_points,
             wall_s) -> RadiativeStar:
    """The :class:`~sphverify.stellar.RadiativeStar` of a solved model on ``n_points`` radii.

    The arrays are made read-only: :func:`~sphverify.stellar.radiative_star` shares one
    result between callers through its cache.
    """
    M, R = params["M"], params["R"]
    P_c, T_c, L_s, eps0 = (math.exp(v) for v in z)
    r = np.linspace(0.0, R, n_points)
    inside = profile(r[1:-1])
    rho_c = density(laws, P_c, T_c)
    if surface == "photosphere":
        P_s, T_s = photosphere(M, R, L_s, laws)
        rho_s = float(density(laws, P_s, T_s))
    else:
        P_s, T_s, rho_s = 0.0, 0.0, 0.0
    m = np.concatenate([[0.0], inside["m"], [M]])
    P = np.concatenate([[P_c], inside["P"], [P_s]])
    T = np.concatenate([[T_c], inside["T"], [T_s]])
    L = np.concatenate([[0.0], inside["L"], [L_s]])
    rho = np.concatenate([[rho_c], inside["rho"], [rho_s]])
    eps_in = energy_generation(laws, inside["rho"], inside["T"])
    kappa_in = opacity(laws, inside["rho"], inside["T"])
    eps_c = energy_generation(laws, rho_c, T_c)
    # the centre's L/m is its limit eps_c; the surface's gradient is the envelope's
    # 1/(1 + n_e); at the surface itself kappa and eps are limits too (kappa -> infinity for
    # Kramers), so the surface row records the last finite neighbour instead of a limit
    grad_in = radiative_gradient(laws, inside["P"], inside["T"], inside["L"] / inside["m"],
                                 inside["rho"])
    grad_c = radiative_gradient(laws, P_c, T_c, eps_c, rho_c)
    beta_in = gas_pressure_fraction(laws, inside["P"], inside["T"])
    beta_c = gas_pressure_fraction(laws, P_c, T_c)
    if surface == "photosphere":
        # the photosphere is an ordinary point: every law has its finite value there
        grad_s = radiative_gradient(laws, P_s, T_s, L_s / M, rho_s)
        eps_s, kappa_s = energy_generation(laws, rho_s, T_s), opacity(laws, rho_s, T_s)
        beta_s = gas_pressure_fraction(laws, P_s, T_s)
    else:
        grad_s, eps_s, kappa_s = 1.0 / (1.0 + envelope_index(laws)), 0.0, kappa_in[-1]
        beta_s = beta_in[-1]
    grad_rad = np.concatenate([[grad_c], grad_in, [grad_s]])
    eps = np.concatenate([[eps_c], eps_in, [eps_s]])
    kappa = np.concatenate([[opacity(laws, rho_c, T_c)], kappa_in, [kappa_s]])
    beta = np.concatenate([[beta_c], beta_in, [beta_s]]).astype(float)
    grad_ad = adiabatic_gradient(beta)
    for array in (r, m, P, T, L, rho, eps, kappa, grad_rad, beta, grad_ad):
        array.flags.writeable = False  # shared through the cache
    return RadiativeStar(r=r, m=m, rho=rho, P=P, T=T, L=L, eps=eps, kappa=kappa,
                         grad_rad=grad_rad, grad_ad=grad_ad, beta=beta, P_c=P_c, T_c=T_c,
                         rho_c=rho_c, L_s=L_s, eps0=eps0, route=route, surface=surface,
                         nfev=int(nfev), wall_s=wall_s, params=MappingProxyType(dict(params)),
                         _profile=profile)
