"""The radiating star's equilibrium figures (Brookshaw 1994: a *radiating equilibrium
figure* radiates what it generates), from a run's ``meta``, and the requirement that judges
them beside the profile band.

>>> meta = {"luminosity": 0.26, "generation": 0.996, "luminosity_ode": 1.0}
>>> round(thermal_balance(meta), 3), round(luminosity_error(meta), 2)
(-0.739, -0.74)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

__all__ = ["thermal_balance", "luminosity_error", "Requirement", "STAR_EQUILIBRIUM",
           "check_requirements"]


def thermal_balance(meta: Mapping[str, Any]) -> float:
    """:math:`L_\\mathrm{surface} / \\int\\varepsilon\\,dm - 1` of the stopped star (NaN for
    a star without thermal terms, which radiates nothing)."""
    if meta.get("luminosity") is None:
        return math.nan
    return float(meta["luminosity"]) / float(meta["generation"]) - 1.0


def luminosity_error(meta: Mapping[str, Any]) -> float:
    """:math:`L_\\mathrm{SPH} / L_\\mathrm{ODE} - 1`: the surface luminosity against the ODE
    star's, whose L the eigenvalue fixes (NaN for a star without thermal terms)."""
    if meta.get("luminosity") is None:
        return math.nan
    return float(meta["luminosity"]) / float(meta["luminosity_ode"]) - 1.0


@dataclass(frozen=True)
class Requirement:
    """A figure of a run's ``meta`` that must lie within ``bound`` in magnitude, beside its
    band (a star that meets its profile band while radiating a quarter of what it generates
    is not the paper's star)."""

    name: str
    figure: Callable[[Mapping[str, Any]], float]
    bound: float
    reason: str


#: the radiating equilibrium figure: it radiates what it generates (balance 1 %, the stop's
#: own tolerance when thermal balance is asked) and so the ODE's luminosity (5 %, the
#: profile band's tolerance)
STAR_EQUILIBRIUM = (
    Requirement("balance", thermal_balance, 0.01,
                "a radiating equilibrium figure radiates what it generates"),
    Requirement("L_sph/L_ode - 1", luminosity_error, 0.05,
                "the ODE star's luminosity, fixed by its eigenvalue"),
)


def check_requirements(requirements, meta: Mapping[str, Any]) -> list[str]:
    """The requirements ``meta`` misses, each in words (empty: all met)."""
    missed = []
    for req in requirements:
        value = req.figure(meta)
        if not (math.isfinite(value) and abs(value) <= req.bound):
            missed.append(f"{req.name} {value:+.3f} outside ±{req.bound:g} ({req.reason})")
    return missed
