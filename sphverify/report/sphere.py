"""The SPH sphere's convergence: implicit sweeps far beyond the explicit ones, the time error
beside the spatial error, and error against wall time for every method.

For each sphere scene (sphere-robin, sphere-radiative, sphere-kramers) the section sweeps SPH
with TR-BDF2 (:data:`IMPLICIT`) in the :data:`VARIANTS`: Brookshaw's surface term (the law at
each particle's temperature) and the law at the surface temperature extrapolated over each
particle's depth (``flux_at = "surface"``, :meth:`sphverify.sph.radiating.RadiatingBody.
surface_temperature`) on the lattice and on a relaxed glass, beside SPH explicit (the scene's
own sweep), FiPy and scikit-fem (P1).
It estimates TR-BDF2's time error by Richardson extrapolation in time (the same run at twice
the steps) and fits the observed order in h. Runs go through the sweeps, so they are stored and
reused like every other run of the report.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from sphverify.report.case_section import reference_note, reproduce_command
from sphverify.report.figures import convergence_figure, cost_figure
from sphverify.report.render import slug, table
from sphverify.catalogue import expectation, make_scene
from sphverify.sweep import SharedReference, start_sweep
from sphverify.verify import fit_order

__all__ = ["SPHERE_SCENES", "VARIANTS", "IMPLICIT", "start_sphere_study",
           "finish_sphere_study", "sphere_summary"]

SPHERE_SCENES = ("sphere-robin", "sphere-radiative", "sphere-kramers")


@dataclass(frozen=True)
class Variant:
    """An implicit SPH sweep of the study: its label, SPH options and particles per radius
    per scene (n = 40 is 2.7e5 particles)."""

    label: str
    options: dict
    resolutions: dict


_ALL = (6, 8, 12, 16, 24, 32, 40)
#: TR-BDF2 with 16 steps to t_end: its time error (measured below) is far below the spatial one
IMPLICIT = {"integrator": "tr-bdf2", "n_steps": 16}
VARIANTS = (
    Variant("sph implicit, flux at T_s", {"flux_at": "surface"},
            dict.fromkeys(SPHERE_SCENES, _ALL)),
    Variant("sph implicit, flux at T_s, glass", {"flux_at": "surface", "placement": "glass"},
            {"sphere-robin": _ALL[:-1], "sphere-radiative": _ALL[:-1],
             "sphere-kramers": _ALL[:-2]}),
    Variant("sph implicit, Brookshaw", {"flux_at": "particle"},
            dict.fromkeys(SPHERE_SCENES, _ALL[:-2])),
    # Brookshaw's operator renormalised by its second moment (docs/notes/renormalised-operator.md)
    Variant("sph implicit, flux at T_s, renormalised",
            {"flux_at": "surface", "operator": "renormalised"},
            dict.fromkeys(SPHERE_SCENES, _ALL)),
    Variant("sph implicit, flux at T_s, glass, renormalised",
            {"flux_at": "surface", "placement": "glass", "operator": "renormalised"},
            {"sphere-robin": _ALL[:-1], "sphere-radiative": _ALL[:-1],
             "sphere-kramers": _ALL[:-2]}),
)
QUICK = (6, 8)
#: where the time error is measured (the same run at twice the steps), on the first variant
TIME_CHECK = (8, 16)
DOUBLED = {**IMPLICIT, **VARIANTS[0].options, "n_steps": 2 * IMPLICIT["n_steps"]}
GRID = ("fipy", "skfem")


TITLE = "The SPH sphere: convergence out to 2.7e5 particles"
_ANCHOR = slug(TITLE)


@dataclass
class _Started:
    scene: str
    sweeps: dict  # label -> PendingSweep
    doubled: object  # PendingSweep of the implicit runs at twice the steps
    overrides: dict = field(default_factory=dict)  # the scene's (a quick preview's)


def start_sphere_study(quick: bool, store, executor) -> list[_Started]:
    """Submit every run of the section to ``executor`` (stored runs are reused)."""
    started = []
    for name in SPHERE_SCENES:
        # a quick preview takes the scene's quick parameters, as the case sections do; its
        # runs' store keys name the quick reference they are measured against
        # (sphverify.sweep.planned_reference), so where that is another run than the full
        # one they are stored apart from the full runs
        overrides = dict(make_scene(name).quick_params) if quick else {}
        scene = make_scene(name, overrides)
        reference = (None if scene.exact is not None
                     else SharedReference(executor, name, overrides, quick))
        sweeps = {}
        for variant in VARIANTS:
            resolutions = QUICK if quick else variant.resolutions[name]
            sweeps[variant.label] = start_sweep(name, "sph", resolutions, overrides,
                                                options={**IMPLICIT, **variant.options},
                                                store=store, executor=executor,
                                                reference=reference)
        checks = QUICK[-1:] if quick else TIME_CHECK
        sweeps["sph explicit (Heun)"] = start_sweep(
            name, "sph", expectation(scene).sweep_resolutions("sph", quick), overrides, store=store,
            executor=executor, reference=reference)
        for method in GRID:
            resolutions = expectation(scene).sweep_resolutions(method, quick)
            sweeps[method] = start_sweep(name, method, resolutions, overrides, store=store,
                                         executor=executor, reference=reference)
        doubled = start_sweep(name, "sph", checks, overrides, options=DOUBLED, store=store,
                              executor=executor, reference=reference)
        started.append(_Started(name, sweeps, doubled, overrides))
    return started


def _time_errors(implicit, doubled) -> dict[int, float]:
    """Richardson in time for a second-order scheme: the error of the run at
    :math:`\\Delta t` is :math:`|T_{\\Delta t} - T_{\\Delta t/2}|\\cdot 2^2/(2^2 - 1)`, relative
    L2, from the stored profiles (both runs sample the same particles)."""
    import numpy as np

    runs = {r["n"]: r for r in implicit.runs}
    out = {}
    for fine in doubled.runs:
        coarse = runs[fine["n"]]
        T1, T2 = np.asarray(coarse["profile"]["T"]), np.asarray(fine["profile"]["T"])
        out[fine["n"]] = float(np.linalg.norm(T1 - T2) / np.linalg.norm(T2) * 4.0 / 3.0)
    return out


def finish_sphere_study(started: list[_Started], fig_dir: Path) -> str:
    """Collect the runs, draw the figures and return the markdown section."""
    lines = [f"## {TITLE}", "",
             f"SPH with TR-BDF2 ({IMPLICIT['n_steps']} steps to t_end, Newton on the sparse "
             "Jacobian) beside the explicit sweep (Heun at 0.4 of the Gershgorin step limit), "
             "FiPy and scikit-fem P1. Errors are relative L2 against the eigen-series "
             "(sphere-robin) or the scene's reference run; the time error of TR-BDF2 is "
             "estimated by Richardson extrapolation in time from the same run at twice the "
             "steps.", "",
             "Two surface terms: *Brookshaw's* evaluates the boundary law at each layer "
             "particle's own temperature; but T rises inwards from the surface with the "
             "gradient F(T_s)/k, so a particle at depth z sees T_s + z F/k and the layer "
             "over-cools by a factor 1 + H z/k (about 1 + 1.2/n for a lattice ball): a "
             "first-order error with a large constant. *Flux at T_s* evaluates the law at "
             "the surface temperature extrapolated over each particle's depth by the boundary "
             "condition itself (T_s + z F(T_s)/k = T_i, solved per particle). *Glass*: flux "
             "at T_s on particles cut from a periodic glass relaxed to an rms density scatter "
             "of 2.5e-3 (`sphverify.sph.glass`), with the surface function cut at q = 0.1 and "
             "rescaled (SPH option `q_floor`), so that the interior's disorder, |n| of a few "
             "per cent at every resolution, does not radiate; without the floor that noise's "
             "share of the luminosity grows as n and so does the error. *Renormalised*: "
             "Brookshaw's pair weights times (s_i + s_j)/2, s = d/M_i with M_i the particle's "
             "discrete second moment, where the neighbourhood is full (SPH option `operator`; "
             "it removes the operator's lattice sum and conserves energy; "
             "docs/notes/renormalised-operator.md).", ""]
    targets = []
    for item in started:
        sweeps = {label: pending.result() for label, pending in item.sweeps.items()}
        scene = make_scene(item.scene, item.overrides)
        targets += _target_rows(item.scene, sweeps)
        lines += [f"### {item.scene}: SPH sweeps", ""]
        doubled = item.doubled.result()
        time_errors = _time_errors(sweeps[VARIANTS[0].label], doubled)
        for variant in VARIANTS:
            label = variant.label
            implicit = sweeps[label]
            rows = []
            for run in implicit.runs:
                checked = variant is VARIANTS[0] and run["n"] in time_errors
                rows.append([run["n"], run["dof"], f"{run['errors']['l2']:.3e}",
                             f"{time_errors[run['n']]:.1e}" if checked else "-",
                             f"{run['wall_s']:.1f}", run["steps"]])
            fit = fit_order(implicit.resolutions, implicit.errors("l2"))
            tail = fit_order(implicit.resolutions[-3:], implicit.errors("l2")[-3:])
            command = reproduce_command(item.scene, "sph", implicit.resolutions,
                                        item.overrides, {**IMPLICIT, **variant.options})
            against = reference_note(scene, implicit.runs)
            if variant is VARIANTS[0]:  # the time error needs the runs at twice the steps too
                again = reproduce_command(item.scene, "sph", doubled.resolutions,
                                          item.overrides, DOUBLED)
                against += (f"; the time error, by Richardson in time against the same runs "
                            f"at twice the steps: `{again}`{reference_note(scene, doubled.runs)}")
            lines += [f"*{label}:*", "",
                      table(["n per radius", "particles", "L2 error", "time error", "wall s",
                             "steps"], rows), "", f"Reproduce: `{command}`{against}", "",
                      f"Observed order in h: {fit.order:.2f} ± {fit.stderr:.2f} over all n, "
                      f"{tail.order:.2f} over the finest three.", ""]
        stem = f"sphere-study-{item.scene}"
        convergence_figure(fig_dir / f"{stem}-convergence.png", f"{item.scene}: SPH",
                           [(label, sw.resolutions, sw.errors("l2"))
                            for label, sw in sweeps.items() if label.startswith("sph")],
                           slopes=(1, 2))
        cost_figure(fig_dir / f"{stem}-cost.png", f"{item.scene}: error against wall time",
                    [(label, [r["wall_s"] for r in sw.runs], sw.errors("l2"))
                     for label, sw in sweeps.items()])
        lines += [f"![convergence](fig/{stem}-convergence.png) ![cost](fig/{stem}-cost.png)",
                  ""]
    lines += ["### The targets", "",
              f"Errors decreasing monotonically in n, a fitted order of at least {TARGET_ORDER} "
              f"in h and an error below {TARGET_ERROR:.1%} at {TARGET_N} per radius (for "
              f"{' and '.join(TARGET_SCENES)}; sphere-kramers is shown beside them):", "",
              table(["scene", "variant", f"error at {TARGET_N}", "order", "monotone",
                     "all three"], targets), ""]
    return "\n".join(lines)


#: the issue's targets for the SPH sphere: order in h, error at TARGET_N per radius, for the
#: TARGET_SCENES (sphere-kramers is shown beside them)
TARGET_ORDER, TARGET_ERROR, TARGET_N = 0.9, 5e-3, 32
TARGET_SCENES = ("sphere-robin", "sphere-radiative")


def sphere_summary(started: list[_Started]) -> list[str]:
    """The summary's lines for the study: per scene, the implicit variant with the smallest
    error at :data:`TARGET_N` per radius among those that reach it, judged against the
    targets (:data:`TARGET_SCENES` only: the others have none); in a quick preview, where none
    reaches it, at the finest resolution all variants measured, not judged. The scene's
    default, explicit SPH, is the case's row above it."""
    rows = []
    for item in started:
        sweeps = [(variant.label, item.sweeps[variant.label].result()) for variant in VARIANTS]
        targets = {row[1]: row[-1] for row in _target_rows(item.scene, dict(sweeps))}
        reaching = [(label, sweep) for label, sweep in sweeps if TARGET_N in sweep.resolutions]
        if reaching:
            sweeps, finest = reaching, TARGET_N
        else:
            common = set.intersection(*(set(sweep.resolutions) for _, sweep in sweeps))
            if not common:
                raise ValueError(f"{item.scene}: the variants share no resolution")
            finest = max(common)
        measured = []
        for label, sweep in sweeps:
            errors = dict(zip(sweep.resolutions, sweep.errors("l2")))
            order = fit_order(sweep.resolutions, sweep.errors("l2")).order
            if item.scene not in TARGET_SCENES:
                judged = "no target"
            elif finest == TARGET_N:
                judged = targets[label]
            else:
                judged = f"not judged (no run at {TARGET_N})"
            measured.append((errors[finest], [item.scene, label, finest, f"{errors[finest]:.2e}",
                                              f"{order:.2f}", judged]))
        rows.append(min(measured, key=lambda pair: pair[0])[1])
    if not rows:
        return []
    return ["### The SPH sphere's best variant", "",
            f"Per scene the implicit SPH variant of [the sphere study](#{_ANCHOR}) with the "
            f"smallest error at {TARGET_N} per radius (in a preview, at the finest resolution "
            "all variants measured), and its targets (monotone errors, a fitted order of at "
            f"least {TARGET_ORDER}, below {TARGET_ERROR:.1%} at {TARGET_N} per radius; for "
            f"{' and '.join(TARGET_SCENES)} only):", "",
            table(["scene", "best SPH variant", "n per radius", "error", "order", "targets"],
                  rows), ""]


def _target_rows(scene: str, sweeps) -> list[list]:
    rows = []
    for variant in VARIANTS:
        sweep = sweeps[variant.label]
        errors = dict(zip(sweep.resolutions, sweep.errors("l2")))
        order = fit_order(sweep.resolutions, sweep.errors("l2")).order
        monotone = all(b < a for a, b in zip(sweep.errors("l2"), sweep.errors("l2")[1:]))
        at = errors.get(TARGET_N)
        met = at is not None and at < TARGET_ERROR and order >= TARGET_ORDER and monotone
        rows.append([scene, variant.label, "-" if at is None else f"{at:.2e}",
                     f"{order:.2f}", "yes" if monotone else "no", "met" if met else "not met"])
    return rows
