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

from sphverify.expected import Band, Expectation, register_expectation
from sphverify.scene import Scene, register_scene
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


@register_scene("sph-star", defaults=dict(DEFAULT_STAR, radiating=True),
                description="SPH radiating star relaxed with hydro, gravity and radiative "
                            "diffusion, against the radiative-star ODE")
def build_sph_star(params: Mapping[str, Any]) -> Scene:
    """The radiative star of ``radiative-star``'s parameters (zero surface) as a relaxed SPH
    particle set; resolution is the particle count. ``radiating = false`` drops the thermal
    terms (diffusion, generation and the surface loss, which a radiating equilibrium needs
    together): the hydrostatic figure at fixed entropy, started at the
    ODE's temperature (the first stage of the radiating star's relaxation)."""
    validate_star(params)
    radiating = bool(params["radiating"])
    return Scene(
        name="sph-star", kind="sph-star", params=params,
        terms=("hydro", "gravity", "damping")
        + (("radiative-diffusion", "energy-generation", "radiative-boundary") if radiating
           else ()),
        t_end=math.inf, exact=StarReference(params), methods=("sph",),
        inner_radius=0.5 * float(params["R"]), reference=None, field="T",
        description=(f"SPH radiating star, nu = {params['nu']:g}" if radiating else
                     "SPH hydrostatic star at fixed entropy (no thermal terms)"),
    )


@register_expectation("sph-star")
def sph_star_expected(scene: Scene) -> Expectation:
    # the band judges the paper's claim, the inner half of the radius, in a norm: the
    # relative L2 error of T over the particles inside R/2 (within 5 %, the paper's
    # "within 5 %" profile band as a norm). The scene's default is the balanced star (grey
    # layer, split path: docs/notes/star-balance.md); at 1000 particles it measures 5.4 %
    # (T) and 4.3 % (rho), L_sph/L_ode 0.82: a miss, reported as one. The hydrostatic path
    # the paper's figures show (thermal = explicit, balance not required) measured 3.6e-2 ...
    # 1.8e-2 at 515 ... 3053 particles; it is the star section's sweep
    # (sphverify/report/star.py)
    return Expectation(
        bands={"sph": Band(order=None, max_error=0.05, norm="l2_inner",
                           reason="T inside R/2, the region the paper says equal masses "
                                  "model (within 5 %); the envelope is unresolved, so no "
                                  "order is claimed")},
        resolutions=(1000,), quick_resolutions=(1000,))
