"""The radiative free surface of Brookshaw (1994) and the free-surface detector of Marrone et
al. (2010); every public name of the submodules is importable from here."""

from sphverify.sph.surface.calibration import (DEFAULT_H_FACTOR, ball_luminosity_factor,
                                               calibration_constant, flat_lattice_column,
                                               half_space_profile, lattice_flux,
                                               projected_kernel, second_moment,
                                               surface_function)
from sphverify.sph.surface.cooling import (SURFACE_LAWS, paper_cooling, radiative_cooling,
                                           robin_cooling)
from sphverify.sph.surface.detect import DETECTION_EIGENVALUE, detect_surface, detection_threshold
from sphverify.sph.surface.renormalisation import (number_density_volume,
                                                   renormalisation_eigenvalue,
                                                   renormalisation_matrix)
from sphverify.sph.surface.term import SurfaceSettings, SurfaceTerm
from sphverify.sph.surface.vectors import SURFACE_FORMS, outward_normals, surface_vector

__all__ = [
    "SURFACE_FORMS", "SURFACE_LAWS", "DEFAULT_H_FACTOR", "DETECTION_EIGENVALUE",
    "surface_vector", "outward_normals",
    "projected_kernel", "half_space_profile", "ball_luminosity_factor",
    "flat_lattice_column", "lattice_flux", "second_moment", "calibration_constant",
    "surface_function", "radiative_cooling", "robin_cooling", "paper_cooling",
    "number_density_volume", "renormalisation_matrix", "renormalisation_eigenvalue",
    "detect_surface", "detection_threshold", "SurfaceTerm", "SurfaceSettings",
]
