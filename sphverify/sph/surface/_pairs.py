"""Pair geometry shared by the surface-vector sums of Brookshaw (1994, eqs. 23 and 24) and the
renormalisation matrix of Marrone et al. (2010): the distance :math:`r_{ij}` and the mean
smoothing length :math:`\\bar h_{ij} = (h_i + h_j)/2` of a pair, the checked and sorted inputs
of the front ends, and the return to the caller's particle order.
"""

from __future__ import annotations

import numba
import numpy as np

from sphverify.sph.neighbours import neighbours_for
from sphverify.sph.validate import as_particle_field


@numba.njit(cache=True)
def pair_distance(x, h, i, j, dim):
    """:math:`|\\mathbf r_j - \\mathbf r_i|` and :math:`\\bar h_{ij}` (jitted, one pair)."""
    r2 = 0.0
    for a in range(dim):
        d = x[j, a] - x[i, a]
        r2 += d * d
    return np.sqrt(r2), 0.5 * (h[i] + h[j])


def pairs(x, h, nl):
    """Every pair of the list at once (numpy): i, j, :math:`\\mathbf r_j - \\mathbf r_i`,
    :math:`r_{ij}`, :math:`\\bar h_{ij}`."""
    i = np.repeat(np.arange(x.shape[0]), np.diff(nl.indptr))
    j = nl.indices
    dx = x[j] - x[i]                       # r_j - r_i
    r = np.sqrt(np.sum(dx * dx, axis=1))
    hij = 0.5 * (h[i] + h[j])
    return i, j, dx, r, hij


def prepare(x, volume, h, kernel, neighbours):
    """Checked inputs in the neighbour list's order: x, V, h (contiguous), kernel, list."""
    x, h, kern, neighbours = neighbours_for(x, h, kernel, neighbours)
    volume = as_particle_field("volume V", volume, len(x), positive=True)
    order = neighbours.order
    return (np.ascontiguousarray(x[order]), np.ascontiguousarray(volume[order]),
            np.ascontiguousarray(h[order]), kern, neighbours)


def check_backend(backend):
    if backend not in ("numba", "numpy"):
        raise ValueError(f"unknown backend {backend!r}; use 'numba' or 'numpy'")


def unsort(values, nl):
    """Per-particle ``values`` in the list's order back in the caller's order."""
    out = np.empty_like(values)
    out[nl.order] = values
    return out
