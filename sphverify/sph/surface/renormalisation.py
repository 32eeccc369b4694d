"""The SPH renormalisation matrix of Marrone et al. (2010) and its smallest eigenvalue.

.. math::

    B_i = \\sum_j V_j (\\mathbf r_j - \\mathbf r_i)\\otimes\\nabla_i W_{ij}

is the identity wherever the neighbourhood is full (:math:`\\int -x\\, \\partial_x W\\, dV = 1`),
whatever the particle masses, and its smallest eigenvalue :math:`\\lambda_i` is about 1/2 on a
flat free surface. With the number-density volumes :math:`V_j = 1/\\sum_k W_{jk}` it does not
see a contact of particle masses at all, where both of Brookshaw's (1994) surface vectors do.

The matrix sum exists jitted (serial) and as a numpy twin with the same numbers.
"""

from __future__ import annotations

import numba
import numpy as np

from sphverify.sph.density import summation_density
from sphverify.sph.kernels import DEFAULT_KERNEL, shape_derivative_scalar
from sphverify.sph.neighbours import NeighbourList
from sphverify.sph.surface._pairs import check_backend, pair_distance, pairs, prepare, unsort
from sphverify.sph.threads import use_threads

__all__ = ["number_density_volume", "renormalisation_matrix", "renormalisation_eigenvalue"]


@numba.njit(cache=True, inline="always")
def _renormalisation_row(i, out, x, volume, h, indptr, indices, kid, dim, sigma):
    for p in range(indptr[i], indptr[i + 1]):
        j = indices[p]
        r, hij = pair_distance(x, h, i, j, dim)
        power = hij  # hij^(d+1) by products
        for _ in range(dim):
            power *= hij
        # (r_j - r_i) (x) grad_i W_ij = -(r_j - r_i) (x) (r_j - r_i) W'/r
        weight = -volume[j] * sigma * shape_derivative_scalar(r / hij, kid, dim) / (power * r)
        for a in range(dim):
            for b in range(dim):
                out[i, a, b] += weight * (x[j, a] - x[i, a]) * (x[j, b] - x[i, b])


@numba.njit(cache=True)
def _renormalisation_serial(x, volume, h, indptr, indices, kid, dim, sigma):
    out = np.zeros((x.shape[0], dim, dim))
    for i in range(x.shape[0]):
        _renormalisation_row(i, out, x, volume, h, indptr, indices, kid, dim, sigma)
    return out


@numba.njit(cache=True, parallel=True)
def _renormalisation_parallel(x, volume, h, indptr, indices, kid, dim, sigma):
    # each row summed by one thread in CSR order: the serial loop's bits
    out = np.zeros((x.shape[0], dim, dim))
    for i in numba.prange(x.shape[0]):
        _renormalisation_row(i, out, x, volume, h, indptr, indices, kid, dim, sigma)
    return out


def _renormalisation_numpy(x, volume, h, nl, kernel, dim):
    i, j, dx, r, hij = pairs(x, h, nl)
    weight = -volume[j] * kernel.sigma(dim) * kernel.shape_derivative(r / hij, dim) / (
        hij ** (dim + 1) * r)
    out = np.zeros((len(x), dim, dim))
    for a in range(dim):
        for b in range(dim):
            out[:, a, b] = np.bincount(i, weights=weight * dx[:, a] * dx[:, b], minlength=len(x))
    return out


def number_density_volume(x, h, *, kernel: str = DEFAULT_KERNEL,
                          neighbours: NeighbourList | None = None) -> np.ndarray:
    """Volumes from the particle number density, :math:`V_i = 1/\\sum_j W_{ij}` (self included).

    Independent of the particle masses, so a contact of masses on a uniform lattice is invisible
    to sums weighted with these volumes.
    """
    return 1.0 / summation_density(x, 1.0, h, kernel=kernel, neighbours=neighbours)


def renormalisation_matrix(x, volume, h, *, kernel: str = DEFAULT_KERNEL,
                           neighbours: NeighbourList | None = None,
                           backend: str = "numba", parallel: bool | None = None) -> np.ndarray:
    """:math:`B_i = \\sum_j V_j (\\mathbf r_j - \\mathbf r_i)\\otimes\\nabla_i W_{ij}`.

    Shape (N, d, d): the SPH renormalisation matrix of Marrone et al. (2010); it is the
    identity for a full neighbourhood (:math:`\\int -x\\, \\partial_x W\\, dV = 1`) and
    symmetric for radial kernels. ``parallel``: the rows over numba's threads (``None``: when
    numba has more than one), the same bits.
    """
    check_backend(backend)
    xs, vs, hs, kern, nl = prepare(x, volume, h, kernel, neighbours)
    dim = xs.shape[1]
    if backend == "numpy":
        B = _renormalisation_numpy(xs, vs, hs, nl, kern, dim)
    else:
        loop = _renormalisation_parallel if use_threads(parallel) else _renormalisation_serial
        B = loop(xs, vs, hs, nl.indptr, nl.indices, kern.kid, dim, kern.sigma(dim))
    return unsort(B, nl)


def renormalisation_eigenvalue(x, volume, h, **options) -> np.ndarray:
    """Smallest eigenvalue :math:`\\lambda_i` of :func:`renormalisation_matrix` (Marrone et al.
    2010): about 1 inside, about 1/2 on a flat free surface, lower at edges and corners."""
    return np.linalg.eigvalsh(renormalisation_matrix(x, volume, h, **options))[:, 0]
