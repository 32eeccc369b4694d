"""Brookshaw's 1D bar (1994, section 4): steady conduction with a uniform source."""

from __future__ import annotations

import math

from sphverify.exact.bar import bar_steady
from sphverify.expected import Band, Expectation, register_expectation
from sphverify.scene import Scene, positive, register_scene

_LATTICE = Band(order=2.0, tol=0.2, max_error=1e-3, norm="l2",
                reason="second-order consistent on a lattice; the mirror kink in T'' "
                       "near the walls is an O(h^2) global error")
_DISORDERED = Band(order=None, max_error=0.05, norm="l2", from_resolution=50,
                   reason="Brookshaw's operator is not consistent on disordered particles; "
                          "the paper's claim is only that the error stays small, from its "
                          "own about 50 particles on: the bound holds at every N >= 50")


def _sph_band(options) -> Band:
    return _LATTICE if options.get("placement", "uniform") == "uniform" else _DISORDERED


def _sph_resolutions(options):
    # marching costs steps ~ n^2: its sweep stops one refinement earlier
    if options.get("integrator", "steady") == "steady":
        return (25, 50, 100, 200, 400), (25, 50, 100)
    return (25, 50, 100, 200), (25, 50)


@register_scene("bar-steady", {"S": 1.0})
def bar_steady_scene(params) -> Scene:
    """Steady heat flow in a bar, T'' = -S, T(0) = T(1) = 0 (Brookshaw 1994)."""
    positive(params, "S")
    S = params["S"]
    return Scene(
        name="bar-steady", kind="bar", params=params,
        terms=("conduction", "source", "dirichlet-mirror"), t_end=math.inf,
        exact=lambda x, t: bar_steady(x, S), methods=("sph", "exact"),
        description="Brookshaw's bar: T'' = -S on [0, 1], T(0) = T(1) = 0, exact S x(1-x)/2",
    )


@register_expectation("bar-steady")
def bar_steady_expected(scene: Scene) -> Expectation:
    return Expectation(bands={"sph": _sph_band}, resolutions=(25, 50, 100, 200, 400),
                       quick_resolutions=(25, 50, 100),
                       method_resolutions={"sph": _sph_resolutions})
