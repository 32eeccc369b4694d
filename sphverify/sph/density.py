"""Summation density :math:`\\rho_i = \\sum_j m_j W(|r_{ij}|, \\bar h_{ij}) + m_i W(0, h_i)`."""

from __future__ import annotations

import numba
import numpy as np

from sphverify.sph.cell_search import squared_distance
from sphverify.sph.kernels import DEFAULT_KERNEL, shape_scalar
from sphverify.sph.neighbours import NeighbourList, neighbours_for
from sphverify.sph.threads import use_threads
from sphverify.sph.validate import as_particle_field

__all__ = ["summation_density"]


@numba.njit(cache=True, inline="always")
def _inverse_power(h, dim):
    # 1/h^dim by multiplication (a power with an integer exponent is a library call)
    inv = 1.0 / h
    out = inv
    for _ in range(dim - 1):
        out *= inv
    return out


@numba.njit(cache=True, inline="always")
def _density_row(i, x, m, h, indptr, indices, kid, dim, sigma, uniform):
    # one particle's sum over its row in CSR order (the same bits whichever thread runs it);
    # with one h for all (``uniform``) the pair's 1/h^d is the particle's own, taken out of
    # the sum
    hi = h[i]
    acc = m[i] * shape_scalar(0.0, kid, dim) * _inverse_power(hi, dim)
    if uniform:
        inv = 1.0 / hi
        pairs = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            pairs += m[j] * shape_scalar(np.sqrt(squared_distance(x, i, j)) * inv, kid, dim)
        return sigma * (acc + pairs * _inverse_power(hi, dim))
    for p in range(indptr[i], indptr[i + 1]):
        j = indices[p]
        inv = 2.0 / (hi + h[j])  # 1 / hbar_ij
        w = 1.0
        for _ in range(dim):
            w *= inv
        acc += m[j] * shape_scalar(np.sqrt(squared_distance(x, i, j)) * inv, kid, dim) * w
    return sigma * acc


@numba.njit(cache=True)
def _density_serial(x, m, h, indptr, indices, kid, dim, sigma, uniform):
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = _density_row(i, x, m, h, indptr, indices, kid, dim, sigma, uniform)
    return out


@numba.njit(cache=True, parallel=True)
def _density_parallel(x, m, h, indptr, indices, kid, dim, sigma, uniform):
    out = np.empty(x.shape[0])
    for i in numba.prange(x.shape[0]):
        out[i] = _density_row(i, x, m, h, indptr, indices, kid, dim, sigma, uniform)
    return out


def _density_numpy(x, m, h, indptr, indices, kernel, dim):
    rows = np.repeat(np.arange(x.shape[0]), np.diff(indptr))
    r = np.sqrt(np.sum((x[rows] - x[indices]) ** 2, axis=1))
    hij = 0.5 * (h[rows] + h[indices])
    pair = m[indices] * kernel.shape(r / hij, dim) / hij**dim
    self_term = m * kernel.shape(0.0, dim) / h**dim
    return kernel.sigma(dim) * (self_term + np.bincount(rows, weights=pair, minlength=len(x)))


def summation_density(x, m, h, *, kernel: str = DEFAULT_KERNEL,
                      neighbours: NeighbourList | None = None, backend: str = "numba",
                      parallel: bool | None = None):
    """SPH summation density of particles ``x`` with masses ``m`` and smoothing lengths ``h``.

    ``parallel``: the particles' rows spread over numba's threads (``None``: when numba has
    more than one). Each row is summed in its CSR order by one thread, so the result is the
    same bits with any thread count.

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
        rows = _density_parallel if use_threads(parallel) else _density_serial
        rho = rows(xs, ms, hs, neighbours.indptr, neighbours.indices, kern.kid, dim,
                   kern.sigma(dim), bool(hs.min() == hs.max()))
    elif backend == "numpy":
        rho = _density_numpy(xs, ms, hs, neighbours.indptr, neighbours.indices, kern, dim)
    else:
        raise ValueError(f"unknown backend {backend!r}; use 'numba' or 'numpy'")
    out = np.empty(n)
    out[order] = rho
    return out
