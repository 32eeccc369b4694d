"""The SPH radiating star (Brookshaw 1994, figures 4 and 5): the radiative-star ODE's
parameters, solved with moving particles and compared with the ODE profile of the same star.

The reference comes with the scene: :class:`StarReference` solves the structure equations
(:func:`sphverify.stellar.radiative_star`, numba-free) on first use and hands the SPH adapter
the eigenvalue :math:`\\varepsilon_0`, the ODE radius and the profiles m(r), rho(r), T(r), so the
SPH code never imports a reference.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from sphverify.scene import Band, Scene, register_scene
from sphverify.stellar import DEFAULT_STAR, radiative_star, validate_star

__all__ = ["StarReference", "STAR_LAWS"]

#: the material-law parameters the ODE star takes beside M and R
STAR_LAWS = ("G", "mu", "gas_constant", "sigma", "kappa0", "a", "b", "lam", "nu", "a_rad")


class StarReference:
    """The ODE star of the scene's parameters; ``self(x, t)`` is its T at radius ``x``.

    Radii at or beyond the ODE radius get the zero surface's T = 0.
    """

    def __init__(self, params: Mapping[str, Any]):
        self.params = dict(params)
        self._star = None

    @property
    def star(self):
        if self._star is None:
            p = self.params
            self._star = radiative_star(p["M"], p["R"], surface="zero",
                                        **{key: p[key] for key in STAR_LAWS})
        return self._star

    @property
    def eps0(self) -> float:
        return float(self.star.eps0)

    @property
    def luminosity(self) -> float:
        return float(self.star.L_s)

    @property
    def radius(self) -> float:
        return float(self.params["R"])

    def profile(self, r) -> dict[str, np.ndarray]:
        """ODE ``m, P, L, T, rho`` at radii ``r`` (the centre and the exterior clipped)."""
        r = np.asarray(r, dtype=float)
        R = self.radius
        inside = np.clip(r, 1e-9 * R, R * (1.0 - 1e-9))
        out = {key: np.asarray(value, dtype=float).copy()
               for key, value in self.star.profile(inside).items()}
        beyond = r >= R
        for key in ("P", "T", "rho"):
            out[key][beyond] = 0.0
        return out

    def __call__(self, x, t=math.inf):  # steady: t is unused
        return self.profile(np.abs(np.asarray(x, dtype=float)))["T"]


@register_scene("sph-star", defaults=dict(DEFAULT_STAR),
                description="SPH radiating star relaxed with hydro, gravity and radiative "
                            "diffusion, against the radiative-star ODE")
def build_sph_star(params: Mapping[str, Any]) -> Scene:
    """The radiative star of ``radiative-star``'s parameters (zero surface) as a relaxed SPH
    particle set; resolution is the particle count."""
    validate_star(params)
    return Scene(
        name="sph-star", kind="sph-star", params=params,
        terms=("hydro", "gravity", "radiative-diffusion", "energy-generation",
               "radiative-boundary", "damping"),
        t_end=math.inf, exact=StarReference(params), methods=("sph",),
        # the band is the L2 error of T over every particle (the generic norm of the sweep's
        # errors; an inner-half norm, meta's l2_inner, is not one the band machinery offers).
        # It holds for the report's stars (hydrostatic path, eta 1.0: 0.051 at 515 particles,
        # 0.064 at 909) but not for the balanced star (0.56, eta 1.2) nor at 3053 particles
        # (0.23, eta 1.0): the unresolved envelope beyond ~0.55 R dominates it (docs/hydro.md)
        bands={"sph": Band(order=None, max_error=0.1, norm="l2",
                           reason="T over every particle, measured 0.05-0.07 at 500-1000 "
                                  "equal-mass particles on the hydrostatic path (eta 1.0); "
                                  "the envelope is unresolved (the paper: half the radius "
                                  "modelled), so no order is claimed; the inner-half bound "
                                  "is in tests/test_sph_star.py")},
        # one star in the report (460 s at 1000 particles with the thermal solves, 2 shared
        # cores; docs/hydro.md): the
        # sweep over particle number belongs to the star's own report section, not built yet
        resolutions=(1000,), quick_resolutions=(1000,), reference=None, field="T",
        description=f"SPH radiating star, nu = {params['nu']:g}",
    )
