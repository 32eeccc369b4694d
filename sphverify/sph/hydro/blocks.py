"""Pair loops that add each unordered pair to both particles, spread over threads with
results independent of the thread count.

A loop over pairs listed once each (the smoothing's force pairs) adds a pair's term to its
row's particle i and to its partner j, any particle: two threads running two rows may add to
the same j. The rows are therefore cut into ``BLOCKS`` blocks of consecutive rows (in the
search's space order), and each block adds into a buffer of its own covering only the
particles its pairs touch, its rows and their partners (:func:`blocks_of`). A particle's
total is then its rows in the blocks' buffers summed in block order (:func:`reduce_serial`,
:func:`reduce_parallel`). Each block's sums run in its rows' order, whichever thread runs
it, and the blocks are fixed by the particle count alone, so the result is the same bits on
one thread as on many: the serial and the parallel variant of each loop compute the same.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["BLOCKS", "Blocks", "blocks_of", "triangle_blocks", "reduce_serial",
           "reduce_parallel"]

#: blocks a pair list is cut into: the results depend on it and on the particle count (the
#: grouping of each particle's sum), never on the thread count, and it bounds the threads a
#: loop can use. Fewer, longer blocks overlap less: a block's buffer spans its rows and a
#: band of neighbouring cells either side (in 3D about two cell planes, 2e4 particles at
#: 2e5), so the buffers of 16 blocks hold 2.4 times the particle count at 2e5 particles
BLOCKS = 16


class Blocks:
    """The blocks of a pair list: block b holds rows ``first[b]`` to ``first[b + 1] - 1``, and
    its buffer rows ``base[b]`` to ``base[b + 1] - 1`` stand for the particles ``lo[b]``
    onwards."""

    def __init__(self, first, lo, base):
        self.first, self.lo, self.base = first, lo, base

    @property
    def size(self) -> int:
        """Buffer rows of all blocks together."""
        return int(self.base[-1])


@numba.njit(cache=True, inline="always")
def _range(b, first, indptr, indices):
    lo, hi = first[b], first[b + 1] - 1
    for p in range(indptr[first[b]], indptr[first[b + 1]]):
        j = indices[p]
        lo = min(lo, j)
        hi = max(hi, j)
    return lo, hi


@numba.njit(cache=True)
def _ranges_serial(first, indptr, indices, lo, hi):
    for b in range(lo.size):
        lo[b], hi[b] = _range(b, first, indptr, indices)


@numba.njit(cache=True, parallel=True)
def _ranges_parallel(first, indptr, indices, lo, hi):
    for b in numba.prange(lo.size):
        lo[b], hi[b] = _range(b, first, indptr, indices)


def _with_ranges(first, lo, hi) -> Blocks:
    base = np.zeros(lo.size + 1, dtype=np.int64)
    np.cumsum(np.maximum(hi - lo + 1, 0), out=base[1:])
    return Blocks(first, lo, base)


def blocks_of(indptr: np.ndarray, indices: np.ndarray, parallel: bool) -> Blocks:
    """The blocks of the CSR pair list ``indptr``, ``indices`` (rows and partners both
    particle numbers in one order): ``BLOCKS`` runs of rows of one length."""
    n = indptr.size - 1
    rows = max(1, -(-n // BLOCKS))
    count = max(1, -(-n // rows))
    first = np.minimum(np.arange(count + 1, dtype=np.int64) * rows, n)
    lo, hi = np.empty(count, dtype=np.int64), np.empty(count, dtype=np.int64)
    (_ranges_parallel if parallel else _ranges_serial)(first, indptr, indices, lo, hi)
    return _with_ranges(first, lo, hi)


def triangle_blocks(n: int) -> Blocks:
    """The blocks of every pair (i, j > i) of ``n`` particles, row i holding j = i + 1 to
    n - 1: ``BLOCKS`` runs of rows with about as many pairs each (the rows shorten down the
    list), block b touching the particles from its first row on."""
    count = max(1, min(BLOCKS, n))
    # the pairs before row a are a n - a (a + 1)/2: a_b = n (1 - sqrt(1 - b/count)) splits
    # them evenly
    cut = np.floor(n * (1.0 - np.sqrt(1.0 - np.arange(count + 1) / count))).astype(np.int64)
    first = np.unique(np.clip(cut, 0, n))
    first[-1] = n
    lo = first[:-1].copy()
    return _with_ranges(first, lo, np.full(lo.size, n - 1, dtype=np.int64))


@numba.njit(cache=True, inline="always")
def _reduce_chunk(c, first, buf, lo, base, out, is_max):
    # the particles first[c] to first[c + 1] - 1: each block's buffer rows that stand for
    # them added (or maxed) in, block after block, so each particle's total runs in block
    # order
    a, e = first[c], first[c + 1]
    for k in range(a, e):
        for col in range(out.shape[1]):
            out[k, col] = 0.0
    for b in range(lo.size):
        for k in range(max(a, lo[b]), min(e, lo[b] + base[b + 1] - base[b])):
            row = base[b] + k - lo[b]
            for col in range(out.shape[1]):
                if is_max:
                    out[k, col] = max(out[k, col], buf[row, col])
                else:
                    out[k, col] += buf[row, col]


@numba.njit(cache=True)
def _reduce_serial(first, buf, lo, base, out, is_max):
    for c in range(lo.size):
        _reduce_chunk(c, first, buf, lo, base, out, is_max)


@numba.njit(cache=True, parallel=True)
def _reduce_parallel(first, buf, lo, base, out, is_max):
    for c in numba.prange(lo.size):
        _reduce_chunk(c, first, buf, lo, base, out, is_max)


def reduce_serial(blocks: Blocks, buf: np.ndarray, out: np.ndarray, is_max: bool = False):
    """``out[k] =`` the blocks' ``buf`` rows standing for particle k, summed in block order
    (``is_max``: their largest, and 0); ``buf`` and ``out`` 2-d."""
    _reduce_serial(blocks.first, buf, blocks.lo, blocks.base, out, is_max)


def reduce_parallel(blocks: Blocks, buf: np.ndarray, out: np.ndarray, is_max: bool = False):
    """:func:`reduce_serial` over numba's threads (the same bits)."""
    _reduce_parallel(blocks.first, buf, blocks.lo, blocks.base, out, is_max)
