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
:math:`|r_{ij}| < q_s \\max(h_i, h_j)`; it is built here in CSR form from the compiled cell search
of :mod:`sphverify.sph.hydro.search`: candidates within ``REACH`` times each particle's own
support (their squared distances kept for the Newton sums), over particles renumbered in
cell order so the sums read memory nearly in sequence. The pairs within the mean support
:math:`q_s (h_i + h_j)/2`, which conduction and the surface terms use, are a subset of these:
:meth:`SmoothingSolution.neighbour_list` filters them out without a second search.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from sphverify.sph.hydro.search import candidates, cell_grid, force_pairs, to_caller_order
from sphverify.sph.kernels import get_kernel, shape_derivative_scalar, shape_scalar
from sphverify.sph.neighbours import NeighbourList, neighbours_from_pairs
from sphverify.sph.validate import as_particle_field, as_positions

__all__ = ["SmoothingSolution", "adapt_smoothing", "SmoothingNotConverged"]

#: relative tolerance on h of the Newton iteration
H_TOLERANCE = 1e-8
#: candidate neighbours are searched within this factor times the support of the current h
REACH = 1.1


class SmoothingNotConverged(RuntimeError):
    """The smoothing-length iteration did not converge (isolated or coincident particles)."""


@dataclass(frozen=True, eq=False)
class SmoothingSolution:
    """Converged smoothing lengths and densities, in the caller's particle order.

    Attributes
    ----------
    h, rho, omega : smoothing length, summation density, grad-h factor :math:`\\Omega_i`.
    indptr, indices : symmetric CSR pairs with :math:`|r_{ij}| < q_s \\max(h_i, h_j)`, each
        row's indices sorted.
    iterations : largest number of Newton iterations any particle took.
    order : the search's cell order (``x[order]``: particles in space order).
    space_indptr, space_indices : the same pairs over the space-ordered particles.
    kernel : name of the kernel.
    """

    h: np.ndarray
    rho: np.ndarray
    omega: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    iterations: int
    order: np.ndarray
    space_indptr: np.ndarray
    space_indices: np.ndarray
    kernel: str

    def neighbour_list(self, x) -> NeighbourList:
        """The :class:`~sphverify.sph.neighbours.NeighbourList` of (x, h): the force pairs
        within the mean support :math:`q_s (h_i + h_j)/2`, over the search's space order."""
        return neighbours_from_pairs(x, self.h, self.order, self.space_indptr,
                                     self.space_indices, kernel=self.kernel)


@numba.njit(cache=True)
def _newton(m, h0, reach, indptr, indices, r2, eta, kid, dim, sigma, support, tol, max_iter):
    n = m.shape[0]
    h = h0.copy()
    rho = np.empty(n)
    omega = np.empty(n)
    status = np.zeros(n, dtype=np.int64)  # 0 converged, 1 out of reach, 2 no convergence
    worst = 0
    w0 = shape_scalar(0.0, kid, dim)
    for i in range(n):
        hi = h[i]
        for it in range(max_iter):
            hinv = 1.0 / hi
            hd = hinv ** dim
            acc = m[i] * w0
            dacc = -m[i] * dim * w0
            for p in range(indptr[i], indptr[i + 1]):
                j = indices[p]
                q = np.sqrt(r2[p]) * hinv
                if q < support:
                    f = shape_scalar(q, kid, dim)
                    acc += m[j] * f
                    dacc -= m[j] * (dim * f + q * shape_derivative_scalar(q, kid, dim))
            rho_sum = sigma * acc * hd
            drho_dh = sigma * dacc * hd * hinv
            rho_h = m[i] * (eta * hinv) ** dim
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
            if support * hi > reach[i]:
                status[i] = 1  # search again, wider: its neighbours are not all listed
                hi *= 1.5
                break
            if abs(step) < tol * hi:
                rho[i] = rho_sum
                omega[i] = 1.0 + hi / (dim * rho_sum) * drho_dh
                worst = max(worst, it + 1)
                break
        else:
            status[i] = 2
        h[i] = hi
    return h, rho, omega, status, worst


def adapt_smoothing(x, m, h_guess, *, eta: float = 1.2, kernel: str = "cubic",
                    max_rebuilds: int = 20, max_iterations: int = 50) -> SmoothingSolution:
    """Solve :math:`\\rho_i = \\sum_j m_j W(r_{ij}, h_i)`, :math:`h_i = \\eta (m_i/\\rho_i)^{1/d}`.

    ``h_guess`` (scalar or per particle) starts the iteration: the previous step's h in a time
    march. Candidate neighbours are searched within ``REACH`` times the support of the guess; if
    any particle's h grows beyond that, the search is made again with the larger h.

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
    for _ in range(max_rebuilds):
        reach = REACH * support * h
        grid = cell_grid(x, reach)
        order = grid.order
        cand_ptr, cand_idx, cand_r2 = candidates(grid, reach[order])
        hs, rho_s, omega_s, status, worst = _newton(
            m[order], h[order], reach[order], cand_ptr, cand_idx, cand_r2, float(eta),
            kern.kid, dim, sigma, support, H_TOLERANCE, max_iterations)
        h = np.empty(n)
        h[order] = hs
        if (status == 2).any():
            i = int(order[np.argmax(status == 2)])
            raise SmoothingNotConverged(
                f"smoothing length of particle {i} at {x[i].tolist()} did not converge in "
                f"{max_iterations} Newton iterations (h = {h[i]:.3e})")
        if not (status == 1).any():
            break
    else:
        raise SmoothingNotConverged(
            f"smoothing lengths still outgrow their neighbour search after {max_rebuilds} "
            f"searches (largest h {h.max():.3e})")
    rho, omega = np.empty(n), np.empty(n)
    rho[order], omega[order] = rho_s, omega_s
    # the force pairs: within the support of either particle, symmetric
    space_ptr, space_idx = force_pairs(cand_ptr, cand_idx, cand_r2, hs, support)
    indptr, indices = to_caller_order(space_ptr, space_idx, order)
    return SmoothingSolution(h=h, rho=rho, omega=omega, indptr=indptr, indices=indices,
                             iterations=int(worst), order=order, space_indptr=space_ptr,
                             space_indices=space_idx, kernel=kern.name)
