"""Brookshaw's conduction operator on fixed particles as a precomputed sparse weighted sum.

When particles do not move, the pair geometry of Brookshaw's operator (Brookshaw 1994,
eq. 11) is constant, and the heating rate is a fixed weighted sum over the neighbour list:

.. math::

    \\dot u_i = \\sum_j c_{ij}\\, \\kappa(k_i, k_j)\\, (T_j - T_i), \\qquad
    c_{ij} = -\\sigma_d \\frac{m_j}{\\rho_i \\rho_j}
    \\frac{f'(r_{ij} / \\bar h_{ij})}{\\bar h_{ij}^{d+1}\\, r_{ij}} \\ge 0,

with :math:`\\bar h_{ij} = (h_i + h_j)/2`, :math:`f` the kernel's shape function
(:math:`W = \\sigma_d h^{-d} f(r/h)`, :math:`f' \\le 0`), and
:math:`\\kappa(k_i, k_j) = k_i + k_j` (arithmetic mean, Brookshaw 1994) or
:math:`4 k_i k_j / (k_i + k_j)` (harmonic mean, Cleary & Monaghan 1999). These are the numbers
:func:`sphverify.sph.conduction_rate` computes with ``operator="brookshaw"``, which evaluates
the kernel for every pair on every call; here :math:`c_{ij}` is computed once, stored as
float64 in the neighbour list's space order beside the list's column indices as int32 (12 bytes
per directed pair), and a call reads them back.

A call gathers T (and a per-particle k) into space order and checks the gathered values, runs
the row loop, and scatters the rows back to the caller's order; the particles' geometry is not
checked again. Each of these exists as a serial and a parallel jitted function; the two row
loops share one jitted row function, which sums a row in CSR order, so a row's sum is the same
whatever the thread count. A numpy twin (:mod:`sphverify.sph.operator_numpy`) computes the
same numbers. With a constant k the row sums :math:`\\sum_j c_{ij} (T_j - T_i)` and multiplies
it by :math:`\\kappa(k, k) = 2k`; for a per-particle k fixed between calls,
:meth:`BrookshawOperator.rate_function` multiplies the weights by :math:`\\kappa(k_i, k_j)`
once and then runs that same row.

References
----------
Brookshaw, L. (1994), "Solving the heat diffusion equation in SPH", Memoirs of the
Astronomical Society of Italy 65, 1033.
Cleary, P. W. & Monaghan, J. J. (1999), "Conduction modelling using smoothed particle
hydrodynamics", Journal of Computational Physics 148, 227.
"""

from __future__ import annotations

import copy

import numpy as np
import scipy.sparse

from sphverify.sph import operator_jit as jit
from sphverify.sph import operator_numpy as twin
from sphverify.sph.conduction import MEANS
from sphverify.sph.kernels import DEFAULT_KERNEL
from sphverify.sph.neighbours import NeighbourList, neighbours_for
from sphverify.sph.validate import as_particle_field

__all__ = ["BrookshawOperator", "conduction_operator"]

_INT32_MAX = np.iinfo(np.int32).max
_NO_VALUES = np.empty(0)  # stands for k in the gather when k is a constant


class BrookshawOperator:
    """Brookshaw's conduction operator on fixed particles, with precomputed pair weights.

    Build it with :func:`conduction_operator`. The weights :math:`c_{ij}` (without the
    conductivity) are held in the neighbour list's space order; :meth:`rate`,
    :meth:`rate_function`, :meth:`pairs` and :meth:`matrix` take and return arrays in the
    caller's order.

    Attributes
    ----------
    n, dim : int
        Particle count and dimension.
    n_pairs : int
        Number of directed pairs :math:`(i, j)`.
    kernel : Kernel
        The smoothing kernel.
    mean : str
        ``"arithmetic"`` or ``"harmonic"`` mean of the conductivity.
    backend : str
        ``"numba"`` or ``"numpy"`` (the twin, same numbers).
    """

    def __init__(self, x, m, rho, h, *, kernel=DEFAULT_KERNEL, mean="arithmetic",
                 neighbours: NeighbourList | None = None, backend="numba"):
        if mean not in MEANS:
            raise ValueError(f"unknown mean {mean!r}; known means: {MEANS}")
        if backend not in ("numba", "numpy"):
            raise ValueError(f"unknown backend {backend!r}; use 'numba' or 'numpy'")
        x, h, self.kernel, nl = neighbours_for(x, h, kernel, neighbours)
        self.n, self.dim = x.shape
        if self.n > _INT32_MAX:
            raise ValueError(f"{self.n} particles: too many for int32 neighbour indices")
        m = as_particle_field("mass m", m, self.n, positive=True)
        rho = as_particle_field("density rho", rho, self.n, positive=True)
        self.mean, self.backend = mean, backend
        self._harmonic = mean == "harmonic"
        self._order = np.ascontiguousarray(nl.order, dtype=np.int64)
        self._indptr = np.ascontiguousarray(nl.indptr, dtype=np.int64)
        self._indices = np.ascontiguousarray(nl.indices, dtype=np.int32)
        self.n_pairs = int(self._indptr[-1])
        order = self._order
        xs, ms, rhos, hs = (np.ascontiguousarray(a[order]) for a in (x, m, rho, h))
        if backend == "numba":
            self._c = jit.weights(xs, ms, rhos, hs, self._indptr, self._indices,
                                  self.kernel.kid, self.dim, self.kernel.sigma(self.dim))
            self._moments = jit.second_moments(xs, rhos, self._indptr, self._indices, self._c,
                                               self.dim)
        else:
            self._c = twin.weights(xs, ms, rhos, hs, self._indptr, self._indices,
                                   self.kernel, self.dim)
            self._moments = twin.second_moments(xs, rhos, self._indptr, self._indices,
                                                self._c)
        self.renormalised = False

    @property
    def nbytes(self) -> int:
        """Bytes held: weights, indices, row pointers, the permutation and the moments."""
        return sum(a.nbytes for a in (self._c, self._indices, self._indptr, self._order,
                                      self._moments))

    @property
    def bytes_per_pair(self) -> float:
        """Bytes read per directed pair by :meth:`rate`: one float64 weight, one int32 index."""
        return (self._c.nbytes + self._indices.nbytes) / max(self.n_pairs, 1)

    # -- renormalisation -----------------------------------------------------------------

    def second_moments(self) -> np.ndarray:
        """:math:`M_i = \\rho_i \\sum_j c_{ij} r_{ij}^2` in the caller's order (the weights
        without any renormalisation).

        The operator applied to :math:`T = |\\mathbf x - \\mathbf x_i|^2` with k = 1 gives
        :math:`2 M_i/\\rho_i` at particle i, where the Laplacian is :math:`2d/\\rho_i`: a full
        neighbourhood has :math:`M_i = d` in the continuum, and :math:`d(1 + \\epsilon)` on a
        lattice at fixed h/spacing (its lattice sum, :math:`\\epsilon` = +1.01 % for the
        cubic in 3D at h = 1.5 spacings); a truncated one (a free surface) has less.
        """
        out = np.empty(self.n)
        out[self._order] = self._moments
        return out

    def renormalise(self, scale) -> BrookshawOperator:
        """A copy with the pair weights :math:`c_{ij} (s_i + s_j)/2` (``scale`` = s, the
        caller's order, positive and finite).

        With :math:`s_i = d/M_i` (:meth:`second_moments`) on the particles whose
        neighbourhood is full, each such particle's discrete second moment is d up to the
        difference of its neighbours' s: the lattice sum goes where all of them are full. The
        pair mean keeps :math:`c'_{ij} m_i = c'_{ji} m_j` wherever :math:`c` had it, so the
        pair term still conserves :math:`\\sum_i m_i u_i` exactly (a row scale
        :math:`s_i c_{ij}` would not, by :math:`(s_i - s_j)` per pair).
        """
        if self.renormalised:  # its second moments are the original weights'
            raise ValueError("the operator is renormalised already")
        s = as_particle_field("renormalisation scale", scale, self.n, positive=True)
        renormalised = copy.copy(self)  # shares the geometry's arrays, which are never written
        renormalised._c = jit.pair_scaled(self._c, np.ascontiguousarray(s[self._order]),
                                          self._indptr, self._indices)
        renormalised.renormalised = True
        return renormalised

    # -- checks --------------------------------------------------------------------------

    def _temperature(self, T):
        T = np.asarray(T, dtype=np.float64)
        if T.ndim == 0:
            T = np.full(self.n, float(T))
        elif T.shape != (self.n,):
            raise ValueError(f"temperature T must be a scalar or have shape ({self.n},), "
                             f"got shape {T.shape}")
        return T if T.flags.c_contiguous else np.ascontiguousarray(T)

    def _conductivity(self, k):
        """A positive finite float, or a per-particle array (checked when gathered)."""
        k = np.asarray(k, dtype=np.float64)
        if k.ndim == 0:
            value = float(k)
            if not 0.0 < value < np.inf:
                raise ValueError(f"conductivity k must be positive and finite; got k = {value!r}")
            return value
        if k.shape != (self.n,):
            raise ValueError(f"conductivity k must be a scalar or have shape ({self.n},), "
                             f"got shape {k.shape}")
        return k if k.flags.c_contiguous else np.ascontiguousarray(k)

    def _kappa(self, k: float) -> float:
        return 4.0 * k * k / (k + k) if self._harmonic else k + k

    def _raise_bad(self, T, k):
        # the slow path, only on bad input: name the first bad particle in the caller's order
        bad = ~np.isfinite(T)
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(f"temperature T must be finite; particle {i} has "
                             f"T = {float(T[i])!r}")
        bad = ~((np.asarray(k) > 0.0) & (np.asarray(k) < np.inf))
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(f"conductivity k must be positive and finite; particle {i} has "
                             f"k = {float(k[i])!r}")
        raise AssertionError("a bad value was counted but not found")

    # -- evaluation ------------------------------------------------------------------------

    def rate(self, T, k, parallel: bool = False) -> np.ndarray:
        """Conduction heating rate :math:`\\dot u_i = [\\nabla\\cdot(k\\nabla T)/\\rho]_i`.

        Parameters
        ----------
        T : array_like, shape (N,)
            Temperatures in the caller's order (a scalar is broadcast); must be finite.
        k : float or array_like, shape (N,)
            Conductivity, constant or per particle; must be positive and finite.
        parallel : bool
            Run the parallel loop; the result has the same bits for any thread count.

        Returns
        -------
        ndarray, shape (N,)
            :math:`\\dot u_i = \\sum_j c_{ij}\\, \\kappa(k_i, k_j)\\, (T_j - T_i)`, in the
            caller's order.

        Raises
        ------
        ValueError
            If T or k has the wrong shape, T is not finite or k is not positive and finite;
            the message names the first bad particle and its value.
        """
        T = self._temperature(T)
        k = self._conductivity(k)
        if self.backend == "numpy":
            return self._rate_numpy(T, k)
        if isinstance(k, float):
            return self._rate_fixed(T, k, self._c, self._kappa(k), parallel)
        n = self.n
        Ts = np.empty(n)
        ks = np.empty(n)
        gather = jit.gather_parallel if parallel else jit.gather_serial
        if gather(T, k, self._order, Ts, ks) != (0, 0):
            self._raise_bad(T, k)
        out = np.empty(n)
        rows = jit.rows_varying_parallel if parallel else jit.rows_varying_serial
        rows(Ts, ks, self._indptr, self._indices, self._c, self._harmonic, out)
        return self._scatter(out, parallel)

    def _rate_fixed(self, T, k, w, scale, parallel):
        """:math:`s \\sum_j w_{ij} (T_j - T_i)`: constant k (w = c, s = kappa) or weights
        already multiplied by kappa (s = 1)."""
        Ts = np.empty(self.n)
        gather = jit.gather_parallel if parallel else jit.gather_serial
        if gather(T, _NO_VALUES, self._order, Ts, _NO_VALUES) != (0, 0):
            self._raise_bad(T, k)
        out = np.empty(self.n)
        rows = jit.rows_fixed_parallel if parallel else jit.rows_fixed_serial
        rows(Ts, self._indptr, self._indices, w, scale, out)
        return self._scatter(out, parallel)

    def _scatter(self, out, parallel):
        result = np.empty(self.n)
        (jit.scatter_parallel if parallel else jit.scatter_serial)(out, self._order, result)
        return result

    def rate_function(self, k, parallel: bool = False):
        """``T -> rate`` for a conductivity fixed between calls, checked once.

        For a per-particle k the weights are multiplied by :math:`\\kappa(k_i, k_j)` here,
        once (8 more bytes per pair, held by the returned function), so that a call reads one
        weight and one index per pair and computes no mean: the harmonic mean's division per
        pair goes. The result has the same bits as ``rate(T, k, parallel)``.

        Parameters
        ----------
        k : float or array_like, shape (N,)
            Conductivity, constant or per particle; positive and finite.
        parallel : bool
            Run the parallel loops (same bits for any thread count).

        Returns
        -------
        callable
            ``rate(T)``, T in the caller's order, checked finite as in :meth:`rate`.
        """
        k = self._conductivity(k)
        if self.backend == "numpy" or isinstance(k, float):
            return lambda T: self.rate(T, k, parallel)
        if not ((k > 0.0) & (k < np.inf)).all():
            self._raise_bad(np.zeros(self.n), k)
        w = jit.premultiplied(np.ascontiguousarray(k[self._order]), self._indptr, self._indices,
                              self._c, self._harmonic)
        return lambda T: self._rate_fixed(self._temperature(T), k, w, 1.0, parallel)

    def _rate_numpy(self, T, k):
        order = self._order
        scalar = isinstance(k, float)
        if not np.isfinite(T).all() or not (scalar or ((k > 0.0) & (k < np.inf)).all()):
            self._raise_bad(T, k)
        out = np.empty(self.n)
        out[order] = twin.rate(T[order], k if scalar else k[order], self._indptr,
                               self._indices, self._c, self._harmonic)
        return out

    def pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Directed pairs and their geometric weights, in the caller's order.

        Returns
        -------
        i, j : ndarray of int64, shape (P,)
            Particle indices in the caller's order; every unordered pair appears twice.
        c : ndarray of float64, shape (P,)
            :math:`c_{ij} \\ge 0` without the conductivity:
            :math:`\\dot u_i = \\sum_j c_{ij}\\, \\kappa(k_i, k_j)\\, (T_j - T_i)`.
        """
        rows = twin.rows_of(self._indptr)
        return self._order[rows], self._order[self._indices], self._c.copy()

    def matrix(self, k) -> scipy.sparse.csr_matrix:
        """The operator as a sparse matrix A (caller's order), :math:`\\dot u = A T`.

        Valid for a conductivity independent of T: :math:`A_{ij} = c_{ij}\\kappa(k_i, k_j)`
        for :math:`j \\ne i` and :math:`A_{ii} = -\\sum_j A_{ij}`, so rows sum to zero.

        Parameters
        ----------
        k : float or array_like, shape (N,)
            Conductivity, constant or per particle; positive and finite.

        Returns
        -------
        scipy.sparse.csr_matrix, shape (N, N)
        """
        k = self._conductivity(k)
        rows = twin.rows_of(self._indptr)
        if isinstance(k, float):
            w = self._kappa(k) * self._c
        else:
            if not ((k > 0.0) & (k < np.inf)).all():
                self._raise_bad(np.zeros(self.n), k)
            ks = k[self._order]
            w = self._c * twin.kappa(ks[rows], ks[self._indices], self._harmonic)
        diagonal = -np.bincount(rows, weights=w, minlength=self.n)
        space = np.arange(self.n)
        data = np.concatenate([w, diagonal])
        i = self._order[np.concatenate([rows, space])]
        j = self._order[np.concatenate([self._indices, space])]
        return scipy.sparse.csr_matrix((data, (i, j)), shape=(self.n, self.n))


def conduction_operator(x, m, rho, h, *, kernel=DEFAULT_KERNEL, mean="arithmetic",
                        neighbours: NeighbourList | None = None,
                        backend="numba") -> BrookshawOperator:
    """Brookshaw's conduction operator for fixed particles, its pair weights computed once.

    Validates the particles once and precomputes, for every directed pair of the neighbour
    list, the weight

    .. math::

        c_{ij} = -\\frac{m_j}{\\rho_i \\rho_j} \\frac{W'(r_{ij}, \\bar h_{ij})}{r_{ij}} \\ge 0,
        \\qquad \\bar h_{ij} = \\frac{h_i + h_j}{2},

    so that :meth:`BrookshawOperator.rate` evaluates Brookshaw's (1994, eq. 11) operator

    .. math::

        \\dot u_i = \\sum_j c_{ij}\\, \\kappa(k_i, k_j)\\, (T_j - T_i)

    as a sparse weighted sum, with :math:`\\kappa = k_i + k_j` (``mean="arithmetic"``) or
    :math:`4 k_i k_j / (k_i + k_j)` (``mean="harmonic"``, Cleary & Monaghan 1999): the same
    numbers, to round-off, as :func:`sphverify.sph.conduction_rate` with the same arguments.

    Parameters
    ----------
    x : array_like, shape (N, d)
        Positions, d in 1..3 (a 1D array is N points on a line).
    m, rho : float or array_like, shape (N,)
        Masses and densities, positive.
    h : float or array_like, shape (N,)
        Smoothing lengths, positive.
    kernel : str
        A name from :func:`sphverify.sph.kernel_names`.
    mean : str
        ``"arithmetic"`` or ``"harmonic"`` mean of the conductivity.
    neighbours : NeighbourList, optional
        A list from :func:`sphverify.sph.find_neighbours` for these x and h (built when None).
    backend : str
        ``"numba"`` (jitted loops) or ``"numpy"`` (the readable twin, same numbers).

    Returns
    -------
    BrookshawOperator

    Raises
    ------
    ValueError
        On bad particles (shapes, non-finite or non-positive values), an unknown kernel, mean
        or backend, or a neighbour list built for other particles.

    References
    ----------
    Brookshaw, L. (1994), Mem. Soc. Astron. Ital. 65, 1033, eq. 11.
    Cleary, P. W. & Monaghan, J. J. (1999), J. Comput. Phys. 148, 227.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.linspace(0.0, 1.0, 11)[:, None]
    >>> op = conduction_operator(x, 0.1, 1.0, 0.1)
    >>> rate = op.rate(x[:, 0] ** 2, 1.0)
    >>> round(float(rate[5]), 6)   # d2(x^2)/dx2 = 2 in the interior
    2.0
    >>> i, j, c = op.pairs()
    >>> bool((c >= 0).all())       # heat flows from hot to cold
    True
    >>> A = op.matrix(1.0)
    >>> bool(np.allclose(A @ x[:, 0] ** 2, rate))
    True
    >>> fixed_k = op.rate_function(np.ones(11))   # k checked once, kappa_ij multiplied in
    >>> bool(np.array_equal(fixed_k(x[:, 0] ** 2), op.rate(x[:, 0] ** 2, np.ones(11))))
    True
    """
    return BrookshawOperator(x, m, rho, h, kernel=kernel, mean=mean, neighbours=neighbours,
                             backend=backend)
