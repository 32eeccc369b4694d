"""SPH-only checks of Brookshaw's (1994) radiative free-surface term (section 5).

- ``surface-flux-slab``: a uniform-T flat lattice surface radiates :math:`\\sigma T^4` per unit
  area; resolution is :math:`10\\,h/\\Delta` (the lattice-quadrature error of the continuum
  calibration against h/spacing).
- ``surface-luminosity-ball``: a uniform-T ball radiates :math:`4\\pi R^2\\sigma T^4`;
  resolution is particles per radius (:math:`N \\approx 4\\pi n^3/3`; n = 9.46 is the paper's
  3544 particles).
- ``surface-contact``: false surface detections at a 10:1 density contact; resolution is lattice
  sites per side of the periodic box. The field is the fraction of contact particles not
  detected (exact: 1), so its relative error is the false-positive fraction.

The checked quantity is a scalar, stored as a one-point field whose exact value is 1 so the
ordinary relative norms apply; the contact's counts are in ``Solution.meta`` (see
:mod:`sphverify.methods.sph`). The kernel, h/spacing, surface form, placement and
calibration are the SPH method's options.
"""

from __future__ import annotations

import math

import numpy as np

from sphverify.expected import Band, Expectation, register_expectation
from sphverify.scene import Scene, positive, register_scene


def _one(x, t):
    return np.ones(np.shape(x))


@register_scene("surface-flux-slab", defaults={"dim": 1})
def surface_flux_slab_scene(params) -> Scene:
    """Uniform-T flat lattice surface: flux / (sigma T^4) against h/spacing."""
    if params["dim"] not in (1, 2, 3):
        raise ValueError(f"parameter 'dim' must be 1, 2 or 3, got {params['dim']!r}")
    return Scene(
        name="surface-flux-slab", kind="surface-slab", params=params, terms=("surface",),
        t_end=math.inf, exact=_one, methods=("sph",), field="flux_ratio",
        description=f"flat lattice surface, {params['dim']}D: flux / sigma T^4",
    )


@register_expectation("surface-flux-slab")
def surface_flux_slab_expected(scene: Scene) -> Expectation:
    return Expectation(
        bands={"sph": Band(None, 0.0, 0.02, "l2",
                           "the continuum calibration is exact; what is left is the lattice "
                           "quadrature error of the sums, fixed by h/spacing (it does not shrink "
                           "with depth): within 2% at and above the kernel's default h/spacing")},
        # h/spacing 1.2 to 2.5: every kernel's default (gaussian 1.2, cubic and Wendland C2
        # 1.5, Wendland C4 1.8) and beyond
        resolutions=(12, 15, 18, 20, 25), quick_resolutions=(15, 20))


_CURVED = Band(None, 0.0, 0.03, "l2",
               "curvature factor removes the O(h/R) bias; what is left is the lattice "
               "roughness of a cut cubic lattice, about 1% and not monotone in n")
_FLAT = Band(1.0, 0.3, 0.05, "l2",
             "the flat calibration misses the curvature of the layer: a continuum "
             "bias of -0.43 h/R (cubic), first order in 1/n")


def _ball_band(options) -> Band:
    return _FLAT if options.get("curvature") == "none" else _CURVED


@register_scene("surface-luminosity-ball", defaults={"R": 1.0, "T": 1.0, "sigma": 1.0})
def surface_luminosity_ball_scene(params) -> Scene:
    """Uniform-T ball: L / (4 pi R^2 sigma T^4) against particles per radius."""
    positive(params, "R", "T", "sigma")
    return Scene(
        name="surface-luminosity-ball", kind="surface-ball", params=params, terms=("surface",),
        t_end=math.inf, exact=_one, methods=("sph",), field="luminosity_ratio",
        description="uniform ball: L / 4 pi R^2 sigma T^4",
    )


@register_expectation("surface-luminosity-ball")
def surface_luminosity_ball_expected(scene: Scene) -> Expectation:
    return Expectation(bands={"sph": _ball_band}, resolutions=(6, 8, 10, 12, 16),
                       quick_resolutions=(6, 8, 10))


@register_scene("surface-contact", defaults={"ratio": 10.0})
def surface_contact_scene(params) -> Scene:
    """10:1 density contact: false surface detections of the paper's vectors and of the
    renormalisation-eigenvalue detector; its recall on a ball's true surface."""
    positive(params, "ratio")
    return Scene(
        name="surface-contact", kind="surface-contact", params=params, terms=("surface",),
        t_end=math.inf, exact=_one, methods=("sph",), field="clean_fraction",
        description="10:1 mass contact in a periodic lattice: the fraction of particles "
                    "not detected as surface (1 - false positives / N)",
    )


@register_expectation("surface-contact")
def surface_contact_expected(scene: Scene) -> Expectation:
    return Expectation(
        bands={"sph": Band(None, 0.0, 0.0, "l2",
                           "the eigenvalue detector with number-density volumes sees a full "
                           "neighbourhood at a mass contact: no false positives at all")},
        resolutions=(12, 16, 20), quick_resolutions=(12, 16))
