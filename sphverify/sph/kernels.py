"""SPH smoothing kernels in 1, 2 and 3 dimensions, normalised, with their gradients.

Every kernel is written :math:`W(r, h) = \\sigma_d h^{-d} f(q)`, :math:`q = r/h`, with a shape
function :math:`f` of compact support :math:`q < q_s`:

- ``cubic``: the M4 cubic B-spline (Monaghan 1992), support :math:`2h`;
- ``wendland-c2``, ``wendland-c4``: Wendland (1995) functions as given by Dehnen & Aly (2012),
  support :math:`2h` (the 1D forms are the 1D Wendland functions of the same smoothness);
- ``gaussian``: :math:`e^{-q^2} - e^{-9}`, truncated at :math:`q = 3` and shifted so that it
  reaches zero continuously (support :math:`3h`; the shift keeps
  :math:`\\int x\\, \\partial_x W = -1` exact despite the truncation).

The normalisation :math:`\\sigma_d` of every kernel is computed by quadrature of
:math:`f` over its support, not typed in, so that :math:`\\int W\\, dV = 1` holds for the
truncated Gaussian as for the others.

The shape functions exist twice: vectorised numpy (:func:`shape`, :func:`shape_derivative`)
and scalar jitted (:func:`shape_derivative_scalar`) for the pair loops, with the same
formulas written in the same order.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numba
import numpy as np
from scipy import integrate, special

__all__ = ["DEFAULT_KERNEL", "H_FACTOR", "Kernel", "KERNELS", "get_kernel", "kernel_names",
           "sphere_surface"]

#: the kernel of every function and of the SPH method unless told otherwise: the M4 cubic B-spline
DEFAULT_KERNEL = "cubic"
#: default h / particle spacing, for every kernel: the cubic's best flat-lattice flux ratio
H_FACTOR = 1.5

# integer ids for the jitted code (no Python objects in jitted code)
CUBIC, WENDLAND_C2, WENDLAND_C4, GAUSSIAN = 0, 1, 2, 3
_GAUSS_CUT = 3.0
_GAUSS_SHIFT = float(np.exp(-_GAUSS_CUT**2))


def _shape_numpy(q: np.ndarray, kid: int, dim: int) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if kid == CUBIC:
        return np.where(q < 1.0, 1.0 - 1.5 * q**2 + 0.75 * q**3,
                        np.where(q < 2.0, 0.25 * (2.0 - q) ** 3, 0.0))
    if kid == GAUSSIAN:
        return np.where(q < _GAUSS_CUT, np.exp(-q * q) - _GAUSS_SHIFT, 0.0)
    s = np.clip(1.0 - 0.5 * q, 0.0, None)
    if kid == WENDLAND_C2:
        if dim == 1:
            return s**3 * (1.5 * q + 1.0)
        return s**4 * (2.0 * q + 1.0)
    if dim == 1:  # WENDLAND_C4
        return s**5 * (2.0 * q * q + 2.5 * q + 1.0)
    return s**6 * (35.0 / 12.0 * q * q + 3.0 * q + 1.0)


def _shape_derivative_numpy(q: np.ndarray, kid: int, dim: int) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if kid == CUBIC:
        return np.where(q < 1.0, -3.0 * q + 2.25 * q**2,
                        np.where(q < 2.0, -0.75 * (2.0 - q) ** 2, 0.0))
    if kid == GAUSSIAN:
        return np.where(q < _GAUSS_CUT, -2.0 * q * np.exp(-q * q), 0.0)
    s = np.clip(1.0 - 0.5 * q, 0.0, None)
    if kid == WENDLAND_C2:
        if dim == 1:
            return -3.0 * q * s**2
        return -5.0 * q * s**3
    if dim == 1:
        return -3.5 * q * s**4 * (2.0 * q + 1.0)
    return -(14.0 / 3.0) * q * s**5 * (2.5 * q + 1.0)


@numba.njit(cache=True)
def shape_derivative_scalar(q, kid, dim):
    """:math:`f'(q)` for one pair; same formulas as the numpy twin."""
    if kid == CUBIC:
        if q < 1.0:
            return -3.0 * q + 2.25 * q**2
        if q < 2.0:
            return -0.75 * (2.0 - q) ** 2
        return 0.0
    if kid == GAUSSIAN:
        if q < _GAUSS_CUT:
            return -2.0 * q * np.exp(-q * q)
        return 0.0
    s = 1.0 - 0.5 * q
    if s <= 0.0:
        return 0.0
    if kid == WENDLAND_C2:
        if dim == 1:
            return -3.0 * q * s**2
        return -5.0 * q * s**3
    if dim == 1:
        return -3.5 * q * s**4 * (2.0 * q + 1.0)
    return -(14.0 / 3.0) * q * s**5 * (2.5 * q + 1.0)


@numba.njit(cache=True)
def shape_scalar(q, kid, dim):
    """:math:`f(q)` for one pair; same formulas as the numpy twin."""
    if kid == CUBIC:
        if q < 1.0:
            return 1.0 - 1.5 * q**2 + 0.75 * q**3
        if q < 2.0:
            return 0.25 * (2.0 - q) ** 3
        return 0.0
    if kid == GAUSSIAN:
        if q < _GAUSS_CUT:
            return np.exp(-q * q) - _GAUSS_SHIFT
        return 0.0
    s = 1.0 - 0.5 * q
    if s <= 0.0:
        return 0.0
    if kid == WENDLAND_C2:
        if dim == 1:
            return s**3 * (1.5 * q + 1.0)
        return s**4 * (2.0 * q + 1.0)
    if dim == 1:
        return s**5 * (2.0 * q * q + 2.5 * q + 1.0)
    return s**6 * (35.0 / 12.0 * q * q + 3.0 * q + 1.0)


def sphere_surface(dim: int) -> float:
    """Surface area of the unit sphere in ``dim`` dimensions (2 points in 1D)."""
    return 2.0 * np.pi ** (dim / 2) / special.gamma(dim / 2)


@lru_cache(maxsize=None)
def _normalisation(kid: int, dim: int, support: float) -> float:
    """:math:`\\sigma_d = 1 / (S_d \\int_0^{q_s} f(q) q^{d-1} dq)` by adaptive quadrature."""
    breaks = [1.0] if kid == CUBIC else None
    mass, _ = integrate.quad(lambda q: float(_shape_numpy(q, kid, dim)) * q ** (dim - 1),
                             0.0, support, points=breaks, epsabs=0.0, epsrel=1e-13, limit=200)
    return 1.0 / (sphere_surface(dim) * mass)


@dataclass(frozen=True)
class Kernel:
    """A smoothing kernel: ``name``, integer ``kid`` for jitted code, ``support`` in units of h."""

    name: str
    kid: int
    support: float

    def sigma(self, dim: int) -> float:
        """Normalisation :math:`\\sigma_d` (quadrature, cached)."""
        _check_dim(dim)
        return _normalisation(self.kid, dim, self.support)

    def shape(self, q, dim: int) -> np.ndarray:
        return _shape_numpy(q, self.kid, dim)

    def shape_derivative(self, q, dim: int) -> np.ndarray:
        return _shape_derivative_numpy(q, self.kid, dim)

    def w(self, r, h, dim: int) -> np.ndarray:
        """:math:`W(r, h)`."""
        h = np.asarray(h, dtype=float)
        return self.sigma(dim) / h**dim * self.shape(np.asarray(r) / h, dim)

    def dwdr(self, r, h, dim: int) -> np.ndarray:
        """:math:`\\partial W / \\partial r`."""
        h = np.asarray(h, dtype=float)
        return self.sigma(dim) / h ** (dim + 1) * self.shape_derivative(np.asarray(r) / h, dim)

    def gradient(self, dx: np.ndarray, h, dim: int | None = None) -> np.ndarray:
        """:math:`\\nabla W` at separations ``dx`` (shape (..., d)): :math:`W'(r)\\, dx/r`."""
        dx = np.asarray(dx, dtype=float)
        dim = dx.shape[-1] if dim is None else dim
        r = np.linalg.norm(dx, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            factor = np.where(r > 0, self.dwdr(r, h, dim) / np.where(r > 0, r, 1.0), 0.0)
        return factor[..., None] * dx


def _check_dim(dim: int) -> None:
    if dim not in (1, 2, 3):
        raise ValueError(f"dimension must be 1, 2 or 3, got {dim!r}")


KERNELS: dict[str, Kernel] = {
    "cubic": Kernel("cubic", CUBIC, 2.0),
    "wendland-c2": Kernel("wendland-c2", WENDLAND_C2, 2.0),
    "wendland-c4": Kernel("wendland-c4", WENDLAND_C4, 2.0),
    "gaussian": Kernel("gaussian", GAUSSIAN, _GAUSS_CUT),
}


def kernel_names() -> list[str]:
    return list(KERNELS)


def get_kernel(name: str | Kernel) -> Kernel:
    """Look a kernel up by name; unknown names raise ``ValueError`` listing the known ones."""
    if isinstance(name, Kernel):
        return name
    try:
        return KERNELS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown kernel {name!r}; known kernels: {', '.join(KERNELS)}") from None
