"""The ``sph`` method: a scene, the SPH options and a resolution, turned into an SPH run.

The SPH options (kernel, h/spacing, particle placement, surface form and calibration,
integrator, ...) are the method's, each declared once in :data:`TABLES` by scene kind. Resolution is particles across the bar or slab, particles per radius of a
ball, :math:`10\\,h/\\Delta` for the flat-surface flux, or lattice sites per side of the contact
box.
"""

from __future__ import annotations

import math
import os
import time
from typing import Any, Mapping

import numpy as np

from sphverify import physics
from sphverify.methods import register_method
from sphverify.methods.options import Option, OptionTable
from sphverify.scene import Scene
from sphverify.solution import Cost, Solution
from sphverify.sph.bar import solve_bar
from sphverify.sph.bodies import ball_lattice, mass_contact, true_surface
from sphverify.sph.glass import glass_ball
from sphverify.sph.density import summation_density
from sphverify.sph.integrate import INTEGRATORS, RKL2_STAGES, real_stability_interval
from sphverify.sph.kernels import DEFAULT_KERNEL, H_FACTOR, kernel_names
from sphverify.sph.neighbours import find_neighbours
from sphverify.sph.operator_choice import OPERATORS
from sphverify.sph.particles import place_on_interval
from sphverify.sph.radiating import FLUX_AT, RadiatingBody, ball_body, march_cooling, slab_body
from sphverify.methods.star import STAR_TABLE, check_star_options, solve_star, star_table
from sphverify.sph.surface import (SURFACE_FORMS, SurfaceSettings, SurfaceTerm, detect_surface,
                                   lattice_flux, number_density_volume,
                                   renormalisation_eigenvalue)

__all__ = ["TABLES", "OPTIONS", "sph_table", "sph_options", "check_options", "cooling_body",
           "solve_sph"]

def _explicit(o) -> bool:
    return o["integrator"] in INTEGRATORS and not INTEGRATORS[o["integrator"]].implicit


def _implicit(o) -> bool:
    return o["integrator"] in INTEGRATORS and INTEGRATORS[o["integrator"]].implicit


def _kernel() -> Option:
    return Option("kernel", DEFAULT_KERNEL, "smoothing kernel", choices=tuple(kernel_names()))


def _h_factor() -> Option:
    return Option("h_factor", H_FACTOR, "h / particle spacing (the cubic's flux-table default)",
                  low=0.0, low_open=True)


def _form() -> Option:
    return Option("form", "first-moment",
                  "surface vector: first-moment (Brookshaw 1994, eq. 23) | colour-gradient (eq. 24)",
                  choices=tuple(SURFACE_FORMS))


def _calibration() -> Option:
    return Option("calibration", "lattice",
                  "surface calibration: continuum (quadrature C) | lattice (C over the flat "
                  "lattice's flux)", choices=("continuum", "lattice"))


def _q_floor_option() -> Option:
    return Option("q_floor", "auto", "surface function cut at this floor and rescaled (the "
                  f"noise of disorder); auto: 0 on a lattice, {GLASS_Q_FLOOR} on a glass",
                  values="auto | [0, 1)")


def _placement(choices: tuple) -> Option:
    return Option("placement", choices[0], "particle placement", choices=choices)


def _seed(when: str, placements: tuple) -> Option:
    return Option("seed", 0, "random seed of the placement", low=0,
                  applies=lambda o: o["placement"] in placements, when=when)


#: the surface function's floor on a glass (``q_floor = "auto"``): its interior particles'
#: noise is q ~ 0.02, at most 0.06 at h = 1.5 spacings, at every resolution
GLASS_Q_FLOOR = 0.1

_BODY = (
    _kernel(), _h_factor(), _form(),
    Option("law", "boundary", "surface law: boundary (sigma T^4 or H T, from the scene) | "
           "paper (Brookshaw's q k T / h^2)", choices=("boundary", "paper")),
    Option("mean", "arithmetic", "mean of k in the pair term",
           choices=("arithmetic", "harmonic")),
    Option("operator", OPERATORS[0], "pair operator: brookshaw (the paper's) | renormalised "
           "(by the second moment where the neighbourhood is full; conservative)",
           choices=OPERATORS),
    _calibration(),
    Option("flux_at", FLUX_AT[0], "where the surface law is evaluated: particle (Brookshaw) | "
           "surface (at the extrapolated surface temperature)", choices=tuple(FLUX_AT)),
    _q_floor_option(),
    Option("integrator", "modified-euler", "time integrator", choices=tuple(INTEGRATORS)),
    Option("cfl", 0.4, "fraction of the (Gershgorin) explicit step limit", low=0.0,
           low_open=True, applies=_explicit, when="'integrator' is explicit"),
    Option("stages", RKL2_STAGES, "RKL2 stages per super-step (limit (s^2 + s - 2)/4 "
           "Euler's)", low=2, applies=lambda o: o["integrator"] == "rkl2",
           when="'integrator' = 'rkl2'"),
    Option("allow_unstable", False, "march with a cfl above the sharp limit, on purpose",
           applies=_explicit, when="'integrator' is explicit"),
    Option("n_steps", 64, "implicit time steps to t_end (the first step's size with time_tol)",
           low=1, applies=_implicit, when="'integrator' is implicit"),
    Option("time_tol", 0.0, "tr-bdf2 steps by error estimate, local error <= time_tol "
           "max|T| per step (0: fixed steps)", low=0.0, high=1.0, high_open=True,
           applies=lambda o: o["integrator"] == "tr-bdf2", when="'integrator' = 'tr-bdf2'"),
    Option("progress", False, "tqdm bar on the time steps", shapes_result=False),
)
_BALL = (
    _placement(("lattice", "glass")),
    _seed("'placement' = 'glass'", ("glass",)),
    Option("curvature", "ball", "surface curvature factor: ball (O(h/R)) | none",
           choices=("ball", "none")),
)


def _not_steady(o) -> bool:
    return o["integrator"] != "steady"


#: scene kind -> the SPH options that apply there, each declared once
TABLES: dict[str, OptionTable] = {
    "bar": OptionTable((
        _placement(("uniform", "frac", "jitter")),
        Option("jitter", 0.3, "jitter amplitude, in spacings", low=0.0, high=0.5,
               high_open=True, applies=lambda o: o["placement"] == "jitter",
               when="'placement' = 'jitter'"),
        _seed("'placement' = 'jitter'", ("jitter",)),
        Option("source", "smoothed", "source: direct | smoothed (with the operator's weights)",
               choices=("direct", "smoothed")),
        Option("operator", "brookshaw", "second derivative: brookshaw | double-sum | "
               "double-adjoint (Biriukov & Price 2019)",
               choices=("brookshaw", "double-sum", "double-adjoint")),
        _kernel(), _h_factor(),
        Option("integrator", "auto", "auto (steady for brookshaw, modified-euler for the "
               "double sums) | steady | euler | modified-euler",
               choices=("auto", "steady", "euler", "modified-euler")),
        Option("cfl", 0.5, "fraction of the explicit stability limit", low=0.0, low_open=True,
               applies=_not_steady, when="'integrator' is not 'steady'"),
        Option("allow_unstable", False, "march with cfl > 1, beyond the sharp limit, on purpose",
               applies=_not_steady, when="'integrator' is not 'steady'"),
        Option("t_march", 1.5, "marching end time: exp(-pi^2 t) ~ 4e-7 of the transient left",
               low=0.0, low_open=True, applies=_not_steady, when="'integrator' is not 'steady'"),
    )),
    "slab": OptionTable(_BODY),
    "sphere": OptionTable(_BODY + _BALL),
    "surface-slab": OptionTable((_kernel(), _form())),
    "surface-ball": OptionTable((_kernel(), _h_factor(), _form(), _calibration(),
                                 _q_floor_option()) + _BALL),
    "surface-contact": OptionTable((
        _kernel(), _h_factor(), _placement(("lattice", "glass")),
        _seed("'placement' = 'glass'", ("glass",)),
        Option("ball_resolution", 10, "particles per radius of the ball beside the contact",
               low=2))),
    "sph-star": STAR_TABLE,
}
#: scene kind -> the defaults of :data:`TABLES`
OPTIONS = {kind: table.defaults() for kind, table in TABLES.items()}


def sph_table(scene: Scene) -> OptionTable:
    if scene.kind not in TABLES:
        raise ValueError(f"no SPH set-up for scenes of kind {scene.kind!r} ({scene.name})")
    if scene.kind == "sph-star":
        return star_table(scene)   # the thermal options only where the scene radiates
    return TABLES[scene.kind]


def sph_options(scene: Scene) -> Mapping[str, Any]:
    return sph_table(scene).defaults()


def _q_floor(value, placement: str) -> float:
    if value == "auto":
        return GLASS_Q_FLOOR if placement == "glass" else 0.0
    try:
        floor = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"sph option 'q_floor' must be 'auto' or a number, got {value!r}") \
            from None
    if not (0.0 <= floor < 1.0):  # the flat surface's q is 1.48 (cubic, 3D): keep well below
        raise ValueError(f"sph option 'q_floor' must lie in [0, 1), got {value!r}")
    return floor


def check_options(scene: Scene, options: dict) -> dict:
    """The SPH options' checks across options (each option's own type, choices and range
    are checked by its declaration, :data:`TABLES`); ``integrator = "auto"`` on the bar
    becomes ``"steady"`` for Brookshaw's operator and ``"modified-euler"`` for the double
    summations (marched so that the first one's growth shows)."""
    if scene.kind == "sph-star":
        return check_star_options(options)
    if scene.kind == "bar":
        if options["integrator"] == "auto":
            marched = options["operator"] != "brookshaw"
            options["integrator"] = "modified-euler" if marched else "steady"
        if options["operator"] != "brookshaw" and options["integrator"] == "steady":
            raise ValueError(f"operator {options['operator']!r} is time-marched: use integrator "
                             "'euler' or 'modified-euler', not 'steady'")
    if options.get("time_tol", 0.0) != 0.0 and options.get("integrator") != "tr-bdf2":
        raise ValueError(f"sph option 'time_tol' (steps by error estimate) needs "
                         f"integrator 'tr-bdf2', got {options.get('integrator')!r}")
    if "q_floor" in options:
        options["q_floor"] = _q_floor(options["q_floor"], options.get("placement", "lattice"))
    if options.get("law") == "paper" and options.get("flux_at") == "surface":
        raise ValueError("sph option flux_at = 'surface' extrapolates with the boundary law; "
                         "use law = 'boundary'")
    if options.get("law") == "paper" and not scene.has("radiative-boundary"):
        raise ValueError("sph option law = 'paper' (q k T/h^2) applies to radiative "
                         "boundaries only")
    return options


def _solution(scene, n, start, x, fields, weights, t, steps, dof, **extra) -> Solution:
    return Solution(scene=scene.name, method="sph", resolution=n, params=dict(scene.params),
                    x=x, fields=fields, weights=weights, t=t,
                    cost=Cost(wall_s=time.perf_counter() - start, steps=steps, dof=dof),
                    **extra)


# -- the bar ----------------------------------------------------------------------------------

def _bar(scene: Scene, n: int, o) -> Solution:
    start = time.perf_counter()
    if o["placement"] == "jitter":
        x = place_on_interval("jitter", n, amplitude=o["jitter"], seed=o["seed"])
    else:
        x = place_on_interval(o["placement"], n)
    run = solve_bar(x, S=scene.params["S"], h_factor=o["h_factor"], kernel=o["kernel"],
                    operator=o["operator"], source=o["source"],
                    integrator=o["integrator"], cfl=o["cfl"], t_end=o["t_march"],
                    allow_unstable=o["allow_unstable"])
    return _solution(scene, n, start, x, {"T": run.T}, run.weights, run.t, run.steps, n,
                     meta=run.meta)


# -- cooling slabs and spheres ----------------------------------------------------------------

#: peak bytes per directed neighbour pair of a fixed-particle run (the CSR list, the operators'
#: pair weights, and the pair arrays of one Jacobian or coefficient assembly)
BYTES_PER_PAIR = 64


def _available_bytes() -> int:
    """Memory available to a new allocation (Linux ``MemAvailable``; physical memory else)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def check_memory(particles: float, h_factor: float, dim: int) -> None:
    """Refuse, before any allocation, a run whose pair data would not fit in memory."""
    support = 2.0 * h_factor  # in spacings: the support radius of a 2h kernel
    pairs_each = {1: 2.0 * support, 2: math.pi * support**2,
                  3: 4.0 / 3.0 * math.pi * support**3}[dim]
    need = particles * pairs_each * BYTES_PER_PAIR
    have = _available_bytes()
    if need > have:
        raise ValueError(f"{particles:.3g} particles with about {pairs_each:.0f} neighbours "
                         f"each need about {need / 2**30:.3g} GiB; {have / 2**30:.3g} GiB "
                         f"are available")

def _surface_settings(scene: Scene, o) -> SurfaceSettings:
    p = scene.params
    if scene.has("robin-boundary"):
        law, coefficient = "robin", p["H"]
    elif scene.has("radiative-boundary"):
        law, coefficient = "radiative", p["sigma"]
    else:
        raise ValueError(f"scene {scene.name!r} names no surface law "
                         f"(robin-boundary or radiative-boundary) in its terms {scene.terms}")
    if o["law"] == "paper":
        law = "paper"
    return SurfaceSettings(form=o["form"], law=law, coefficient=coefficient,
                           T_ext=p["T_ext"], q_floor=o["q_floor"],
                           lattice_h_factor=o["h_factor"] if o["calibration"] == "lattice"
                           else None)


def cooling_body(scene: Scene, n: int, o) -> RadiatingBody:
    """The radiating body of a cooling scene (slab or sphere) at resolution ``n`` with the
    SPH options ``o`` (as :func:`~sphverify.methods.resolve_options` gives them: those the
    set-up does not read take their defaults)."""
    o = {**sph_options(scene), **o}
    p = scene.params
    law = physics.conductivity_law(p.get("conductivity", "constant"), p)
    common = dict(h_factor=o["h_factor"], rho=p["rho"], c_v=p["c_v"], kernel=o["kernel"],
                  mean=o["mean"], surface=_surface_settings(scene, o),
                  conductivity=law.k, conductivity_dT=None if law.constant else law.k_dT,
                  flux_at=o["flux_at"], operator=o["operator"])
    if scene.kind == "slab":
        return slab_body(n, p["L"], **common)
    x, d = _ball_particles(o, n, p["R"])
    return ball_body(x, d, curvature=o["curvature"] == "ball", **common)


def _explicit_step(body: RadiatingBody, T_max: float, o, stages) -> float:
    """``cfl`` times Gershgorin's step (:meth:`RadiatingBody.stable_step`), which with
    cfl <= 1 is below the sharp limit whatever the particles (Gershgorin's discs contain the
    spectrum). A cfl above 1 is checked against the sharp limit of the Jacobian at the hottest
    state (:meth:`RadiatingBody.sharp_step`) and refused beyond it unless ``allow_unstable``."""
    interval = real_stability_interval(o["integrator"], stages)
    dt = body.stable_step(T_max, o["cfl"], interval=interval)
    if o["cfl"] > 1.0 and not o["allow_unstable"]:
        sharp = body.sharp_step(T_max, interval=interval)
        if dt > sharp * (1.0 + 1e-9):
            raise ValueError(f"explicit time step {dt:.6g} (cfl = {o['cfl']!r}) exceeds the "
                             f"sharp limit {sharp:.6g} of these particles (beta/|lambda|max of "
                             f"the Jacobian at T = {T_max:g}, {o['integrator']}); set sph "
                             "option allow_unstable=true to march beyond it")
    return dt


def _cooling(scene: Scene, n: int, o) -> Solution:
    p = scene.params
    start = time.perf_counter()
    body = cooling_body(scene, n, o)
    T0 = np.full(body.n, float(p["T0"]))
    stages = o["stages"] if o["integrator"] == "rkl2" else None
    if INTEGRATORS[o["integrator"]].implicit:
        dt = scene.t_end / o["n_steps"]
    else:
        dt = _explicit_step(body, max(p["T0"], p["T_ext"]), o, stages)
    run = march_cooling(body, T0, scene.t_end, dt, o["integrator"], tol=o["time_tol"],
                        stages=stages, progress=o["progress"])
    radial = scene.kind == "sphere"
    meta = {"h": float(body.h), "particles": body.n, "dt": scene.t_end / run.steps,
            "neighbours": body.neighbours.mean_neighbours,
            "surface_particles": int(np.count_nonzero(body.surface.q > 1e-3)),
            "radiated": run.radiated, "energy_change": body.energy(run.T) - body.energy(T0),
            **run.control,
            "resolution_meaning": "particles per radius (N ~ 4 pi n^3 / 3)" if radial
            else "particles across L"}
    x = np.linalg.norm(body.x, axis=1) if radial else body.x[:, 0]
    return _solution(scene, n, start, x, {"T": run.T}, body.volume.copy(), scene.t_end,
                     run.steps, body.n, luminosity=(run.times, run.luminosity),
                     energy_error=run.energy_error, meta=meta)


# -- uniform-temperature surface checks ---------------------------------------------------------

def _scalar(scene, n, start, name, value, dof, meta) -> Solution:
    return _solution(scene, n, start, np.zeros(1), {name: np.array([float(value)])},
                     np.ones(1), math.inf, 0, dof, meta=meta)


def _flat_flux(scene: Scene, n: int, o) -> Solution:
    """Flux ratio of a flat lattice surface at :math:`h/\\Delta = n/10`."""
    start = time.perf_counter()
    ratio = lattice_flux(o["kernel"], scene.params["dim"], n / 10.0, o["form"])
    return _scalar(scene, n, start, "flux_ratio", ratio, 0,
                   {"h_factor": n / 10.0, "flux_error": ratio - 1.0})


def _ball_particles(o, n, R):
    check_memory(4.0 / 3.0 * math.pi * n**3, o["h_factor"], 3)
    if o["placement"] == "lattice":
        return ball_lattice(n, R)
    return glass_ball(n, R, seed=o["seed"], kernel=o["kernel"], h_factor=o["h_factor"])


def _ball_ratio(x, d, p, o, calibration, curvature, floor):
    h = o["h_factor"] * d
    volume = np.full(len(x), d**3)
    options = {}
    if calibration == "lattice":
        options["lattice_h_factor"] = o["h_factor"]
    if curvature == "ball":
        options["curvature_radius"] = (3.0 * volume.sum() / (4.0 * np.pi)) ** (1 / 3)
    term = SurfaceTerm.build(x, volume, h, kernel=o["kernel"], form=o["form"], law="radiative",
                             coefficient=p["sigma"], T_ext=0.0, q_floor=floor, **options)
    T = np.full(len(x), p["T"])
    return term.luminosity(T) / (4.0 * np.pi * p["R"] ** 2 * p["sigma"] * p["T"] ** 4)


def _ball_luminosity(scene: Scene, n: int, o) -> Solution:
    """:math:`L/(4\\pi R^2\\sigma T^4)` of a uniform ball with ``n`` particles per radius.

    The field is the ratio with the options' calibration and curvature; meta carries
    ``ratio_paper`` (continuum calibration, no curvature factor: Brookshaw's term as is).
    """
    p = scene.params
    start = time.perf_counter()
    x, d = _ball_particles(o, n, p["R"])
    ratio = _ball_ratio(x, d, p, o, o["calibration"], o["curvature"], o["q_floor"])
    paper = _ball_ratio(x, d, p, o, "continuum", "none", 0.0)
    return _scalar(scene, n, start, "luminosity_ratio", ratio, len(x),
                   {"particles": len(x), "ratio_paper": paper,
                    "h_over_R": o["h_factor"] * d / p["R"]})


def _contact(scene: Scene, n: int, o) -> Solution:
    """Surface detections at the mass contact (every one false) and true-surface recall on a
    ball.

    The field ``clean_fraction`` is the fraction of contact particles the eigenvalue detector
    leaves undetected (exact: 1), so its relative error is the false-positive fraction. Meta
    has ``false_positives`` (that detector's count), ``false_positives_first_moment`` and
    ``false_positives_colour_gradient`` (Brookshaw's vectors with summation-density volumes
    :math:`m/\\rho`), ``contact_particles``, ``ball_recall_*`` (fraction of the true surface
    found) and ``ball_deeper_*`` (detections deeper than one spacing) per detector, and
    ``lambda_min_contact``.
    """
    start = time.perf_counter()
    kernel, hf = o["kernel"], o["h_factor"]
    x, m, n_real, h, d = mass_contact(n, scene.params["ratio"], hf, kernel)
    nl = find_neighbours(x, h, kernel=kernel)
    rho = summation_density(x, m, h, kernel=kernel, neighbours=nl)
    volume = m / rho
    meta = {"contact_particles": n_real}
    for method in ("first-moment", "colour-gradient"):
        det = detect_surface(x, h, volume=volume, method=method, kernel=kernel, spacing=d,
                             neighbours=nl)[:n_real]
        meta[f"false_positives_{method.replace('-', '_')}"] = int(det.sum())
    eig = detect_surface(x, h, method="eigenvalue", kernel=kernel, neighbours=nl)[:n_real]
    lam = renormalisation_eigenvalue(x, number_density_volume(x, h, kernel=kernel, neighbours=nl),
                                     h, kernel=kernel, neighbours=nl)[:n_real]
    meta["lambda_min_contact"] = float(lam.min())
    meta["false_positives"] = int(eig.sum())
    xb, db = _ball_particles(o, o["ball_resolution"], 1.0)
    hb = hf * db
    nlb = find_neighbours(xb, hb, kernel=kernel)
    true = true_surface(xb, db, 1.0)
    meta["ball_true_surface"] = int(true.sum())
    for method in ("eigenvalue", "first-moment", "colour-gradient"):
        det = detect_surface(xb, hb, volume=db**3, method=method, kernel=kernel, spacing=db,
                             neighbours=nlb)
        key = method.replace("-", "_")
        meta[f"ball_recall_{key}"] = float(np.count_nonzero(det & true) / true.sum())
        meta[f"ball_deeper_{key}"] = int(np.count_nonzero(det & ~true))
    clean = 1.0 - meta["false_positives"] / n_real
    return _scalar(scene, n, start, "clean_fraction", clean, n_real, meta)


_SETUPS = {
    "bar": _bar,
    "slab": _cooling,
    "sphere": _cooling,
    "surface-slab": _flat_flux,
    "surface-ball": _ball_luminosity,
    "surface-contact": _contact,
    "sph-star": solve_star,
}


@register_method("sph", table=sph_table, check=check_options,
                 resolution="particles N (across, per radius or in all)")
def solve_sph(scene: Scene, resolution: int, options) -> Solution:
    """Solve ``scene`` with SPH at ``resolution`` (see module) with the SPH ``options``."""
    return _SETUPS[scene.kind](scene, resolution, options)
