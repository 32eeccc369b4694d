"""Summation density :math:`\\rho_i = \\sum_j m_j W(|r_{ij}|, \\bar h_{ij}) + m_i W(0, h_i)`."""

from __future__ import annotations

import numba
import numpy as np

from sphverify.sph.kernels import DEFAULT_KERNEL, shape_scalar
from sphverify.sph.neighbours import NeighbourList, neighbours_for, squared_distance
from sphverify.sph.validate import as_particle_field

__all__ = ["summation_density"]


@numba.njit(cache=True)
def _density(x, m, h, indptr, indices, kid, dim, sigma):
    n = x.shape[0]
    out = np.empty(n)
    for i in range(n):
        acc = m[i] * shape_scalar(0.0, kid, dim) / h[i] ** dim
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            r2 = squared_distance(x, i, j)
            hij = 0.5 * (h[i] + h[j])
            acc += m[j] * shape_scalar(np.sqrt(r2) / hij, kid, dim) / hij**dim
        out[i] = sigma * acc
    return out


def _density_numpy(x, m, h, indptr, indices, kernel, dim):
    rows = np.repeat(np.arange(x.shape[0]), np.diff(indptr))
    r = np.sqrt(np.sum((x[rows] - x[indices]) ** 2, axis=1))
    hij = 0.5 * (h[rows] + h[indices])
    pair = m[indices] * kernel.shape(r / hij, dim) / hij**dim
    self_term = m * kernel.shape(0.0, dim) / h**dim
    return kernel.sigma(dim) * (self_term + np.bincount(rows, weights=pair, minlength=len(x)))


def summation_density(x, m, h, *, kernel: str = DEFAULT_KERNEL,
                      neighbours: NeighbourList | None = None, backend: str = "numba"):
    """SPH summation density of particles ``x`` with masses ``m`` and smoothing lengths ``h``.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.arange(-20.0, 21.0)[:, None]       # unit spacing, unit masses
    >>> round(float(summation_density(x, 1.0, 1.3)[20]), 2)   # a lattice sum close to 1
    1.0
    """
    x, h, kern, neighbours = neighbours_for(x, h, kernel, neighbours)
    n, dim = x.shape
    m = as_particle_field("mass m", m, n, positive=True)
    order = neighbours.order
    xs, ms, hs = np.ascontiguousarray(x[order]), m[order], h[order]
    if backend == "numba":
        rho = _density(xs, ms, hs, neighbours.indptr, neighbours.indices, kern.kid, dim,
                       kern.sigma(dim))
    elif backend == "numpy":
        rho = _density_numpy(xs, ms, hs, neighbours.indptr, neighbours.indices, kern, dim)
    else:
        raise ValueError(f"unknown backend {backend!r}; use 'numba' or 'numpy'")
    out = np.empty(n)
    out[order] = rho
    return out
