"""The former ``find_neighbours`` (cKDTree pairs over a cell sort), kept out of the package as
the reference ``tests/test_neighbours.py`` and ``benchmarks/bench_neighbours.py`` compare
:func:`sphverify.sph.neighbours.find_neighbours` with: the same pair set.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from sphverify.sph.kernels import DEFAULT_KERNEL, get_kernel
from sphverify.sph.neighbours import NeighbourList, pairs_to_csr
from sphverify.sph.validate import as_positions, as_smoothing_length

__all__ = ["spatial_order", "find_neighbours_kdtree"]


def spatial_order(x: np.ndarray, cell: float) -> np.ndarray:
    """Permutation ordering particles by cells of side ``cell``, cells in row-major order.

    A simple cell sort is enough to make neighbour access nearly sequential in memory; it is
    what makes the pair loop's speed independent of the order the caller's particles come in.
    (The former cKDTree search's order; :func:`~sphverify.sph.neighbours.find_neighbours` now
    takes the cell grid's.)
    """
    lo = x.min(axis=0)
    cells = np.floor((x - lo) / cell).astype(np.int64)
    keys = tuple(cells[:, d] for d in reversed(range(x.shape[1])))
    return np.lexsort(keys)


def find_neighbours_kdtree(x, h, *, kernel: str = DEFAULT_KERNEL) -> NeighbourList:
    """The former :func:`~sphverify.sph.neighbours.find_neighbours`: :func:`spatial_order`,
    scipy's ``cKDTree.query_pairs`` at the largest support, the pairs filtered to the mean
    support when h varies, :func:`~sphverify.sph.neighbours.pairs_to_csr` (rows in pair order,
    not sorted)."""
    x = as_positions(x)
    h = as_smoothing_length(h, len(x))
    support = get_kernel(kernel).support
    order = spatial_order(x, support * float(h.mean()))
    xs, hs = x[order], h[order]
    tree = cKDTree(xs)
    pairs = tree.query_pairs(support * float(hs.max()), output_type="ndarray")
    first, second = pairs[:, 0], pairs[:, 1]
    if hs.min() != hs.max():  # variable h: keep pairs within the support of the mean h
        dist = np.linalg.norm(xs[first] - xs[second], axis=1)
        keep = dist < support * 0.5 * (hs[first] + hs[second])
        first, second = first[keep], second[keep]
    coincident = tree.query_pairs(0.0, output_type="ndarray")  # cheap: a zero-radius search
    if len(coincident):
        a, b = order[coincident[0, 0]], order[coincident[0, 1]]
        raise ValueError(f"coincident particles {a} and {b} at {x[a].tolist()}")
    indptr, indices = pairs_to_csr(len(x), first, second)
    return NeighbourList(order=order, indptr=indptr, indices=indices,
                         kernel=get_kernel(kernel).name, n=len(x), dim=x.shape[1], h=h)
