"""Pressure force, artificial viscosity and the adiabatic energy equation, in grad-h form.

The conservative, symmetric equations derived from the Lagrangian with variable h
(Springel & Hernquist 2002; Price & Monaghan 2007, eqs. 13-15; Price 2012, *J. Comput. Phys.*
231, 759, eqs. 33-35):

.. math::

    \\frac{d\\mathbf v_i}{dt} = -\\sum_j m_j\\left[\\frac{P_i}{\\Omega_i\\rho_i^2}\\nabla_i W_{ij}(h_i)
    + \\frac{P_j}{\\Omega_j\\rho_j^2}\\nabla_i W_{ij}(h_j) + \\Pi_{ij}\\,\\overline{\\nabla_i W_{ij}}
    \\right],

.. math::

    \\frac{du_i}{dt} = \\frac{P_i}{\\Omega_i\\rho_i^2}\\sum_j m_j\\,\\mathbf v_{ij}\\cdot
    \\nabla_i W_{ij}(h_i) + \\frac12\\sum_j m_j \\Pi_{ij}\\,\\mathbf v_{ij}\\cdot
    \\overline{\\nabla_i W_{ij}},

with :math:`\\overline{\\nabla W} = (\\nabla W(h_i) + \\nabla W(h_j))/2` and Monaghan's (1992,
*ARA&A* 30, 543, eq. 4.1) artificial viscosity, switched off by ``alpha = beta = 0``:

.. math::

    \\Pi_{ij} = \\frac{-\\alpha \\bar c_{ij} \\mu_{ij} + \\beta \\mu_{ij}^2}{\\bar\\rho_{ij}}, \\quad
    \\mu_{ij} = \\frac{\\bar h_{ij}\\,\\mathbf v_{ij}\\cdot\\mathbf r_{ij}}{r_{ij}^2 + 0.01\\bar h_{ij}^2}
    \\ \\text{when}\\ \\mathbf v_{ij}\\cdot\\mathbf r_{ij} < 0,\\ 0\\ \\text{otherwise}.

With self-gravity the softening's own grad-h term :math:`G\\zeta_i/\\Omega_i` joins
:math:`P_i/(\\Omega_i\\rho_i^2)` in the force
(:func:`~sphverify.sph.hydro.gravity.softening_correction`).

Every pair term is antisymmetric in (i, j), so total momentum and angular momentum are
conserved to round-off, and :math:`\\sum_i m_i(\\mathbf v_i\\cdot\\dot{\\mathbf v}_i + \\dot u_i)
= 0`. The loop runs over rows (particle i gathers from its neighbours), serially: each
particle's sum has one order whatever the thread count.
"""

from __future__ import annotations

import numba
import numpy as np

from sphverify.sph.kernels import get_kernel, shape_derivative_scalar
from sphverify.sph.neighbours import squared_distance

__all__ = ["hydro_forces"]


@numba.njit(cache=True)
def _forces(x, v, m, h, rho, omega, P, c, zeta, indptr, indices, alpha, beta, kid, dim, sigma,
            support):
    n = x.shape[0]
    acc = np.zeros((n, dim))
    dudt = np.zeros(n)
    mu_max = np.zeros(n)
    dx = np.empty(dim)
    for i in range(n):
        pi_term = P[i] / (omega[i] * rho[i] * rho[i])
        fi_term = pi_term + zeta[i] / omega[i]
        hi_inv = 1.0 / h[i]
        work = 0.0
        heat = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            r2 = squared_distance(x, i, j)
            vr = 0.0
            for a in range(dim):
                dx[a] = x[i, a] - x[j, a]
                vr += (v[i, a] - v[j, a]) * dx[a]
            r = np.sqrt(r2)
            # W'(r, h)/r for i's and j's smoothing lengths (zero beyond each support)
            gi = 0.0
            qi = r * hi_inv
            if qi < support:
                gi = sigma * shape_derivative_scalar(qi, kid, dim) * hi_inv ** (dim + 1) / r
            gj = 0.0
            hj_inv = 1.0 / h[j]
            qj = r * hj_inv
            if qj < support:
                gj = sigma * shape_derivative_scalar(qj, kid, dim) * hj_inv ** (dim + 1) / r
            fj_term = P[j] / (omega[j] * rho[j] * rho[j]) + zeta[j] / omega[j]
            visc = 0.0
            if vr < 0.0:
                hbar = 0.5 * (h[i] + h[j])
                mu = hbar * vr / (r2 + 0.01 * hbar * hbar)
                visc = (-alpha * 0.5 * (c[i] + c[j]) * mu + beta * mu * mu) / (
                    0.5 * (rho[i] + rho[j]))
                if -mu > mu_max[i]:
                    mu_max[i] = -mu
            gbar = 0.5 * (gi + gj)
            scale = m[j] * (fi_term * gi + fj_term * gj + visc * gbar)
            for a in range(dim):
                acc[i, a] -= scale * dx[a]
            work += m[j] * vr * gi
            heat += m[j] * visc * vr * gbar
        dudt[i] = pi_term * work + 0.5 * heat
    return acc, dudt, mu_max


def hydro_forces(x, v, m, h, rho, omega, P, c, indptr, indices, *, alpha=1.0, beta=2.0,
                 kernel="cubic", zeta=None):
    r"""Acceleration, :math:`du/dt` and the largest :math:`|\mu_{ij}|` per particle.

    All arrays are per particle, in one order, with the CSR pairs of
    :func:`~sphverify.sph.hydro.smoothing.adapt_smoothing`; ``alpha``, ``beta`` Monaghan's
    viscosity coefficients (0, 0 switches it off); ``zeta`` the softening's grad-h term
    :math:`G\zeta_i` of :func:`~sphverify.sph.hydro.gravity.softening_correction` when
    self-gravity is on (it joins :math:`P_i/(\Omega_i\rho_i^2)` in the force, not in du/dt).
    """
    kern = get_kernel(kernel)
    x = np.ascontiguousarray(x, dtype=float)
    dim = x.shape[1]
    zeta = np.zeros(len(x)) if zeta is None else np.ascontiguousarray(zeta, dtype=float)
    return _forces(x, np.ascontiguousarray(v, dtype=float), m, h, rho, omega, P, c, zeta, indptr,
                   indices, float(alpha), float(beta), kern.kid, dim, kern.sigma(dim),
                   kern.support)
