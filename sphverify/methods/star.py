"""The SPH radiating star (scene kind ``sph-star``; Brookshaw 1994, figures 4 and 5).

The scene carries its ODE star (``scene.exact``, a :class:`sphverify.cases.star.StarReference`):
its radius, m(r), rho(r), T(r) and the eigenvalue :math:`\\varepsilon_0`, so this adapter
reaches the SPH library only. It holds the options (:data:`STAR_TABLE`,
:func:`check_star_options`), :func:`solve_star` (Scene to Solution) and :func:`profile_errors`;
the star's laws (:class:`StarLaws`, :func:`photosphere_factor`) and its thermal paths
(:data:`THERMAL_PATHS`) are library code on arrays, :mod:`sphverify.sph.hydro.star`, whose
names are importable from here too. The run:

1. places ``n`` particles with :func:`~sphverify.sph.hydro.stretched_ball` to the ODE's
   m(r) (equal masses, or masses following rho below ``mass_knee`` times the central density
   down to ``mass_floor``: ``masses = variable``, or rho L_rho^3 there: ``masses = scale``,
   :mod:`sphverify.sph.hydro.initial`), with h = ``eta`` (m/rho)^(1/3) (the
   relaxed centre's deficit is a smoothing-length error, docs/notes/star-centre.md);
2. sets :math:`u = c_v T_\\mathrm{ODE}(r)`, :math:`c_v = \\mathcal R/((\\gamma-1)\\mu)`;
3. relaxes under damped hydrodynamics (pressure, Monaghan viscosity, softened self-gravity,
   damping :math:`-\\mathbf v/t_\\mathrm{damp}`) with conduction by Brookshaw's operator,
   :math:`k = 16\\sigma T^3/(3\\kappa\\rho)`, :math:`\\kappa = \\kappa_0\\rho^aT^b`, generation
   :math:`\\varepsilon_0\\rho^\\lambda T^\\nu` and the free-surface term
   :math:`\\Lambda = q\\sigma T^4/h` (q from the first-moment surface vector, cut at
   ``q_floor``, rebuilt every evaluation on the moving particles; with ``surface_flux =
   photosphere`` scaled so that the detected layer radiates :math:`\\sigma T^4 4\\pi r_s^2` at
   a uniform T, :func:`photosphere_factor`; with ``surface_flux = grey`` that loss times
   :math:`4/(3(\\tau_i + c))`, the grey layer of docs/notes/star-grey-layer.md), with ``thermal = solve``
   or ``explicit`` all explicit in one KDK leapfrog whose step takes the Courant, force and
   diffusion limits (item 4 for the other paths). The three
   thermal terms are multiplied by ``thermal_speedup`` f: hydrostatic and thermal equilibrium
   (each term's balance) are unchanged, the Kelvin-Helmholtz time (~80 dynamical times for
   the default star) is divided by f;
4. with ``thermal = split`` (the default, a time-scale split), the march carries the
   adiabatic and viscous work only (no thermal term, so no diffusion limit on the step:
   the Kelvin-Helmholtz time is ~80 dynamical times, and thermal equilibrium on the
   instantaneous structure is the physics of the relaxed state); every ``thermal_every``
   steps it pauses and, unless the criteria hold there, replaces T by the thermal
   equilibrium of the frozen particles (x, m, rho, h and the detected surface fixed;
   :mod:`sphverify.sph.hydro.thermal`: pseudo-transient backward Euler and Newton's method
   on the sparse Jacobian, started from the last solution as the march left it and, with
   ``warm_start``, from the last solve's final pseudo-step), at which
   :math:`L = \\int\\varepsilon\\,dm` to the solve's tolerance (1e-8); the damped hydro then
   resumes with :math:`u = c_v T`. ``thermal = solve`` pauses and solves the
   same way but carries the three thermal terms explicitly between the pauses (its step
   falls to the diffusion limit once the solves heat the envelope; ``split`` reaches the
   balance in fewer, Courant-limited steps but over ~4 times the physical time, with outer
   particles lifted off, docs/notes/star-thermal-paths.md); ``thermal =
   implicit`` carries them by one backward-Euler step per KDK step on the geometry at the
   step's start (:func:`~sphverify.sph.hydro.thermal.backward_euler`); ``thermal =
   explicit`` keeps the explicit terms only (the Kelvin-Helmholtz time, ~80 dynamical
   times, is then beyond the budget);
5. stops at a pause (every step with ``explicit``) where :math:`K/|\\Omega|`, the virial
   residual and the thermal balance :math:`|L_\\mathrm{surface}/\\int\\varepsilon\\,dm - 1|`
   are all below their tolerances, on the state the march reached (its T evolved by the
   march since the last solve; with ``split`` the luminosity is evaluated there, on the
   current particles), or raises :class:`StarNotRelaxed` with the history
   (and the thermal solves') at the budget (``t_max``, ``max_steps``, ``max_alternations``)
   or when a thermal solve fails, or at once on a thermal runaway (a particle hotter than
   :data:`RUNAWAY` times the ODE's central T, before :math:`T^\\nu` overflows).

The scene's terms are what is computed: hydro, gravity and damping always; conduction,
generation and the surface loss (:data:`THERMAL_TERMS`) only when the scene names them
(``radiating = true``, the default). Without them the run is the hydrostatic figure at fixed
entropy (u = c_v T_ODE at the start, then adiabatic and viscous work alone), stopped on the
hydro criteria; its options are :data:`HYDROSTATIC_TABLE` (no thermal option).

``meta`` names the path (``thermal`` and ``thermal_path``, :data:`THERMAL_PATHS`) and adds
to the relaxation's figures the profile errors of :func:`profile_errors`
(``within_5pct``, ``depart_radius``, ``l2_inner``, ``rms_inner``, ``profile_median``),
``thermal_solves`` (per solve: balance before and after, pseudo-steps, Newton iterations,
wall) and ``interior_surface_particles``: particles the detector marks as surface (and that
radiate) with :math:`r < R_\\mathrm{sph} - 2h_i`, :math:`R_\\mathrm{sph}` the outermost
particle's radius from the centre of mass.
"""

from __future__ import annotations

import time
from dataclasses import fields, replace

import numpy as np

from sphverify.methods.options import Option, OptionTable
from sphverify.scene import Scene
from sphverify.solution import Cost, Solution
from sphverify.sph.hydro import (Particles, Physics, SelfGravity, Viscosity, energies,
                                 free_evolution)
from sphverify.sph.hydro.gravity import check_softening
from sphverify.sph.hydro.initial import stretched_ball
# the laws, thermal paths and relaxation (library, on arrays and typed settings)
from sphverify.sph.hydro.star import (RUNAWAY, THERMAL_PATHS, THERMAL_TOLERANCE, WARM_START,
                                      RelaxSettings, StarLaws, StarNotRelaxed, ImplicitThermal,
                                      photosphere_factor, relax_star)
from sphverify.sph.kernels import DEFAULT_KERNEL
from sphverify.verify.profile import PROFILE_BIN, PROFILE_THRESHOLD, RMS_RADII, profile_figures

__all__ = ["STAR_TABLE", "STAR_OPTIONS", "HYDROSTATIC_TABLE", "THERMAL_TERMS", "radiating",
           "star_table", "check_star_options", "solve_star", "StarLaws", "StarNotRelaxed",
           "profile_errors", "PROFILE_BIN", "PROFILE_THRESHOLD", "photosphere_factor",
           "THERMAL_PATHS", "RUNAWAY", "THERMAL_TOLERANCE", "WARM_START"]


#: above this particle count the tree replaces the direct sum: below about 1.4e4 the direct
#: sum is the faster on one thread (1e4 particles: 0.19 s against the tree's 0.26 s), exact,
#: and needs none of the tree's 30-45 s of compilation per process (docs/notes/gravity-backends.md)
DIRECT_MAX = 10_000


def _variable(o) -> bool:
    return o["masses"] != "equal"


def _solves(o) -> bool:
    return o["thermal"] != "explicit"


_POSITIVE = {"low": 0.0, "low_open": True}
_FRACTION = {"low": 0.0, "high": 1.0, "low_open": True, "high_open": True}

#: the SPH options of the star, each declared once (the relaxation's defaults are those of
#: the library's :class:`~sphverify.sph.hydro.star.RelaxSettings`)
STAR_TABLE = OptionTable((
    Option("masses", "equal", "particle masses: equal (the paper) | variable (mass ~ rho to "
           "mass_floor) | scale (mass ~ rho L_rho^3 beyond the knee, L_rho the density's scale "
           "length: h a fixed fraction of it, to mass_floor)",
           choices=("equal", "variable", "scale")),
    Option("mass_floor", 0.05, "variable masses: floor of m_i / m_max", low=0.0, high=1.0,
           low_open=True, applies=_variable, when="'masses' is not 'equal'"),
    Option("mass_knee", 1.0, "variable masses: equal above this rho / rho_c, m ~ rho (scale: "
           "rho L_rho^3) below (1: from the centre)", low=0.0, high=1.0, low_open=True,
           applies=_variable, when="'masses' is not 'equal'"),
    Option("t_damp", 0.5, "damping time, in units of sqrt(R^3/(G M))", **_POSITIVE),
    Option("thermal_speedup", 1.0, "conduction, generation and surface loss times this "
           "factor: the same equilibrium, reached in a 1/factor thermal time", **_POSITIVE,
           applies=lambda o: o["thermal"] != "split",
           when="'thermal' is not 'split' (its march carries no thermal term, and a common "
                "factor leaves the frozen solves' equilibrium unchanged)"),
    Option("kinetic_fraction", RelaxSettings.kinetic_fraction, "stop: K / |Omega| below this", **_FRACTION),
    Option("virial_tolerance", RelaxSettings.virial_tolerance, "stop: |2K + 3 int P dV + Omega| / |Omega| below this",
           **_FRACTION),
    Option("balance_tolerance", RelaxSettings.balance_tolerance, "stop: |L_surface / int eps dm - 1| below this",
           **_FRACTION),
    Option("thermal", RelaxSettings.thermal, "thermal path: " + "; ".join(
        f"{name}: {text}" for name, text in THERMAL_PATHS.items()),
        choices=tuple(THERMAL_PATHS)),
    Option("thermal_every", RelaxSettings.thermal_every, "steps between thermal solves (and criteria tests)", low=1,
           applies=_solves, when="'thermal' is not 'explicit' (which tests every step)"),
    Option("warm_start", RelaxSettings.warm_start, "a thermal solve's pseudo-time starts near the last one's "
           "final step instead of ten explicit diffusion limits", applies=_solves,
           when="'thermal' is not 'explicit' (which never solves)"),
    Option("max_alternations", RelaxSettings.max_alternations, "thermal solves at most, before StarNotRelaxed", low=1,
           applies=_solves, when="'thermal' is not 'explicit' (which never solves)"),
    Option("t_max", RelaxSettings.t_max, "budget: time, in dynamical times", **_POSITIVE),
    Option("max_steps", RelaxSettings.max_steps, "budget: steps", low=1),
    Option("q_floor", 0.1, "surface function floor (interior noise of a glass)", low=0.0,
           high=1.0, high_open=True),
    Option("surface_flux", "grey", "surface loss: local (Brookshaw's q sigma T^4/h on the "
           "detected particles) | photosphere (that loss scaled so that at a uniform T the "
           "detected layer radiates sigma T^4 4 pi r_s^2) | grey (the photosphere's loss "
           "times 4/(3 (tau + grey_offset)), tau = (4+a-b)/(4(1+a)) kappa P/g the optical depth "
           "above each particle from its own opacity: the layer at T^4 = 3/4 T_eff^4 (tau + "
           "grey_offset), docs/notes/star-grey-layer.md; the default: with local the balanced "
           "envelope lifts off, with photosphere it radiates 17 % too little)",
           choices=("local", "photosphere", "grey")),
    Option("grey_offset", 0.0, "grey surface layer: c in T^4 = 3/4 T_eff^4 (tau + c); 0 the "
           "reference ODE's zero surface, 2/3 Eddington's grey photosphere", low=0.0,
           applies=lambda o: o["surface_flux"] == "grey",
           when="'surface_flux' is 'grey'"),
    Option("gravity", "auto", f"self-gravity: auto (direct up to {DIRECT_MAX} particles, "
           "else tree) | direct | tree", choices=("auto", "direct", "tree")),
    Option("softening", 0.5, "gravity's softening length over h, in (0, 1] (docs/hydro.md: "
           "the softening's share of the centre's deficit; 0.5 for equal masses)", low=0.0,
           high=1.0,
           low_open=True),
    Option("kernel", DEFAULT_KERNEL, "smoothing kernel", choices=("cubic",)),
    Option("eta", 0.95, "h = eta (m/rho)^(1/3): 0.95 (~29 neighbours in the support) "
           "shrinks the relaxed centre's deficit and the envelope's h^2 smoothing bias "
           "(docs/star-section.md); the library's hydro default is 1.2 (~58)", **_POSITIVE),
    Option("seed", 0, "glass seed", low=0),
    Option("free_time", 0.0, "after the stop, this many dynamical times of free (undamped) "
           "hydrodynamics at fixed entropy, on a copy, timed apart: meta free_evolution "
           "holds the drift of R_90 and of the central density (0: none)", low=0.0),
    Option("progress", RelaxSettings.progress, "tqdm bar on the relaxation", shapes_result=False),
))
#: the star's option defaults (of :data:`STAR_TABLE`)
STAR_OPTIONS = STAR_TABLE.defaults()

#: the scene's terms that carry heat (diffusion, generation and the surface loss): the star
#: computes each only where its scene names it, and they come together
THERMAL_TERMS = ("radiative-diffusion", "energy-generation", "radiative-boundary")
#: the options that shape the thermal terms, read only when the scene names them
THERMAL_OPTIONS = ("thermal_speedup", "balance_tolerance", "thermal", "thermal_every",
                   "warm_start", "max_alternations", "q_floor", "surface_flux", "grey_offset")
#: the options of a star without thermal terms (the hydrostatic figure at fixed entropy)
HYDROSTATIC_TABLE = OptionTable(tuple(option for option in STAR_TABLE
                                      if option.name not in THERMAL_OPTIONS))


def radiating(scene: Scene) -> bool:
    """Whether the star's scene names its thermal terms (all three; some alone have no
    equilibrium to relax to, and are refused by name)."""
    named = [term for term in THERMAL_TERMS if scene.has(term)]
    if named and len(named) < len(THERMAL_TERMS):
        missing = [term for term in THERMAL_TERMS if term not in named]
        raise ValueError(f"sph-star: the thermal terms {THERMAL_TERMS} come together (a "
                         f"radiating equilibrium needs all three); the scene names {named} "
                         f"without {missing}")
    return bool(named)


def star_table(scene: Scene) -> OptionTable:
    """The star's options on ``scene``: :data:`STAR_TABLE`, or :data:`HYDROSTATIC_TABLE` when
    the scene names no thermal term."""
    return STAR_TABLE if radiating(scene) else HYDROSTATIC_TABLE


def check_star_options(options: dict) -> dict:
    """The star's checks across options (each option's own are its declaration's)."""
    check_softening(options["softening"])  # the grad-h term's pairs reach 2h
    return options


def _profile_errors(r, fields, weights, reference):
    R = reference.radius
    ode = reference.profile(r)
    edge = min(0.5, *RMS_RADII)
    if not np.any(np.asarray(r) < edge * R):
        raise ValueError(f"no particle inside {edge:g} of the ODE radius {R!r}: cannot "
                         "measure the inner errors")
    figures = profile_figures(r, fields, {name: ode[name] for name in fields}, weights, R)
    edges = np.arange(0.0, 1.0 + 0.5 * PROFILE_BIN, PROFILE_BIN) * R
    return {"bin_edges": edges.tolist(),
            "median": {name: f["medians"] for name, f in figures.items()},
            "within_5pct": {name: f["within"] for name, f in figures.items()},
            "depart_radius": {name: f["within"] * R for name, f in figures.items()},
            "l2_inner": {name: f["l2_inner"] for name, f in figures.items()},
            "rms_inner": {name: f["rms_inner"] for name, f in figures.items()}}


def profile_errors(solution: Solution, reference) -> dict:
    r"""The SPH star's T and rho against the ODE star, by radius.

    ``solution``: a ``sph-star`` :class:`~sphverify.solution.Solution` (radii ``x`` from the
    centre of mass, ``fields`` T and rho, ``weights`` the particle volumes m/rho);
    ``reference``: the scene's :class:`~sphverify.cases.star.StarReference` (``scene.exact``).

    Returns a dict of

    - ``bin_edges``: radii 0, 0.05 R, ..., R (R the ODE radius, bins of :data:`PROFILE_BIN`);
    - ``median[f]``: per bin, the median over its particles of :math:`|f/f_\mathrm{ODE}-1|`
      (NaN for an empty bin; a particle at or beyond R counts as an infinite error);
    - ``depart_radius[f]``: the inner edge of the first bin, counted from the centre, whose
      median exceeds :data:`PROFILE_THRESHOLD` (5%), or of the first empty bin beyond the
      outermost particle (an empty bin inside it is passed over); R if none
      (:func:`sphverify.verify.profile.within_fraction`);
    - ``within_5pct[f]``: ``depart_radius[f] / R``, the fraction of the ODE radius over which
      f is within 5% from the centre out;
    - ``l2_inner[f]``: the relative L2 error, volume weighted,
      :math:`\sqrt{\sum_i V_i (f_i - f_\mathrm{ODE})^2 / \sum_i V_i f_\mathrm{ODE}^2}`
      over the particles with r < R/2;
    - ``rms_inner[f][edge]``: the per-particle rms relative error
      :math:`\sqrt{\frac1{N_\mathrm{in}}\sum_{r_i < eR}(f_i/f_\mathrm{ODE}(r_i) - 1)^2}`,
      unweighted, over the particles with r < e R for e in
      :data:`~sphverify.verify.profile.RMS_RADII`, keyed ``"0.3"`` and ``"0.5"`` (the balanced
      star's targets: 1.5 % and 2 %),

    for f in T and rho; the radii r are from the centre of mass, the ODE read at each
    particle's r (``reference.profile``), the same for every figure.
    """
    return _profile_errors(np.asarray(solution.x, dtype=float), solution.fields,
                           np.asarray(solution.weights, dtype=float), reference)


def solve_star(scene: Scene, n: int, o) -> Solution:
    """Relax an SPH star of ``n`` particles to the scene's ODE star (module doc)."""
    start = time.perf_counter()
    p = scene.params
    if p["a_rad"] != 0:
        raise ValueError(f"sph-star: the SPH gas has no radiation pressure, a_rad must be 0, "
                         f"got {p['a_rad']!r}")
    ref = scene.exact
    R = ref.radius
    variable = o["masses"] != "equal"
    density = (lambda r: float(ref.profile([r])["rho"][0])) if variable else None
    floor = o["mass_floor"] if variable else None
    x, m = stretched_ball(n, lambda r: 0.0 if r <= 0 else float(ref.profile([r])["m"][0]),
                          R, density=density, floor=floor, knee=o["mass_knee"],
                          law="scale" if o["masses"] == "scale" else "density", seed=o["seed"],
                          samples=800)
    c_v = p["gas_constant"] / ((5.0 / 3.0 - 1.0) * p["mu"])
    T0 = ref(np.linalg.norm(x, axis=1))
    method = o["gravity"]
    if method == "auto":
        method = "direct" if len(x) <= DIRECT_MAX else "tree"
    # the terms the scene names: hydro, gravity and damping always, the thermal ones together
    physics = Physics(gamma=5.0 / 3.0, c_v=c_v, viscosity=Viscosity(),
                      gravity=SelfGravity(G=p["G"], method=method, softening=o["softening"]),
                      damping=o["t_damp"], kernel=o["kernel"], eta=o["eta"])
    laws = implicit = None
    if radiating(scene):
        laws = StarLaws(p, ref.eps0, kernel=o["kernel"], q_floor=o["q_floor"],
                        photosphere=o["surface_flux"] == "photosphere",
                        grey=o["grey_offset"] if o["surface_flux"] == "grey" else None)
        laws.T_limit = RUNAWAY * float(ref.profile([0.0])["T"][0])
        hot = laws.check_temperature
        f = float(o["thermal_speedup"])
        if o["thermal"] == "implicit":
            implicit = ImplicitThermal(laws, c_v, o["kernel"], f)
            physics = replace(physics, cooling=implicit.geometry)
        elif o["thermal"] != "split":
            # split: the march carries the adiabatic and viscous work only
            physics = replace(
                physics, conductivity=lambda T, rho: f * laws.conductivity(hot(T), rho),
                generation=lambda rho, T: f * laws.generation(rho, hot(T)),
                cooling=lambda *state: f * laws.cooling(*state))
    particles = Particles.create(x, m, c_v * np.maximum(T0, 1e-6 * float(T0.max())),
                                 eta=o["eta"])
    t_dyn = float(np.sqrt(R**3 / (p["G"] * p["M"])))
    settings = RelaxSettings(**{f.name: o[f.name] for f in fields(RelaxSettings) if f.name in o})
    run, solves = relax_star(particles, physics, laws, c_v, settings, t_dyn, implicit)
    fin = run.particles
    rates = run.rates
    e = energies(fin, rates, physics)
    centre = np.sum(fin.m[:, None] * fin.x, axis=0) / fin.m.sum()
    r = np.linalg.norm(fin.x - centre, axis=1)
    order = np.argsort(r)
    T = fin.u / c_v
    meta = {"radius": float(np.max(r)), "radius_ode": R, "luminosity_ode": ref.luminosity,
            "eps0": ref.eps0, "K": e["K"], "Omega": e["Omega"],
            "U": e["U"], "virial": e["virial"], "steps": run.steps, "time": run.time,
            "particles": int(len(r)), "gravity": method,
            "history": {key: np.asarray(value).tolist() for key, value in run.history.items()},
            "terms": list(scene.terms), "free_evolution": None}
    if laws is not None:
        meta.update({"luminosity": laws.luminosity,
                     "generation": float(np.sum(fin.m * laws.generation(rates.rho, T))),
                     "surface_particles": laws.surface_particles, "thermal_solves": solves,
                     "thermal": o["thermal"], "thermal_path": THERMAL_PATHS[o["thermal"]]})
    if implicit is not None:
        meta["implicit_newton_iterations"] = implicit.iterations
        meta["implicit_steps"] = implicit.steps
    # the run record's profile holds x and T (the scene's field): rho and m travel in meta
    meta["rho"] = rates.rho[order].tolist()
    meta["m"] = fin.m[order].tolist()
    weights = fin.m[order] / rates.rho[order]
    errors = _profile_errors(r[order], {"T": T[order], "rho": rates.rho[order]}, weights, ref)
    meta.update({key: errors[key] for key in ("within_5pct", "depart_radius", "l2_inner",
                                              "rms_inner")})
    meta["profile_median"] = errors["median"]
    # detector false positives: marked surface deeper than two smoothing lengths below the
    # outermost particle
    mask = laws.surface_mask if laws is not None and laws.surface_mask is not None \
        else np.zeros(len(r), bool)
    meta["interior_surface_particles"] = int(np.count_nonzero(mask & (r < meta["radius"]
                                                                      - 2.0 * fin.h)))
    # the radiating layer's median T over the effective temperature of a sphere through it
    # (sigma T_eff^4 = L / 4 pi r^2, r its median radius): near 1 when the layer radiates
    # like a photosphere at its own T (docs/notes/star-balance.md, the hot envelope)
    meta["radiating_T_over_T_eff"] = None
    if mask.any() and laws is not None and laws.luminosity > 0:
        r_rad = float(np.median(r[mask]))
        T_eff = (laws.luminosity / (4.0 * np.pi * r_rad**2 * laws.sigma)) ** 0.25
        meta["radiating_T_over_T_eff"] = float(np.median(T[mask]) / T_eff)
    relaxed_wall = time.perf_counter() - start
    if o["free_time"] > 0:
        # after every figure above is taken (the thermal laws keep their state): the hydro
        # terms alone, undamped, on a copy, timed apart. Over 10 t_dyn against the ~80 t_dyn
        # Kelvin-Helmholtz time the test is mechanical: a relaxed star stays put
        clock = time.perf_counter()
        hydro = replace(physics, conductivity=None, generation=None, cooling=None)
        meta["free_evolution"] = {**free_evolution(fin, hydro, o["free_time"] * t_dyn),
                                  "wall_s": time.perf_counter() - clock}
    return Solution(scene=scene.name, method="sph", resolution=n, params=dict(p),
                    x=r[order], fields={"T": T[order], "rho": rates.rho[order],
                                        "m": fin.m[order]},
                    weights=weights, t=run.time,
                    cost=Cost(wall_s=relaxed_wall, steps=run.steps,
                              dof=int(len(r))),
                    meta=meta)
