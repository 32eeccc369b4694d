"""A free-surface detector that is not fooled by density contacts (Marrone et al. 2010).

Both of Brookshaw's (1994) surface vectors are non-zero at an internal density contact whenever
the volumes :math:`V_j = m_j/\\rho_j` come from a smoothed summation density (Brookshaw 1994,
end of the free-surface section). The detector of Marrone et al. (2010) instead compares the
smallest eigenvalue :math:`\\lambda_i` of the renormalisation matrix
:math:`B_i = \\sum_j V_j (\\mathbf r_j - \\mathbf r_i)\\otimes\\nabla_i W_{ij}`, taken with the
number-density volumes :math:`V_j = 1/\\sum_k W_{jk}`, with :data:`DETECTION_EIGENVALUE`:
:math:`\\lambda_i` is 1 wherever the neighbourhood is full, whatever the particle masses, and
about 1/2 at a free surface. Brookshaw's vectors remain available as detectors, with the
continuum half-space profile of :math:`|\\mathbf n|` one particle spacing deep as threshold.
"""

from __future__ import annotations

import numpy as np

from sphverify.sph.kernels import DEFAULT_KERNEL
from sphverify.sph.neighbours import NeighbourList, neighbours_for
from sphverify.sph.surface.calibration import half_space_profile
from sphverify.sph.surface.renormalisation import (number_density_volume,
                                                   renormalisation_eigenvalue)
from sphverify.sph.surface.vectors import form_id, surface_vector
from sphverify.sph.validate import as_particle_field

__all__ = ["DETECTION_EIGENVALUE", "detect_surface", "detection_threshold"]

#: Marrone et al. (2010) call a particle a surface particle below this eigenvalue; the half-space
#: profile of lambda (report, tests) puts it at about one particle spacing of depth
DETECTION_EIGENVALUE = 0.75


def detection_threshold(kernel: str, dim: int, form: str, depth: float) -> float:
    """The continuum :math:`|\\mathbf n|` at ``depth`` (units of h) below a flat surface: the
    threshold above which a particle is called a surface particle by Brookshaw's vectors."""
    return half_space_profile(kernel, dim, form, depth)


def detect_surface(x, h, *, volume=None, method: str = "eigenvalue", kernel: str = DEFAULT_KERNEL,
                   spacing: float | np.ndarray | None = None,
                   neighbours: NeighbourList | None = None) -> np.ndarray:
    """Boolean mask of free-surface particles.

    Parameters
    ----------
    method : ``"eigenvalue"``: :math:`\\lambda_i <` :data:`DETECTION_EIGENVALUE` with
        number-density volumes (Marrone et al. 2010; volumes ignored); ``"first-moment"`` or
        ``"colour-gradient"``: Brookshaw's :math:`|\\mathbf n_i|` above the flat-surface
        profile at one particle spacing of depth (:func:`detection_threshold`), with the given
        volumes.
    spacing : particle spacing (scalar or per particle) for the vector thresholds; default
        :math:`V_i^{1/d}`.
    """
    x, h, kern, neighbours = neighbours_for(x, h, kernel, neighbours)
    n, dim = x.shape
    if method == "eigenvalue":
        vol = number_density_volume(x, h, kernel=kern.name, neighbours=neighbours)
        lam = renormalisation_eigenvalue(x, vol, h, kernel=kern.name, neighbours=neighbours)
        return lam < DETECTION_EIGENVALUE
    form_id(method)
    if volume is None:
        raise ValueError(f"method {method!r} needs the particle volumes")
    volume = as_particle_field("volume V", volume, n, positive=True)
    size = np.linalg.norm(surface_vector(x, volume, h, form=method, kernel=kern.name,
                                         neighbours=neighbours), axis=1)
    spacing = volume ** (1.0 / dim) if spacing is None else np.broadcast_to(spacing, (n,))
    depth = np.asarray(spacing) / h
    thresholds = np.array([detection_threshold(kern.name, dim, method, float(z))
                           for z in np.round(depth, 12)]) if np.ptp(depth) > 0 else \
        np.full(n, detection_threshold(kern.name, dim, method, float(depth[0])))
    return size > thresholds
