"""The radiating star: the relaxed SPH star (scene ``sph-star``) against its ODE star, as in
Brookshaw (1994), figures 4 and 5, and a sweep over particle number.

Runs. Every run is one relaxation of :func:`sphverify.methods.star.solve_star`, submitted
through the report's executor with :func:`sphverify.sweep.start_sweep` (one sweep per run, so
that a run which raises costs only its own row), stored and reused like every run of the
report: the equal-mass sweep over particle number at :data:`RESOLUTIONS` (particles), the
profile figures at :data:`HEADLINE` (the paper's 3544), the variable-mass star
(``masses = variable``) at :data:`VARIABLE`.
``--quick`` runs both mass laws at :data:`QUICK` only.

Options (:data:`OPTIONS`): the hydrostatic criteria (K/|Omega| < 1e-4, virial residual
< 1 %) with the thermal terms explicit (``thermal = explicit``) and the thermal balance
tabulated, not required (``balance_tolerance`` 0.99), so each star stops at the ODE's
temperature; ``eta = 0.95`` and a gravity softening of 0.5 h (eta 1.0 and h for variable
masses, :data:`MASS_OPTIONS`): eta sets both the relaxed centre's deficit and the envelope's
smoothing bias (h^2 of its convex density profile), the softening a sixth of the centre's
deficit. Why these, and what each costs: docs/star-section.md, docs/notes/star-centre.md and
docs/notes/star-envelope.md.

Figures of merit, computed here from each run's particles (radius r_i, T_i, rho_i, m_i) and
the ODE profile (:class:`sphverify.cases.star.StarReference`):

- relative error per particle :math:`e_i = f_i/f_\\mathrm{ODE}(r_i) - 1` for f = T, rho;
- per bin of width :data:`BIN` R_ode from the centre, the median of :math:`|e_i|`;
- *within 5 %*: the fraction of R_ode from the centre out to the inner edge of the first bin
  whose median exceeds :data:`WITHIN` (an empty bin inside the outermost particle is passed
  over; beyond it the SPH star has ended, which ends the region); the *departure radius* is
  that edge in units of r, given with the failing bin's median; the *5 % band* is the longest
  run of consecutive bins within 5 % wherever it lies (the relaxed centre is low by a
  smoothing-length error, so the band may start off-centre);
- inner-half relative L2 error, volume-weighted by :math:`m_i/\\rho_i`:
  :math:`\\sqrt{\\sum_{r_i<R/2} w_i (f_i-f_\\mathrm{ODE})^2/\\sum_{r_i<R/2} w_i
  f_\\mathrm{ODE}^2}` (the region the paper models; tests/test_sph_star.py uses the same);
- per-particle rms relative error :math:`\\sqrt{\\langle e_i^2\\rangle}` over the
  particles inside 0.3 R_ode and inside R_ode/2 (:data:`~sphverify.verify.profile.RMS_RADII`;
  the balanced star's targets, 1.5 % and 2 %), unweighted;
- :math:`R_\\mathrm{sph}/R_\\mathrm{ODE}` (outermost particle), :math:`L_\\mathrm{sph}/
  L_\\mathrm{ODE}` (surface term's luminosity), the balance at the stop, steps, wall time.

The observed order of the inner-half L2 error is fitted by least squares on log(error)
against log(N), N the particles kept: error ~ N^-p. Against the mean spacing
:math:`\\Delta\\propto N^{-1/3}` the same fit gives error ~ Delta^(3p); the section states both.

Computation (runs -> :class:`StarData`, plain JSON-able values) is kept apart from
rendering (data -> markdown and figures): :func:`collect_star_study` and
:func:`render_star_section`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sphverify.methods.star import STAR_OPTIONS, StarNotRelaxed
from sphverify.report.figures import (convergence_figure, cost_figure, history_figure,
                                      profile_figure)
from sphverify.report.render import table
from sphverify.catalogue import make_scene
from sphverify.sweep import start_sweep
from sphverify.verify import fit_order
from sphverify.verify.profile import (PROFILE_BIN, PROFILE_THRESHOLD, RMS_RADII, best_band,
                                      bin_medians, inner_l2, inner_rms, within_fraction)

__all__ = ["RESOLUTIONS", "HEADLINE", "BALANCED", "PATHS", "PATH_OPTIONS", "run_options",
           "VARIABLE", "QUICK", "OPTIONS", "MASS_OPTIONS", "MASSES", "WITHIN", "BIN",
           "CLAIM_FRACTION", "SCENE", "TITLE", "star_runs", "bin_medians", "within_fraction",
           "best_band", "inner_l2", "figures_of_merit", "start_star_study",
           "collect_star_study", "render_star_section", "finish_star_study", "StarData"]

SCENE = "sph-star"
TITLE = "The radiating star"
#: particles of the equal-mass sweep over N (each star keeps exactly the count asked),
#: chosen by cost (docs/star-section.md); 1000 is the report's sph-star case's
RESOLUTIONS = (500, 1000, 1400, 3544)
#: the resolution of the equal-mass profile figures and of the paper's claim
HEADLINE = 3544
#: the balanced star (the scene's default: a radiating equilibrium) at these particle counts;
#: 1000 is the sph-star case's run
BALANCED = (1000, 3544)
#: the resolution of the variable-mass star (at 3544 it is beyond the report's budget)
VARIABLE = 1000
#: ``--quick``: the smallest only, both mass laws
QUICK = (500,)
MASSES = ("equal", "variable")
#: hydrostatic criteria only (module doc): the thermal balance is tabulated, not required;
#: eta = 0.95 (the envelope's h^2 smoothing bias and the centre's deficit, both measured
#: against eta at 3544 particles) and the softening 0.5 h (docs/star-section.md)
#: the hydro criteria are the former defaults (K/|Omega| < 1e-4, virial < 1 %), stated here
#: since the scene's default became the balanced star (stricter: 1e-6, 1e-3)
OPTIONS = {"thermal": "explicit", "balance_tolerance": 0.99, "eta": 0.95, "softening": 0.5,
           "kinetic_fraction": 1e-4, "virial_tolerance": 0.01, "surface_flux": "local"}
#: per mass law, on top of :data:`OPTIONS`: variable masses keep eta 1.0 and the softening h,
#: as measured (with 0.5 h the 909-particle variable star did not settle: K/|Omega| 1.4e-4
#: after 20000 steps)
MASS_OPTIONS = {"equal": {}, "variable": {"eta": 1.0, "softening": 1.0}}
#: the two paths of the section: the balanced star (the scene's defaults) and the hydrostatic
#: path at the ODE's temperature (:data:`OPTIONS`), the first stage of the balanced one
PATHS = ("balanced", "hydrostatic")
PATH_OPTIONS = {"balanced": {}, "hydrostatic": OPTIONS}


def run_options(path: str, masses: str) -> dict:
    """The star options of one of the section's runs (the case's run is ``balanced``,
    ``equal``: the same options, so both share one relaxation)."""
    return {**PATH_OPTIONS[path], **MASS_OPTIONS[masses], "masses": masses}
#: the relative error a bin may have to count as matching the ODE, and the bin width / R_ode
#: the figures of merit's bin width and threshold (sphverify.verify.profile)
WITHIN, BIN = PROFILE_THRESHOLD, PROFILE_BIN
#: "about one half of the radius" (Brookshaw 1994, equal masses), issue 9's "at least one half"
CLAIM_FRACTION = 0.5


def star_runs(quick: bool) -> list[tuple[str, str, int]]:
    """(path, masses, requested particles) of every run, the costliest first (they start
    first in the pool): the balanced stars at :data:`BALANCED`, the hydrostatic path's
    equal-mass sweep and its variable-mass star at :data:`VARIABLE`."""
    resolutions = QUICK if quick else RESOLUTIONS
    variable = QUICK[0] if quick else VARIABLE
    balanced = QUICK if quick else BALANCED
    runs = ([("balanced", "equal", n) for n in balanced]
            + [("hydrostatic", "equal", n) for n in resolutions]
            + [("hydrostatic", "variable", variable)])
    return sorted(set(runs), key=lambda run: (-run[2], run[0], run[1]))


# ---------------------------------------------------------------- figures of merit


def star_option(options, name: str):
    """A star option of the section's runs: its value in ``options``, else its default."""
    return options.get(name, STAR_OPTIONS[name])


def _profiles(record) -> dict[str, np.ndarray]:
    meta = record["meta"]
    return {"r": np.asarray(record["profile"]["x"], dtype=float),
            "T": np.asarray(record["profile"]["T"], dtype=float),
            "rho": np.asarray(meta["rho"], dtype=float),
            "m": np.asarray(meta["m"], dtype=float)}


def figures_of_merit(record, reference) -> dict:
    """The section's figures of merit (module doc) of one stored run against ``reference``
    (the scene's ODE star)."""
    p = _profiles(record)
    meta = record["meta"]
    R = reference.radius
    ode = reference.profile(p["r"])
    weights = p["m"] / p["rho"]
    out = {"particles": int(meta["particles"]), "n": int(record["n"]),
           "masses": record["options"].get("masses", "equal")}
    for name in ("T", "rho"):
        medians = bin_medians(p["r"], p[name], ode[name], R)
        fraction, at = within_fraction(medians, float(p["r"].max()), R)
        out[name] = {"within": fraction, "depart_r": fraction * R, "depart_error": at,
                     "band": best_band(medians), "medians": medians.tolist(),
                     "l2_inner": inner_l2(p["r"], p[name], ode[name], weights, R),
                     "rms_inner": {f"{edge:g}": inner_rms(p["r"], p[name], ode[name], R, edge)
                                   for edge in RMS_RADII}}
    # a star without thermal terms radiates nothing: no luminosity, no balance
    luminosity = meta.get("luminosity")
    last = meta["history"]["balance"][-1]
    out.update(radius_ratio=meta["radius"] / meta["radius_ode"],
               luminosity_ratio=math.nan if luminosity is None
               else luminosity / meta["luminosity_ode"],
               balance=math.nan if last is None else float(last), steps=int(record["steps"]),
               time=float(meta["time"]), wall_s=float(record["wall_s"]),
               reused=bool(record.get("reused", False)))
    return out


# ---------------------------------------------------------------- runs -> data


@dataclass
class _Started:
    quick: bool
    pending: dict  # (masses, n) -> PendingSweep


def start_star_study(quick: bool, store, executor) -> _Started:
    """Submit every run of the section to ``executor`` (stored runs are reused)."""
    pending = {}
    for path, masses, n in star_runs(quick):
        pending[(path, masses, n)] = start_sweep(SCENE, "sph", [n],
                                                 options=run_options(path, masses),
                                                 store=store, executor=executor)
    return _Started(quick, pending)


@dataclass
class StarData:
    """The section's numbers, JSON-able: one entry per run (figures of merit, or the error
    of a star that did not relax), the order fits, and the headline runs' profiles and
    histories with the ODE curve for the figures."""

    quick: bool
    options: dict
    headline: int
    runs: list = field(default_factory=list)       # dicts: figures_of_merit or error rows
    order: dict = field(default_factory=dict)      # field -> {"N": (p, se), "spacing": ...}
    profiles: dict = field(default_factory=dict)   # "path/masses" -> {"r", "T", "rho", ...}
    histories: dict = field(default_factory=dict)  # "path/masses" -> {"t", "kinetic", ...}
    ode: dict = field(default_factory=dict)        # {"r", "T", "rho"} on a fine grid
    criteria: dict = field(default_factory=dict)


def _history(record) -> dict:
    h = record["meta"]["history"]
    omega = np.abs(np.asarray(h["Omega"], dtype=float))
    # the split path measures the balance at its pauses only: NaN (null in the store)
    # between them
    balance = np.array([np.nan if b is None else b for b in h["balance"]], dtype=float)
    return {"t": list(h["t"]), "kinetic": (np.asarray(h["K"]) / omega).tolist(),
            "virial": list(h["virial"]), "balance": balance.tolist()}


def _orders(runs) -> dict:
    """Order fits of the inner-half L2 errors over the equal-mass runs that relaxed."""
    relaxed = sorted((r for r in runs if r["masses"] == "equal" and "error" not in r
                      and r["path"] == "hydrostatic"), key=lambda r: r["particles"])
    # a particle count run twice (another requested n of the same count) counts once
    sweep = list({r["particles"]: r for r in reversed(relaxed)}.values())[::-1]
    out = {}
    if len(sweep) < 2:
        return out
    N = np.array([r["particles"] for r in sweep], dtype=float)
    for name in ("T", "rho"):
        errors = [r[name]["l2_inner"] for r in sweep]
        if min(errors) <= 0:  # an exact profile has no order to fit (log 0)
            continue
        in_n, in_h = fit_order(N, errors), fit_order(np.cbrt(N), errors)
        out[name] = {"N": (in_n.order, in_n.stderr), "spacing": (in_h.order, in_h.stderr),
                     "particles": N.tolist(), "errors": errors}
    return out


def collect_star_study(started: _Started) -> StarData:
    """Collect the runs and compute every number of the section (no rendering)."""
    from sphverify.methods import resolve_options

    scene = make_scene(SCENE)
    reference = scene.exact
    headline = QUICK[0] if started.quick else HEADLINE
    variable = QUICK[0] if started.quick else VARIABLE
    data = StarData(quick=started.quick, options=dict(OPTIONS), headline=headline)
    for path in PATHS:
        resolved = resolve_options(scene, "sph", PATH_OPTIONS[path])
        data.criteria[path] = {key: resolved[key] for key in
                               ("kinetic_fraction", "virial_tolerance", "balance_tolerance")}
    for (path, masses, n), pending in sorted(started.pending.items()):
        try:
            record = pending.result().runs[0]
        except StarNotRelaxed as err:
            history = getattr(err, "history", None) or {}
            data.runs.append({"path": path, "masses": masses, "n": n,
                              "error": f"StarNotRelaxed: {err}",
                              "steps": len(history.get("t", [])) - 1 if history else None})
            continue
        merit = {"path": path, **figures_of_merit(record, reference)}
        data.runs.append(merit)
        if n == (headline if masses == "equal" else variable):
            p = _profiles(record)
            data.profiles[f"{path}/{masses}"] = {"r": p["r"].tolist(), "T": p["T"].tolist(),
                                                 "rho": p["rho"].tolist(),
                                                 "particles": merit["particles"]}
            data.histories[f"{path}/{masses}"] = _history(record)
    data.order = _orders(data.runs)
    r = np.linspace(0.0, reference.radius, 400)
    ode = reference.profile(r)
    data.ode = {"r": r.tolist(), "T": ode["T"].tolist(), "rho": ode["rho"].tolist()}
    return data


# ---------------------------------------------------------------- data -> markdown


def _pct(value) -> str:
    if value is None:
        return "-"
    value = float(value)  # a JSON store may hold NaN as the string "nan"
    return "-" if math.isnan(value) else f"{100 * value:.1f} %"


def _band(band) -> str:
    return "none" if band is None else f"{band[0]:.2f}-{band[1]:.2f}"


#: the rms columns hold T and rho in one cell each, so the table stays within its column
_HEADER = ["path", "particles", "masses", "T within 5 %", "T departs at r", "T 5 % band",
           "rho within 5 %", "rho departs at r", "rho 5 % band", "L2 T, r < R/2",
           "L2 rho, r < R/2"] + [f"rms T, rho, r < {edge:g} R" for edge in RMS_RADII] + [
           "R_sph/R_ode", "L_sph/L_ode", "balance at stop", "steps", "wall s"]


def _rms_pair(run, edge: float) -> str:
    """T's and rho's per-particle rms relative error inside ``edge`` R_ode, in percent ("-"
    where a figure of merit has no rms)."""
    key = f"{edge:g}"
    if "rms_inner" not in run["T"]:
        return "-"
    return f"{100 * run['T']['rms_inner'][key]:.2f}, {100 * run['rho']['rms_inner'][key]:.2f} %"


def _row(run) -> list:
    if "error" in run:
        return [run["path"], f"- ({run['n']})", run["masses"],
                f"**ERROR** `{run['error']}`"] + ["-"] * (len(_HEADER) - 4)
    cells = [run["path"], str(run["particles"]) if run["particles"] == run["n"]
             else f"{run['particles']} ({run['n']} asked)", run["masses"]]
    for name in ("T", "rho"):
        f = run[name]
        cells += [f"{f['within']:.2f}", f"{f['depart_r']:.3f} ({_pct(f['depart_error'])})",
                  _band(f["band"])]
    cells += [f"{run['T']['l2_inner']:.3e}", f"{run['rho']['l2_inner']:.3e}"]
    cells += [_rms_pair(run, edge) for edge in RMS_RADII]
    cells += [f"{run['radius_ratio']:.3f}", f"{run['luminosity_ratio']:.3f}",
              f"{run['balance']:+.3f}", run["steps"],
              f"{run['wall_s']:.1f}" + (" (stored)" if run["reused"] else "")]
    return cells


def _claim(data: StarData, path: str) -> str:
    equal = next((r for r in data.runs if r["masses"] == "equal" and r["n"] == data.headline
                  and r["path"] == path), None)
    if equal is None or "error" in equal:
        why = "was not run" if equal is None else "did not relax (its row below)"
        return f"The {path} equal-mass star at the headline resolution {why}: no verdict."
    held = [name for name in ("T", "rho") if equal[name]["within"] >= CLAIM_FRACTION]
    verdict = ("holds for " + " and ".join(held)) if held else "does not hold"
    radiates = (f" It radiates L_sph/L_ode = {equal['luminosity_ratio']:.3f} of the ODE star's "
                f"luminosity, its balance at the stop {equal['balance']:+.3f}.")
    return (f"The {path} star, equal masses at {equal['particles']} particles: T within 5 % "
            f"from the "
            f"centre out to {equal['T']['within']:.2f} R_ode, rho out to "
            f"{equal['rho']['within']:.2f} R_ode (5 % bands {_band(equal['T']['band'])} and "
            f"{_band(equal['rho']['band'])}); the claim (at least {CLAIM_FRACTION:.2f} R_ode "
            f"from the centre) {verdict}." + radiates)


def _order_text(data: StarData) -> str:
    if not data.order:
        return ("Fewer than two equal-mass stars relaxed"
                + (" (the quick preview runs one resolution)" if data.quick else "")
                + ": no order is fitted.")
    parts = []
    for name, fit in data.order.items():
        (p, se), (q, qe) = fit["N"], fit["spacing"]
        pm = (lambda e: f" ± {e:.2f}") if math.isfinite(se) else (lambda e: "")
        parts.append(f"{name}: error ~ N^({-p:+.2f}{pm(se)}), i.e. ~ Delta^({q:+.2f}"
                     f"{pm(qe)}) in the mean spacing")
    if any(not math.isfinite(fit["N"][1]) for fit in data.order.values()):
        parts.append("two stars only, so no standard error")
    return ("Observed order of the inner-half L2 error (least squares on log error against "
            "log N over the equal-mass stars; N the particles kept; the mean spacing Delta "
            "~ N^(-1/3), so its order is three times N's): " + "; ".join(parts) + ". "
            "Second order in the spacing is N^(-2/3); an order near zero or negative says the "
            "error is not a discretisation error shrinking with N (the stars stop at "
            "different thermal states: the balance column).")


def _figures(data: StarData, fig_dir: Path) -> list[str]:
    stem = "star"
    lines = []
    ode = data.ode
    keys = [(path, masses) for path in PATHS for masses in MASSES]
    for path, masses in keys:
        if f"{path}/{masses}" not in data.profiles:
            continue
        p = data.profiles[f"{path}/{masses}"]
        pair = []
        for name, label in (("rho", "rho"), ("T", "T")):
            png = f"{stem}-{path}-{masses}-{name}.png"
            profile_figure(fig_dir / png, f"{label}(r), {path} star, {masses} masses, "
                           f"{p['particles']} particles",
                           [(f"SPH particles ({masses} masses)", p["r"], p[name])],
                           reference=("ODE star", ode["r"], ode[name]), field=label,
                           xlabel="r")
            pair.append(f"![{path} star, {masses} masses, {name}](fig/{png})")
        lines += [" ".join(pair), ""]
    for path, masses in keys:
        if f"{path}/{masses}" not in data.histories:
            continue
        h = data.histories[f"{path}/{masses}"]
        crit = data.criteria[path]
        png = f"{stem}-{path}-{masses}-history.png"
        history_figure(fig_dir / png, f"relaxation, {path} star, {masses} masses",
                       [("K/|Omega|", h["t"], h["kinetic"]),
                        ("|virial residual|", h["t"], h["virial"]),
                        ("|L/int eps dm - 1|", h["t"], h["balance"])],
                       tolerances=[("K/|Omega| stop", crit["kinetic_fraction"]),
                                   ("virial stop", crit["virial_tolerance"]),
                                   ("balance stop", crit["balance_tolerance"])])
        lines.append(f"![relaxation history, {path} star, {masses} masses](fig/{png})")
    lines.append("")
    if data.order:
        conv, cost = f"{stem}-convergence.png", f"{stem}-cost.png"
        convergence_figure(fig_dir / conv, "SPH star, hydrostatic path: inner-half L2 error "
                           "(equal masses)",
                           [(name, np.cbrt(fit["particles"]), fit["errors"])
                            for name, fit in data.order.items()], slopes=(1, 2),
                           xlabel="N^(1/3) (inverse mean spacing)")
        walls = {r["particles"]: r["wall_s"] for r in data.runs
                 if r["masses"] == "equal" and "error" not in r and r["path"] == "hydrostatic"}
        cost_figure(fig_dir / cost, "SPH star, hydrostatic path: error against wall time",
                    [(name, [walls[n] for n in fit["particles"]], fit["errors"])
                     for name, fit in data.order.items()])
        lines += [f"![convergence](fig/{conv}) ![cost](fig/{cost})", ""]
    return lines


def render_star_section(data: StarData, fig_dir: Path) -> str:
    """The section's markdown, with its figures written into ``fig_dir``."""
    fig_dir = Path(fig_dir)
    crit = data.criteria
    lines = [f"## {TITLE}", "",
             "The radiative star of `radiative-star` relaxed with moving SPH particles (scene "
             "`sph-star`: pressure, viscosity, softened self-gravity, damping, Brookshaw "
             "conduction with Kramers opacity, generation eps0 rho^lam T^nu and the radiating "
             "surface term) against its ODE profile, as in Brookshaw (1994), figures 4 and 5: "
             "every particle's rho and T (points) against the ODE star (line).",
             "",
             "Two paths, each row of the table one relaxation. **The balanced star** (path "
             "`balanced`, the scene's default, which the `sph-star` case judges): damped "
             "hydrodynamics at fixed entropy between pauses, and at each pause where the "
             "balance fails T set to the thermal equilibrium of the frozen particles "
             "(`thermal = split`, warm-started), with the grey surface layer (`surface_flux = "
             "grey`: the outer particles radiate as the zero-surface grey atmosphere would at "
             "their optical depth, docs/notes/star-grey-layer.md); stopped at K/|Omega| < "
             f"{data.criteria['balanced']['kinetic_fraction']:g}, virial residual < "
             f"{data.criteria['balanced']['virial_tolerance']:g} and thermal balance "
             f"|L/int eps dm - 1| < {data.criteria['balanced']['balance_tolerance']:g}: a "
             "radiating equilibrium figure, as the paper's. **The hydrostatic path** (path "
             "`hydrostatic`, the first stage, the paper's figures' comparison at the ODE's "
             "temperature): the thermal terms explicit in the hydro step (`thermal = "
             "explicit`, Brookshaw's local surface term), stopped at K/|Omega| < "
             f"{crit['hydrostatic']['kinetic_fraction']:g} and virial residual < "
             f"{crit['hydrostatic']['virial_tolerance']:g}, the balance tabulated, not "
             f"required (< {crit['hydrostatic']['balance_tolerance']:g}): its surface term "
             "radiates a fraction of what the star generates (the L_sph/L_ode column), and "
             "the fraction falls with N. With Brookshaw's local term the balanced envelope "
             "runs hot and lifts off (docs/hydro.md); with the photosphere scaling it "
             "balances 17 % dim (docs/notes/star-balance.md).",
             "",
             f"Smoothing length h = {float(star_option(data.options, 'eta'))} (m/rho)^(1/3) and "
             f"gravity softened over {float(star_option(data.options, 'softening'))} h (SPH "
             f"options `eta` and `softening`; their defaults are {STAR_OPTIONS['eta']} and "
             f"{STAR_OPTIONS['softening']}; the "
             "variable-mass star keeps eta 1.0 and the softening h, with which it was "
             "measured to settle). With the library's h the relaxed centre is low in rho and "
             "T by a smoothing-length error of the condensed core, which expands nearly "
             "adiabatically, and the envelope's density is high by the kernel's smoothing "
             "of its convex profile, ~h^2; the shorter h shrinks both, the softening a sixth "
             "of the centre's (docs/star-section.md). Variable masses (m ~ rho from the "
             "centre) make h nearly uniform, so their core is coarser than with equal masses "
             "and their centre lower (the variable row): at a given particle count they trade "
             "the core for the envelope.",
             "",
             f"Figures of merit: the median |relative error| per {BIN:g} R_ode bin; *within "
             f"5 %* is the fraction of R_ode from the centre out to the first bin whose median "
             f"exceeds {100 * WITHIN:g} %, *departs at* that bin's inner edge (its median in "
             "brackets), the *5 % band* the longest run of bins within 5 % wherever it lies; "
             "L2 errors are relative, volume-weighted (m/rho), over r < R_ode/2; the rms "
             "columns are the per-particle rms of f/f_ode - 1 (unweighted) over the particles "
             "inside 0.3 R_ode and R_ode/2, T's then rho's (the balanced star's targets: "
             "1.5 % and 2 %).",
             "",
             "**The paper's claim** (Brookshaw 1994, constant masses): the SPH star follows "
             "the ODE star to within about 5 % over about one half of the radius. "
             + _claim(data, "balanced") + " " + _claim(data, "hydrostatic"),
             "",
             table(_HEADER, [_row(run) for run in data.runs]),
             "",
             "The order below is the hydrostatic path's (two balanced stars give no fit).",
             _order_text(data),
             ""]
    if data.quick:
        lines += [f"Quick preview: {QUICK[0]} particles asked, both paths and both mass "
                  f"laws; the full report runs the balanced star at "
                  f"{', '.join(map(str, BALANCED))} and the hydrostatic path's sweep at "
                  f"{', '.join(map(str, RESOLUTIONS))} (equal masses), and shows equal masses "
                  f"at {HEADLINE} and variable masses at {VARIABLE}.", ""]
    lines += _figures(data, fig_dir)
    return "\n".join(lines)


def finish_star_study(started: _Started, fig_dir: Path) -> str:
    """Collect the runs, compute the section's numbers, draw its figures, return markdown."""
    return render_star_section(collect_star_study(started), fig_dir)
