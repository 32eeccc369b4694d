"""The radiative star's parameters, result type and errors.

:data:`DEFAULT_STAR` names every parameter :func:`~sphverify.stellar.radiative_star` accepts,
:func:`validate` refuses the values for which no radiative-zero model exists, and
:class:`RadiativeStar` is what a solve returns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from sphverify.stellar.structure import StarLaws

__all__ = ["DEFAULT_STAR", "SURFACES", "RadiativeStar", "StructureError", "star_laws",
           "validate"]

#: default star: Kramers opacity, a pp-chain-like energy generation (nu = 4) that keeps the
#: radiative gradient below 0.4 everywhere, and sigma = kappa0 = 1, which give L = 0.0124, a
#: Kelvin-Helmholtz time G M^2/(R L) of about eighty dynamical times
DEFAULT_STAR: Mapping[str, float] = MappingProxyType({
    "M": 1.0, "R": 1.0, "G": 1.0, "mu": 1.0, "gas_constant": 1.0,
    "sigma": 1.0, "kappa0": 1.0, "a": 1.0, "b": -3.5, "lam": 1.0, "nu": 4.0,
    "a_rad": 0.0,
})

#: surface conditions offered: P = T = 0, or an Eddington grey photosphere at tau = 2/3
SURFACES = ("zero", "photosphere")


class StructureError(ValueError):
    """Raised when the structure equations have no solution for the given parameters."""


@dataclass(frozen=True)
class RadiativeStar:
    """A converged radiative-star model on a radial grid.

    Attributes
    ----------
    r, m, rho, P, T, L : profiles from the centre (``r[0] = 0``) to the surface
        (``r[-1] = R``, where :math:`P = T = \\rho = 0` for the zero surface and the
        photospheric values for the photospheric one).
    eps, kappa : energy generation and opacity on the grid.
    grad_rad : radiative gradient :math:`\\nabla_{rad}` (centre and surface values are
        their limits).
    grad_ad : adiabatic gradient on the grid, 0.4 for the monatomic ideal gas, lower with
        radiation pressure (:func:`~sphverify.stellar.structure.adiabatic_gradient`).
    beta : :math:`P_{gas}/P` on the grid (1 without radiation pressure); at a zero surface
        the last finite neighbour's value.
    convective : where :math:`\\nabla_{rad} > \\nabla_{ad}` (Schwarzschild criterion); the
        model itself stays radiative there, so a flagged region marks where a real star would
        convect.
    P_c, T_c, rho_c, L_s, eps0 : the eigenvalues found.
    route : ``"shooting"`` or ``"bvp"``.
    surface : ``"zero"`` or ``"photosphere"``.
    nfev : right-hand-side evaluations (shooting) or collocation nodes times iterations.
    wall_s : wall-clock time of the solve, in seconds.
    params : the parameters of the model.
    """

    r: np.ndarray
    m: np.ndarray
    rho: np.ndarray
    P: np.ndarray
    T: np.ndarray
    L: np.ndarray
    eps: np.ndarray
    kappa: np.ndarray
    grad_rad: np.ndarray
    grad_ad: np.ndarray
    beta: np.ndarray
    P_c: float
    T_c: float
    rho_c: float
    L_s: float
    eps0: float
    route: str
    surface: str
    nfev: int
    wall_s: float
    params: Mapping[str, float]
    _profile: Any = field(repr=False, compare=False, default=None)

    @property
    def convective(self) -> np.ndarray:
        """Boolean mask of the grid points where :math:`\\nabla_{rad} > \\nabla_{ad}`."""
        return self.grad_rad > self.grad_ad

    @property
    def radiative_throughout(self) -> bool:
        """True when :math:`\\nabla_{rad} < \\nabla_{ad}` at every grid point."""
        return not bool(np.any(self.convective))

    @property
    def convective_core(self) -> bool:
        """True when the centre is convectively unstable."""
        return bool(self.convective[0])

    @property
    def convective_core_radius(self) -> float:
        """Outer edge (grid resolution) of the convective core; 0 when there is none."""
        if not self.convective_core:
            return 0.0
        stable = np.flatnonzero(~self.convective)
        return float(self.r[stable[0]]) if stable.size else float(self.r[-1])

    def profile(self, r) -> dict[str, np.ndarray]:
        """Dense profiles ``m, P, L, T, rho`` at radii ``r`` in ``(0, R)``."""
        return self._profile(np.asarray(r, dtype=float))


def star_laws(params: Mapping[str, float], eps0: float) -> StarLaws:
    """The material laws of a star's parameters, with the energy-generation constant ``eps0``.

    ``eps0`` is not a parameter but the eigenvalue, so every trial of the solvers supplies its
    own.
    """
    return StarLaws(G=params["G"], mu=params["mu"], gas_constant=params["gas_constant"],
                    sigma=params["sigma"], kappa0=params["kappa0"], a=params["a"],
                    b=params["b"], eps0=eps0, lam=params["lam"], nu=params["nu"],
                    a_rad=params["a_rad"])


def validate(params: Mapping[str, float]) -> None:
    """Refuse parameters that are not numbers of the right sign, or admit no model.

    Raises
    ------
    ValueError
        For a non-positive or non-finite ``M, R, G, mu, gas_constant, sigma, kappa0``, a
        negative or non-finite ``a_rad``, or non-finite exponents.
    StructureError
        For exponents with no radiative-zero envelope (:math:`a \\le -1` or :math:`b \\ge 3`)
        or an energy generation that grows outwards.
    """
    for key in ("M", "R", "G", "mu", "gas_constant", "sigma", "kappa0"):
        value = params[key]
        if isinstance(value, bool) or not (value > 0) or not math.isfinite(value):
            raise ValueError(f"radiative star: {key} must be positive and finite, got {value!r}")
    a_rad = params["a_rad"]
    if isinstance(a_rad, bool) or not (a_rad >= 0) or not math.isfinite(a_rad):
        raise ValueError(f"radiative star: radiation constant a_rad must be >= 0 and finite "
                         f"(0 = no radiation pressure), got {a_rad!r}")
    for key in ("a", "b", "lam", "nu"):
        if not math.isfinite(params[key]):
            raise ValueError(f"radiative star: {key} must be finite, got {params[key]!r}")
    a, b = params["a"], params["b"]
    if not (a > -1.0):
        raise StructureError(f"radiative star: opacity exponent a must exceed -1 for a "
                             f"radiative-zero envelope, got a={a!r}")
    if not (3.0 - b > 0.0):
        # P^(1+a) ~ T^(4+a-b) needs (4+a-b)/(1+a) > 1, i.e. b < 3, for P to vanish faster
        # than T at the surface
        raise StructureError(f"radiative star: opacity exponent b must be < 3 for a "
                             f"radiative-zero envelope (P ~ T^(1+n), n > 0), got b={b!r}")
    if params["nu"] < 0 or params["lam"] < 0:
        raise StructureError(
            f"radiative star: energy generation must not grow outwards (lam, nu >= 0), got "
            f"lam={params['lam']!r}, nu={params['nu']!r}")
