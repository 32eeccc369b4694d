"""The grid reference methods: ``fipy``, ``fipy-naive``, ``skfem``, ``skfem-p2``.

Each reads a diffusion scene into a :class:`~sphverify.grid.problem.DiffusionProblem` (laws
from :mod:`sphverify.physics`, boundary from the scene's terms) and solves it on
``resolution`` cells or elements with :mod:`sphverify.grid.fipy_solver` or
:mod:`sphverify.grid.skfem_solver`. The time discretisation is the methods' options
(:func:`time_options`: by scene kind, :data:`TIME_OPTIONS`, or by scene,
:data:`SCENE_TIME_OPTIONS`): ``time_scheme``, ``time_grading`` (steps graded as
:math:`t_i = t_{end} (i/N)^g`), ``n_steps`` and ``n_steps_p2`` (the step count of P2, whose
O(h^3) error needs a finer time resolution); a step count of 0 is chosen from the resolution
by :func:`auto_steps`; ``nonlinear_tol`` and ``max_iter`` are Newton's tolerance and
iteration cap per step; ``progress`` a bar over the time steps (display only). Each option
is declared once, :func:`grid_table`. Every run repeats its march with half the steps and
records the estimated time error as ``meta["time_error_l2"]``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from sphverify import physics
from sphverify.grid.fipy_solver import solve_fipy
from sphverify.grid.problem import DiffusionProblem, GridRun, round_off_clipped
from sphverify.grid.skfem_solver import solve_skfem
from sphverify.grid.timestepping import ORDER
from sphverify.methods import register_method
from sphverify.methods.options import Option, OptionTable
from sphverify.scene import Scene
from sphverify.solution import Cost, Solution

__all__ = ["problem_from_scene", "grid_table", "time_options", "TIME_OPTIONS", "SCENE_TIME_OPTIONS",
           "TIME_SCHEMES"]

GRID_KINDS = ("slab", "sphere", "planar", "spherical", "lumped")


def _cold_clipped(law):
    # Finite elements undershoot slightly ahead of a heat front; a temperature a round-off
    # below zero is cold material, so the law is evaluated at max(T, 0) there.
    def clipped(T):
        return law(np.maximum(T, 0.0))

    return clipped


def _boundary_laws(scene: Scene):
    p = scene.params
    if scene.has("robin-boundary"):
        return (lambda T: physics.robin_flux(T, p["H"], p["T_ext"]),
                lambda T: physics.robin_flux_dT(T, p["H"], p["T_ext"]))
    if scene.has("radiative-boundary"):
        return (lambda T: physics.radiative_flux(T, p["sigma"], p["T_ext"]),
                lambda T: physics.radiative_flux_dT(T, p["sigma"], p["T_ext"]))
    return None, None


def _temperature_scale(scene: Scene, initial, extent: float) -> float:
    """The largest temperature the data name: the initial profile's and the external one."""
    scale = float(np.max(np.abs(initial(np.linspace(0.0, extent, 1025)))))
    if scene.has("robin-boundary") or scene.has("radiative-boundary"):
        scale = max(scale, abs(float(scene.params["T_ext"])))
    return scale


#: the automatic step count N = ceil(c n^(p/q)) of a method of spatial order p, with a time
#: scheme of order q, on n cells: the time error then falls as fast as the spatial error, a
#: fixed fraction of it at every n (c measured: ``docs/grid-time-integration.md``)
AUTO_STEPS = {1: 4.0, 2: 4.0, 3: 6.0}
MIN_STEPS = 8


def auto_steps(space_order: int, time_order: int, resolution: int) -> int:
    """Steps that keep the time error a fixed fraction of the spatial error (see above)."""
    c = AUTO_STEPS[space_order]
    return max(MIN_STEPS, math.ceil(c * resolution ** (space_order / time_order)))


TIME_SCHEMES = ("backward-euler", "crank-nicolson", "sdirk3")
_GRADED_SDIRK = {"time_scheme": "sdirk3", "time_grading": 2.0, "n_steps": 0, "n_steps_p2": 0}
_LUMPED = {"time_scheme": "crank-nicolson", "time_grading": 1.0, "n_steps": 200,
           "n_steps_p2": 200}
#: the grid methods' options, by scene kind. The cooling scenes (slab, sphere) march with the
#: three-stage SDIRK on steps graded towards the start, their number following the resolution
#: (0: :func:`auto_steps`), so the time error stays a fixed fraction of the spatial error. The
#: Zel'dovich waves keep Crank-Nicolson with fixed steps; P2 Newton from the previous step
#: needs 400 steps to converge on the heat wave's steep initial front at 200 elements (it
#: fails in the first steps with 100).
TIME_OPTIONS = {
    "slab": _GRADED_SDIRK, "sphere": _GRADED_SDIRK,
    "planar": {"time_scheme": "crank-nicolson", "time_grading": 1.0, "n_steps": 100,
               "n_steps_p2": 400},
    "spherical": {"time_scheme": "crank-nicolson", "time_grading": 1.0, "n_steps": 100,
                  "n_steps_p2": 400},
    "lumped": _LUMPED,
}
#: scenes whose options are not their kind's: the lumped-cooling sphere keeps Crank-Nicolson
#: with 200 fixed steps (its error is the O(Bi) of the lumped law, not a discretisation error)
SCENE_TIME_OPTIONS = {"lumped-cooling": _LUMPED}


def time_options(scene: Scene) -> dict:
    """The grid methods' options on ``scene`` with their defaults."""
    if scene.name in SCENE_TIME_OPTIONS:
        return dict(SCENE_TIME_OPTIONS[scene.name])
    if scene.kind not in TIME_OPTIONS:
        raise ValueError(f"grid solvers do not handle scene kind {scene.kind!r}")
    return dict(TIME_OPTIONS[scene.kind])


def grid_table(scene: Scene, steps_key: str = "n_steps") -> OptionTable:
    """The grid methods' options on ``scene``: the time discretisation (defaults by scene
    kind, :data:`TIME_OPTIONS`) and Newton's settings. ``steps_key`` names the entry of
    :data:`TIME_OPTIONS` that holds the method's default step count: ``n_steps_p2`` for P2
    (its O(h^3) error needs finer steps), ``n_steps`` for the others."""
    t = time_options(scene)
    return OptionTable((
        Option("time_scheme", t["time_scheme"], "time scheme", choices=TIME_SCHEMES),
        # the first graded step, t_end N^-g, stays above the round-off of t_end (g log10 N
        # below 16) for every step count up to the budget's: g <= 4 with N <= 5000
        Option("time_grading", t["time_grading"], "steps graded as t_i = t_end (i/N)^g",
               low=1.0, high=4.0),
        # a run's cost grows with its steps; 1e5 is far beyond where each scheme's time error
        # falls under the finest grid's spatial error (docs/notes/grid-orders.md)
        Option("n_steps", t[steps_key], "time steps to t_end (0: chosen from the resolution, "
               "auto_steps)", low=0, high=100_000),
        Option("nonlinear_tol", 1e-10, "Newton's tolerance on each step's update", low=0.0,
               low_open=True),
        Option("max_iter", 50, "Newton iterations per time step at most", low=1),
        Option("progress", DiffusionProblem.progress, "tqdm bar on the time steps",
               shapes_result=False),
    ))


def _p1_table(scene: Scene) -> OptionTable:
    return grid_table(scene, "n_steps")


def _p2_table(scene: Scene) -> OptionTable:
    return grid_table(scene, "n_steps_p2")


def problem_from_scene(scene: Scene, options=None, n_steps_key: str = "n_steps",
                       resolution: int = 0, space_order: int = 2) -> DiffusionProblem:
    """Read a diffusion scene (kinds slab, sphere, planar, spherical, lumped) with the time
    options ``options`` (by default :data:`TIME_OPTIONS` of its kind).

    A step count of 0 (the cooling scenes' default) means :func:`auto_steps` for a method of
    ``space_order`` on ``resolution`` cells.
    """
    p = scene.params
    if scene.kind not in GRID_KINDS:
        raise ValueError(f"grid solvers do not handle scene kind {scene.kind!r}")
    t = {**grid_table(scene, n_steps_key).defaults(), **(options or {})}
    radial = scene.kind in ("sphere", "spherical", "lumped")
    law = physics.conductivity_law(p.get("conductivity", "constant"), p)
    conductivity, conductivity_dT = law.k, law.k_dT
    if not law.constant:
        conductivity, conductivity_dT = _cold_clipped(law.k), _cold_clipped(law.k_dT)
    flux, flux_dT = _boundary_laws(scene)
    scheme = t["time_scheme"]
    n_steps = t["n_steps"]
    if n_steps == 0:
        n_steps = auto_steps(space_order, ORDER[scheme], resolution)
    exact = scene.exact
    t0 = float(p.get("t0", 0.0))
    if t0 > 0:
        if exact is None:
            raise ValueError(f"scene {scene.name!r} starts at t0 > 0 without an exact solution")

        def initial(x):
            return np.asarray(exact(x, t0), dtype=float)
    else:
        T0 = p["T0"]

        def initial(x):
            return np.full(np.shape(x), T0, dtype=float)

    # a round-off below zero of the data's temperature scale is a zero temperature, not one
    # the laws refuse (a body at T0 = 0 heated from outside)
    scale = _temperature_scale(scene, initial, p["R"] if radial else p["L"])
    if law.constant:  # k does not depend on T: any T below zero reads the same k
        conductivity, conductivity_dT = _cold_clipped(law.k), _cold_clipped(law.k_dT)
    if flux is not None:
        flux, flux_dT = round_off_clipped(flux, scale), round_off_clipped(flux_dT, scale)
    return DiffusionProblem(
        temperature_scale=scale,
        radial=radial, extent=p["R"] if radial else p["L"],
        heat_capacity=p["rho"] * p["c_v"], conductivity=conductivity,
        conductivity_dT=conductivity_dT, constant_conductivity=law.constant,
        flux=flux, flux_dT=flux_dT, linear_flux=not scene.has("radiative-boundary"),
        initial=initial, t0=t0, t_end=scene.t_end,
        n_steps=n_steps, scheme=scheme,
        grading=t["time_grading"], tol=t["nonlinear_tol"], max_iter=t["max_iter"],
        estimate_time_error=True, progress=t["progress"],
    )


def _solution(scene: Scene, method: str, n: int, run: GridRun, problem: DiffusionProblem,
              start: float) -> Solution:
    march = run.march
    return Solution(
        scene=scene.name, method=method, resolution=n, params=dict(scene.params),
        x=run.x, fields={"T": run.T}, weights=run.weights, t=problem.t_end,
        cost=Cost(wall_s=time.perf_counter() - start, steps=march.steps, dof=run.dof),
        luminosity=(march.times, march.luminosity) if problem.flux is not None else None,
        energy_error=march.energy_error, meta=run.meta)


def _fipy(scene: Scene, n: int, face_rule: str, method: str, options) -> Solution:
    start = time.perf_counter()
    problem = problem_from_scene(scene, options, resolution=n,
                                 space_order=1 if face_rule == "cell" else 2)
    return _solution(scene, method, n, solve_fipy(problem, n, face_rule), problem, start)


def _skfem(scene: Scene, n: int, order: int, method: str, options) -> Solution:
    start = time.perf_counter()
    # the O(h^3) error of P2 needs a finer time resolution to stay above the O(dt^2) one
    problem = problem_from_scene(scene, options, "n_steps_p2" if order == 2 else "n_steps",
                                 resolution=n, space_order=order + 1)
    return _solution(scene, method, n, solve_skfem(problem, n, order), problem, start)


@register_method("fipy", table=_p1_table, resolution="cells N")
def fipy_second_order(scene: Scene, resolution: int, options) -> Solution:
    """FiPy finite volumes with the boundary face value from the half-cell balance
    (second order)."""
    return _fipy(scene, resolution, "half-cell", "fipy", options)


@register_method("fipy-naive", table=_p1_table, resolution="cells N")
def fipy_naive(scene: Scene, resolution: int, options) -> Solution:
    """FiPy finite volumes with the boundary cell's value on the face (first order)."""
    return _fipy(scene, resolution, "cell", "fipy-naive", options)


@register_method("skfem", table=_p1_table, resolution="elements N")
def skfem_p1(scene: Scene, resolution: int, options) -> Solution:
    """scikit-fem P1 Galerkin with Newton per step."""
    return _skfem(scene, resolution, 1, "skfem", options)


@register_method("skfem-p2", table=_p2_table, resolution="elements N")
def skfem_p2(scene: Scene, resolution: int, options) -> Solution:
    """scikit-fem P2 Galerkin with Newton per step."""
    return _skfem(scene, resolution, 2, "skfem-p2", options)
