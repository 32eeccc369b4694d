"""Self-gravity softened by the cubic-spline kernel, by direct summation and by a tree.

A particle's mass is spread like the M4 cubic spline of its smoothing length (support 2h), so
the pair potential is :math:`G m_i m_j \\phi(r_{ij}, h_{ij})` with (Price & Monaghan 2007,
*MNRAS* 374, 1347, appendix A; :math:`q = r/h`)

.. math::

    \\phi(r, h) = \\frac1h\\begin{cases}
    \\tfrac23 q^2 - \\tfrac{3}{10}q^4 + \\tfrac1{10}q^5 - \\tfrac75, & 0 \\le q < 1\\\\
    \\tfrac43 q^2 - q^3 + \\tfrac3{10}q^4 - \\tfrac1{30}q^5 - \\tfrac85 + \\tfrac1{15q}, & 1\\le q<2\\\\
    -1/q, & q \\ge 2\\end{cases}

.. math::

    \\phi'(r, h) = \\frac1{h^2}\\begin{cases}
    \\tfrac43 q - \\tfrac65 q^3 + \\tfrac12 q^4, & 0 \\le q < 1\\\\
    \\tfrac83 q - 3q^2 + \\tfrac65 q^3 - \\tfrac16 q^4 - \\tfrac1{15q^2}, & 1 \\le q < 2\\\\
    1/q^2, & q \\ge 2\\end{cases}

(:math:`\\phi'` is the kernel's enclosed mass over :math:`r^2`, checked by quadrature in the
tests). The softening length is :math:`\\epsilon_i = f h_i`, a fixed ``softening`` factor
:math:`0 < f \\le 1` times the smoothing length (f = 1 the default: the gas's own kernel; a
shorter softening cuts the softening's share of the relaxed star's central deficit,
docs/notes/star-centre.md). The pair's softening is
:math:`\\epsilon_{ij} = \\max(\\epsilon_i, \\epsilon_j)`, the convention of pytreegrav
(Grudić & Gurvich 2021, whose softening radius is the kernel support, :math:`2\\epsilon`
here), so that the direct sum checks the tree's multipole approximation and nothing else.
The direct sum is O(N^2), each pair evaluated once and added to both particles, in blocks
of rows (:mod:`sphverify.sph.hydro.blocks`), serially or spread over numba's threads
(``parallel``): the same floating-point operations in the same order either way, so the
result does not depend on the thread count. A row's partners run in chunks whose
Newtonian pass vectorises (:func:`direct_gravity`). The tree
(pytreegrav's Barnes–Hut, monopole, ``theta`` its opening angle, walked serially) is the
O(N log N) path.

Since h follows the density, the pair potential changes through h as well as r; the
softening's grad-h term (:func:`softening_correction`) puts that change into the force, so that
total energy is conserved to the integrator's error (docs/notes/hydro-performance.md). With
:math:`\\epsilon_i = f h_i` the potential's h derivative is

.. math::

    \\frac{\\partial\\phi(r, f h)}{\\partial h} = f\\,\\frac{\\partial\\phi}{\\partial\\epsilon}
    \\Big|_{\\epsilon = f h} = -\\frac{\\phi(r, f h) + r\\,\\phi'(r, f h)}{h},

(:math:`\\partial\\phi/\\partial\\epsilon = -(\\phi + r\\phi')/\\epsilon`, since
:math:`\\epsilon\\,\\phi(r, \\epsilon)` is a function of :math:`r/\\epsilon` only): the factor f
of the chain rule cancels the f of :math:`\\epsilon`, and f enters only through the kernel's
argument and its support :math:`r < 2 f h_i`, inside the smoothing's pair list
(:math:`r < 2\\max(h_i, h_j)`) for every :math:`f \\le 1`; that is why f > 1 is refused.

The potential energy is :math:`\\Omega = \\tfrac12\\sum_i m_i\\Phi_i`, the self pair excluded.
"""

from __future__ import annotations

import numba
import numpy as np

from sphverify.sph.cell_search import squared_distance
from sphverify.sph.hydro.blocks import (blocks_of, reduce_parallel, reduce_serial,
                                        triangle_blocks)
from sphverify.sph.threads import use_threads

__all__ = ["softened_potential", "softened_force", "softening_correction",
           "pair_softening_correction", "direct_gravity",
           "tree_gravity", "gravity", "check_softening", "GRAVITY_METHODS"]

GRAVITY_METHODS = ("tree", "direct")


@numba.njit(cache=True)
def _phi(r, h):
    q = r / h
    if q < 1.0:
        return (2.0 / 3.0 * q**2 - 0.3 * q**4 + 0.1 * q**5 - 1.4) / h
    if q < 2.0:
        return (4.0 / 3.0 * q**2 - q**3 + 0.3 * q**4 - q**5 / 30.0 - 1.6
                + 1.0 / (15.0 * q)) / h
    return -1.0 / r


@numba.njit(cache=True)
def _dphi(r, h):
    q = r / h
    if q < 1.0:
        return (4.0 / 3.0 * q - 1.2 * q**3 + 0.5 * q**4) / (h * h)
    if q < 2.0:
        return (8.0 / 3.0 * q - 3.0 * q**2 + 1.2 * q**3 - q**4 / 6.0
                - 1.0 / (15.0 * q * q)) / (h * h)
    return 1.0 / (r * r)


def check_softening(softening) -> float:
    """The softening factor f as a float, or a ValueError naming it: 0 < f <= 1 and finite
    (f > 1 would reach beyond the smoothing's pair list, over which the grad-h term sums)."""
    try:
        if isinstance(softening, bool):
            raise TypeError
        f = float(softening)
    except (TypeError, ValueError):
        raise ValueError(f"softening factor must be a number in (0, 1], got {softening!r}") \
            from None
    if not (np.isfinite(f) and 0.0 < f <= 1.0):
        raise ValueError(f"softening factor must be finite and in (0, 1] (the softening length "
                         f"is softening * h; the grad-h term's pairs reach 2h), got "
                         f"{softening!r}")
    return f


@numba.njit(cache=True, inline="always")
def _dphi_dh(r, eps, h):
    # d phi(r, f h)/dh = -(phi + r phi')/h at eps = f h (module doc)
    return -(_phi(r, eps) + r * _dphi(r, eps)) / h


@numba.njit(cache=True)
def _zeta(x, m, h, eps, rho, indptr, indices, G):
    n = x.shape[0]
    zeta = np.zeros(n)
    for i in range(n):
        acc = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            if eps[j] > eps[i]:
                continue
            r = np.sqrt(squared_distance(x, i, j))
            if r >= 2.0 * eps[i]:
                continue
            acc += (0.5 if eps[j] == eps[i] else 1.0) * m[j] * _dphi_dh(r, eps[i], h[i])
        zeta[i] = G * (-h[i] / (3.0 * rho[i])) * acc
    return zeta


@numba.njit(cache=True, inline="always")
def _zeta_block(blk, first, lo, base, m, h, eps, indptr, indices, r2, buf):
    # the rows of block blk, each unordered pair once (the smoothing's space-ordered half
    # list, with the r^2 its search found): its term goes to the particle whose softening is
    # the pair's (both at a tie, half each), into the block's buffer
    for i in range(first[blk], first[blk + 1]):
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            r = np.sqrt(r2[p])
            tie = 0.5 if eps[j] == eps[i] else 1.0
            if eps[j] <= eps[i] and r < 2.0 * eps[i]:
                buf[base[blk] + i - lo[blk], 0] += tie * m[j] * _dphi_dh(r, eps[i], h[i])
            if eps[i] <= eps[j] and r < 2.0 * eps[j]:
                buf[base[blk] + j - lo[blk], 0] += tie * m[i] * _dphi_dh(r, eps[j], h[j])


@numba.njit(cache=True)
def _zeta_blocks_serial(first, lo, base, m, h, eps, indptr, indices, r2, buf):
    for blk in range(lo.size):
        _zeta_block(blk, first, lo, base, m, h, eps, indptr, indices, r2, buf)


@numba.njit(cache=True, parallel=True)
def _zeta_blocks_parallel(first, lo, base, m, h, eps, indptr, indices, r2, buf):
    for blk in numba.prange(lo.size):
        _zeta_block(blk, first, lo, base, m, h, eps, indptr, indices, r2, buf)


def _zeta_pairs(m, h, eps, rho, indptr, indices, r2, G, parallel):
    # the blocks' buffers (sphverify.sph.hydro.blocks), summed in block order: the same bits
    # serial and parallel
    blocks = blocks_of(indptr, indices, parallel)
    buf = np.zeros((blocks.size, 1))
    loop = _zeta_blocks_parallel if parallel else _zeta_blocks_serial
    loop(blocks.first, blocks.lo, blocks.base, m, h, eps, indptr, indices, r2, buf)
    acc = np.empty((m.shape[0], 1))
    (reduce_parallel if parallel else reduce_serial)(blocks, buf, acc)
    return G * (-h / (3.0 * rho)) * acc[:, 0]


def softening_correction(x, m, h, rho, indptr, indices, G: float = 1.0,
                         softening: float = 1.0) -> np.ndarray:
    r""":math:`G\zeta_i`, the softening's grad-h term (Price & Monaghan 2007, eqs. 25-27,
    for the pair softening :math:`\max(\epsilon_i, \epsilon_j)`, :math:`\epsilon = f h`,
    ``softening`` f):

    .. math::

        \zeta_i = \frac{\partial h_i}{\partial\rho_i}\sum_{j:\,\epsilon_j \le \epsilon_i}
        m_j \frac{\partial\phi(r_{ij}, f h_i)}{\partial h_i}, \qquad
        \frac{\partial\phi(r, f h)}{\partial h} = -\frac{\phi(r, fh) + r\phi'(r, fh)}{h}

    (ties counted half; :math:`\partial h_i/\partial\rho_i = -h_i/(3\rho_i)`; the sum runs over
    the smoothing's pairs ``indptr``, ``indices``, :math:`r_{ij} < 2\max(h_i, h_j)`, which hold
    the softening's support :math:`2 f h_i` for f <= 1). With it the force
    :math:`-G\sum_j m_j[\zeta_i/\Omega_i\nabla_i W_{ij}(h_i) + \zeta_j/\Omega_j\nabla_i
    W_{ij}(h_j)]` makes the softened potential energy's change through h an exact part of
    the energy balance: :math:`\partial\Omega/\partial h_i = m_i\zeta_i/(\partial h_i/\partial
    \rho_i)` (tested by finite differences).
    """
    f = check_softening(softening)
    h = np.ascontiguousarray(h, dtype=float)
    return _zeta(np.ascontiguousarray(x, dtype=float), m, h, f * h, rho, indptr, indices,
                 float(G))


def pair_softening_correction(x, m, solution, G: float = 1.0, softening: float = 1.0,
                              parallel: bool | None = None) -> np.ndarray:
    r""":func:`softening_correction` over the force pairs of ``solution`` (a
    :class:`~sphverify.sph.hydro.smoothing.SmoothingSolution`: h, rho and its pairs listed
    once each over the space-ordered particles, the list the step's force loop takes), in
    the caller's order.

    The same terms, summed another way: each unordered pair is visited once and its term
    :math:`m_j\partial\phi(r_{ij}, f h_i)/\partial h_i` added to the particle whose
    softening is the pair's (to both, half each, at a tie), so no caller-order list of
    both directions is built, and each pair's distance is the r^2 the search stored with it
    (``x`` is checked against the solution's particles, not read again). Each particle's sum
    runs in another order than :func:`softening_correction`'s: the two agree to round-off
    (tested). The pairs run in blocks of rows (:mod:`sphverify.sph.hydro.blocks`), spread
    over numba's threads with ``parallel`` (``None``: when numba has more than one): the
    same bits with any thread count.
    """
    f = check_softening(softening)
    order = solution.order
    x = np.asarray(x, dtype=float)
    n = order.size
    if x.shape != (n, 3):
        raise ValueError(f"positions must be ({n}, 3) for the solution's {n} particles, got "
                         f"shape {x.shape}")
    m = np.asarray(m, dtype=float)
    if m.shape not in ((), (n,)):
        raise ValueError(f"masses must be a scalar or have one value a particle ({n}), got "
                         f"shape {m.shape}")
    h = np.ascontiguousarray(solution.h[order], dtype=float)
    zeta_s = _zeta_pairs(np.ascontiguousarray(np.broadcast_to(m, (n,))[order]), h, f * h,
                         np.ascontiguousarray(solution.rho[order], dtype=float),
                         solution.pair_indptr, solution.pair_indices, solution.pair_r2,
                         float(G), use_threads(parallel))
    zeta = np.empty(n)
    zeta[order] = zeta_s
    return zeta


@numba.njit(cache=True)
def _vectorised(fun_id, r, h):
    out = np.empty(r.size)
    for k in range(r.size):
        out[k] = _phi(r[k], h[k]) if fun_id == 0 else _dphi(r[k], h[k])
    return out


def softened_potential(r, h) -> np.ndarray:
    """:math:`\\phi(r, h)` of a unit mass (G = 1)."""
    r, h = np.broadcast_arrays(np.asarray(r, dtype=float), np.asarray(h, dtype=float))
    return _vectorised(0, r.ravel().copy(), h.ravel().copy()).reshape(r.shape)


def softened_force(r, h) -> np.ndarray:
    """:math:`\\phi'(r, h)`: the attraction of a unit mass at distance r (G = 1)."""
    r, h = np.broadcast_arrays(np.asarray(r, dtype=float), np.asarray(h, dtype=float))
    return _vectorised(1, r.ravel().copy(), h.ravel().copy()).reshape(r.shape)


#: partners of a row taken at once by the direct sum: its scratch (three arrays this long)
#: stays in the first-level cache, and the Newtonian pass over them is one vectorised loop
CHUNK = 512


# error_model="numpy" drops numba's test for a zero divisor, a branch that keeps the pass
# over the partners from vectorising; the division is the same IEEE division (the same
# bits), and a zero distance (two particles at one place) is caught after the sum
@numba.njit(cache=True, inline="always", error_model="numpy")
def _direct_block(blk, first, lo, base, X, Y, Z, m, eps, E2, buf):
    """The rows of block blk of every pair (i, j > i), each pair once: its acceleration
    (over -G) and potential (over G) added to both particles, into the block's buffer
    (columns: acceleration, potential). Row i's partners run in chunks of ``CHUNK``: every
    pair Newtonian first, one square root and one division, in a loop without branches;
    then, where the chunk has pairs inside their support (r < 2 eps_ij, few), those pairs
    again with the kernel's polynomials; then the partners' sums and the row's, each in j
    order: the same operations in the same order as one loop over j."""
    n = X.shape[0]
    a = lo[blk]
    A0, A1, A2, A3 = np.zeros(n - a), np.zeros(n - a), np.zeros(n - a), np.zeros(n - a)
    g, pot, r2 = np.empty(CHUNK), np.empty(CHUNK), np.empty(CHUNK)
    for i in range(first[blk], first[blk + 1]):
        xi, yi, zi, ei, mi = X[i], Y[i], Z[i], eps[i], m[i]
        e2i = 4.0 * ei * ei
        t0 = t1 = t2 = t3 = 0.0
        for s in range(i + 1, n, CHUNK):
            e = min(s + CHUNK, n)
            size = e - s
            # views from 0, so that numba's indices need no wraparound test
            x, y, z, mj, ej, e2j = X[s:e], Y[s:e], Z[s:e], m[s:e], eps[s:e], E2[s:e]
            b0, b1, b2, b3 = A0[s - a:e - a], A1[s - a:e - a], A2[s - a:e - a], A3[s - a:e - a]
            near = 0
            for k in range(size):
                d0, d1, d2 = xi - x[k], yi - y[k], zi - z[k]
                q2 = d0 * d0 + d1 * d1 + d2 * d2
                inv = 1.0 / np.sqrt(q2)
                r2[k] = q2
                g[k] = inv * inv * inv
                pot[k] = -inv
                near += q2 < max(e2i, e2j[k])     # r < 2 max(eps_i, eps_j)
            if near:
                for k in range(size):
                    if r2[k] < max(e2i, e2j[k]):
                        r = np.sqrt(r2[k])
                        g[k] = _dphi(r, max(ei, ej[k])) / r
                        pot[k] = _phi(r, max(ei, ej[k]))
            for k in range(size):
                f = mi * g[k]
                b0[k] -= f * (xi - x[k])
                b1[k] -= f * (yi - y[k])
                b2[k] -= f * (zi - z[k])
                b3[k] += mi * pot[k]
            for k in range(size):
                f = mj[k] * g[k]
                t0 += f * (xi - x[k])
                t1 += f * (yi - y[k])
                t2 += f * (zi - z[k])
                t3 += mj[k] * pot[k]
        A0[i - a] += t0
        A1[i - a] += t1
        A2[i - a] += t2
        A3[i - a] += t3
    off = base[blk]
    for k in range(n - a):
        buf[off + k, 0] = A0[k]
        buf[off + k, 1] = A1[k]
        buf[off + k, 2] = A2[k]
        buf[off + k, 3] = A3[k]


# (the error model is the caller's: the block is inlined into each variant)
@numba.njit(cache=True, error_model="numpy")
def _direct_serial(first, lo, base, X, Y, Z, m, eps, E2, buf):
    for blk in range(lo.size):
        _direct_block(blk, first, lo, base, X, Y, Z, m, eps, E2, buf)


@numba.njit(cache=True, parallel=True, error_model="numpy")
def _direct_parallel(first, lo, base, X, Y, Z, m, eps, E2, buf):
    for blk in numba.prange(lo.size):
        _direct_block(blk, first, lo, base, X, Y, Z, m, eps, E2, buf)


def direct_gravity(x, m, h, G: float = 1.0, parallel: bool | None = None):
    """Accelerations (N, 3) and potentials (N,) by direct summation over all pairs, ``h`` the
    softening lengths (pair softening max(h_i, h_j)).

    Each pair is evaluated once and added to both particles, in blocks of rows with about
    as many pairs each (:func:`sphverify.sph.hydro.blocks.triangle_blocks`), so the total
    momentum is conserved to the round-off of the sums. ``parallel``: the blocks over
    numba's threads (``None``: when numba has more than one, ``numba.get_num_threads() >
    1``); a particle's total is its blocks' in block order whichever thread ran them, so the
    result is bit-identical with any thread count (tested). Within a row the partners run
    in chunks of ``CHUNK``, the positions as three arrays: a branch-free Newtonian pass
    (numba vectorises its square roots and divisions), the few pairs inside their support
    redone with the kernel, then the sums, in the order of one loop over the partners (the
    same bits as that loop; 2.2x faster at 3544 particles, docs/performance.md). Particles
    at one place (a zero distance) raise a ValueError.
    """
    x = np.asarray(x, dtype=float)
    X, Y, Z = (np.ascontiguousarray(x[:, c]) for c in range(3))
    m = np.ascontiguousarray(np.broadcast_to(m, (len(x),)), dtype=float)
    h = np.ascontiguousarray(h, dtype=float)
    parallel = use_threads(parallel)
    blocks = triangle_blocks(len(x))
    buf = np.zeros((blocks.size, 4))
    loop = _direct_parallel if parallel else _direct_serial
    loop(blocks.first, blocks.lo, blocks.base, X, Y, Z, m, h, 4.0 * h * h, buf)
    total = np.empty((len(x), 4))
    (reduce_parallel if parallel else reduce_serial)(blocks, buf, total)
    if not np.all(np.isfinite(total)):
        raise ValueError("direct gravity is not finite: two particles at one place, or a "
                         "position, mass or softening that is not finite")
    return -float(G) * total[:, :3], float(G) * total[:, 3]


def tree_gravity(x, m, h, G: float = 1.0, theta: float = 0.5):
    """Accelerations and potentials by pytreegrav's Barnes–Hut tree (softening radius 2h,
    ``h`` the softening lengths)."""
    import pytreegrav

    x = np.ascontiguousarray(x, dtype=float)
    m = np.ascontiguousarray(m, dtype=float)
    eps = 2.0 * np.ascontiguousarray(h, dtype=float)
    tree = pytreegrav.ConstructTree(x, m, eps)
    acc = pytreegrav.AccelTarget(x, x, m, softening_target=eps, softening_source=eps,
                                 tree=tree, G=G, theta=theta, method="tree", parallel=False)
    pot = pytreegrav.PotentialTarget(x, x, m, softening_target=eps, softening_source=eps,
                                     tree=tree, G=G, theta=theta, method="tree",
                                     parallel=False)
    return acc, pot  # pytreegrav leaves the self pair out, as the direct sum does


def gravity(x, m, h, *, G: float = 1.0, method: str = "tree", theta: float = 0.5,
            softening: float = 1.0, parallel: bool | None = None):
    """Softened self-gravity: ``(acceleration, potential)`` by ``method`` 'tree' or 'direct',
    with the softening lengths ``softening`` times the smoothing lengths ``h``; ``parallel``
    the direct sum's (:func:`direct_gravity`; the tree is walked serially)."""
    eps = check_softening(softening) * np.asarray(h, dtype=float)
    if method == "direct":
        return direct_gravity(x, m, eps, G, parallel)
    if method == "tree":
        return tree_gravity(x, m, eps, G, theta)
    raise ValueError(f"unknown gravity method {method!r}; known methods: {GRAVITY_METHODS}")
