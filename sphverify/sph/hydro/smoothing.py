"""Summation density with a variable smoothing length, solved to convergence, with the grad-h
correction.

Each particle's smoothing length and density satisfy together (Springel & Hernquist 2002;
Price & Monaghan 2007, *MNRAS* 374, 1347, eqs. 5-10)

.. math::

    \\rho_i = \\sum_j m_j W(|r_{ij}|, h_i), \\qquad h_i = \\eta\\,(m_i/\\rho_i)^{1/d},

the sum including :math:`j = i` and using particle i's own h (a *gather* sum). The pair is solved
per particle by Newton–Raphson on :math:`f(h) = \\rho(h) - m_i (\\eta/h)^d` to a relative
tolerance of 1e-8, not by a fixed number of fixed-point sweeps: the grad-h force is the exact
gradient of the thermal energy only if h and rho are consistent, so the energy conservation of
the moving system depends on solving this pair, not just approximating it. The same sum gives

.. math::

    \\Omega_i = 1 - \\frac{\\partial h_i}{\\partial \\rho_i}\\sum_j m_j
    \\frac{\\partial W_{ij}(h_i)}{\\partial h_i}, \\qquad
    \\frac{\\partial W}{\\partial h} = -\\frac{\\sigma_d}{h^{d+1}}\\,(d\\,f(q) + q f'(q)),

which enters the pressure force (:mod:`sphverify.sph.hydro.forces`).

The neighbour list the forces need holds every pair within the support of either particle,
:math:`|r_{ij}| < q_s \\max(h_i, h_j)`; it is built here in CSR form with the compiled cell
search of :mod:`sphverify.sph.cell_search`, over particles renumbered in cell order so memory
is read nearly in sequence. One particle at a time: its candidates within ``REACH`` times its
own support are gathered into a small buffer with their squared distances, Newton runs on them
while they are in cache, and only its force pairs are written out; a particle whose h
outgrows the reach is widened by 1.5 and searched again alone.

The force pairs are listed once each, as they are found: when particle i is solved (in cell
order) every earlier particle's h is final and no later one's is, so row i keeps a gather pair
:math:`|r_{ij}| < q_s h_i` with a later j always, and with an earlier j only when
:math:`|r_{ij}| \\ge q_s h_j` (else j's row holds the pair already): each unordered pair in one
row (31 of 77 candidates a particle on a jittered lattice), which the pair-symmetric force loop
(:func:`~sphverify.sph.hydro.forces.pair_forces`) takes as it is. Both directions, over the
space order and over the caller's, are built on first use. The pairs within the mean support
:math:`q_s (h_i + h_j)/2`, which conduction and the surface terms use, are a subset of these:
:meth:`SmoothingSolution.neighbour_list` filters them out without a second search.

On more than one thread (``parallel``) the particles are shared out in chunks of
``PARALLEL_CHUNK`` in cell order, in two passes: each particle searched and solved as above,
from its own guess, with its gather pairs kept in its chunk's region; then, every h being
final, each row's pairs kept by the same rule and copied side by side. Each particle's
Newton iteration and row are the serial pass's, operation for operation: the same bits for
any thread count.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numba
import numpy as np

from sphverify.sph.cell_search import cell_grid, gather, symmetric_pairs, to_caller_order
from sphverify.sph.kernels import (CUBIC, DEFAULT_KERNEL, get_kernel, shape_derivative_scalar,
                                   shape_scalar, sphere_surface)
from sphverify.sph.neighbours import NeighbourList, neighbours_from_pairs
from sphverify.sph.threads import use_threads
from sphverify.sph.validate import as_particle_field, as_positions

__all__ = ["DEFAULT_ETA", "SmoothingSolution", "adapt_smoothing", "SmoothingNotConverged"]

#: default eta of h = eta (m/rho)^(1/d): about 58 neighbours within the cubic's 2h in 3D
DEFAULT_ETA = 1.2

#: relative tolerance on h of the Newton iteration
H_TOLERANCE = 1e-8
#: candidate neighbours are searched within this factor times the support of the current h
REACH = 1.1
#: the serial pass's pair buffers start at this many a particle (grown when a search needs
#: more): h adapts to about 58 neighbours within q_s h (DEFAULT_ETA, 3D), each unordered pair
#: is kept once (31 a particle measured on a jittered lattice), and the kept pairs are
#: returned as views of the buffers, so the margin is memory held; a particle's candidates'
#: buffer starts at 8 times this
GATHER_PER_PARTICLE = 40
#: the parallel search's chunk of particles (in cell order) a thread takes at a time
PARALLEL_CHUNK = 1024
#: a chunk's buffer of gather pairs holds this many times the neighbours eta asks for, a
#: particle, and one particle's candidates more (the count within the support adapts to the
#: neighbours on average; a chunk whose particles need more has the buffers doubled and the
#: pass run again)
REGION_MARGIN = 1.25


class SmoothingNotConverged(RuntimeError):
    """The smoothing-length iteration did not converge (isolated or coincident particles)."""


@dataclass(frozen=True, eq=False)
class SmoothingSolution:
    """Converged smoothing lengths and densities, in the caller's particle order.

    Attributes
    ----------
    h, rho, omega : smoothing length, summation density, grad-h factor :math:`\\Omega_i`.
    iterations : largest number of Newton iterations any particle took.
    order : the search's cell order (``x[order]``: particles in space order).
    pair_indptr, pair_indices, pair_r2 : the force pairs :math:`|r_{ij}| < q_s \\max(h_i,
        h_j)` over the space-ordered particles, each unordered pair once (in one of its two
        rows), with its squared distance: what the pair-symmetric force loop
        (:func:`~sphverify.sph.hydro.forces.pair_forces`) takes.
    kernel : name of the kernel.

    Both directions of the pairs are built when first asked for (and kept):
    ``space_indptr``, ``space_indices``, ``space_r2`` over the space-ordered particles, and
    ``indptr``, ``indices`` over the caller's, each row's indices sorted.
    """

    h: np.ndarray
    rho: np.ndarray
    omega: np.ndarray
    iterations: int
    order: np.ndarray
    pair_indptr: np.ndarray
    pair_indices: np.ndarray
    pair_r2: np.ndarray
    kernel: str

    @cached_property
    def _space(self):
        return symmetric_pairs(self.pair_indptr, self.pair_indices, self.pair_r2)

    @property
    def space_indptr(self) -> np.ndarray:
        return self._space[0]

    @property
    def space_indices(self) -> np.ndarray:
        return self._space[1]

    @property
    def space_r2(self) -> np.ndarray:
        return self._space[2]

    @cached_property
    def _caller(self):
        return to_caller_order(self.space_indptr, self.space_indices, self.order)

    @property
    def indptr(self) -> np.ndarray:
        return self._caller[0]

    @property
    def indices(self) -> np.ndarray:
        return self._caller[1]

    def neighbour_list(self, x) -> NeighbourList:
        """The :class:`~sphverify.sph.neighbours.NeighbourList` of (x, h): the force pairs
        within the mean support :math:`q_s (h_i + h_j)/2`, over the search's space order."""
        return neighbours_from_pairs(x, self.h, self.order, self.space_indptr,
                                     self.space_indices, self.space_r2, kernel=self.kernel)


@numba.njit(inline="always")
def _cubic(q):
    # the cubic B-spline's f(q) and f'(q), the formulas of kernels.shape_scalar and
    # shape_derivative_scalar (the same bits), chosen by selects rather than branches (q
    # against 1 and 2 is a coin toss over a particle's candidates); 0 beyond q = 2, where
    # the terms it adds are exact zeros
    inner = q < 1.0
    outer = q < 2.0
    s = 2.0 - q
    f_in = 1.0 - 1.5 * q**2 + 0.75 * q**3
    f_out = 0.25 * s**3
    d_in = -3.0 * q + 2.25 * q**2
    d_out = -0.75 * s**2
    f = f_in if inner else (f_out if outer else 0.0)
    df = d_in if inner else (d_out if outer else 0.0)
    return f, df


@numba.njit(cache=True)
def _solve_one(mi, hi, reach, mj, r, count, eta, kid, dim, sigma, support, tol, max_iter, w0):
    # Newton on f(h) = rho(h) - m_i (eta/h)^d over one particle's candidates (masses mj and
    # distances r, the first count); returns h, rho, omega, status (0 converged,
    # 1 out of reach: h already widened by 1.5 for a new search, 2 no convergence), iterations
    for it in range(max_iter):
        hinv = 1.0 / hi
        hd = hinv ** dim
        acc = mi * w0
        dacc = -mi * dim * w0
        if kid == CUBIC:
            for p in range(count):
                q = r[p] * hinv
                f, df = _cubic(q)
                acc += mj[p] * f
                dacc -= mj[p] * (dim * f + q * df)
        else:
            for p in range(count):
                q = r[p] * hinv
                if q < support:
                    f = shape_scalar(q, kid, dim)
                    acc += mj[p] * f
                    dacc -= mj[p] * (dim * f + q * shape_derivative_scalar(q, kid, dim))
        rho_sum = sigma * acc * hd
        drho_dh = sigma * dacc * hd * hinv
        rho_h = mi * (eta * hinv) ** dim
        f_val = rho_sum - rho_h
        f_der = drho_dh + dim * rho_h * hinv
        # f > 0: more mass within the support than h_i asks for, so h is too large; where
        # the Newton slope has the wrong sign (h far too large) step towards the root
        if f_der > 0.0:
            step = -f_val / f_der
        else:
            step = -0.2 * hi if f_val > 0.0 else 0.2 * hi
        # keep a Newton step within a factor 1.2 either way: the iteration then cannot jump
        # to the spurious root h -> 0 (where only the self term counts)
        step = min(max(step, -hi / 6.0), 0.2 * hi)
        hi += step
        if support * hi > reach:
            return hi * 1.5, 0.0, 0.0, 1, it + 1  # its neighbours are not all listed
        if abs(step) < tol * hi:
            return hi, rho_sum, 1.0 + hi / (dim * rho_sum) * drho_dh, 0, it + 1
    return hi, 0.0, 0.0, 2, max_iter


@numba.njit(cache=True, inline="always")
def _search_one(xs, ms, hi, i, start, lo, side, shape, eta, kid, dim, sigma, support, tol,
                max_iter, max_searches, w0, cj, cr2, cm, cr):
    # gather particle i's candidates within REACH times the support of its h into the local
    # buffers cj, cr2 (cr their distances), solve h and rho on them, widening and searching
    # again while h outgrows the reach. Returns status (0 converged, 2 no convergence, 3
    # still out of reach after max_searches, 4 the cells visited hold more than the buffers),
    # the candidates' count, h, rho, omega and the Newton iterations
    st, count, rho_i, omega_i, its = 3, 0, 0.0, 0.0, 0
    for _ in range(max_searches):
        reach = REACH * support * hi
        count = gather(xs, i, reach, start, lo, side, shape, cj, cr2)
        if count < 0:
            return 4, 0, hi, 0.0, 0.0, 0
        for p in range(count):  # each distance's root once, for every iteration
            cm[p] = ms[cj[p]]
            cr[p] = np.sqrt(cr2[p])
        hi, rho_i, omega_i, st, its = _solve_one(
            ms[i], hi, reach, cm, cr, count, eta, kid, dim, sigma, support, tol, max_iter, w0)
        if st != 1:
            break
    if st == 1:
        st = 3
    return st, count, hi, rho_i, omega_i, its


@numba.njit(cache=True)
def _search_and_solve(xs, ms, h, start, lo, side, shape, eta, kid, dim, sigma, support, tol,
                      max_iter, max_searches, first, size, gptr, gidx, gr2, rho, omega, status,
                      iterations):
    # per ordered particle from `first`: search and solve it (_search_one) and append its
    # force pairs with r^2 to gidx/gr2, each unordered pair once (in the row of the later one
    # unless the earlier one's support reaches the later one). Returns the first particle not
    # done: n; or one that failed (status 2, 3); or one whose candidates (status 4) or pairs
    # (status 5) did not fit, h[i] untouched: the caller grows the buffers and calls again
    # from there. The buffers are never rebound here (a rebound array in the loop costs more
    # than the search).
    n = xs.shape[0]
    w0 = shape_scalar(0.0, kid, dim)
    cap = gidx.size
    cj = np.empty(size, dtype=np.int64)
    cr2 = np.empty(size)
    cm = np.empty(size)
    cr = np.empty(size)
    fill = gptr[first]
    for i in range(first, n):
        st, count, hi, rho_i, omega_i, its = _search_one(
            xs, ms, h[i], i, start, lo, side, shape, eta, kid, dim, sigma, support, tol,
            max_iter, max_searches, w0, cj, cr2, cm, cr)
        if st == 4:
            status[i] = 4
            return i
        if st != 0:
            h[i] = hi
            status[i] = st
            return i
        if fill + count > cap:
            status[i] = 5
            return i
        # the force pairs |r_ij| < q_s max(h_i, h_j), each unordered pair once: in the row of
        # i a gather pair (r < q_s h_i) with a later j (not solved yet), or with an earlier j
        # (solved: h_j final) whose own support did not reach i (else j's row holds it)
        si = support * hi
        for p in range(count):  # written always, kept by advancing: no branch
            j = cj[p]
            r = cr[p]
            gidx[fill] = j
            gr2[fill] = cr2[p]
            fill += (r < si) & ((j > i) | (r >= support * h[j]))
        h[i] = hi
        rho[i], omega[i], iterations[i] = rho_i, omega_i, its
        gptr[i + 1] = fill
    return n


@numba.njit(cache=True, parallel=True)
def _search_and_solve_chunks(xs, ms, h_guess, start, lo, side, shape, eta, kid, dim, sigma,
                             support, tol, max_iter, max_searches, chunk, size, per, h, rho,
                             omega, status, iterations, row_start, row_count, cidx, cr2s):
    # the parallel first pass: chunks of `chunk` ordered particles spread over the threads,
    # each particle searched and solved as in _search_and_solve, from its guess, its gather
    # pairs (r < q_s h_i, in candidate order) with r^2 written to its chunk's region of
    # cidx/cr2s, `per` a particle and `size` (a particle's candidates at most) more: chunk c,
    # particles a..b-1, has [per a + c size, per b + (c + 1) size). The final h of every
    # particle is needed before the pairs can be listed once each. A particle's status is as
    # in _search_and_solve; status 5 (its region is full: its chunk's particles have more
    # than `per` gather pairs each on average) leaves the rest of its chunk undone
    n = xs.shape[0]
    w0 = shape_scalar(0.0, kid, dim)
    for c in numba.prange((n + chunk - 1) // chunk):
        a = c * chunk
        b = min(n, a + chunk)
        cj = np.empty(size, dtype=np.int64)
        cr2 = np.empty(size)
        cm = np.empty(size)
        cr = np.empty(size)
        fill = per * a + c * size
        end = per * b + (c + 1) * size
        for i in range(a, b):
            st, count, hi, rho_i, omega_i, its = _search_one(
                xs, ms, h_guess[i], i, start, lo, side, shape, eta, kid, dim, sigma, support,
                tol, max_iter, max_searches, w0, cj, cr2, cm, cr)
            status[i] = st
            if st != 0:
                h[i] = hi  # a failure's h, for its message (status 4 is searched again)
                continue
            if fill + count > end:
                status[i] = 5
                break
            si = support * hi
            row_start[i] = fill
            for p in range(count):
                cidx[fill] = cj[p]
                cr2s[fill] = cr2[p]
                fill += cr[p] < si
            row_count[i] = fill - row_start[i]
            h[i], rho[i], omega[i], iterations[i] = hi, rho_i, omega_i, its
    return 0


@numba.njit(cache=True, parallel=True)
def _keep_pairs(h, support, row_start, row_count, cidx, cr2s, keep, counts):
    # the parallel second pass: which of each row's gather pairs _search_and_solve's rule
    # keeps, now that every h is final (a later j always, an earlier j only if its own
    # support does not reach i), and how many a row
    for i in numba.prange(h.size):
        k = 0
        for p in range(row_start[i], row_start[i] + row_count[i]):
            j = cidx[p]
            kept = (j > i) | (np.sqrt(cr2s[p]) >= support * h[j])
            keep[p] = kept
            k += kept
        counts[i + 1] = k


@numba.njit(cache=True, parallel=True)
def _copy_kept(row_start, row_count, cidx, cr2s, keep, gptr, gidx, gr2):
    # the kept pairs side by side: the same pairs, in the same order, as the serial pass
    # lists (the outputs come from numpy, whose large arrays get huge pages: a fresh 100 MB
    # in 4 KiB pages costs more in page faults than this copy)
    for i in numba.prange(row_start.size):
        q = gptr[i]
        for p in range(row_start[i], row_start[i] + row_count[i]):
            if keep[p]:  # (no write-always trick: past its row's end is another row's)
                gidx[q] = cidx[p]
                gr2[q] = cr2s[p]
                q += 1


def _search_serial(grid, hs, ms, eta, kid, dim, sigma, support, max_searches, max_iter):
    # one pass in cell order (_search_and_solve), each particle's pairs listed as it is
    # solved; a short buffer is grown and the pass carried on from the particle it stopped at.
    # Stops at the first particle that fails (status 2 or 3)
    n = len(hs)
    rho_s, omega_s = np.empty(n), np.empty(n)
    status, iterations = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    gptr = np.zeros(n + 1, dtype=np.int64)
    cap = GATHER_PER_PARTICLE * n + 64
    gidx, gr2 = np.empty(cap, dtype=np.int64), np.empty(cap)
    size = 8 * GATHER_PER_PARTICLE  # the candidates' buffer: the cells visited hold ~250
    row = 0
    while row < n:
        row = _search_and_solve(grid.x, ms, hs, grid.start, grid.lo, float(grid.side),
                                grid.shape, eta, kid, dim, sigma, support, H_TOLERANCE,
                                max_iter, max_searches, row, size, gptr, gidx, gr2, rho_s,
                                omega_s, status, iterations)
        if row == n or status[row] in (2, 3):
            break
        # a buffer was short: grow it, redo the particle from its start
        if status[row] == 4:
            size *= 4
        else:
            cap *= 2
            gidx = np.concatenate([gidx, np.empty(cap - gidx.size, dtype=np.int64)])
            gr2 = np.concatenate([gr2, np.empty(cap - gr2.size)])
        status[row] = 0
    used = int(gptr[n]) if row == n else 0
    return hs, rho_s, omega_s, iterations, status, gptr, gidx[:used], gr2[:used]


def _search_parallel(grid, hs, ms, eta, kid, dim, sigma, support, max_searches, max_iter):
    # two passes over numba's threads: every particle searched and solved, its gather pairs
    # kept (_search_and_solve_chunks), then the pairs listed once each by the serial pass's
    # rule (_keep_pairs, _copy_kept). Each particle's solve and row are the serial pass's,
    # operation for operation, so the result is the same bits for any thread count and as
    # the serial pass's. A short buffer (a particle's cells, or a chunk's region when its
    # particles average more than `per` gather pairs) is grown and the first pass run again
    n = len(hs)
    h, rho_s, omega_s = np.empty(n), np.empty(n), np.empty(n)
    status, iterations = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    row_start, row_count = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    size = 8 * GATHER_PER_PARTICLE
    # a chunk's region: REGION_MARGIN times the neighbours eta asks for, a particle (58
    # within the cubic's 2h in 3D at the default eta), and a few more
    ball = sphere_surface(dim) / dim * (support * eta) ** dim
    per = int(REGION_MARGIN * ball) + 16
    chunks = -(-n // PARALLEL_CHUNK)
    while True:
        room = per * n + chunks * size
        cidx, cr2s = np.empty(room, dtype=np.int64), np.empty(room)
        status[:] = 0  # (a chunk left at a full region leaves its later particles' as they were)
        _search_and_solve_chunks(grid.x, ms, hs, grid.start, grid.lo, float(grid.side),
                                 grid.shape, eta, kid, dim, sigma, support, H_TOLERANCE,
                                 max_iter, max_searches, PARALLEL_CHUNK, size, per, h,
                                 rho_s, omega_s, status, iterations, row_start, row_count,
                                 cidx, cr2s)
        if (status == 4).any():
            size *= 4
        elif (status == 5).any():
            per *= 2
        else:
            break
    if status.any():
        return h, rho_s, omega_s, iterations, status, None, None, None
    keep, counts = np.empty(cidx.size, dtype=np.bool_), np.zeros(n + 1, dtype=np.int64)
    _keep_pairs(h, support, row_start, row_count, cidx, cr2s, keep, counts)
    gptr = np.cumsum(counts)
    gidx, gr2 = np.empty(gptr[n], dtype=np.int64), np.empty(gptr[n])
    _copy_kept(row_start, row_count, cidx, cr2s, keep, gptr, gidx, gr2)
    return h, rho_s, omega_s, iterations, status, gptr, gidx, gr2


def adapt_smoothing(x, m, h_guess, *, eta: float = DEFAULT_ETA, kernel: str = DEFAULT_KERNEL,
                    max_rebuilds: int = 20, max_iterations: int = 50,
                    parallel: bool | None = None) -> SmoothingSolution:
    """Solve :math:`\\rho_i = \\sum_j m_j W(r_{ij}, h_i)`, :math:`h_i = \\eta (m_i/\\rho_i)^{1/d}`.

    ``h_guess`` (scalar or per particle) starts the iteration: the previous step's h in a time
    march. Candidate neighbours are searched within ``REACH`` times the support of the guess; a
    particle whose h grows beyond that is searched again with the larger h (1.5 times, up to
    ``max_rebuilds`` searches). ``parallel``: the particles spread over numba's threads
    (``None``: when numba has more than one), in two passes (every h first, then the pairs);
    each particle's solve and row are the serial pass's, so the result is the same bits with
    any thread count, and as the serial one's.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.stack(np.meshgrid(*[np.arange(8.0)] * 3), -1).reshape(-1, 3)
    >>> sol = adapt_smoothing(x, 1.0, 1.0)
    >>> bool(np.allclose(sol.h, 1.2 * (1.0 / sol.rho) ** (1 / 3), rtol=1e-7))
    True
    """
    x = as_positions(x)
    n, dim = x.shape
    m = as_particle_field("mass m", m, n, positive=True)
    h = as_particle_field("smoothing length guess h", h_guess, n, positive=True).copy()
    if not eta > 0:
        raise ValueError(f"eta must be positive, got {eta!r}")
    kern = get_kernel(kernel)
    sigma = kern.sigma(dim)
    support = kern.support
    grid = cell_grid(x, REACH * support * h)
    order = grid.order
    if parallel is None:  # (one chunk has nothing to share out)
        parallel = use_threads(None) and n > PARALLEL_CHUNK
    search = _search_parallel if parallel else _search_serial
    hs, rho_s, omega_s, iterations, status, gptr, gidx, gr2 = search(
        grid, h[order], m[order], float(eta), kern.kid, dim, sigma, support, max_rebuilds,
        max_iterations)
    failed = np.flatnonzero(status)
    if failed.size:
        row = int(failed[0])
        i = int(order[row])
        if status[row] == 2:
            raise SmoothingNotConverged(
                f"smoothing length of particle {i} at {x[i].tolist()} did not converge "
                f"in {max_iterations} Newton iterations (h = {hs[row]:.3e})")
        raise SmoothingNotConverged(
            f"smoothing length of particle {i} at {x[i].tolist()} still outgrows its "
            f"neighbour search after {max_rebuilds} searches (h = {hs[row]:.3e})")
    same = np.flatnonzero(gr2 == 0.0)
    if same.size:
        a = int(np.searchsorted(gptr, same[0], side="right") - 1)
        i, j = int(order[a]), int(order[gidx[same[0]]])
        raise ValueError(f"coincident particles {min(i, j)} and {max(i, j)} at "
                         f"{x[i].tolist()}: the pressure force and the kernel gradient "
                         "are undefined there")
    h = np.empty(n)
    h[order] = hs
    rho, omega = np.empty(n), np.empty(n)
    rho[order], omega[order] = rho_s, omega_s
    return SmoothingSolution(h=h, rho=rho, omega=omega, iterations=int(iterations.max()),
                             order=order, pair_indptr=gptr, pair_indices=gidx, pair_r2=gr2,
                             kernel=kern.name)
