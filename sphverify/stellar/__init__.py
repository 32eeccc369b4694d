"""Stellar references: Lane-Emden polytropes and the radiative-star structure ODE.

These solvers are the references the SPH radiating star is compared with; they never import
the SPH or grid code. The modules, each with one job:

lane_emden
    Lane-Emden polytropes.
structure
    The material laws and structure equations, as small pure functions.
star
    The radiative star's parameters (:data:`DEFAULT_STAR`), result type and errors.
eddington
    Eddington's standard model, where every continuation starts.
continuation
    Continuations from that model to the requested exponents and to a photospheric surface.
trial, boundary
    Bounded trial integrations and the states they start from.
shooting, collocation
    The two routes to the radiative star.
profile
    Dense and gridded profiles of a solved star.
radiative
    The public entry points :func:`radiative_star` and :func:`solve_radiative_star`.
diagnostics
    Residuals of the structure equations and CGS unit conversions.
"""

from sphverify.stellar.diagnostics import structure_residuals, unit_conversions
from sphverify.stellar.eddington import eddington_beta
from sphverify.stellar.lane_emden import Polytrope, PolytropicStar, lane_emden
from sphverify.stellar.radiative import radiative_star, solve_radiative_star
from sphverify.stellar.star import DEFAULT_STAR, SURFACES, RadiativeStar, StructureError
from sphverify.stellar.star import validate as validate_star
from sphverify.stellar.structure import polytropic_structure

__all__ = [
    "DEFAULT_STAR",
    "SURFACES",
    "Polytrope",
    "PolytropicStar",
    "RadiativeStar",
    "StructureError",
    "eddington_beta",
    "lane_emden",
    "polytropic_structure",
    "radiative_star",
    "solve_radiative_star",
    "structure_residuals",
    "unit_conversions",
    "validate_star",
]
