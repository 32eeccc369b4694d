"""The ``ode`` method: Lane-Emden and radiative-star scenes solved by the stellar integrators.

``resolution`` is the integrator's tolerance exponent, :math:`\\mathrm{rtol} = 10^{-k}` for
resolution :math:`k` (2 to 13 for Lane-Emden and the shooting route, 3 to 9 for the collocation
route); the output is always :data:`N_POINTS` cell-centred radii with shell volumes as weights.
The error therefore falls with ``resolution`` roughly as :math:`10^{-k}`, not as a power of
it: the scenes' bands cap the finest error and set no order.
"""

from __future__ import annotations

import math
import time

import numpy as np

from sphverify.methods import register_method
from sphverify.methods.options import Option, OptionTable
from sphverify.scene import Scene
from sphverify.solution import Cost, Solution
from sphverify.stellar import radiative_star
from sphverify.stellar.lane_emden import lane_emden

__all__ = ["solve_ode", "N_POINTS", "tolerance", "cell_centres"]

N_POINTS = 256
LAW_KEYS = ("G", "mu", "gas_constant", "sigma", "kappa0", "a", "b", "lam", "nu", "a_rad")


def tolerance(resolution: int, lowest: int = 13, highest: int = 2) -> float:
    """Relative tolerance :math:`10^{-\\mathrm{resolution}}` within ``[highest, lowest]``."""
    if not (highest <= resolution <= lowest):
        raise ValueError(f"ode: resolution (tolerance exponent) must lie in [{highest}, "
                         f"{lowest}], got {resolution!r}")
    return 10.0 ** -resolution


def cell_centres(extent: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` cell-centred radii on ``[0, extent]`` and their shell volumes."""
    edges = np.linspace(0.0, extent, n + 1)
    return 0.5 * (edges[1:] + edges[:-1]), 4.0 * np.pi / 3.0 * np.diff(edges**3)


def _lane_emden(scene: Scene, resolution: int, options):
    rtol = tolerance(resolution)
    poly = lane_emden(scene.params["n"], rtol=rtol, xi_max=scene.params["xi_max"])
    xi, weights = cell_centres(poly.xi_max, N_POINTS)
    fields = {"theta": poly.theta(xi), "dtheta": poly.dtheta(xi)}
    meta = {"rtol": rtol, "xi1": poly.xi1, "mass_constant": poly.mass_constant,
            "central_condensation": poly.central_condensation}
    return xi, weights, fields, poly.nfev, meta


def _radiative_star(scene: Scene, resolution: int, options):
    p = scene.params
    route = options["route"]
    rtol = tolerance(resolution, *((13, 2) if route == "shooting" else (9, 3)))
    star = radiative_star(p["M"], p["R"], route=route, rtol=rtol,
                          surface=p["surface"], **{key: p[key] for key in LAW_KEYS})
    r, weights = cell_centres(p["R"], N_POINTS)
    fields = dict(star.profile(r))
    meta = {"rtol": rtol, "route": route, "P_c": star.P_c, "T_c": star.T_c,
            "L_s": star.L_s, "eps0": star.eps0, "radiative_throughout":
            star.radiative_throughout, "convective_core": star.convective_core,
            "max_grad_rad": float(np.max(star.grad_rad))}
    return r, weights, fields, star.nfev, meta


_KINDS = {"lane-emden": _lane_emden, "radiative-star": _radiative_star}


#: the radiative star's two routes: shooting from both ends, or scipy's collocation
_ROUTE = Option("route", "shooting", "the eigenvalue problem's route: shooting from both ends "
                "| bvp (scipy's collocation, the zero surface only)",
                choices=("shooting", "bvp"))


def _table(scene: Scene) -> OptionTable:
    return OptionTable((_ROUTE,) if scene.kind == "radiative-star" else ())


def _check(scene: Scene, options: dict) -> dict:
    if options.get("route") == "bvp" and scene.params["surface"] == "photosphere":
        raise ValueError("surface 'photosphere' needs route 'shooting' (the collocation "
                         "route offers the zero surface only), got 'bvp'")
    return options


@register_method("ode", table=_table, check=_check,
                 resolution="tolerance exponent k (rtol = 10^-k)")
def solve_ode(scene: Scene, resolution: int, options) -> Solution:
    """Solve a ``lane-emden`` or ``radiative-star`` scene with integrator tolerance
    :math:`10^{-\\mathrm{resolution}}`.

    Returns a steady :class:`~sphverify.solution.Solution` on :data:`N_POINTS` cell-centred
    radii (``xi`` for Lane-Emden) with shell volumes as weights; ``cost.steps`` counts
    right-hand-side evaluations.
    """
    if scene.kind not in _KINDS:
        raise ValueError(f"ode: cannot solve scenes of kind {scene.kind!r}; "
                         f"kinds: {', '.join(_KINDS)}")
    start = time.perf_counter()
    x, weights, fields, nfev, meta = _KINDS[scene.kind](scene, resolution, options)
    return Solution(scene=scene.name, method="ode", resolution=resolution,
                    params=dict(scene.params), x=x, fields=fields, weights=weights, t=math.inf,
                    cost=Cost(wall_s=time.perf_counter() - start, steps=int(nfev),
                              dof=int(x.size)),
                    meta=meta)
