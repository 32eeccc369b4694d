"""Material and boundary laws of heat diffusion, as small pure numpy functions.

Every law takes temperatures (and densities) as arrays and returns an array of the same shape;
each comes with its derivative in temperature so implicit solvers can build Newton Jacobians.
Inputs are validated: a NaN, an infinite, or a negative temperature or density raises
``ValueError`` naming the bad value rather than propagating a silent NaN.

The laws of heat diffusion with a radiative surface (Brookshaw 1994, sections 2 and 5):

- conductivity: constant, power law :math:`k = k_0 T^a \\rho^b`, radiative
  :math:`k = 16 \\sigma T^3 / (3 \\kappa \\rho)`;
- opacity: Kramers :math:`\\kappa = \\kappa_0 \\rho T^{-7/2}`;
- boundary flux (outward, per unit area): linear Robin :math:`H (T - T_{ext})` and radiative
  :math:`\\sigma (T^4 - T_{ext}^4)`.

Examples
--------
>>> import numpy as np
>>> from sphverify.physics import radiative_flux, kramers_conductivity
>>> float(radiative_flux(np.array([1.0]), sigma=1.0, T_ext=0.0)[0])
1.0
>>> float(kramers_conductivity(np.array([1.0]), rho=1.0, sigma=3.0, kappa0=16.0)[0])
1.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial
from typing import Callable, Mapping

import numpy as np

__all__ = [
    "check_temperature",
    "check_density",
    "constant_conductivity",
    "constant_conductivity_dT",
    "power_law_conductivity",
    "power_law_conductivity_dT",
    "kramers_opacity",
    "kramers_opacity_dT",
    "radiative_conductivity",
    "radiative_conductivity_dT",
    "kramers_conductivity",
    "kramers_conductivity_dT",
    "robin_flux",
    "robin_flux_dT",
    "radiative_flux",
    "radiative_flux_dT",
    "ConductivityLaw",
    "CONDUCTIVITY_LAWS",
    "conductivity_law",
]


# -- validation ------------------------------------------------------------------------------

def _check_array(values, name: str, allow_zero: bool = True) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    bad = ~np.isfinite(array) | ((array < 0) if allow_zero else (array <= 0))
    if np.any(bad):
        first = array.flat[int(np.flatnonzero(bad)[0])]
        need = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be finite and {need}, got {first!r}")
    return array


def _check_scalar(value, name: str, allow_zero: bool = True) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        need = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be finite and {need}, got {value!r}")
    return value


def check_temperature(T) -> np.ndarray:
    """``T`` as a float array; raises ``ValueError`` on NaN, inf or a negative temperature."""
    return _check_array(T, "temperature T")


def check_density(rho) -> np.ndarray:
    """``rho`` as a float array; raises ``ValueError`` on NaN, inf or a non-positive density."""
    return _check_array(rho, "density rho", allow_zero=False)


# -- conductivity ----------------------------------------------------------------------------

def constant_conductivity(T, k: float) -> np.ndarray:
    """Constant conductivity :math:`k(T) = k`, broadcast to the shape of ``T``."""
    T = check_temperature(T)
    return np.full_like(T, _check_scalar(k, "conductivity k", allow_zero=False))


def constant_conductivity_dT(T, k: float) -> np.ndarray:
    """:math:`dk/dT = 0` for a constant conductivity."""
    T = check_temperature(T)
    _check_scalar(k, "conductivity k", allow_zero=False)
    return np.zeros_like(T)


def power_law_conductivity(T, k0: float, a: float, rho=1.0, b: float = 0.0) -> np.ndarray:
    """Power-law conductivity :math:`k = k_0 T^a \\rho^b`.

    With :math:`a = n` and :math:`b = 0` this is the law of the Zel'dovich–Barenblatt
    nonlinear heat wave (Zel'dovich & Raizer 1967, ch. X). ``a`` must be non-negative so that
    :math:`k(0) = 0` is finite (cold material does not conduct).
    """
    T = check_temperature(T)
    rho = check_density(rho)
    k0 = _check_scalar(k0, "k0", allow_zero=False)
    a = _check_scalar(a, "exponent a")
    return k0 * T**a * rho**b


def power_law_conductivity_dT(T, k0: float, a: float, rho=1.0, b: float = 0.0) -> np.ndarray:
    """:math:`dk/dT = a k_0 T^{a-1} \\rho^b`, taken as 0 at :math:`T = 0` (one-sided, as the
    law is only defined for :math:`T \\ge 0`; finite there for :math:`a \\ge 1`)."""
    T = check_temperature(T)
    rho = check_density(rho)
    k0 = _check_scalar(k0, "k0", allow_zero=False)
    a = _check_scalar(a, "exponent a")
    if a == 0:
        return np.zeros(np.broadcast(T, rho).shape)
    hot = T > 0
    # T**(a-1) only where T > 0: at T = 0 it is infinite for a < 1 and would raise
    safe = np.where(hot, T, 1.0)
    return np.where(hot, a * k0 * safe ** (a - 1.0) * rho**b, 0.0)


# -- opacity and radiative conductivity ------------------------------------------------------

def kramers_opacity(T, rho, kappa0: float) -> np.ndarray:
    """Kramers opacity per unit mass :math:`\\kappa = \\kappa_0 \\rho T^{-7/2}`
    (Kippenhahn, Weigert & Weiss, *Stellar Structure and Evolution*, 2nd ed., eq. 17.5)."""
    T = _check_array(T, "temperature T", allow_zero=False)
    rho = check_density(rho)
    kappa0 = _check_scalar(kappa0, "kappa0", allow_zero=False)
    return kappa0 * rho * T**-3.5


def kramers_opacity_dT(T, rho, kappa0: float) -> np.ndarray:
    """:math:`d\\kappa/dT = -\\tfrac{7}{2} \\kappa / T` for the Kramers law."""
    T = _check_array(T, "temperature T", allow_zero=False)
    return -3.5 * kramers_opacity(T, rho, kappa0) / T


def radiative_conductivity(T, rho, kappa, sigma: float = 1.0) -> np.ndarray:
    """Radiative (diffusion-limit) conductivity :math:`k = 16 \\sigma T^3 / (3 \\kappa \\rho)`
    (Kippenhahn, Weigert & Weiss, eq. 5.12).

    Parameters
    ----------
    T, rho : temperature and density.
    kappa : opacity per unit mass (array or scalar), positive.
    sigma : Stefan–Boltzmann constant in the units of the scene.
    """
    T = check_temperature(T)
    rho = check_density(rho)
    kappa = _check_array(kappa, "opacity kappa", allow_zero=False)
    sigma = _check_scalar(sigma, "sigma", allow_zero=False)
    return 16.0 * sigma * T**3 / (3.0 * kappa * rho)


def radiative_conductivity_dT(T, rho, kappa, dkappa_dT=0.0, sigma: float = 1.0) -> np.ndarray:
    """:math:`dk/dT` of :func:`radiative_conductivity`,
    :math:`k (3/T - \\kappa^{-1} d\\kappa/dT)`, written without dividing by ``T``."""
    T = check_temperature(T)
    rho = check_density(rho)
    kappa = _check_array(kappa, "opacity kappa", allow_zero=False)
    sigma = _check_scalar(sigma, "sigma", allow_zero=False)
    return (16.0 * sigma * (3.0 * T**2 - T**3 * np.asarray(dkappa_dT) / kappa)
            / (3.0 * kappa * rho))


def kramers_conductivity(T, rho, sigma: float, kappa0: float) -> np.ndarray:
    """Radiative conductivity with Kramers opacity,
    :math:`k = 16 \\sigma T^3 / (3 \\kappa \\rho) = 16 \\sigma T^{13/2} / (3 \\kappa_0 \\rho^2)`.

    Written in the closed power-law form so that it is defined (and zero) at :math:`T = 0`.
    """
    T = check_temperature(T)
    rho = check_density(rho)
    sigma = _check_scalar(sigma, "sigma", allow_zero=False)
    kappa0 = _check_scalar(kappa0, "kappa0", allow_zero=False)
    return 16.0 * sigma * T**6.5 / (3.0 * kappa0 * rho**2)


def kramers_conductivity_dT(T, rho, sigma: float, kappa0: float) -> np.ndarray:
    """:math:`dk/dT = \\tfrac{13}{2} \\cdot 16 \\sigma T^{11/2} / (3 \\kappa_0 \\rho^2)`."""
    T = check_temperature(T)
    rho = check_density(rho)
    sigma = _check_scalar(sigma, "sigma", allow_zero=False)
    kappa0 = _check_scalar(kappa0, "kappa0", allow_zero=False)
    return 6.5 * 16.0 * sigma * T**5.5 / (3.0 * kappa0 * rho**2)


# -- boundary fluxes (outward, per unit area) ------------------------------------------------

def robin_flux(T, H: float, T_ext: float) -> np.ndarray:
    """Linear (Newton cooling) boundary flux :math:`q = H (T - T_{ext})`, so that
    :math:`-k\\, \\partial T/\\partial n = q`."""
    T = check_temperature(T)
    H = _check_scalar(H, "heat-transfer coefficient H")
    T_ext = _check_scalar(T_ext, "ambient temperature T_ext")
    return H * (T - T_ext)


def robin_flux_dT(T, H: float, T_ext: float) -> np.ndarray:
    """:math:`dq/dT = H`."""
    T = check_temperature(T)
    _check_scalar(T_ext, "ambient temperature T_ext")
    return np.full_like(T, _check_scalar(H, "heat-transfer coefficient H"))


def radiative_flux(T, sigma: float, T_ext: float) -> np.ndarray:
    """Black-body boundary flux :math:`q = \\sigma (T^4 - T_{ext}^4)` (Brookshaw 1994, section 5)."""
    T = check_temperature(T)
    sigma = _check_scalar(sigma, "sigma", allow_zero=False)
    T_ext = _check_scalar(T_ext, "ambient temperature T_ext")
    return sigma * (T**4 - T_ext**4)


def radiative_flux_dT(T, sigma: float, T_ext: float) -> np.ndarray:
    """:math:`dq/dT = 4 \\sigma T^3`."""
    T = check_temperature(T)
    sigma = _check_scalar(sigma, "sigma", allow_zero=False)
    _check_scalar(T_ext, "ambient temperature T_ext")
    return 4.0 * sigma * T**3


# -- the table of conductivity laws ----------------------------------------------------------

@dataclass(frozen=True)
class ConductivityLaw:
    """A conductivity law bound to its parameters: :math:`k(T)`, :math:`dk/dT`, and whether
    :math:`k` is independent of :math:`T` (then solvers assemble their operator once)."""

    k: Callable[[np.ndarray], np.ndarray]
    k_dT: Callable[[np.ndarray], np.ndarray]
    constant: bool


def _constant_law(p: Mapping[str, float]) -> ConductivityLaw:
    k = _check_scalar(p["k"], "conductivity k", allow_zero=False)
    return ConductivityLaw(partial(constant_conductivity, k=k),
                           partial(constant_conductivity_dT, k=k), True)


def _power_law(p: Mapping[str, float]) -> ConductivityLaw:
    k0, n, rho = p["k0"], p["n"], p["rho"]
    return ConductivityLaw(partial(power_law_conductivity, k0=k0, a=n, rho=rho, b=0.0),
                           partial(power_law_conductivity_dT, k0=k0, a=n, rho=rho, b=0.0),
                           n == 0)


def _kramers_law(p: Mapping[str, float]) -> ConductivityLaw:
    rho, sigma, kappa0 = p["rho"], p["sigma"], p["kappa0"]
    return ConductivityLaw(partial(kramers_conductivity, rho=rho, sigma=sigma, kappa0=kappa0),
                           partial(kramers_conductivity_dT, rho=rho, sigma=sigma, kappa0=kappa0),
                           False)


#: law name -> (parameter names it reads, builder)
CONDUCTIVITY_LAWS: dict[str, tuple[tuple[str, ...], Callable[[Mapping], ConductivityLaw]]] = {
    "constant": (("k",), _constant_law),
    "power-law": (("k0", "n", "rho"), _power_law),
    "kramers": (("rho", "sigma", "kappa0"), _kramers_law),
}


def conductivity_law(name: str, params: Mapping[str, float]) -> ConductivityLaw:
    """The conductivity law ``name`` with its parameters read from ``params``.

    >>> law = conductivity_law("kramers", {"rho": 1.0, "sigma": 3.0, "kappa0": 16.0})
    >>> float(law.k(np.array([1.0]))[0]), law.constant
    (1.0, False)
    """
    if name not in CONDUCTIVITY_LAWS:
        raise ValueError(f"unknown conductivity law {name!r}; known: "
                         f"{', '.join(CONDUCTIVITY_LAWS)}")
    keys, build = CONDUCTIVITY_LAWS[name]
    missing = [key for key in keys if key not in params]
    if missing:
        raise ValueError(f"conductivity law {name!r} needs parameters {missing}")
    return build(params)
