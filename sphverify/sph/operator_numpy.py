"""The numpy twin of :mod:`sphverify.sph.operator`: Brookshaw's precomputed pair weights and
the rate they give, in array operations over the neighbour list's directed pairs.

The weights, in the neighbour list's space order (row i, column j = ``indices[p]``),

.. math::

    c_{ij} = -\\frac{\\sigma_d}{\\rho_i} \\frac{m_j}{\\rho_j}
    \\frac{f'(r_{ij} / \\bar h_{ij})}{\\bar h_{ij}^{d+1}\\, r_{ij}} \\ge 0,
    \\qquad \\bar h_{ij} = \\frac{h_i + h_j}{2},

with the power :math:`\\bar h_{ij}^{-(d+1)}` multiplied out from :math:`2/(h_i + h_j)` as the
jitted loop does, and the rate :math:`\\dot u_i = \\sum_j c_{ij}\\, \\kappa(k_i, k_j)
(T_j - T_i)`, :math:`\\kappa = k_i + k_j` (arithmetic) or :math:`4 k_i k_j / (k_i + k_j)`
(harmonic), summed per row with ``np.bincount``. The same numbers as the jitted loops up to
the order of each row's sum (round-off); :class:`sphverify.sph.operator.BrookshawOperator`
uses these with ``backend="numpy"``, and :func:`rows_of` and :func:`kappa` for its pairs and
matrix with either backend.
"""

from __future__ import annotations

import numpy as np

__all__ = ["rows_of", "weights", "second_moments", "kappa", "rate"]


def rows_of(indptr):
    """The row (particle i, space order) of every directed pair of a CSR neighbour list."""
    return np.repeat(np.arange(indptr.size - 1), np.diff(indptr))


def weights(x, m, rho, h, indptr, indices, kernel, dim):
    """:math:`c_{ij}` for every directed pair, in space order (arguments in space order)."""
    i, j = rows_of(indptr), indices
    r = np.sqrt(np.sum((x[i] - x[j]) ** 2, axis=1))
    hinv = 2.0 / (h[i] + h[j])
    power = hinv.copy()
    for _ in range(dim):
        power *= hinv
    factor = kernel.shape_derivative(r * hinv, dim) * power / r
    return (-kernel.sigma(dim) / rho)[i] * (m / rho)[j] * factor


def second_moments(x, rho, indptr, indices, c):
    """:math:`M_i = \\rho_i \\sum_j c_{ij} r_{ij}^2` in space order (arguments in space
    order)."""
    i, j = rows_of(indptr), indices
    r2 = np.sum((x[i] - x[j]) ** 2, axis=1)
    return rho * np.bincount(i, weights=c * r2, minlength=x.shape[0])


def kappa(ki, kj, harmonic):
    """:math:`\\kappa(k_i, k_j)`: the harmonic mean's :math:`4 k_i k_j / (k_i + k_j)` or the
    arithmetic :math:`k_i + k_j`."""
    return 4.0 * ki * kj / (ki + kj) if harmonic else ki + kj


def rate(Ts, ks, indptr, indices, c, harmonic):
    """The rate in space order; ``ks`` a per-particle array or a float (constant k)."""
    i, j = rows_of(indptr), indices
    if np.ndim(ks) == 0:
        constant = float(kappa(ks, ks, harmonic))
        terms = c * (Ts[j] - Ts[i])
        return constant * np.bincount(i, weights=terms, minlength=Ts.size)
    terms = c * kappa(ks[i], ks[j], harmonic) * (Ts[j] - Ts[i])
    return np.bincount(i, weights=terms, minlength=Ts.size)
