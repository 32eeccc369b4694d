"""Pressure force, artificial viscosity and the adiabatic energy equation, in grad-h form.

The conservative, symmetric equations derived from the Lagrangian with variable h
(Springel & Hernquist 2002; Price & Monaghan 2007, eqs. 13-15; Price 2012, *J. Comput. Phys.*
231, 759, eqs. 33-35):

.. math::

    \\frac{d\\mathbf v_i}{dt} = -\\sum_j m_j\\left[\\frac{P_i}{\\Omega_i\\rho_i^2}\\nabla_i W_{ij}(h_i)
    + \\frac{P_j}{\\Omega_j\\rho_j^2}\\nabla_i W_{ij}(h_j) + \\Pi_{ij}\\,\\overline{\\nabla_i W_{ij}}
    \\right],

.. math::

    \\frac{du_i}{dt} = \\frac{P_i}{\\Omega_i\\rho_i^2}\\sum_j m_j\\,\\mathbf v_{ij}\\cdot
    \\nabla_i W_{ij}(h_i) + \\frac12\\sum_j m_j \\Pi_{ij}\\,\\mathbf v_{ij}\\cdot
    \\overline{\\nabla_i W_{ij}},

with :math:`\\overline{\\nabla W} = (\\nabla W(h_i) + \\nabla W(h_j))/2` and Monaghan's (1992,
*ARA&A* 30, 543, eq. 4.1) artificial viscosity, switched off by ``alpha = beta = 0``:

.. math::

    \\Pi_{ij} = \\frac{-\\alpha \\bar c_{ij} \\mu_{ij} + \\beta \\mu_{ij}^2}{\\bar\\rho_{ij}}, \\quad
    \\mu_{ij} = \\frac{\\bar h_{ij}\\,\\mathbf v_{ij}\\cdot\\mathbf r_{ij}}{r_{ij}^2 + 0.01\\bar h_{ij}^2}
    \\ \\text{when}\\ \\mathbf v_{ij}\\cdot\\mathbf r_{ij} < 0,\\ 0\\ \\text{otherwise}.

With self-gravity the softening's own grad-h term :math:`G\\zeta_i/\\Omega_i` joins
:math:`P_i/(\\Omega_i\\rho_i^2)` in the force
(:func:`~sphverify.sph.hydro.gravity.softening_correction`).

Every pair term is antisymmetric in (i, j), so total momentum and angular momentum are
conserved to round-off, and :math:`\\sum_i m_i(\\mathbf v_i\\cdot\\dot{\\mathbf v}_i + \\dot u_i)
= 0`. Two loops, each particle's sum in one order whatever the thread count:
:func:`hydro_forces` runs over rows, serially (particle i gathers from its neighbours, every
pair seen from both sides), :func:`pair_forces` over each unordered pair once, in the
neighbour search's space order, adding the pair's shared bracket to both particles (half the
kernel gradients, and the pair list needs no move to the caller's numbering), in blocks of
rows that threads can share (:mod:`sphverify.sph.hydro.blocks`); the two agree to
round-off. The moving-particle model calls :func:`pair_forces`, and with self-gravity the
softening's grad-h term over the same pairs
(:func:`~sphverify.sph.hydro.gravity.pair_softening_correction`): no caller-order list.
"""

from __future__ import annotations

import numba
import numpy as np

from sphverify.sph.cell_search import squared_distance
from sphverify.sph.hydro.blocks import blocks_of, reduce_parallel, reduce_serial
from sphverify.sph.kernels import DEFAULT_KERNEL, get_kernel, shape_derivative_scalar
from sphverify.sph.threads import use_threads

__all__ = ["hydro_forces", "pair_forces"]


@numba.njit(cache=True, inline="always")
def _separation(x, v, i, j, dx, dim):
    """:math:`\\mathbf r_{ij}` into ``dx``; returns :math:`r_{ij}^2`,
    :math:`\\mathbf v_{ij}\\cdot\\mathbf r_{ij}` and :math:`r_{ij}`."""
    r2 = squared_distance(x, i, j)
    vr = 0.0
    for a in range(dim):
        dx[a] = x[i, a] - x[j, a]
        vr += (v[i, a] - v[j, a]) * dx[a]
    return r2, vr, np.sqrt(r2)


@numba.njit(cache=True, inline="always")
def _gradient(r, hinv, pre, post, kid, dim, support):
    """:math:`W'(r, h)/r` = ``pre`` f'(r/h) ``post`` / r, zero beyond the support; pre post
    is :math:`\\sigma/h^{d+1}`, split as each loop forms it (the row loop sigma and
    :math:`h^{-(d+1)}`, the pair loop the product and 1), so each keeps its bits."""
    q = r * hinv
    if q < support:
        return pre * shape_derivative_scalar(q, kid, dim) * post / r
    return 0.0


@numba.njit(cache=True, inline="always")
def _viscosity(i, j, r2, vr, h, c, rho, alpha, beta):
    """Monaghan's :math:`\\Pi_{ij}` and :math:`\\mu_{ij}` of an approaching pair
    (``vr`` < 0; a receding pair has none)."""
    hbar = 0.5 * (h[i] + h[j])
    mu = hbar * vr / (r2 + 0.01 * hbar * hbar)
    return (-alpha * 0.5 * (c[i] + c[j]) * mu + beta * mu * mu) / (0.5 * (rho[i] + rho[j])), mu


@numba.njit(cache=True)
def _forces(x, v, m, h, rho, omega, P, c, zeta, indptr, indices, alpha, beta, kid, dim, sigma,
            support):
    n = x.shape[0]
    acc = np.zeros((n, dim))
    dudt = np.zeros(n)
    mu_max = np.zeros(n)
    dx = np.empty(dim)
    for i in range(n):
        pi_term = P[i] / (omega[i] * rho[i] * rho[i])
        fi_term = pi_term + zeta[i] / omega[i]
        hi_inv = 1.0 / h[i]
        hi_post = hi_inv ** (dim + 1)
        work = 0.0
        heat = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            r2, vr, r = _separation(x, v, i, j, dx, dim)
            # W'(r, h)/r for i's and j's smoothing lengths (zero beyond each support)
            gi = _gradient(r, hi_inv, sigma, hi_post, kid, dim, support)
            hj_inv = 1.0 / h[j]
            gj = _gradient(r, hj_inv, sigma, hj_inv ** (dim + 1), kid, dim, support)
            fj_term = P[j] / (omega[j] * rho[j] * rho[j]) + zeta[j] / omega[j]
            visc = 0.0
            if vr < 0.0:
                visc, mu = _viscosity(i, j, r2, vr, h, c, rho, alpha, beta)
                if -mu > mu_max[i]:
                    mu_max[i] = -mu
            gbar = 0.5 * (gi + gj)
            scale = m[j] * (fi_term * gi + fj_term * gj + visc * gbar)
            for a in range(dim):
                acc[i, a] -= scale * dx[a]
            work += m[j] * vr * gi
            heat += m[j] * visc * vr * gbar
        dudt[i] = pi_term * work + 0.5 * heat
    return acc, dudt, mu_max


def hydro_forces(x, v, m, h, rho, omega, P, c, indptr, indices, *, alpha=1.0, beta=2.0,
                 kernel=DEFAULT_KERNEL, zeta=None):
    r"""Acceleration, :math:`du/dt` and the largest :math:`|\mu_{ij}|` per particle.

    All arrays are per particle, in one order, with the CSR pairs of
    :func:`~sphverify.sph.hydro.smoothing.adapt_smoothing`; ``alpha``, ``beta`` Monaghan's
    viscosity coefficients (0, 0 switches it off); ``zeta`` the softening's grad-h term
    :math:`G\zeta_i` of :func:`~sphverify.sph.hydro.gravity.softening_correction` when
    self-gravity is on (it joins :math:`P_i/(\Omega_i\rho_i^2)` in the force, not in du/dt).
    """
    kern = get_kernel(kernel)
    x = np.ascontiguousarray(x, dtype=float)
    dim = x.shape[1]
    zeta = np.zeros(len(x)) if zeta is None else np.ascontiguousarray(zeta, dtype=float)
    return _forces(x, np.ascontiguousarray(v, dtype=float), m, h, rho, omega, P, c, zeta, indptr,
                   indices, float(alpha), float(beta), kern.kid, dim, kern.sigma(dim),
                   kern.support)


@numba.njit(cache=True, inline="always")
def _pair_block(blk, first, lo, base, x, v, m, h, rho, f_term, hinv, gfac, c, indptr, indices,
                alpha, beta, kid, dim, support, buf, mu_buf):
    # the rows of block blk, each unordered pair once: its bracket, shared by both particles,
    # added to both, into the block's buffer (columns: acceleration, work, heat; mu apart)
    lo_b, off = lo[blk], base[blk]
    dx = np.empty(dim)
    acc_i = np.empty(dim)
    for i in range(first[blk], first[blk + 1]):
        si_ = off + i - lo_b
        for a in range(dim):
            acc_i[a] = 0.0
        work_i = 0.0
        heat_i = 0.0
        mu_i = mu_buf[si_, 0]
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            sj_ = off + j - lo_b
            r2, vr, r = _separation(x, v, i, j, dx, dim)
            gi = _gradient(r, hinv[i], gfac[i], 1.0, kid, dim, support)
            gj = _gradient(r, hinv[j], gfac[j], 1.0, kid, dim, support)
            visc = 0.0
            if vr < 0.0:
                visc, mu = _viscosity(i, j, r2, vr, h, c, rho, alpha, beta)
                mu_i = max(mu_i, -mu)
                mu_buf[sj_, 0] = max(mu_buf[sj_, 0], -mu)
            gbar = 0.5 * (gi + gj)
            bracket = f_term[i] * gi + f_term[j] * gj + visc * gbar
            si = m[j] * bracket
            sj = m[i] * bracket
            for a in range(dim):
                acc_i[a] -= si * dx[a]
                buf[sj_, a] += sj * dx[a]
            pair_heat = visc * vr * gbar
            work_i += m[j] * vr * gi
            buf[sj_, dim] += m[i] * vr * gj
            heat_i += m[j] * pair_heat
            buf[sj_, dim + 1] += m[i] * pair_heat
        for a in range(dim):
            buf[si_, a] += acc_i[a]
        buf[si_, dim] += work_i
        buf[si_, dim + 1] += heat_i
        mu_buf[si_, 0] = mu_i


@numba.njit(cache=True)
def _pair_blocks_serial(first, lo, base, x, v, m, h, rho, f_term, hinv, gfac, c, indptr,
                        indices, alpha, beta, kid, dim, support, buf, mu_buf):
    for blk in range(lo.size):
        _pair_block(blk, first, lo, base, x, v, m, h, rho, f_term, hinv, gfac, c, indptr,
                    indices, alpha, beta, kid, dim, support, buf, mu_buf)


@numba.njit(cache=True, parallel=True)
def _pair_blocks_parallel(first, lo, base, x, v, m, h, rho, f_term, hinv, gfac, c, indptr,
                          indices, alpha, beta, kid, dim, support, buf, mu_buf):
    for blk in numba.prange(lo.size):
        _pair_block(blk, first, lo, base, x, v, m, h, rho, f_term, hinv, gfac, c, indptr,
                    indices, alpha, beta, kid, dim, support, buf, mu_buf)


def _pair_forces(x, v, m, h, rho, omega, P, c, zeta, indptr, indices, alpha, beta, kid, dim,
                 sigma, support, parallel):
    # the blocks' buffers (sphverify.sph.hydro.blocks), summed in block order: the same bits
    # serial and parallel
    hinv = 1.0 / h
    gfac = sigma * hinv ** (dim + 1)  # sigma / h^(d+1): W'(r, h)/r = gfac f'(q)/r
    f_term = P / (omega * rho * rho) + zeta / omega  # P/(Omega rho^2) + G zeta/Omega
    blocks = blocks_of(indptr, indices, parallel)
    buf, mu_buf = np.zeros((blocks.size, dim + 2)), np.zeros((blocks.size, 1))
    loop = _pair_blocks_parallel if parallel else _pair_blocks_serial
    loop(blocks.first, blocks.lo, blocks.base, x, v, m, h, rho, f_term, hinv, gfac, c, indptr,
         indices, alpha, beta, kid, dim, support, buf, mu_buf)
    total, mu_max = np.empty((x.shape[0], dim + 2)), np.empty((x.shape[0], 1))
    reduce = reduce_parallel if parallel else reduce_serial
    reduce(blocks, buf, total)
    reduce(blocks, mu_buf, mu_max, is_max=True)
    dudt = P / (omega * rho * rho) * total[:, dim] + 0.5 * total[:, dim + 1]
    return total[:, :dim], dudt, mu_max[:, 0]


def pair_forces(x, v, m, P, c, solution, *, alpha=1.0, beta=2.0, kernel=DEFAULT_KERNEL, zeta=None,
                parallel: bool | None = None):
    r""":func:`hydro_forces` over the force pairs of ``solution`` (a
    :class:`~sphverify.sph.hydro.smoothing.SmoothingSolution`: h, rho, :math:`\Omega` and its
    pairs listed once each over the space-ordered particles), in the caller's order.

    The same equations, summed another way: each unordered pair's bracket
    :math:`m_j[\ldots]` of the momentum equation is symmetric in (i, j) but for the masses
    (the pressure terms swap with the two kernel gradients, :math:`\Pi_{ij}` and
    :math:`\overline{\nabla W}` are symmetric), so it is evaluated once and added to both
    particles with opposite signs, as are the two du/dt terms, half the kernel gradients of
    a row-by-row loop. The loop runs over the particles in the search's space order (the
    inputs gathered into it, the results scattered back), in blocks of rows
    (:mod:`sphverify.sph.hydro.blocks`), spread over numba's threads with ``parallel``
    (``None``: when numba has more than one): the same bits with any thread count. Each
    particle's sums then run in another order than :func:`hydro_forces`'s: the results agree
    to round-off.
    """
    kern = get_kernel(kernel)
    order = solution.order
    x = np.asarray(x, dtype=float)
    n = order.size
    if x.ndim != 2 or x.shape[0] != n:
        raise ValueError(f"positions must be ({n}, d) for the solution's {n} particles, got "
                         f"shape {x.shape}")
    dim = x.shape[1]
    v = np.asarray(v, dtype=float)
    if v.shape != x.shape:
        raise ValueError(f"velocities must have the positions' shape {x.shape}, got {v.shape}")

    def field(name, value):  # per particle (or one for all), gathered into space order
        value = np.asarray(value, dtype=float)
        if value.shape not in ((), (n,)):
            raise ValueError(f"{name} must be a scalar or have one value a particle ({n}), "
                             f"got shape {value.shape}")
        return np.ascontiguousarray(np.broadcast_to(value, (n,))[order])

    zeta = np.zeros(n) if zeta is None else field("zeta", zeta)
    acc_s, dudt_s, mu_s = _pair_forces(
        np.ascontiguousarray(x[order]), np.ascontiguousarray(v[order]), field("m", m),
        field("h", solution.h), field("rho", solution.rho), field("omega", solution.omega),
        field("P", P), field("c", c), zeta, solution.pair_indptr, solution.pair_indices,
        float(alpha), float(beta), kern.kid, dim, kern.sigma(dim), kern.support,
        use_threads(parallel))
    acc, dudt, mu_max = np.empty((n, dim)), np.empty(n), np.empty(n)
    acc[order], dudt[order], mu_max[order] = acc_s, dudt_s, mu_s
    return acc, dudt, mu_max
