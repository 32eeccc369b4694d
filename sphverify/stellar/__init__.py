"""Stellar references: Lane-Emden polytropes and the radiative-star structure ODE.

These solvers are the references the SPH radiating star is compared with; they never import
the SPH or grid code.
"""

from sphverify.stellar.lane_emden import Polytrope, PolytropicStar, lane_emden
from sphverify.stellar.radiative import (
    DEFAULT_STAR,
    SURFACES,
    RadiativeStar,
    StructureError,
    eddington_beta,
    radiative_star,
    structure_residuals,
    unit_conversions,
)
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
    "structure_residuals",
    "unit_conversions",
]
