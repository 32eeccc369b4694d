"""SPH conduction operators: Brookshaw's (1985, 1994) and two double summations.

Brookshaw's operator (Brookshaw 1994, eq. 11):

.. math::

    \\left[\\frac{1}{\\rho}\\nabla\\cdot(k\\nabla T)\\right]_i = \\sum_j \\frac{m_j\\, \\kappa_{ij}
    (T_i - T_j)}{\\rho_i \\rho_j} \\frac{r_{ij}\\cdot\\nabla_i W_{ij}}{|r_{ij}|^2},

with :math:`\\kappa_{ij} = k_i + k_j` (arithmetic mean) or :math:`4 k_i k_j / (k_i + k_j)`
(harmonic mean, Cleary & Monaghan 1999), :math:`W_{ij} = W(|r_{ij}|, \\bar h_{ij})`,
:math:`\\bar h_{ij} = (h_i + h_j)/2`. Since :math:`r\\cdot\\nabla W / r^2 = W'(r)/r \\le 0`,
heat flows from hot to cold, and the pair term is antisymmetric: :math:`\\sum_i m_i \\dot u_i = 0`.

The double summation takes an SPH gradient for the flux, then an SPH divergence:

.. math::

    G_i = k_i \\sum_j V_j (T_j - T_i) \\nabla_i W_{ij}, \\qquad
    \\dot u_i = \\sum_j m_j \\left(\\frac{G_i}{\\rho_i^2} + \\frac{G_j}{\\rho_j^2}\\right)\\cdot
    \\nabla_i W_{ij}.

The *adjoint* double summation (``"double-adjoint"``; Biriukov & Price 2019, "Stable
anisotropic heat conduction in smoothed particle hydrodynamics", MNRAS 483, 4901,
arXiv:1812.04006: two first derivatives, alternating the differenced and the symmetric SPH
operators) takes the differenced gradient with the density of particle i,

.. math::

    G_i = \\frac{k_i}{\\rho_i} \\sum_j m_j (T_j - T_i) \\nabla_i W_{ij}, \\qquad
    \\dot u_i = \\sum_j m_j \\left(\\frac{G_i}{\\rho_i^2} + \\frac{G_j}{\\rho_j^2}\\right)\\cdot
    \\nabla_i W_{ij}.

Why the density of i: write the differenced gradient as a matrix,
:math:`(\\mathsf D_a T)_i = \\rho_i^{-1}\\sum_j m_j (T_j - T_i)\\,\\partial_a W_{ij}`. Its
adjoint in the mass inner product :math:`\\langle u, v\\rangle = \\sum_i m_i u_i v_i` is, with
:math:`\\nabla_j W_{ji} = -\\nabla_i W_{ij}`,

.. math::

    (\\mathsf D_a^* F)_i = -\\sum_j m_j \\left(\\frac{F_i}{\\rho_i} + \\frac{F_j}{\\rho_j}\\right)
        \\partial_a W_{ij},

so with :math:`F = G/\\rho = (k/\\rho)\\,\\mathsf D T` the symmetric divergence above is
:math:`-\\mathsf D^* (k/\\rho)\\,\\mathsf D`: the rate is
:math:`\\dot u = -\\mathsf D^*\\mathsf K\\mathsf D\\,T` with
:math:`\\mathsf K = \\mathrm{diag}(k/\\rho) > 0`, self-adjoint and non-positive in the mass
inner product on *any* particle set: a real spectrum in :math:`(-\\infty, 0]`, nothing grows,
and the energy :math:`\\sum_i m_i T_i^2` decays as
:math:`-\\sum_i m_i (k_i/\\rho_i)|(\\mathsf D T)_i|^2`; and
:math:`\\sum_i m_i \\dot u_i = -\\langle \\mathsf D 1, \\mathsf K \\mathsf D T\\rangle = 0`
(the differenced gradient of a constant vanishes): heat is conserved. The first double
summation weights the gradient by :math:`V_j = m_j/\\rho_j` instead; the two are the same at
uniform density, but off it the first is not the divergence's adjoint, and its spectrum
leaves the real axis (and on disordered particles into the right half-plane: it grows). Both
share the double summation's defect: the differenced gradient of the odd-even pattern on a
lattice vanishes, so the shortest wave is not damped.

All exist as jitted loops (serial and parallel, two separately decorated functions sharing one
jitted row function, so a row's sum is the same whatever the thread count) and as numpy twins.
"""

from __future__ import annotations

import numba
import numpy as np

from sphverify.sph.kernels import DEFAULT_KERNEL, shape_derivative_scalar
from sphverify.sph.neighbours import NeighbourList, neighbours_for
from sphverify.sph.validate import as_particle_field

__all__ = ["ConductionOperator", "conduction_rate", "OPERATORS", "MEANS"]

OPERATORS = ("brookshaw", "double-sum", "double-adjoint")
MEANS = ("arithmetic", "harmonic")


# -- jitted core -----------------------------------------------------------------------------

@numba.njit(cache=True, inline="always")
def _coordinates(x, i, dim):
    return x[i, 0], x[i, 1] if dim > 1 else 0.0, x[i, 2] if dim > 2 else 0.0


@numba.njit(cache=True, inline="always")
def _pair_factor(xi0, xi1, xi2, hi, x, h, j, kid, dim, sigma):
    """:math:`W'(r_{ij}, \\bar h_{ij}) / r_{ij}` for particle i at ``(xi0, xi1, xi2)`` and
    neighbour j. Particle i's coordinates are scalars hoisted out of the pair loop by the
    caller: that keeps them in registers, worth nearly 2x in the 3D loop."""
    d = xi0 - x[j, 0]
    r2 = d * d
    if dim > 1:
        d = xi1 - x[j, 1]
        r2 += d * d
    if dim > 2:
        d = xi2 - x[j, 2]
        r2 += d * d
    r = np.sqrt(r2)
    hij = 0.5 * (hi + h[j])
    power = hij  # hij ** (dim + 1) by multiplication: cheaper than a general power per pair
    for _ in range(dim):
        power *= hij
    return sigma * shape_derivative_scalar(r / hij, kid, dim) / (power * r)


@numba.njit(cache=True)
def _brookshaw_row(i, x, volume, rho, h, T, k, indptr, indices, kid, dim, sigma, harmonic):
    # The hot loop of the suite, written out in full rather than through _pair_factor: with
    # i's values in scalars it runs about twice as fast (benchmarks/bench_conduction.py).
    # sigma and 1/rho_i are common to the row and applied once at its end.
    xi0 = x[i, 0]
    xi1 = x[i, 1] if dim > 1 else 0.0
    xi2 = x[i, 2] if dim > 2 else 0.0
    hi, Ti, ki = h[i], T[i], k[i]
    acc = 0.0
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
        if harmonic:
            kij = 4.0 * ki * k[j] / (ki + k[j])
        else:
            kij = ki + k[j]
        acc += volume[j] * kij * (Ti - T[j]) * factor
    return sigma * acc / rho[i]


@numba.njit(cache=True)
def _brookshaw_serial(x, m, rho, h, T, k, indptr, indices, kid, dim, sigma, harmonic):
    n = x.shape[0]
    volume = m / rho
    out = np.empty(n)
    for i in range(n):
        out[i] = _brookshaw_row(i, x, volume, rho, h, T, k, indptr, indices, kid, dim, sigma,
                                harmonic)
    return out


@numba.njit(cache=True, parallel=True)
def _brookshaw_parallel(x, m, rho, h, T, k, indptr, indices, kid, dim, sigma, harmonic):
    n = x.shape[0]
    volume = m / rho
    out = np.empty(n)
    for i in numba.prange(n):
        out[i] = _brookshaw_row(i, x, volume, rho, h, T, k, indptr, indices, kid, dim, sigma,
                                harmonic)
    return out


@numba.njit(cache=True)
def _flux_row(i, out, x, m, rho, h, T, k, indptr, indices, kid, dim, sigma, adjoint):
    # G_i: the gradient weighted by V_j = m_j / rho_j (first double summation) or, adjoint,
    # the differenced gradient with 1/rho_i outside the sum (the symmetric divergence's adjoint)
    for a in range(dim):
        out[i, a] = 0.0
    xi0, xi1, xi2 = _coordinates(x, i, dim)
    for p in range(indptr[i], indptr[i + 1]):
        j = indices[p]
        factor = _pair_factor(xi0, xi1, xi2, h[i], x, h, j, kid, dim, sigma)
        mass = m[j] if adjoint else m[j] / rho[j]
        weight = mass * (T[j] - T[i]) * factor
        for a in range(dim):
            out[i, a] += weight * (x[i, a] - x[j, a])
    scale = k[i] / rho[i] if adjoint else k[i]
    for a in range(dim):
        out[i, a] *= scale


@numba.njit(cache=True)
def _divergence_row(i, G, x, m, rho, h, indptr, indices, kid, dim, sigma):
    xi0, xi1, xi2 = _coordinates(x, i, dim)
    acc = 0.0
    for p in range(indptr[i], indptr[i + 1]):
        j = indices[p]
        factor = _pair_factor(xi0, xi1, xi2, h[i], x, h, j, kid, dim, sigma)
        dot = 0.0
        for a in range(dim):
            dot += (G[i, a] / rho[i] ** 2 + G[j, a] / rho[j] ** 2) * (x[i, a] - x[j, a])
        acc += m[j] * dot * factor
    return acc


@numba.njit(cache=True)
def _double_sum_serial(x, m, rho, h, T, k, indptr, indices, kid, dim, sigma, adjoint):
    n = x.shape[0]
    G = np.empty((n, dim))
    for i in range(n):
        _flux_row(i, G, x, m, rho, h, T, k, indptr, indices, kid, dim, sigma, adjoint)
    out = np.empty(n)
    for i in range(n):
        out[i] = _divergence_row(i, G, x, m, rho, h, indptr, indices, kid, dim, sigma)
    return out


@numba.njit(cache=True, parallel=True)
def _double_sum_parallel(x, m, rho, h, T, k, indptr, indices, kid, dim, sigma, adjoint):
    n = x.shape[0]
    G = np.empty((n, dim))
    for i in numba.prange(n):
        _flux_row(i, G, x, m, rho, h, T, k, indptr, indices, kid, dim, sigma, adjoint)
    out = np.empty(n)
    for i in numba.prange(n):
        out[i] = _divergence_row(i, G, x, m, rho, h, indptr, indices, kid, dim, sigma)
    return out


# -- numpy twins -----------------------------------------------------------------------------

def _pair_arrays(x, h, indptr, indices, kernel, dim):
    """Rows, columns, separations and :math:`W'(r)/r` without the kernel's sigma."""
    rows = np.repeat(np.arange(x.shape[0]), np.diff(indptr))
    dx = x[rows] - x[indices]
    r = np.sqrt(np.sum(dx * dx, axis=1))
    hinv = 2.0 / (h[rows] + h[indices])
    power = hinv.copy()  # (1/hij) ** (dim + 1), multiplied out as in the jitted loop
    for _ in range(dim):
        power *= hinv
    factor = kernel.shape_derivative(r * hinv, dim) * power / r
    return rows, indices, dx, factor


def _brookshaw_numpy(x, m, rho, h, T, k, indptr, indices, kernel, dim, harmonic):
    i, j, _, factor = _pair_arrays(x, h, indptr, indices, kernel, dim)
    kij = 4.0 * k[i] * k[j] / (k[i] + k[j]) if harmonic else k[i] + k[j]
    terms = (m / rho)[j] * kij * (T[i] - T[j]) * factor
    return kernel.sigma(dim) * np.bincount(i, weights=terms, minlength=x.shape[0]) / rho


def _double_sum_numpy(x, m, rho, h, T, k, indptr, indices, kernel, dim, adjoint=False):
    n = x.shape[0]
    i, j, dx, factor = _pair_arrays(x, h, indptr, indices, kernel, dim)
    factor = factor * kernel.sigma(dim)
    # the gradient's weight: V_j = m_j / rho_j, or m_j / rho_i for the divergence's adjoint
    weight = m[j] / (rho[i] if adjoint else rho[j]) * (T[j] - T[i]) * factor
    G = k[:, None] * np.stack([np.bincount(i, weights=weight * dx[:, a], minlength=n)
                               for a in range(dim)], axis=1)
    flux = G / rho[:, None] ** 2
    terms = m[j] * np.sum((flux[i] + flux[j]) * dx, axis=1) * factor
    return np.bincount(i, weights=terms, minlength=n)


# -- front end -------------------------------------------------------------------------------

class ConductionOperator:
    """A conduction operator on fixed particles, prepared once and evaluated many times.

    Holds the particles in the neighbour list's space order; :meth:`rate` takes and returns
    arrays in the caller's order. Inputs are validated here, once; :meth:`rate` checks only
    what changes between calls (T, k, rho).

    Parameters
    ----------
    x : (N, d) positions. m : masses. h : smoothing lengths (scalar or per particle).
    kernel : kernel name. operator : ``"brookshaw"``, ``"double-sum"`` or ``"double-adjoint"``.
    mean : ``"arithmetic"`` or ``"harmonic"`` mean of k (Brookshaw only).
    neighbours : a list from :func:`find_neighbours` for these x and h, built when None.
    backend : ``"numba"`` or ``"numpy"``. parallel : use the parallel jitted loop.
    """

    def __init__(self, x, m, h, *, kernel=DEFAULT_KERNEL, operator="brookshaw", mean="arithmetic",
                 neighbours: NeighbourList | None = None, backend="numba", parallel=False):
        x, h, self.kernel, neighbours = neighbours_for(x, h, kernel, neighbours)
        n, self.dim = x.shape
        self.n = n
        m = as_particle_field("mass m", m, n, positive=True)
        if operator not in OPERATORS:
            raise ValueError(f"unknown operator {operator!r}; known operators: {OPERATORS}")
        if mean not in MEANS:
            raise ValueError(f"unknown mean {mean!r}; known means: {MEANS}")
        if backend not in ("numba", "numpy"):
            raise ValueError(f"unknown backend {backend!r}; use 'numba' or 'numpy'")
        self.neighbours = neighbours
        self.operator, self.mean, self.backend, self.parallel = operator, mean, backend, parallel
        order = neighbours.order
        self._order = order
        self._x = np.ascontiguousarray(x[order])
        self._m = np.ascontiguousarray(m[order])
        self._h = np.ascontiguousarray(h[order])
        self._sigma = self.kernel.sigma(self.dim)

    def _field(self, name, values, positive=False):
        arr = as_particle_field(name, values, self.n, positive=positive)
        return np.ascontiguousarray(arr[self._order])

    def rate(self, T, k, rho) -> np.ndarray:
        """:math:`[\\nabla\\cdot(k\\nabla T)/\\rho]_i` for every particle, in the caller's order."""
        return self.rate_function(k, rho)(as_particle_field("temperature T", T, self.n))

    def rate_function(self, k, rho):
        """``T -> rate`` for fixed k and rho, validated once: the fast path of time marching.

        The returned function takes and returns arrays in the caller's order; it does not
        check T (a march watches its state for growth and non-finite values itself).
        """
        k = self._field("conductivity k", k, positive=True)
        rho = self._field("density rho", rho, positive=True)
        nl, order, harmonic = self.neighbours, self._order, self.mean == "harmonic"
        x, m, h = self._x, self._m, self._h
        if self.backend == "numpy":
            if self.operator == "brookshaw":
                def evaluate(Ts):
                    return _brookshaw_numpy(x, m, rho, h, Ts, k, nl.indptr, nl.indices,
                                            self.kernel, self.dim, harmonic)
            else:
                adjoint = self.operator == "double-adjoint"

                def evaluate(Ts):
                    return _double_sum_numpy(x, m, rho, h, Ts, k, nl.indptr, nl.indices,
                                             self.kernel, self.dim, adjoint)
        elif self.operator == "brookshaw":
            loop = _brookshaw_parallel if self.parallel else _brookshaw_serial
            args = (nl.indptr, nl.indices, self.kernel.kid, self.dim, self._sigma, harmonic)

            def evaluate(Ts):
                return loop(x, m, rho, h, Ts, k, *args)
        else:
            loop = _double_sum_parallel if self.parallel else _double_sum_serial
            args = (nl.indptr, nl.indices, self.kernel.kid, self.dim, self._sigma,
                    self.operator == "double-adjoint")

            def evaluate(Ts):
                return loop(x, m, rho, h, Ts, k, *args)

        def rate(T):
            result = np.empty(self.n)
            result[order] = evaluate(np.ascontiguousarray(T[order]))
            return result

        return rate

    def brookshaw_coefficients(self, k, rho):
        """Pairs ``(i, j)`` (caller's order) and :math:`c_{ij} \\ge 0` with
        :math:`\\dot u_i = -\\sum_j c_{ij}(T_i - T_j)`: the operator as a sparse matrix for
        steady solves, time-step limits and eigenvalues (k independent of T).
        """
        k = self._field("conductivity k", k, positive=True)
        rho = self._field("density rho", rho, positive=True)
        nl = self.neighbours
        i, j, _, factor = _pair_arrays(self._x, self._h, nl.indptr, nl.indices, self.kernel,
                                       self.dim)
        kij = 4.0 * k[i] * k[j] / (k[i] + k[j]) if self.mean == "harmonic" else k[i] + k[j]
        c = -self._sigma * self._m[j] * kij / (rho[i] * rho[j]) * factor
        return self._order[i], self._order[j], c


def conduction_rate(x, m, rho, h, T, k, *, kernel=DEFAULT_KERNEL, mean="arithmetic",
                    neighbours: NeighbourList | None = None, operator="brookshaw",
                    backend="numba", parallel=False) -> np.ndarray:
    """Conduction heating rate :math:`du/dt = \\nabla\\cdot(k\\nabla T)/\\rho` per particle.

    Parameters
    ----------
    x : (N, d) positions. m, rho, T, k : per-particle masses, densities, temperatures,
        conductivities (scalars are broadcast). h : smoothing length, scalar or per particle.
    kernel : ``"cubic"``, ``"wendland-c2"``, ``"wendland-c4"`` or ``"gaussian"``.
    mean : ``"arithmetic"`` (Brookshaw 1994) or ``"harmonic"`` (Cleary & Monaghan 1999).
    neighbours : reuse a list from :func:`find_neighbours` (built when None).
    operator : ``"brookshaw"``, ``"double-sum"`` or ``"double-adjoint"`` (Biriukov & Price 2019).
    backend : ``"numba"`` (default) or ``"numpy"`` (the readable twin, same numbers).
    parallel : run the parallel jitted loop (results identical for any thread count).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.linspace(0.0, 1.0, 11)[:, None]
    >>> rate = conduction_rate(x, 0.1, 1.0, 0.1, x[:, 0] ** 2, 1.0)
    >>> round(float(rate[5]), 6)   # d2(x^2)/dx2 = 2 in the interior
    2.0
    """
    op = ConductionOperator(x, m, h, kernel=kernel, operator=operator, mean=mean,
                            neighbours=neighbours, backend=backend, parallel=parallel)
    return op.rate(T, k, rho)
