"""The jitted loops of :class:`sphverify.sph.operator.BrookshawOperator`.

The pair weights :math:`c_{ij}` and second moments in the neighbour list's space order, the
gather of T (and k) into that order with its finiteness check, the row sums and the scatter
back. Each loop a call may run with or without threads exists as a serial and a parallel
function; both share one jitted row function, which sums a row in CSR order, so a row's sum is
the same whatever the thread count. :mod:`sphverify.sph.operator_numpy` is the readable twin
of the weights and moments (same numbers); the operator's docstring gives the formulas.
"""

from __future__ import annotations

import numba
import numpy as np

from sphverify.sph.kernels import shape_derivative_scalar

# -- jitted core: the weights ----------------------------------------------------------------

@numba.njit(cache=True)
def _weights_row(i, out, x, volume, rho, h, indptr, indices, kid, dim, sigma):
    # the pair factor written as in conduction._brookshaw_row, so that the two agree to
    # round-off: f'(r/hij) / (hij^(d+1) r) with 1/hij = 2/(h_i + h_j)
    xi0 = x[i, 0]
    xi1 = x[i, 1] if dim > 1 else 0.0
    xi2 = x[i, 2] if dim > 2 else 0.0
    hi = h[i]
    scale = -sigma / rho[i]
    for p in range(indptr[i], indptr[i + 1]):
        j = indices[p]
        d = xi0 - x[j, 0]
        r2 = d * d
        if dim > 1:
            d = xi1 - x[j, 1]
            r2 += d * d
        if dim > 2:
            d = xi2 - x[j, 2]
            r2 += d * d
        r = np.sqrt(r2)
        hinv = 2.0 / (hi + h[j])
        power = hinv
        for _ in range(dim):
            power *= hinv
        factor = shape_derivative_scalar(r * hinv, kid, dim) * power / r
        out[p] = scale * volume[j] * factor


@numba.njit(cache=True, parallel=True)
def weights(x, m, rho, h, indptr, indices, kid, dim, sigma):
    # each weight is computed on its own, with no sum across pairs: the same bits for any
    # thread count
    volume = m / rho
    out = np.empty(indices.size)
    for i in numba.prange(x.shape[0]):
        _weights_row(i, out, x, volume, rho, h, indptr, indices, kid, dim, sigma)
    return out


@numba.njit(cache=True, parallel=True)
def second_moments(x, rho, indptr, indices, c, dim):
    """:math:`M_i = \\rho_i \\sum_j c_{ij} r_{ij}^2`, each row summed in CSR order (the same
    bits for any thread count)."""
    out = np.empty(x.shape[0])
    for i in numba.prange(x.shape[0]):
        acc = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            r2 = 0.0
            for a in range(dim):
                d = x[i, a] - x[j, a]
                r2 += d * d
            acc += c[p] * r2
        out[i] = rho[i] * acc
    return out


@numba.njit(cache=True, parallel=True)
def pair_scaled(c, s, indptr, indices):
    """:math:`c_{ij} (s_i + s_j)/2`, one weight at a time (the same bits for any thread
    count)."""
    out = np.empty(c.size)
    for i in numba.prange(s.size):
        si = s[i]
        for p in range(indptr[i], indptr[i + 1]):
            out[p] = c[p] * (0.5 * (si + s[indices[p]]))
    return out


# -- jitted core: gathering the fields into space order and scattering the result back ----
# A separate pass each: fused into the row loop, the scattered stores would miss the cache,
# evicted by the stream of weights (about 10 ms at N = 2e5 against 0.4 ms for the pass).

@numba.njit(cache=True, inline="always")
def _bad_temperature(t):
    return not (t - t == 0.0)  # NaN and +-inf give NaN


@numba.njit(cache=True, inline="always")
def _bad_conductivity(kv):
    return not (0.0 < kv < np.inf)


@numba.njit(cache=True)
def gather_serial(T, k, order, Ts, ks):
    """``Ts = T[order]`` (and ``ks = k[order]`` when k has values); the number of bad T and
    bad k."""
    with_k = k.size > 0
    for a in range(order.size):
        b = order[a]
        Ts[a] = T[b]
        if with_k:
            ks[a] = k[b]
    bad_t = 0
    bad_k = 0
    for a in range(order.size):
        if _bad_temperature(Ts[a]):
            bad_t += 1
        if with_k and _bad_conductivity(ks[a]):
            bad_k += 1
    return bad_t, bad_k


@numba.njit(cache=True, parallel=True)
def gather_parallel(T, k, order, Ts, ks):
    with_k = k.size > 0
    for a in numba.prange(order.size):
        b = order[a]
        Ts[a] = T[b]
        if with_k:
            ks[a] = k[b]
    bad_t = 0
    bad_k = 0
    for a in numba.prange(order.size):
        if _bad_temperature(Ts[a]):
            bad_t += 1
        if with_k and _bad_conductivity(ks[a]):
            bad_k += 1
    return bad_t, bad_k


@numba.njit(cache=True)
def scatter_serial(values, order, out):
    for a in range(order.size):
        out[order[a]] = values[a]


@numba.njit(cache=True, parallel=True)
def scatter_parallel(values, order, out):
    for a in numba.prange(order.size):
        out[order[a]] = values[a]


# -- jitted core: the rows -------------------------------------------------------------------
# The column index is read as unsigned: numba then omits its wrap-around of negative indices,
# which takes about a third of the time of a pair when the data are in cache.

@numba.njit(cache=True)
def _row_fixed(i, Ts, indptr, indices, w):
    """:math:`\\sum_j w_{ij} (T_j - T_i)` over row i, in CSR order."""
    ti = Ts[i]
    acc = 0.0
    for p in range(indptr[i], indptr[i + 1]):
        acc += w[p] * (Ts[np.uint32(indices[p])] - ti)
    return acc


@numba.njit(cache=True)
def _row_arithmetic(i, Ts, ks, indptr, indices, c):
    """:math:`\\sum_j c_{ij} (k_i + k_j) (T_j - T_i)` over row i, in CSR order."""
    ti = Ts[i]
    ki = ks[i]
    acc = 0.0
    for p in range(indptr[i], indptr[i + 1]):
        j = np.uint32(indices[p])
        acc += c[p] * (ki + ks[j]) * (Ts[j] - ti)
    return acc


# error_model="numpy" drops numba's test for a zero divisor (it raises ZeroDivisionError by
# default), a branch per pair that took a fifth of the harmonic row's time; k_i + k_j > 0 is
# checked before, and the division itself is the same IEEE division, the same bits.

@numba.njit(cache=True, error_model="numpy")
def _row_harmonic(i, Ts, ks, indptr, indices, c):
    """:math:`\\sum_j c_{ij} \\frac{4 k_i k_j}{k_i + k_j} (T_j - T_i)` over row i, in CSR
    order."""
    ti = Ts[i]
    ki = ks[i]
    ki4 = 4.0 * ki
    acc = 0.0
    for p in range(indptr[i], indptr[i + 1]):
        j = np.uint32(indices[p])
        kj = ks[j]
        acc += c[p] * (ki4 * kj / (ki + kj)) * (Ts[j] - ti)
    return acc


# The choice of mean is made outside the row loop: with the flag passed into one row function,
# the row was compiled as a call per row and ran at half the speed.

@numba.njit(cache=True)
def rows_fixed_serial(Ts, indptr, indices, w, scale, out):
    for i in range(out.size):
        out[i] = scale * _row_fixed(i, Ts, indptr, indices, w)


@numba.njit(cache=True, parallel=True)
def rows_fixed_parallel(Ts, indptr, indices, w, scale, out):
    for i in numba.prange(out.size):
        out[i] = scale * _row_fixed(i, Ts, indptr, indices, w)


@numba.njit(cache=True)
def rows_varying_serial(Ts, ks, indptr, indices, c, harmonic, out):
    if harmonic:
        for i in range(out.size):
            out[i] = _row_harmonic(i, Ts, ks, indptr, indices, c)
    else:
        for i in range(out.size):
            out[i] = _row_arithmetic(i, Ts, ks, indptr, indices, c)


@numba.njit(cache=True, parallel=True)
def rows_varying_parallel(Ts, ks, indptr, indices, c, harmonic, out):
    if harmonic:
        for i in numba.prange(out.size):
            out[i] = _row_harmonic(i, Ts, ks, indptr, indices, c)
    else:
        for i in numba.prange(out.size):
            out[i] = _row_arithmetic(i, Ts, ks, indptr, indices, c)


@numba.njit(cache=True, parallel=True, error_model="numpy")
def premultiplied(ks, indptr, indices, c, harmonic):
    """:math:`w_{ij} = c_{ij} \\kappa(k_i, k_j)` with the row functions' arithmetic, so that
    the fixed row over w gives the bits of the varying row over c. One weight at a time, no
    sum: the same bits for any thread count."""
    w = np.empty(c.size)
    for i in numba.prange(ks.size):
        ki = ks[i]
        ki4 = 4.0 * ki
        for p in range(indptr[i], indptr[i + 1]):
            kj = ks[np.uint32(indices[p])]
            w[p] = c[p] * (ki4 * kj / (ki + kj)) if harmonic else c[p] * (ki + kj)
    return w
