"""Stellar reference scenes: Lane-Emden polytropes and the radiative star (Brookshaw 1994, figures 4 and 5)."""

from __future__ import annotations

import math
from typing import Any, Mapping

from sphverify.expected import Band, Expectation, register_expectation
from sphverify.scene import Scene, choice, positive, register_scene
from sphverify.stellar import DEFAULT_STAR, SURFACES, validate_star
from sphverify.stellar.lane_emden import CLOSED_FORM_INDICES, closed_form

#: resolution k means integrator rtol = 10^-k (see sphverify.methods.ode)
LE_RESOLUTIONS = (4, 6, 8, 10, 12)
LE_QUICK = (4, 8, 12)
#: the reference run for n without a closed form: the tightest tolerance, beyond the sweep
LE_REFERENCE = 13


@register_scene("lane-emden", defaults={"n": 1.5, "xi_max": 100.0},
                description="Lane-Emden polytrope of index n (theta on [0, xi1])")
def build_lane_emden(params: Mapping[str, Any]) -> Scene:
    """Lane-Emden polytrope of index n; ``xi_max`` is the extent used only for n = 5."""
    n = params["n"]
    if not (0.0 <= n <= 5.0) or not math.isfinite(n):
        raise ValueError(f"parameter 'n' must lie in [0, 5], got {n!r}")
    positive(params, "xi_max")
    exact = None
    methods: tuple[str, ...] = ("ode",)
    extent = None
    if n in CLOSED_FORM_INDICES:
        theta, _ = closed_form(n)
        # the exact method samples theta where the ode method does: [0, xi1], or [0, xi_max]
        extent = {0.0: math.sqrt(6.0), 1.0: math.pi}.get(float(n), params["xi_max"])
        exact = lambda x, t, theta=theta: theta(x)  # noqa: E731 - steady: t is unused
        methods = ("ode", "exact")
    return Scene(
        name="lane-emden", kind="lane-emden", params=params, terms=("gravity", "polytrope"),
        t_end=math.inf, exact=exact, methods=methods,
        reference=None if exact is not None else "ode", field="theta", extent=extent,
        reference_resolution=LE_REFERENCE,
        description=f"Lane-Emden polytrope n = {n:g}",
    )


@register_expectation("lane-emden")
def lane_emden_expected(scene: Scene) -> Expectation:
    bands = {"ode": Band(order=None, max_error=1e-10, norm="linf",
                         reason="resolution is the tolerance exponent; at rtol = 1e-13 the "
                                "global error of DOP853 is a few times 1e-13")}
    if "exact" in scene.methods:
        bands["exact"] = Band(order=None, max_error=1e-14, norm="linf",
                              reason="the closed form sampled against itself")
    return Expectation(bands=bands, resolutions=LE_RESOLUTIONS, quick_resolutions=LE_QUICK)


def _star_resolutions(options):
    # resolution is the tolerance exponent; the collocation route reaches 1e-9 at most
    if options.get("route", "shooting") == "shooting":
        return (4, 6, 8, 10, 12), (4, 8, 12)
    return (4, 5, 6, 7, 8), (4, 6, 8)


@register_scene("radiative-star", defaults={**DEFAULT_STAR, "surface": "zero"},
                description="Radiative star: ideal gas, Kramers opacity, eps0 rho^lam T^nu")
def build_radiative_star(params: Mapping[str, Any]) -> Scene:
    """Radiative star in units G = M = R = 1 solved as a two-point eigenvalue problem; how
    (shooting or collocation) is the ``ode`` method's option ``route``."""
    choice(params, "surface", SURFACES)
    validate_star(params)
    return Scene(
        name="radiative-star", kind="radiative-star", params=params,
        terms=("gravity", "radiative-diffusion", "energy-generation"), t_end=math.inf,
        exact=None, methods=("ode",), reference="ode", field="T",
        # the reference, shooting at rtol 1e-13: a step beyond either route's finest, and for
        # the collocation route an independent solution
        reference_resolution=13,
        description=f"radiative star, nu = {params['nu']:g}, {params['surface']} surface",
    )


@register_expectation("radiative-star")
def radiative_star_expected(scene: Scene) -> Expectation:
    return Expectation(
        bands={"ode": Band(order=None, max_error=1e-6, norm="l2",
                           reason="resolution is the tolerance exponent; the two routes "
                                  "agree to 1e-10, so 1e-6 leaves room for the coarse "
                                  "tolerances")},
        method_resolutions={"ode": _star_resolutions})
