"""Compiled neighbour search: a cell grid, a per-particle search radius, the symmetric force
pairs of variable smoothing lengths and the mean-support list of fixed ones, all in CSR form
without scipy.sparse.

:func:`gather` lists, for one particle i, every j != i with :math:`r_{ij} < R_i`, ``R_i`` the
particle's own search radius, with :math:`r_{ij}^2`, so the Newton iteration on h and rho
(:func:`sphverify.sph.hydro.smoothing.adapt_smoothing`, which calls it one particle at a
time) does not recompute distances; :func:`candidates` is the same for every particle, as CSR.

Design:

- **Cells set by the small radii.** Particles are binned by a counting sort into cubic cells of
  side ``CELL_FRACTION`` times the *smallest* search radius, cells in row-major order (the last
  axis fastest), and renumbered in that order: the particles of a run of cells along the last
  axis are contiguous in memory, and neighbours sit close, whatever order the caller's
  particles come in. Each particle scans only the cells its own radius reaches,
  ``floor((x - R - lo)/c)`` to ``floor((x + R - lo)/c)`` per axis, each row of cells as one
  contiguous range. In a star h varies several times between the condensed core and the
  envelope: cells sized by the largest h would make every core particle test the cube of that
  ratio more candidates (25 to 125 times at a ratio 3 to 5), while cells sized by the small h
  make an envelope particle visit more cells, each nearly empty there (the envelope is
  sparse), so its distance tests stay within a constant factor of its neighbours. The
  distance tests per particle are the volume of its cell box over its sphere: with
  ``CELL_FRACTION = 1/2`` at most 5 cells an axis, (5/2)^3 / (4 pi/3) = 3.7 times its
  candidates in a uniform region (measured 3.2 on a jittered lattice: 247 tests for 77).
- **The cell count is bounded**: a particle far from the rest (an escaped one) would make a
  grid of tiny cells over a huge box; the cell side grows until the grid has at most
  ``MAX_CELLS_PER_PARTICLE`` cells a particle (the cost then moves to the distance tests,
  never to memory).
- **Deterministic.** Each particle's candidates come in cell order, the same for any thread
  count; :func:`mean_support_rows` and
  :func:`~sphverify.sph.hydro.smoothing.adapt_smoothing` spread their particles over
  threads with the same result.

The fixed-h list of :func:`sphverify.sph.neighbours.find_neighbours`, the pairs within the mean
support :math:`|r_{ij}| < q_s (h_i + h_j)/2`, comes from the same grid
(:func:`mean_support_rows`): each particle scans the cells within
:math:`q_s (h_i + \\max h)/2` and writes its whole row at once (both directions tested, no
symmetrising pass), its partners in ascending order; the pair test is the former cKDTree
path's, bit for bit.

The force pairs, the symmetric pairs :math:`|r_{ij}| < q_s\\max(h_i, h_j)`, come from the
search each unordered pair once (:func:`sphverify.sph.hydro.smoothing.adapt_smoothing` selects
them while each particle is solved); :func:`symmetric_pairs` writes both directions, in CSR,
by a counting pass and a fill pass. The caller's CSR
(:func:`to_caller_order`) is one counting-sort pass that visits the caller's rows in ascending
order and appends each row's index to its partners' rows: the pairs being symmetric, every row
comes out complete and with sorted column indices.
"""

from __future__ import annotations

import os

import numba
import numpy as np

from sphverify.sph.threads import use_threads

__all__ = ["CellGrid", "cell_grid", "candidate_bound", "gather", "candidates",
           "mean_support_rows", "symmetric_pairs", "to_caller_order", "squared_distance"]


@numba.njit(inline="always")
def squared_distance(x, i, j):
    """:math:`|x_i - x_j|^2` of rows i, j of positions ``x`` (N, d), the components summed in
    axis order; inlined into the compiled pair loops that share it (the search, the density,
    the force and the mean-support passes), so a pair's r^2 is the same bits in each. In 3D
    the sum is written out (``d0*d0 + d1*d1 + d2*d2``, the loop's sum: ``0 + d0*d0`` is
    ``d0*d0`` exactly), which lets the compiler keep particle i's coordinates in registers
    across a row."""
    if x.shape[1] == 3:
        d0 = x[i, 0] - x[j, 0]
        d1 = x[i, 1] - x[j, 1]
        d2 = x[i, 2] - x[j, 2]
        return d0 * d0 + d1 * d1 + d2 * d2
    r2 = 0.0
    for a in range(x.shape[1]):
        d = x[i, a] - x[j, a]
        r2 += d * d
    return r2


#: cell side over the smallest search radius
CELL_FRACTION = 0.5
#: the cell side grows until the grid has at most this many cells a particle
MAX_CELLS_PER_PARTICLE = 8

#: the most bytes the pair buffer of :func:`mean_support_rows` may grow to: a quarter of this
#: machine's memory (the weights and the operators' copies come on top). A list that would
#: need more is refused with MemoryError, as numpy refuses an array too large, rather than
#: grown until the system kills the process
MAX_PAIR_BYTES = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 4


class CellGrid:
    """Particles binned into cells: ``order`` (space order: ``x[order]``), ``x`` the ordered
    positions, ``start`` the first ordered particle of each cell (length cells + 1), ``lo``,
    ``side``, ``shape`` the grid (three axes; 1 cell on axes beyond the dimension)."""

    def __init__(self, order, x, start, lo, side, shape):
        self.order, self.x, self.start = order, x, start
        self.lo, self.side, self.shape = lo, side, shape


@numba.njit(cache=True)
def _bin(x, lo, side, shape):
    n, dim = x.shape
    off = 3 - dim  # grid axis g holds the particles' axis g - off; the first off have 1 cell
    ncell = shape[0] * shape[1] * shape[2]
    cell = np.empty(n, dtype=np.int64)
    counts = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(n):
        flat = 0
        for g in range(3):
            k = 0
            if g >= off:
                k = int(np.floor((x[i, g - off] - lo[g]) / side))
                k = min(max(k, 0), shape[g] - 1)
            flat = flat * shape[g] + k
        cell[i] = flat
        counts[flat + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):  # stable: within a cell the caller's order
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return order, start


def cell_grid(x: np.ndarray, radius: np.ndarray) -> CellGrid:
    """Bin particles ``x`` (N, d), d <= 3, into cells of side ``CELL_FRACTION`` times the
    smallest of ``radius`` (grown if the grid would exceed ``MAX_CELLS_PER_PARTICLE`` cells a
    particle). Below three dimensions the grid's leading axes have one cell, so the last
    (contiguous) axis is always one of the particles'."""
    n, dim = x.shape
    if dim > 3:
        raise ValueError(f"the cell search handles 1 to 3 dimensions, got {dim}")
    off = 3 - dim
    lo = np.zeros(3)
    lo[off:] = x.min(axis=0)
    extent = np.zeros(3)
    extent[off:] = x.max(axis=0) - lo[off:]
    side = CELL_FRACTION * float(radius.min())
    # the cell count in floats: a particle far from the rest would overflow an integer product
    while np.prod(np.floor(extent[off:] / side) + 1.0) > MAX_CELLS_PER_PARTICLE * n + 27:
        side *= 1.25
    shape = np.ones(3, dtype=np.int64)
    shape[off:] = np.floor(extent[off:] / side).astype(np.int64) + 1
    order, start = _bin(x, lo, side, shape)
    return CellGrid(order, np.ascontiguousarray(x[order]), start, lo, side, shape)


@numba.njit(cache=True)
def _cell_range(xs, i, reach, lo, side, shape):
    # the first and last cell per grid axis that particle i's search within reach visits, as
    # scalars (a tuple in registers, not an array allocated per particle)
    dim = xs.shape[1]
    off = 3 - dim
    lo0 = hi0 = lo1 = hi1 = 0
    if off == 0:
        lo0 = max(int(np.floor((xs[i, 0] - reach - lo[0]) / side)), 0)
        hi0 = min(int(np.floor((xs[i, 0] + reach - lo[0]) / side)), shape[0] - 1)
    if off <= 1:
        lo1 = max(int(np.floor((xs[i, 1 - off] - reach - lo[1]) / side)), 0)
        hi1 = min(int(np.floor((xs[i, 1 - off] + reach - lo[1]) / side)), shape[1] - 1)
    lo2 = max(int(np.floor((xs[i, 2 - off] - reach - lo[2]) / side)), 0)
    hi2 = min(int(np.floor((xs[i, 2 - off] + reach - lo[2]) / side)), shape[2] - 1)
    return lo0, hi0, lo1, hi1, lo2, hi2


@numba.njit(cache=True)
def candidate_bound(xs, i, reach, start, lo, side, shape):
    """Particles in the cells that particle i's search within ``reach`` visits (an upper
    bound on its candidates, for sizing a buffer)."""
    lo0, hi0, lo1, hi1, lo2, hi2 = _cell_range(xs, i, reach, lo, side, shape)
    total = 0
    for c0 in range(lo0, hi0 + 1):
        for c1 in range(lo1, hi1 + 1):
            row = (c0 * shape[1] + c1) * shape[2]
            total += start[row + hi2 + 1] - start[row + lo2]
    return total


@numba.njit(cache=True)
def gather(xs, i, reach, start, lo, side, shape, out_j, out_r2):
    """The ordered particles j != i with :math:`r_{ij}^2 <` ``reach**2``, in cell order, into
    ``out_j`` and their squared distances into ``out_r2``; returns their number, or -1 when
    the cells visited hold more than ``out_j`` (at most :func:`candidate_bound`) can take.
    (The test on r^2 can differ from :math:`r_{ij} <` reach only within a rounding of the
    reach, where the kernel, whose support stays inside the reach, is zero.)"""
    lo0, hi0, lo1, hi1, lo2, hi2 = _cell_range(xs, i, reach, lo, side, shape)
    reach2 = reach * reach
    size = out_j.size
    count = 0
    for c0 in range(lo0, hi0 + 1):
        for c1 in range(lo1, hi1 + 1):
            row = (c0 * shape[1] + c1) * shape[2]
            # the cells lo2..hi2 of this row hold contiguous particles
            first, last = start[row + lo2], start[row + hi2 + 1]
            if count + (last - first) > size:
                return -1
            for j in range(first, last):
                r2 = squared_distance(xs, i, j)
                # written always, kept by advancing the count: no branch to mispredict on
                # whether a tested particle is inside (about a third are)
                out_j[count] = j
                out_r2[count] = r2
                count += (r2 < reach2) & (j != i)
    return count


@numba.njit(cache=True)
def _candidates(xs, radius, start, lo, side, shape, first, size, indptr, idx, r2s):
    # rows first, first + 1, ... through a local buffer of `size`, while idx, r2s hold them;
    # returns the first row not filled (n when done), negated when the local buffer was short
    n = xs.shape[0]
    cj = np.empty(size, dtype=np.int64)
    cr2 = np.empty(size)
    fill = indptr[first]
    for i in range(first, n):
        count = gather(xs, i, radius[i], start, lo, side, shape, cj, cr2)
        if count < 0:
            return -i - 1
        if fill + count > idx.size:
            return i
        idx[fill:fill + count] = cj[:count]
        r2s[fill:fill + count] = cr2[:count]
        fill += count
        indptr[i + 1] = fill
    return n


def candidates(grid: CellGrid, radius: np.ndarray):
    """Every particle's candidates (:func:`gather`) as CSR over the grid's ordered particles:
    row a lists every b != a with :math:`|x_a - x_b| <` ``radius[a]`` (``radius`` in the
    grid's order). Returns ``(indptr, indices, r2)``, ``r2`` the squared distances.
    (:func:`~sphverify.sph.hydro.adapt_smoothing` gathers one particle at a time instead, and
    keeps only its pairs within the support.)
    """
    radius = np.ascontiguousarray(radius, dtype=float)
    n = len(radius)
    indptr = np.zeros(n + 1, dtype=np.int64)
    cap, size = 96 * n + 64, 1024
    idx, r2s = np.empty(cap, dtype=np.int64), np.empty(cap)
    row = 0
    while row < n:
        row = _candidates(grid.x, radius, grid.start, grid.lo, float(grid.side), grid.shape,
                          row, size, indptr, idx, r2s)
        if row < 0:  # a particle's cells hold more than the local buffer
            row, size = -row - 1, 4 * size
        elif row < n:  # the rows so far fill the buffers: grow them, carry on from row
            cap *= 2
            idx = np.concatenate([idx, np.empty(cap - idx.size, dtype=np.int64)])
            r2s = np.concatenate([r2s, np.empty(cap - r2s.size)])
    used = int(indptr[n])
    return indptr, idx[:used], r2s[:used]


@numba.njit(cache=True, inline="always")
def _mean_support_row(xs, hs, reach, start, lo, side, shape, half_support, r2_max, uniform, i,
                      idx, fill, end):
    # row i of the pairs within the mean support, written into idx from fill; returns the
    # fill after it (-1 when its cells could overflow idx before end) and whether a pair at
    # r^2 = 0 was kept
    lo0, hi0, lo1, hi1, lo2, hi2 = _cell_range(xs, i, reach[i], lo, side, shape)
    h_i = hs[i]
    coincident = False
    for c0 in range(lo0, hi0 + 1):
        for c1 in range(lo1, hi1 + 1):
            row = (c0 * shape[1] + c1) * shape[2]
            a, b = start[row + lo2], start[row + hi2 + 1]
            if fill + (b - a) > end:
                return -1, coincident
            # written always, kept by advancing the count (as in gather); the cells come in
            # ascending order, so the row's indices come sorted
            if uniform:
                for j in range(a, b):
                    r2 = squared_distance(xs, i, j)
                    keep = (r2 <= r2_max) & (j != i)
                    coincident |= keep & (r2 == 0.0)
                    idx[fill] = j
                    fill += keep
            else:
                for j in range(a, b):
                    r2 = squared_distance(xs, i, j)
                    keep = (np.sqrt(r2) < half_support * (h_i + hs[j])) & (j != i)
                    coincident |= keep & (r2 == 0.0)
                    idx[fill] = j
                    fill += keep
    return fill, coincident


@numba.njit(cache=True)
def _mean_support_rows(xs, hs, reach, start, lo, side, shape, half_support, r2_max, uniform,
                       first, indptr, idx):
    # rows first, first + 1, ... of the pairs within the mean support, into idx; returns the
    # first row not filled (n when done: a row is left when its cells could overflow idx) and
    # whether a pair at r^2 = 0 was kept
    n = xs.shape[0]
    coincident = False
    fill = indptr[first]
    for i in range(first, n):
        fill, found = _mean_support_row(xs, hs, reach, start, lo, side, shape, half_support,
                                        r2_max, uniform, i, idx, fill, idx.size)
        if fill < 0:
            return i, coincident
        coincident |= found
        indptr[i + 1] = fill
    return n, coincident


@numba.njit(cache=True, parallel=True)
def _mean_support_chunks(xs, hs, reach, start, lo, side, shape, half_support, r2_max, uniform,
                         chunk, per, idx, row_start, row_count, full, found):
    # the rows over numba's threads, a chunk of `chunk` rows at a time, each chunk into its
    # own region of idx (`per` entries a row); full[c]: the region was short (the chunk left
    # undone), found[c]: a kept pair at r^2 = 0
    n = xs.shape[0]
    for c in numba.prange(full.size):
        a = c * chunk
        b = min(n, a + chunk)
        fill = per * a
        end = per * b
        full[c] = False
        found[c] = False
        for i in range(a, b):
            row_start[i] = fill
            fill, seen = _mean_support_row(xs, hs, reach, start, lo, side, shape,
                                           half_support, r2_max, uniform, i, idx, fill, end)
            if fill < 0:
                full[c] = True
                break
            found[c] |= seen
            row_count[i] = fill - row_start[i]


@numba.njit(cache=True, parallel=True)
def _copy_rows(row_start, indptr, idx, out):
    for i in numba.prange(row_start.size):
        a = row_start[i]
        for q in range(indptr[i + 1] - indptr[i]):
            out[indptr[i] + q] = idx[a + q]


#: the parallel rows' chunk (rows a thread takes at a time)
ROW_CHUNK = 4096


def _pair_buffer(size: int, n: int) -> np.ndarray:
    """A pair buffer of ``size`` entries for ``n`` particles, or MemoryError past
    :data:`MAX_PAIR_BYTES`."""
    if 8 * size > MAX_PAIR_BYTES:
        raise MemoryError(f"the neighbour list of {n} particles needs a buffer of more than "
                          f"{size} pairs: more than {MAX_PAIR_BYTES / 2**30:.1f} GiB, a "
                          "quarter of this machine's memory")
    return np.empty(size, dtype=np.int64)


def _rows_serial(grid, hs, reach, half_support, r2_max, uniform):
    n = len(hs)
    indptr = np.zeros(n + 1, dtype=np.int64)
    idx = np.empty(64 * n + 1024, dtype=np.int64)
    row, coincident = 0, False
    while row < n:
        row, found = _mean_support_rows(grid.x, hs, reach, grid.start, grid.lo,
                                        float(grid.side), grid.shape, half_support,
                                        r2_max, uniform, row, indptr, idx)
        coincident |= found
        if row < n:  # the rows so far fill the buffer: grow it, carry on from row
            grown = _pair_buffer(2 * idx.size + 2 * n, n)
            grown[:indptr[row]] = idx[:indptr[row]]
            idx = grown
    used = int(indptr[n])
    try:
        idx.resize(used)  # in place: the unused tail is given back without a copy
    except ValueError:  # another reference to the buffer (a debugger's): copy instead
        idx = idx[:used].copy()
    return indptr, idx, coincident


def _rows_parallel(grid, hs, reach, half_support, r2_max, uniform):
    # chunks of rows over the threads, each into its own region (64 pairs a row, doubled and
    # run again while a region is short), then the rows copied side by side: each row is
    # the serial pass's, the same indices in the same order
    n = len(hs)
    chunks = max(1, -(-n // ROW_CHUNK))
    row_start, row_count = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    full, found = np.zeros(chunks, dtype=np.bool_), np.zeros(chunks, dtype=np.bool_)
    per = 64
    idx = np.empty(per * n + 1024, dtype=np.int64)
    while True:
        _mean_support_chunks(grid.x, hs, reach, grid.start, grid.lo, float(grid.side),
                             grid.shape, half_support, r2_max, uniform, ROW_CHUNK, per, idx,
                             row_start, row_count, full, found)
        if not full.any():
            break
        per *= 2
        idx = _pair_buffer(per * n + 1024, n)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(row_count, out=indptr[1:])
    out = np.empty(indptr[n], dtype=np.int64)
    _copy_rows(row_start, indptr, idx, out)
    return indptr, out, bool(found.any())


def mean_support_rows(x: np.ndarray, h: np.ndarray, support: float,
                      parallel: bool | None = None):
    """The pairs within the mean support, :math:`|x_i - x_j| < q_s (h_i + h_j)/2`, as CSR over
    the particles in cell order (the list of :func:`sphverify.sph.neighbours.find_neighbours`).

    ``x`` (N, d), d <= 3, ``h`` (N,) > 0, ``support`` the kernel's :math:`q_s`;
    ``parallel``: the rows over numba's threads, in chunks of :data:`ROW_CHUNK` rows, each
    into a region of its own, then copied side by side (``None``: when numba has more than
    one thread); each row is the serial pass's. Returns
    ``(order, indptr, indices, coincident)``: ``x[order]`` the particles in cell order, row a
    of the CSR the ordered b != a of the pair set, in ascending order, and ``coincident``
    whether a kept pair has r^2 = 0.

    The pair test is the former cKDTree path's, bit for bit: with one h for all,
    ``r2 <= R * R``, ``R = support * h`` (``cKDTree.query_pairs(R)``'s own test, which keeps
    a pair exactly at the support, of zero weight); with variable h,
    ``sqrt(r2) < support * 0.5 * (h_i + h_j)``, ``r2`` the axis-ordered sum of
    :func:`~sphverify.sph.neighbours.squared_distance` (the same bits as the former
    ``np.linalg.norm`` of the difference). Particle i scans the cells within
    ``support * 0.5 * (h_i + max h)`` (one h: ``R``), widened by 1e-12 of itself and 1e-15
    of the largest coordinate: a kept pair lies within a few roundings of that reach per
    axis, and the cells' bounds ``floor(((x -+ reach) - lo)/side)`` are the binning's
    ``floor((x - lo)/side)`` of a point rounded outwards of it, so every kept pair is
    scanned, whatever the rounding. The cells are :func:`cell_grid`'s, half the smallest
    reach. A row's test count is its cell box over its sphere, about 3 times its pairs in a
    uniform region; with variable h the reach grows with the largest h, so a list over h
    varying several times (a star) is better derived from the force pairs
    (:meth:`~sphverify.sph.hydro.smoothing.SmoothingSolution.neighbour_list`).
    """
    x = np.ascontiguousarray(x, dtype=float)
    h = np.ascontiguousarray(h, dtype=float)
    n = len(x)
    h_max = float(h.max())
    uniform = float(h.min()) == h_max
    half_support = support * 0.5
    if uniform:
        r_max = support * h_max
        exact = np.full(n, r_max)
    else:
        r_max = 0.0
        exact = half_support * (h + h_max)
    reach = exact * (1.0 + 1e-12) + 1e-15 * float(np.abs(x).max())
    grid = cell_grid(x, reach)
    reach = np.ascontiguousarray(reach[grid.order])
    hs = np.ascontiguousarray(h[grid.order])
    rows = _rows_parallel if use_threads(parallel) else _rows_serial
    indptr, idx, coincident = rows(grid, hs, reach, half_support, r_max * r_max, uniform)
    return grid.order, indptr, idx, bool(coincident)


@numba.njit(cache=True)
def _symmetric_pairs(indptr, indices, r2):
    n = indptr.size - 1
    counts = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        counts[i + 1] += indptr[i + 1] - indptr[i]
        for p in range(indptr[i], indptr[i + 1]):
            counts[indices[p] + 1] += 1
    out_ptr = np.cumsum(counts)
    fill = out_ptr[:-1].copy()
    out = np.empty(out_ptr[-1], dtype=np.int64)
    out_r2 = np.empty(out_ptr[-1])
    for i in range(n):
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            out[fill[i]] = j
            out_r2[fill[i]] = r2[p]
            fill[i] += 1
            # (x_j - x_i)^2 is (x_i - x_j)^2 to the bit: negation is exact
            out[fill[j]] = i
            out_r2[fill[j]] = r2[p]
            fill[j] += 1
    return out_ptr, out, out_r2


def symmetric_pairs(indptr, indices, r2):
    """Both directions of pairs listed once each (row i holds j, and no row j holds i), as
    CSR: row i holds the i of every row that lists it and its own entries, in the order the
    counting passes write them (not sorted). Returns ``(indptr, indices, r2)``, ``r2`` each pair's squared distance
    aligned with ``indices`` (the one given for the pair, in both rows)."""
    return _symmetric_pairs(np.ascontiguousarray(indptr, dtype=np.int64),
                            np.ascontiguousarray(indices, dtype=np.int64),
                            np.ascontiguousarray(r2, dtype=float))


@numba.njit(cache=True)
def _to_caller_order(indptr, indices, order):
    n = order.size
    inverse = np.empty(n, dtype=np.int64)
    for a in range(n):
        inverse[order[a]] = a
    counts = np.zeros(n + 1, dtype=np.int64)
    for j in range(n):
        a = inverse[j]
        counts[j + 1] = indptr[a + 1] - indptr[a]
    out_ptr = np.cumsum(counts)
    fill = out_ptr[:-1].copy()
    out = np.empty(out_ptr[-1], dtype=np.int64)
    for i in range(n):  # ascending i: every row receives its indices sorted
        a = inverse[i]
        for p in range(indptr[a], indptr[a + 1]):
            j = order[indices[p]]
            if fill[j] == out_ptr[j + 1]:
                return out_ptr, out, False  # row j receives more than it holds: asymmetric
            out[fill[j]] = i
            fill[j] += 1
    return out_ptr, out, True


def to_caller_order(indptr, indices, order):
    """Symmetric CSR over ordered particles (``x[order]``) as CSR over the caller's particles,
    each row's indices sorted. The pairs must be symmetric (row a holds b iff row b holds a)."""
    out_ptr, out, symmetric = _to_caller_order(indptr, indices,
                                               np.ascontiguousarray(order, dtype=np.int64))
    if not symmetric:
        raise ValueError("pair list is not symmetric: a row receives more pairs than it holds")
    return out_ptr, out
