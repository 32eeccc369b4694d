"""Heat-diffusion scenes for the grid references: Robin and radiative slabs and spheres, a
Kramers-opacity sphere, Zel'dovich heat waves and lumped radiative cooling.

Units are dimensionless (:math:`\\rho = c_v = k = \\sigma = 1` by default), so a slab or sphere
of size 1 has a diffusion time of order 1. Every scene has ``L`` (slab, planar) or ``R``
(sphere, spherical, lumped) for :func:`sphverify.methods.exact.sample_points`.

A scene states physics only: how the grid methods march in time (scheme, step grading and
count) are their options, :func:`sphverify.methods.grid.time_options`. The cooling scenes
march with the three-stage SDIRK on graded steps whose number follows the resolution, so the
time error stays a fixed fraction (1-8 %) of the spatial error at every resolution; each run
records its estimate. The Zel'dovich and lumped scenes keep Crank-Nicolson with fixed steps
(``tests/test_grid_convergence.py`` measures the time orders).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import Callable

import numpy as np

from sphverify.exact.eigen import slab_robin, sphere_robin
from sphverify.exact.lumped import lumped_temperature
from sphverify.exact.zeldovich import front_radius, zeldovich_temperature
from sphverify.expected import Band, Expectation, register_expectation
from sphverify.scene import Scene, choice, non_negative, positive, register_scene

GRID_METHODS = ("fipy", "fipy-naive", "skfem", "skfem-p2")

RESOLUTIONS = (8, 16, 32, 64)
QUICK = (8, 16, 32)

_COMMON = {
    "rho": 1.0, "c_v": 1.0, "T0": 1.0, "T_ext": 0.1,
}


def _validate(params, size_key: str) -> None:
    positive(params, size_key, "rho", "c_v", "t_end")
    if "k" in params:
        positive(params, "k")
    non_negative(params, "T0", "T_ext")
    if "H" in params:
        non_negative(params, "H")
    if "sigma" in params:
        positive(params, "sigma")


def _bands(fipy_naive_reason: str, finest: dict) -> dict:
    """Expected spatial orders (relative L2) of the four grid methods and finest-error caps."""
    return {
        "fipy": Band(2.0, 0.2, finest["fipy"], "l2",
                     "cell-centred FV with a linearly extrapolated boundary face: O(dr^2)"),
        "fipy-naive": Band(1.0, 0.2, finest["fipy-naive"], "l2", fipy_naive_reason),
        "skfem": Band(2.0, 0.2, finest["skfem"], "l2", "P1 Galerkin: L2 error O(h^2)"),
        "skfem-p2": Band(3.0, 0.3, finest["skfem-p2"], "l2", "P2 Galerkin: L2 error O(h^3)"),
        "exact": Band(None, 0.0, 1e-12, "l2", "the closed form itself"),
    }


#: the quick report's parameter overrides: none, since the time steps follow the resolution
#: (SDIRK3, time error a small fraction of the spatial error at every n) and the pinned
#: references apply only at the scenes' own parameters; the quick verdicts are then real
QUICK_PARAMS: dict = {}

#: SPH on the surface scenes: particles across the slab, or per radius of the sphere
SPH_SLAB_RESOLUTIONS = ((25, 50, 100, 200), (25, 50, 100))
SPH_SPHERE_RESOLUTIONS = ((6, 8, 10, 12), (6, 8, 10))
_SPH_SLAB_REASON = ("the surface term spreads the boundary flux over a layer about h deep: "
                    "an O(h) error, first order")
_SPH_SPHERE_REASON = ("first order, as for the slab: the surface term cools the layer about "
                      "h deep with the law at its own temperature, an O(h) error; on the "
                      "lattice cut to a ball the sweep stalls (docs/notes/"
                      "sphere-convergence.md; flux_at = surface removes the layer's error)")


#: SPH with the boundary law at the extrapolated surface temperature (option flux_at)
_SLAB_AT_SURFACE = Band(None, 0.0, 2e-3, "l2",
                        "the layer's first-order over-cooling is gone; what is left is the 1D "
                        "lattice sum of Brookshaw's operator, k (1 - 1.23%) at h = 1.5 "
                        "spacings: a floor of 1.24e-3 that does not shrink at fixed h/spacing")
#: ... and with Brookshaw's operator renormalised by its second moment (option operator)
_SLAB_RENORMALISED = Band(1.0, 0.2, 3e-4, "l2",
                          "the lattice sum is removed where the neighbourhood is full and the "
                          "layer's over-cooling by the law at T_s: what is left is the surface "
                          "term's spreading of the flux over a layer about h deep, an O(h) "
                          "error, first order (docs/notes/renormalised-operator.md)")
_SPHERE_AT_SURFACE = Band(1.5, 0.5, 1e-2, "l2",
                          "the layer's first-order over-cooling is gone (measured order "
                          "1.5-1.6 over 6..16 per radius) until the cut lattice's surface "
                          "layer floors it near 1.3-2e-3 (the operator's lattice sum, k (1 + "
                          "1.01%), is a small part of it: removed, the floor drops by only "
                          "0.2-0.5e-3; docs/notes/renormalised-operator.md)")
_NAIVE = ("FiPy's face value at the boundary is the boundary cell's value, half a cell "
          "inside: an O(dr) error in the boundary flux, first order")
_NO_CLOSED_FORM = ("no closed form: the reference is skfem-p2 at the finest resolution; "
                   "fipy and skfem agree within the GCI of the finer")
#: finest-error caps of the grid methods on the constant-k surface scenes
_FINEST = {"fipy": 1e-4, "fipy-naive": 1e-2, "skfem": 1e-4, "skfem-p2": 1e-5}


@dataclass(frozen=True)
class CoolingCase:
    """One cooling slab or sphere: its defaults, kind, boundary term, closed form (or the
    reference method), grid finest-error caps and SPH band."""

    name: str
    defaults: dict
    kind: str
    boundary: str
    exact: Callable | None
    finest: dict
    sph_cap: float
    description: Callable[[dict], str]
    resolutions: tuple[int, ...] = RESOLUTIONS
    quick_resolutions: tuple[int, ...] = QUICK

    @property
    def size_key(self) -> str:
        return "L" if self.kind == "slab" else "R"

    def build(self, params) -> Scene:
        _validate(params, self.size_key)
        if "kappa0" in params:
            positive(params, "kappa0")
            choice(params, "conductivity", ("kramers",))
            # k = 16 sigma T^3 / (3 kappa rho) with kappa ~ T^-3.5 vanishes as T^6.5: a body
            # at T = 0 conducts nothing, and its heating from outside is a degenerate front
            positive(params, "T0")
        exact = None
        if self.exact is not None:
            exact = partial(self.exact, **{self.size_key: params[self.size_key]},
                            k=params["k"], rho=params["rho"], c_v=params["c_v"],
                            H=params["H"], T0=params["T0"], T_ext=params["T_ext"])
        return Scene(
            name=self.name, kind=self.kind, params=params, terms=("conduction", self.boundary),
            t_end=params["t_end"], exact=None if exact is None else (lambda x, t: exact(x, t)),
            methods=GRID_METHODS + (("exact",) if exact is not None else ()) + ("sph",),
            quick_params=QUICK_PARAMS, reference="exact" if exact is not None else "skfem-p2",
            description=self.description(params),
        )

    def expected(self, scene: Scene) -> Expectation:
        """The grid methods' design orders, SPH's first order (the surface layer's O(h)),
        or the lattice floor with the law at the surface temperature (option flux_at)."""
        brookshaw = (Band(1.0, 0.2, self.sph_cap, "l2", _SPH_SLAB_REASON) if self.kind == "slab"
                     else Band(1.0, 0.2, self.sph_cap, "l2", _SPH_SPHERE_REASON))
        at_surface = _SLAB_AT_SURFACE if self.kind == "slab" else _SPHERE_AT_SURFACE

        def sph(options):
            if options.get("flux_at") != "surface":
                return brookshaw
            if self.kind == "slab" and options.get("operator") == "renormalised":
                return _SLAB_RENORMALISED
            # the sphere's floor is its cut surface layer's, renormalised or not
            return at_surface

        return Expectation(
            bands={**_bands(_NAIVE, self.finest), "sph": sph},
            resolutions=self.resolutions, quick_resolutions=self.quick_resolutions,
            method_resolutions={"sph": SPH_SLAB_RESOLUTIONS if self.kind == "slab"
                                else SPH_SPHERE_RESOLUTIONS})


_ROBIN = {**_COMMON, "k": 1.0, "H": 2.0}
_RADIATIVE = {**_COMMON, "k": 1.0, "sigma": 1.0}

COOLING_CASES = (
    CoolingCase("slab-robin", {**_ROBIN, "L": 1.0, "t_end": 0.2}, "slab", "robin-boundary",
                slab_robin, _FINEST, 3.5e-3,
                lambda p: f"slab, Bi = {p['H'] * p['L'] / p['k']:g}, Robin cooling"),
    CoolingCase("sphere-robin", {**_ROBIN, "R": 1.0, "t_end": 0.1}, "sphere", "robin-boundary",
                sphere_robin, _FINEST, 4.5e-2,
                lambda p: f"sphere, Bi = {p['H'] * p['R'] / p['k']:g}, Robin cooling"),
    CoolingCase("slab-radiative", {**_RADIATIVE, "L": 1.0, "t_end": 0.2}, "slab",
                "radiative-boundary", None, _FINEST, 1.5e-3,
                lambda p: "slab cooling by black-body radiation; " + _NO_CLOSED_FORM),
    CoolingCase("sphere-radiative", {**_RADIATIVE, "R": 1.0, "t_end": 0.1}, "sphere",
                "radiative-boundary", None, _FINEST, 2e-2,
                lambda p: "sphere cooling by black-body radiation; " + _NO_CLOSED_FORM),
    CoolingCase("sphere-kramers",
                {**_COMMON, "R": 1.0, "sigma": 1.0, "kappa0": 16.0 / 3.0,
                 "T_ext": 0.5, "conductivity": "kramers", "t_end": 0.1},
                "sphere", "radiative-boundary", None,
                {"fipy": 1e-3, "fipy-naive": 3e-2, "skfem": 1e-3, "skfem-p2": 1e-4}, 4.5e-2,
                lambda p: "Kramers-opacity sphere, k ~ T^6.5, radiating; " + _NO_CLOSED_FORM,
                # the surface layer, where k falls to T_s^6.5 = 0.15, is resolved from about
                # 16 cells: below, the error falls slower than the design order (P1 3.2x,
                # P2 5.1x from 8 to 16 cells; docs/grid-time-integration.md)
                resolutions=(16, 32, 64, 128), quick_resolutions=(16, 32, 64)),
)

for _case in COOLING_CASES:
    register_scene(_case.name, _case.defaults,
                   description=_case.description(_case.defaults))(_case.build)
    register_expectation(_case.name)(_case.expected)


# -- Zel'dovich heat waves --------------------------------------------------------------------

_ZELDOVICH = {**_COMMON, "k0": 1.0, "n": 2.5, "Q": 1.0, "conductivity": "power-law"}
_FRONT = ("the front T ~ (r_f - r)^(1/n) is not smooth: the cells at the front carry an "
          "L2 error of h^(1/n + 1/2) = h^0.9 for n = 2.5: order about 0.9, not 2")


def _zeldovich(params, name: str, d: int, size_key: str) -> Scene:
    _validate(params, size_key)
    positive(params, "k0", "Q", "t0")
    non_negative(params, "n")
    if not (params["n"] > 0):
        raise ValueError(f"parameter 'n' must be positive for a heat wave, got {params['n']!r}")
    if not params["t_end"] > params["t0"]:
        raise ValueError(f"t_end={params['t_end']!r} must exceed t0={params['t0']!r}")
    law = dict(Q=params["Q"], k0=params["k0"], n=params["n"], d=d, rho=params["rho"],
               c_v=params["c_v"])
    front = front_radius(params["t_end"], **law)
    if front >= params[size_key]:
        raise ValueError(f"the heat front reaches r_f={front:.3g} by t_end, beyond the domain "
                         f"{size_key}={params[size_key]!r}: enlarge it or end earlier")
    return Scene(
        name=name, kind="planar" if d == 1 else "spherical", params=params,
        terms=("conduction",), t_end=params["t_end"],
        exact=lambda x, t: zeldovich_temperature(x, t, **law),
        methods=GRID_METHODS + ("exact",), reference="exact",
        quick_params=QUICK_PARAMS,
        description=f"Zel'dovich heat wave, k = k0 T^{params['n']:g}, d = {d}, "
                    f"started from the exact profile at t0 = {params['t0']:g}",
    )


def _zeldovich_expected(scene: Scene) -> Expectation:
    band = {m: Band(0.9, 0.25, 3e-2, "l2", _FRONT) for m in GRID_METHODS}
    band["exact"] = Band(None, 0.0, 1e-12, "l2", "the closed form itself")
    return Expectation(bands=band, resolutions=(25, 50, 100, 200), quick_resolutions=(25, 50))


register_expectation("zeldovich-planar")(_zeldovich_expected)
register_expectation("zeldovich-spherical")(_zeldovich_expected)


@register_scene("zeldovich-planar", defaults={
    **_ZELDOVICH, "L": 1.0, "t0": 0.0154, "t_end": 0.348})
def zeldovich_planar_scene(params) -> Scene:
    """Planar Zel'dovich-Barenblatt heat wave (energy Q per unit area released at x = 0)."""
    return _zeldovich(params, "zeldovich-planar", 1, "L")


@register_scene("zeldovich-spherical", defaults={
    **_ZELDOVICH, "R": 1.0, "t0": 0.0123, "t_end": 0.19})
def zeldovich_spherical_scene(params) -> Scene:
    """Spherical Zel'dovich-Barenblatt heat wave (energy Q released at r = 0)."""
    return _zeldovich(params, "zeldovich-spherical", 3, "R")


# -- lumped cooling ---------------------------------------------------------------------------

@register_scene("lumped-cooling", defaults={
    **_COMMON, "R": 1.0, "k": 100.0, "sigma": 1.0, "t_end": 0.5})
def lumped_cooling_scene(params) -> Scene:
    """Sphere at small Biot number radiating, against the lumped Stefan-Boltzmann law."""
    _validate(params, "R")
    law = dict(T0=params["T0"], T_ext=params["T_ext"], sigma=params["sigma"],
               rho=params["rho"], c_v=params["c_v"], R=params["R"])
    if law["T0"] < law["T_ext"]:
        raise ValueError(f"lumped cooling needs T0 >= T_ext, got T0={law['T0']!r}, "
                         f"T_ext={law['T_ext']!r}")
    biot = biot_number(params)
    return Scene(
        name="lumped-cooling", kind="sphere", params=params,
        terms=("conduction", "radiative-boundary"), t_end=params["t_end"],
        exact=lambda x, t: np.full(np.shape(x), lumped_temperature(t, **law)),
        methods=GRID_METHODS + ("exact",), reference="exact",
        quick_params=QUICK_PARAMS,
        description=f"lumped radiative cooling of a sphere at Bi = {biot:.3g}",
    )


@register_expectation("lumped-cooling")
def lumped_cooling_expected(scene: Scene) -> Expectation:
    biot = biot_number(scene.params)
    reason = (f"the lumped law neglects the internal gradient: the grid solution differs "
              f"from it by O(Bi), Bi = {biot:.3g}, not by a discretisation error")
    band = {m: Band(None, 0.0, biot, "l2", reason) for m in GRID_METHODS}
    band["exact"] = Band(None, 0.0, 1e-12, "l2", "the closed form itself")
    return Expectation(bands=band, resolutions=(4, 8, 16), quick_resolutions=(4, 8))


def biot_number(params) -> float:
    """Radiative Biot number :math:`Bi = 4 \\sigma T_0^3 R / k` of the linearised surface law."""
    return 4.0 * params["sigma"] * params["T0"] ** 3 * params["R"] / params["k"]
