"""A conductivity contrast across a contact: steady heat flow through two slabs in series.

The bar :math:`[0, 1]` of uniform particles has :math:`k = 1` for :math:`x < 1/2` and
:math:`k = k_c` beyond, :math:`T(0) = 0`, :math:`T(1) = 1` (mirror particles), no source. The
exact steady state is piecewise linear with the series flux
:math:`q = 1/(\\tfrac12 + \\tfrac{1}{2 k_c})`. Brookshaw's operator gives a pair across the
contact the conductivity :math:`k_i + k_j` (arithmetic) or :math:`4 k_i k_j/(k_i + k_j)`
(harmonic, Cleary & Monaghan 1999). At a large contrast the arithmetic pair conducts like the
good conductor and short-circuits the poor conductor's particles within a support of the
contact; the harmonic pair conducts like the poor one, as flux continuity asks.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import spsolve

from sphverify.sph.bar import reduced_operator
from sphverify.sph.boundary import Wall, mirror
from sphverify.sph.conduction import ConductionOperator
from sphverify.sph.density import summation_density
from sphverify.sph.kernels import DEFAULT_KERNEL, H_FACTOR, get_kernel
from sphverify.sph.particles import uniform_line

__all__ = ["contact_error"]


def contact_error(n: int, contrast: float, *, mean: str = "arithmetic",
                  kernel: str = DEFAULT_KERNEL, h_factor: float = H_FACTOR) -> float:
    """Max |T - T_exact| of the steady two-slab bar on ``n`` uniform particles."""
    if not (contrast > 0 and np.isfinite(contrast)):
        raise ValueError(f"conductivity contrast must be positive and finite, got {contrast!r}")
    x = uniform_line(n)[:, None]
    h = h_factor / n
    walls = [Wall(0, 0.0, "dirichlet", 0.0), Wall(0, 1.0, "dirichlet", 1.0)]
    mirrors = mirror(x, walls, width=get_kernel(kernel).support * h)
    x_all = np.concatenate([x, mirrors.x])
    m_all = np.full(len(x_all), 1.0 / n)
    rho = summation_density(x_all, m_all, h, kernel=kernel)
    rho[n:] = rho[mirrors.source]  # ghosts far from the wall lack half their neighbours
    k = np.where(x_all[:, 0] < 0.5, 1.0, contrast)  # a ghost has its source's material
    op = ConductionOperator(x_all, m_all, h, kernel=kernel, mean=mean)
    A, b = reduced_operator(op, mirrors, k, rho)
    T = spsolve(A.tocsc(), b)
    q = 1.0 / (0.5 + 0.5 / contrast)
    s = x[:, 0]
    exact = np.where(s < 0.5, q * s, 0.5 * q + (s - 0.5) * q / contrast)
    return float(np.abs(T - exact).max())
