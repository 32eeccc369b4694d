"""Neighbour lists in compressed sparse row (CSR) form, from the compiled cell search.

:func:`find_neighbours` bins the particles into cells (a counting sort,
:func:`sphverify.sph.cell_search.cell_grid`) and renumbers them in cell order, so that
neighbours sit close in memory; each particle's row comes from the cells its reach touches,
its partners in ascending order. The list keeps that permutation, and the operators apply it
and undo it, so callers may pass particles in any order and get results in their own order.
Fixed-particle scenes build the list once and reuse it. The former search (cKDTree pairs, the
same pair set) is the tests' and the benchmark's reference, outside the package:
``benchmarks/reference_neighbours.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from sphverify.sph.cell_search import mean_support_rows, squared_distance
from sphverify.sph.kernels import DEFAULT_KERNEL, get_kernel
from sphverify.sph.validate import as_positions, as_smoothing_length

__all__ = ["NeighbourList", "find_neighbours", "neighbours_for", "pairs_to_csr",
           "neighbours_from_pairs"]


@dataclass(frozen=True, eq=False)
class NeighbourList:
    """Pairs within the kernel support, in CSR form over space-ordered particles.

    Attributes
    ----------
    order : permutation; ``x[order]`` are the particles in space order (the cell order of
        :func:`find_neighbours`' grid).
    indptr, indices : CSR rows over the ordered particles; row ``a`` lists the ordered
        indices ``b != a`` with :math:`|x_a - x_b| < q_s (h_a + h_b)/2` (from
        :func:`find_neighbours` in ascending order; with one h, a pair exactly at the support
        included).
    kernel : name of the kernel whose support defined the list.
    n, dim : particle count and dimension.
    h : the smoothing lengths (in the caller's order) the list was built for.
    """

    order: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    kernel: str
    n: int
    dim: int
    h: np.ndarray

    @property
    def n_pairs(self) -> int:
        """Number of directed pairs (each unordered pair counted twice)."""
        return int(self.indptr[-1])

    @property
    def mean_neighbours(self) -> float:
        return self.n_pairs / self.n

    def pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Directed pairs ``(i, j)`` in the caller's particle order."""
        rows = np.repeat(np.arange(self.n), np.diff(self.indptr))
        return self.order[rows], self.order[self.indices]

    def check(self, x: np.ndarray, h: np.ndarray) -> None:
        """Raise if this list was built for other particles than ``x`` with ``h``."""
        if x.shape != (self.n, self.dim):
            raise ValueError(
                f"neighbour list was built for {self.n} particles in {self.dim}D, "
                f"got positions of shape {x.shape}"
            )
        if not np.array_equal(np.broadcast_to(h, (self.n,)), self.h):
            raise ValueError("neighbour list was built for other smoothing lengths than h")


@numba.njit(cache=True)
def _pairs_to_csr(n, first, second):
    counts = np.zeros(n + 1, dtype=np.int64)
    for p in range(first.size):
        counts[first[p] + 1] += 1
        counts[second[p] + 1] += 1
    indptr = np.cumsum(counts)
    fill = indptr[:-1].copy()
    indices = np.empty(indptr[-1], dtype=np.int64)
    for p in range(first.size):
        a, b = first[p], second[p]
        indices[fill[a]] = b
        fill[a] += 1
        indices[fill[b]] = a
        fill[b] += 1
    return indptr, indices


def _pairs_to_csr_numpy(n, first, second):
    # the jitted twin fills each row in pair order, a pair's two entries one after the other
    rows = np.empty(2 * first.size, dtype=np.int64)
    cols = np.empty(2 * first.size, dtype=np.int64)
    rows[0::2], rows[1::2] = first, second
    cols[0::2], cols[1::2] = second, first
    indices = cols[np.argsort(rows, kind="stable")]
    indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n))])
    return indptr.astype(np.int64), indices


def pairs_to_csr(n: int, first: np.ndarray, second: np.ndarray, *, jit: bool = True):
    """Symmetric CSR rows from unordered pairs ``(first[p], second[p])``."""
    first = np.ascontiguousarray(first, dtype=np.int64)
    second = np.ascontiguousarray(second, dtype=np.int64)
    if jit:
        return _pairs_to_csr(n, first, second)
    return _pairs_to_csr_numpy(n, first, second)


def find_neighbours(x, h, *, kernel: str = DEFAULT_KERNEL,
                    parallel: bool | None = None) -> NeighbourList:
    """Build the neighbour list of particles ``x`` (shape (N, d)) with smoothing lengths ``h``.

    Two particles are neighbours when :math:`|x_i - x_j| < q_s \\bar h_{ij}`, with
    :math:`\\bar h_{ij} = (h_i + h_j)/2` and :math:`q_s` the kernel's support in units of h
    (2 for the cubic B-spline and the Wendland kernels, 3 for the Gaussian); with one h for
    all a pair exactly at the support is kept (the test is ``r^2 <= (q_s h)^2``, as the former
    cKDTree search had it; the kernel is zero there).

    The compiled cell search of :mod:`sphverify.sph.cell_search`
    (:func:`~sphverify.sph.cell_search.mean_support_rows`): the particles binned by a
    counting sort into cells of half the smallest search reach, ``order`` their cell order,
    and each particle's row, its partners in ascending order, from the cells its reach
    touches. ``parallel``: the rows over numba's threads (``None``: when numba has more than
    one), each row the serial pass's: the same list for any thread count. Coincident
    particles (r = 0) are refused by name.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.arange(10.0)[:, None]
    >>> find_neighbours(x, 0.9).mean_neighbours   # support 1.8: the nearest on each side
    1.8
    """
    x = as_positions(x)
    h = as_smoothing_length(h, len(x))
    kern = get_kernel(kernel)
    order, indptr, indices, coincident = mean_support_rows(x, h, float(kern.support),
                                                           parallel)
    if coincident:
        _refuse_coincident(x, order, indptr, indices)
    return NeighbourList(order=order, indptr=indptr, indices=indices, kernel=kern.name,
                         n=len(x), dim=x.shape[1], h=h)


def _refuse_coincident(x, order, indptr, indices):
    # the first pair at r^2 = 0 in the rows' order, named by the caller's indices
    r2 = _squared_distances(np.ascontiguousarray(x[order]), indptr, indices)
    p = int(np.flatnonzero(r2 == 0.0)[0])
    row = int(np.searchsorted(indptr, p, side="right") - 1)
    a, b = sorted((int(order[row]), int(order[indices[p]])))
    raise ValueError(f"coincident particles {a} and {b} at {x[a].tolist()}")


@numba.njit(cache=True)
def _squared_distances(xs, indptr, indices):
    # r^2 of every CSR pair, for callers whose pair list does not carry it
    n = xs.shape[0]
    r2 = np.empty(indices.size)
    for a in range(n):
        for p in range(indptr[a], indptr[a + 1]):
            r2[p] = squared_distance(xs, a, indices[p])
    return r2


@numba.njit(cache=True)
def _within_mean_support(hs, indptr, indices, r2, support):
    n = hs.size
    counts = np.zeros(n + 1, dtype=np.int64)
    keep = np.zeros(indices.size, dtype=np.bool_)
    for a in range(n):
        for p in range(indptr[a], indptr[a + 1]):
            if np.sqrt(r2[p]) < support * 0.5 * (hs[a] + hs[indices[p]]):
                keep[p] = True
                counts[a + 1] += 1
    out_ptr = np.cumsum(counts)
    out = np.empty(out_ptr[-1], dtype=np.int64)
    q = 0
    for p in range(indices.size):
        if keep[p]:
            out[q] = indices[p]
            q += 1
    return out_ptr, out


def neighbours_from_pairs(x, h, order, indptr, indices, r2=None, *,
                          kernel: str = DEFAULT_KERNEL) -> NeighbourList:
    """The list of :func:`find_neighbours` filtered out of a wider symmetric pair list.

    ``indptr``, ``indices`` are CSR rows over the particles ``x[order]`` holding (at least)
    every pair with :math:`|x_a - x_b| < q_s (h_a + h_b)/2`, such as the force pairs
    :math:`q_s \\max(h_a, h_b)` of :func:`sphverify.sph.hydro.adapt_smoothing`; the pairs
    within the mean support are kept (the distance test of :func:`find_neighbours`), in their
    rows' order. The result is the same pair set as ``find_neighbours(x, h)`` over the
    permutation ``order`` (but for pairs exactly at the support, of zero weight), without a
    second search. ``r2``, when given, is each pair's squared distance aligned with
    ``indices`` (the force pairs carry it from the search); otherwise it is computed.
    """
    x = as_positions(x)
    n = len(x)
    h = as_smoothing_length(h, n)
    order = np.ascontiguousarray(order, dtype=np.int64)
    indptr = np.ascontiguousarray(indptr, dtype=np.int64)
    if order.shape != (n,) or indptr.shape != (n + 1,):
        raise ValueError(f"pairs for {n} particles need an order of length {n} and an indptr "
                         f"of length {n + 1}, got {order.shape} and {indptr.shape}")
    indices = np.ascontiguousarray(indices, dtype=np.int64)
    if indptr[0] != 0 or indptr[-1] != indices.size or (np.diff(indptr) < 0).any():
        raise ValueError(f"indptr must rise from 0 to the {indices.size} indices, got "
                         f"{indptr[0]} to {indptr[-1]}")
    if indices.size and not (0 <= indices.min() and indices.max() < n):
        raise ValueError(f"pair indices must lie in [0, {n}), got {indices.min()} to "
                         f"{indices.max()}")
    if r2 is None:
        r2 = _squared_distances(np.ascontiguousarray(x[order]), indptr, indices)
    else:
        r2 = np.ascontiguousarray(r2, dtype=float)
        if r2.shape != indices.shape:
            raise ValueError(f"r2 must hold one squared distance a pair ({indices.size}), got "
                             f"shape {r2.shape}")
        if r2.size and not (np.isfinite(r2).all() and r2.min() >= 0.0):
            bad = int(np.flatnonzero(~(np.isfinite(r2) & (r2 >= 0.0)))[0])
            raise ValueError(f"squared distances must be finite and >= 0, got r2[{bad}] = "
                             f"{float(r2[bad])!r}")
    kern = get_kernel(kernel)
    first, second = _within_mean_support(np.ascontiguousarray(h[order]), indptr, indices, r2,
                                         float(kern.support))
    return NeighbourList(order=order, indptr=first, indices=second, kernel=kern.name, n=n,
                         dim=x.shape[1], h=h)


def neighbours_for(x, h, kernel: str = DEFAULT_KERNEL, neighbours: NeighbourList | None = None):
    """The front ends' common start: validated positions and smoothing lengths, the kernel,
    and a neighbour list for them, either the caller's (checked: built for these x and h,
    with a support at least the kernel's) or a new one.

    Returns ``(x, h, kernel, neighbours)``.
    """
    x = as_positions(x)
    h = as_smoothing_length(h, len(x))
    kern = get_kernel(kernel)
    if neighbours is None:
        return x, h, kern, find_neighbours(x, h, kernel=kern.name)
    neighbours.check(x, h)
    if get_kernel(neighbours.kernel).support < kern.support:
        raise ValueError(f"neighbour list built for kernel {neighbours.kernel!r} is too short "
                         f"for kernel {kern.name!r}")
    return x, h, kern, neighbours
