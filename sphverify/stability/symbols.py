"""Fourier symbols of the SPH conduction operators: the continuum integral and the lattice sum.

For a plane wave :math:`T = e^{i\\mathbf k\\cdot\\mathbf r}` on particles of volume :math:`V`,
constant density and conductivity, :math:`\\kappa = k/(\\rho c_v)`, Brookshaw's operator
(Brookshaw 1994, eq. 11; both means coincide for constant k) gives :math:`\\dot T = \\lambda T`
with

.. math::

    \\lambda_B(\\mathbf k) = -2\\kappa \\sum_j V\\, G(r_j)
        \\,(1 - \\cos \\mathbf k\\cdot\\mathbf r_j),
    \\qquad G(r) = -\\frac{W'(r)}{r} \\ge 0,

and the double summation (SPH gradient, then SPH divergence) gives

.. math::

    \\lambda_D(\\mathbf k) = -\\kappa\\, |\\mathbf g(\\mathbf k)|^2, \\qquad
    \\mathbf g(\\mathbf k) = \\sum_j V
        \\sin(\\mathbf k\\cdot\\mathbf r_j)\\, \\nabla W(\\mathbf r_j).

The *lattice* symbol is the sum over the points :math:`\\mathbf r_j = \\Delta\\,\\mathbf n` of a
cubic lattice (the exact eigenvalues of a periodic lattice's operator); the *continuum* symbol
replaces the sum by an integral (the paper's analysis), which depends on :math:`s = |\\mathbf
k| h` only:

.. math::

    \\lambda_B = -\\frac{2\\kappa}{h^2} I(s), \\quad
    I(s) = S_d \\sigma_d \\int_0^{q_s} (1 - \\Omega_d(sq))\\,(-f'(q))\\, q^{d-2}\\, dq, \\qquad
    \\lambda_D = -\\kappa\\, |\\mathbf k|^2\\, \\hat W(\\mathbf k)^2,

with :math:`\\Omega_1 = \\cos`, :math:`\\Omega_2 = J_0`, :math:`\\Omega_3(z) = \\sin z / z`, and
:math:`\\hat W` the kernel's Fourier transform. For small k both tend to
:math:`-\\kappa k^2`, the diffusion equation's own symbol. Lengths here are in units of the
spacing :math:`\\Delta` and rates in units of :math:`\\kappa/\\Delta^2`.
"""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np
from scipy import integrate, optimize, special

from sphverify.sph.kernels import DEFAULT_KERNEL, H_FACTOR, sphere_surface, get_kernel

__all__ = ["continuum_symbol", "lattice_symbol", "lattice_points", "max_rate", "SYMBOL_OPERATORS"]

#: operators with a symbol: Brookshaw's (either mean: the same for constant k), Brookshaw's
#: renormalised by its second moment, the double sum
SYMBOL_OPERATORS = ("brookshaw", "renormalised", "double-sum")


def _omega(z, dim):
    """The sphere average of :math:`e^{i\\mathbf k\\cdot\\mathbf r}`, :math:`z = kr`."""
    if dim == 1:
        return np.cos(z)
    if dim == 2:
        return special.j0(z)
    return np.sinc(z / np.pi)


def _quad(func, support):
    # break points where the cubic spline changes piece; adaptive quadrature elsewhere
    value, _ = integrate.quad(func, 0.0, support, points=[1.0] if support == 2.0 else None,
                              epsabs=1e-13, epsrel=1e-11, limit=400)
    return value


def continuum_symbol(s, *, kernel=DEFAULT_KERNEL, dim=1, h_factor=H_FACTOR, operator="brookshaw"):
    """:math:`\\lambda(k)` of the continuum analysis at :math:`s = |k| h`, in units of
    :math:`\\kappa/\\Delta^2` (``h_factor`` = :math:`h/\\Delta`)."""
    kern = get_kernel(kernel)
    sigma, area = kern.sigma(dim), sphere_surface(dim)

    def fprime(q):
        return float(kern.shape_derivative(q, dim))

    if operator in ("brookshaw", "renormalised"):  # the continuum's second moment is d: s = 1
        def integrand(q):  # (-f'/q) q^(d-1): finite at q = 0 for every kernel here
            return (1.0 - _omega(s * q, dim)) * (-fprime(q)) * q ** (dim - 2) if q > 0 else 0.0
        return -2.0 / h_factor**2 * area * sigma * _quad(integrand, kern.support)
    _check_operator(operator)
    w_hat = area * sigma * _quad(lambda q: float(kern.shape(q, dim)) * _omega(s * q, dim)
                                 * q ** (dim - 1), kern.support)
    return -(s / h_factor) ** 2 * w_hat**2


def _check_operator(operator):
    if operator not in SYMBOL_OPERATORS:
        raise ValueError(f"unknown operator {operator!r}; known: {', '.join(SYMBOL_OPERATORS)}")


@lru_cache(maxsize=64)
def lattice_points(kernel=DEFAULT_KERNEL, dim=1, h_factor=H_FACTOR):
    """Points :math:`\\mathbf n \\ne 0` of the unit cubic lattice inside the kernel's support
    (radius :math:`q_s h/\\Delta`), with :math:`G` and :math:`\\nabla W` there (unit volume)."""
    kern = get_kernel(kernel)
    reach = kern.support * h_factor
    m = int(np.floor(reach))
    if m < 1:
        raise ValueError(f"h/spacing = {h_factor!r} gives no neighbours for kernel {kern.name!r}: "
                         f"it must exceed {1.0 / kern.support:g}")
    axis = np.arange(-m, m + 1)
    n = np.array(list(itertools.product(axis, repeat=dim)), dtype=float)
    r = np.linalg.norm(n, axis=1)
    keep = (r > 0) & (r < reach)
    n, r = n[keep], r[keep]
    dwdr = kern.dwdr(r, h_factor, dim)
    return n, -dwdr / r, (dwdr / r)[:, None] * n


def lattice_symbol(k, *, kernel=DEFAULT_KERNEL, dim=1, h_factor=H_FACTOR, operator="brookshaw"):
    """:math:`\\lambda(\\mathbf k)` of the lattice sum at wave vectors ``k`` (shape (..., d), in
    units of :math:`1/\\Delta`), in units of :math:`\\kappa/\\Delta^2`."""
    _check_operator(operator)
    n, G, gradW = lattice_points(kernel, dim, h_factor)
    phase = np.asarray(k, dtype=float) @ n.T
    if operator == "brookshaw":
        return -2.0 * (1.0 - np.cos(phase)) @ G
    if operator == "renormalised":  # divided by the lattice sum sum_n G |n|^2 / d: -|k|^2 at k -> 0
        return -2.0 * (1.0 - np.cos(phase)) @ G * dim / float(G @ np.sum(n * n, axis=1))
    g = np.sin(phase) @ gradW
    return -np.sum(g * g, axis=-1)


def max_rate(*, kernel=DEFAULT_KERNEL, dim=1, h_factor=H_FACTOR, operator="brookshaw",
             symbol="lattice", grid=None, zone=True):
    """:math:`\\max|\\lambda|` over the first Brillouin zone and the wave vector where it is.

    The lattice symbol is searched on a grid over :math:`0 \\le k_1 \\le \\dots \\le k_d \\le
    \\pi` (the cube's symmetries: sign flips and permutations of axes), then refined by a
    bounded quasi-Newton search from the best grid point. The continuum symbol depends on
    :math:`|k|` only and is searched over :math:`0 < |k| \\le \\sqrt d\\,\\pi` (the zone's
    corner), or with ``zone=False`` over all k: the paper's continuum analysis, whose
    supremum for Brookshaw's operator may be its limit :math:`k \\to \\infty`,
    :math:`\\lambda_\\infty = -2\\kappa \\int G\\, d^d r` (returned with k = inf when
    it is the largest). Returns ``(rate, k)``, rate in units of :math:`\\kappa/\\Delta^2`.
    """
    if symbol == "continuum" and not zone:
        rate, k = _max_rate(kernel=kernel, dim=dim, h_factor=h_factor, operator=operator,
                            symbol="continuum", grid=grid or 300, k_max=60.0 / h_factor)
        if operator in ("brookshaw", "renormalised"):
            kern = get_kernel(kernel)
            far = -2.0 / h_factor**2 * sphere_surface(dim) * kern.sigma(dim) * _quad(
                lambda q: -float(kern.shape_derivative(q, dim)) * q ** (dim - 2) if q > 0
                else 0.0, kern.support)
            if -far >= rate:
                return -far, np.array([np.inf])
        return rate, k
    return _max_rate(kernel=kernel, dim=dim, h_factor=h_factor, operator=operator,
                     symbol=symbol, grid=grid)


def _max_rate(*, kernel, dim, h_factor, operator, symbol, grid, k_max=None):
    if symbol == "continuum":
        ks = np.linspace(0.0, k_max or np.sqrt(dim) * np.pi, grid or 100)[1:]
        values = [-continuum_symbol(s * h_factor, kernel=kernel, dim=dim, h_factor=h_factor,
                                    operator=operator) for s in ks]
        best = int(np.argmax(values))
        lo, hi = ks[max(best - 1, 0)], ks[min(best + 1, len(ks) - 1)]
        res = optimize.minimize_scalar(
            lambda s: continuum_symbol(s * h_factor, kernel=kernel, dim=dim, h_factor=h_factor,
                                       operator=operator),
            bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
        k = res.x if -res.fun > values[best] else ks[best]
        return max(-res.fun, values[best]), np.array([k])
    if symbol != "lattice":
        raise ValueError(f"symbol must be 'continuum' or 'lattice', got {symbol!r}")
    axis = np.linspace(0.0, np.pi, grid or {1: 401, 2: 97, 3: 41}[dim])
    k = np.array([p for p in itertools.product(axis, repeat=dim) if list(p) == sorted(p)])
    values = -lattice_symbol(k, kernel=kernel, dim=dim, h_factor=h_factor, operator=operator)
    start = k[int(np.argmax(values))]
    res = optimize.minimize(
        lambda kk: lattice_symbol(kk, kernel=kernel, dim=dim, h_factor=h_factor,
                                  operator=operator),
        start, method="L-BFGS-B", bounds=[(0.0, np.pi)] * dim, options={"ftol": 1e-15})
    if -res.fun >= values.max():
        return float(-res.fun), res.x
    return float(values.max()), start
