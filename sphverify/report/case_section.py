"""One case of the report: submit its sweeps, then render its tables, verdicts and figures.

The figures are drawn by ``figures`` (an executor, the report's process pool) when one is
given, so that a report re-rendered from its store draws them on every core; the futures are
in :attr:`CaseResult.figures`."""

from __future__ import annotations

import dataclasses
import math
import shlex
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sphverify.methods import get_method, resolve_options
from sphverify.report.cases import ReportCase
from sphverify.report.figures import convergence_figure, cost_figure, profile_figure
from sphverify.report.gci import gci_lines, reference_lines
from sphverify.report.render import table
from sphverify.catalogue import expectation, make_scene
from sphverify.sweep import SharedReference, Sweep, planned_reference, start_sweep, submit
from sphverify.verify import check_band, observed_orders
from sphverify.verify.star import check_requirements

__all__ = ["CaseResult", "StartedCase", "start_case", "finish_case", "verdict_label",
           "reproduce_command", "reference_note",
           "PASS", "FAIL", "STALLED", "CONFIRMED", "REFUTED", "OBSERVED"]


@dataclass
class CaseResult:
    case: ReportCase
    sweeps: list[Sweep]
    markdown: str
    summary: list[list[Any]]
    figures: list = field(default_factory=list)  # futures of the figures being drawn


def _fmt(value, spec=".3e") -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else format(value, spec)
    return str(value)


def _dense_exact(scene, runs):
    x_max = max(max(r["profile"]["x"]) for r in runs)
    x = np.linspace(0.0, x_max, 400)
    t = runs[0]["t"]
    return x, scene.exact(x, math.inf if t is None else t)


@dataclass
class StartedCase:
    case: ReportCase
    scene: Any
    overrides: dict
    preview: bool
    pending: list


#: the verdicts: against a band (PASS, stalled at N, FAIL), for a predicted failure, and for
#: no expectation
PASS, FAIL = "PASS", "FAIL"
STALLED = "stalled at N"
CONFIRMED, REFUTED = "predicted failure, confirmed", "predicted failure, refuted"
OBSERVED = "observed"


def _argument(value) -> str:
    if isinstance(value, np.generic):
        value = value.item()  # np.float64(3.0) is 3.0 on the command line
    if isinstance(value, bool):
        return "true" if value else "false"
    return shlex.quote(repr(value) if isinstance(value, float) else str(value))


def _same_reference(a: dict, b: dict) -> bool:
    return all(a.get(k) == b.get(k) for k in ("source", "file", "method", "n"))


def _reference_words(reference: dict) -> str:
    if reference.get("source") == "pinned":
        return f"the pinned file `{reference['file']}`"
    return f"`{reference.get('method')}` at N = {reference.get('n')}"


def reference_note(scene, runs) -> str:
    """The note after a sweep's reproduce command when its ``runs`` were measured against
    another reference than the command's (:func:`sphverify.sweep.planned_reference`; a
    preview's quick one, say): the one they were; "" when it is the same, or the scene has a
    closed form."""
    if scene.exact is not None:
        return ""
    command = planned_reference(scene)
    used = []
    for run in runs:
        reference = run.get("reference") or {}
        if not any(_same_reference(reference, seen) for seen in used):
            used.append(reference)
    if all(_same_reference(reference, command) for reference in used):
        return ""
    return (f" (the errors above are against {' and '.join(map(_reference_words, used))}; "
            f"the command's against {_reference_words(command)})")


def reproduce_command(scene: str, method: str, resolutions, overrides=None,
                      options=None) -> str:
    """The ``sphverify sweep`` command that computes a sweep again: the scene's parameter
    ``overrides`` as ``--set``, the method's ``options`` as ``--option`` (the others at their
    defaults)."""
    words = ["sphverify sweep", scene, "--method", method, "--n", *map(str, resolutions)]
    words += [f"--set {k}={_argument(v)}" for k, v in (overrides or {}).items()]
    words += [f"--option {k}={_argument(v)}" for k, v in (options or {}).items()]
    return " ".join(words)


def verdict_label(result, predicted_failure: str = "") -> str:
    """The verdict of a :class:`~sphverify.verify.BandResult` (or a bare passed/failed):
    PASS, ``stalled at N = n`` (the finest pair's order below the band: out of the
    asymptotic range) or FAIL; for a case predicted to fail its band (a negative result of
    the paper or of the analysis), whether the prediction is confirmed or refuted."""
    passed = result if isinstance(result, bool) else result.passed
    if predicted_failure:
        return REFUTED if passed else CONFIRMED
    return (PASS if passed else FAIL) if isinstance(result, bool) else result.label


def band_in_words(band) -> str:
    """The band in words: the expected order and the error bound."""
    parts = [] if band.order is None else [f"order {band.order:g} ± {band.tol:g}"]
    if math.isfinite(band.max_error):
        parts.append(f"error ≤ {band.max_error:.1e}")
    return ", ".join(parts) or "none"


def start_case(case: ReportCase, quick: bool, store, executor) -> StartedCase:
    """Submit every run of a case (and its one shared reference run) to the pool."""
    overrides = dict(case.overrides)
    preview = quick  # the small resolutions only (and any quick parameters of the scene)
    if preview:
        overrides = {**make_scene(case.scene, overrides).quick_params, **overrides}
    scene = make_scene(case.scene, overrides)
    methods = case.methods or tuple(m for m in scene.methods if m != "exact")
    reference = None
    if scene.exact is None:
        reference = SharedReference(executor, case.scene, overrides, quick)
    pending = []
    for m in methods:
        options = resolve_options(scene, m, case.options if m == "sph" else None)
        resolutions = expectation(scene).sweep_resolutions(m, quick, options)
        pending.append(start_sweep(case.scene, m, resolutions, overrides, options, store=store,
                                   executor=executor, reference=reference))
    return StartedCase(case, scene, overrides, preview, pending)


def finish_case(started: StartedCase, fig_dir: Path, figures=None) -> CaseResult:
    case, scene, overrides, preview = (started.case, started.scene, started.overrides,
                                       started.preview)
    sweeps = [p.result() for p in started.pending]
    field_name = scene.field
    lines = [f"### {case.title}", ""]
    if scene.description and scene.description != case.title:
        lines += [scene.description[0].upper() + scene.description[1:] + ".", ""]
    if case.note:
        lines += [f"*{case.note}*", ""]
    changed = ", ".join(f"`{k} = {v}`" for k, v in overrides.items())
    chosen = ", ".join(f"`{k} = {v}`" for k, v in case.options.items())
    lines += [f"Scene `{case.scene}`" + (f" with {changed}" if changed else "")
              + f"; terms: {', '.join(scene.terms)}"
              + (f"; SPH options {chosen}" if chosen else "") + ".", ""]
    if preview:
        lines += ["*Quick preview: the small resolutions only, so an error bound meant for the "
                  "finest resolution of the full sweep may not be met; the verdicts below are "
                  "indicative and the full report judges.*", ""]
    lines += reference_lines(scene, sweeps)
    summary = []
    for sw in sweeps:
        band = expectation(scene).band(sw.method, sw.options)
        errors_l2 = sw.errors(band.norm if band else "l2")
        try:
            local = [math.nan] + observed_orders(sw.resolutions, sw.errors("l2")).tolist()
        except ValueError:
            local = [math.nan] * len(sw.runs)
        header = ["N", "L1", "L2", "Linf", "order (L2)", "wall s", "steps", "dof"]
        # a band on a norm of its own (the star's inner half) shows it beside the three
        extra_norm = band.norm if band and band.norm not in ("l1", "l2", "linf") else None
        if extra_norm:
            header.insert(4, extra_norm.replace("_", " ").capitalize())
        header += list(case.meta_columns)
        timed = any(run["meta"].get("time_error_l2") is not None for run in sw.runs)
        if timed:
            header.append("time error (L2)")
        rows = []
        for run, p in zip(sw.runs, local):
            e = run["errors"]
            row = [run["n"], _fmt(e["l1"]), _fmt(e["l2"]), _fmt(e["linf"]), _fmt(p, ".2f"),
                   _fmt(run["wall_s"], ".3f"), run["steps"], run["dof"]]
            if extra_norm:
                row.insert(4, _fmt(e.get(extra_norm)))
            row += [_fmt(run["meta"].get(c), ".3g") for c in case.meta_columns]
            if timed:  # the run's own estimate of its time error, beside the L2 error
                row.append(_fmt(run["meta"].get("time_error_l2"), ".1e"))
            if run.get("energy_error") is not None:
                row.append(_fmt(run["energy_error"], ".1e"))
            rows.append(row)
        if any(run.get("energy_error") is not None for run in sw.runs):
            header.append("energy error")
        given = case.options if sw.method == "sph" else None  # as start_case passes them
        command = reproduce_command(case.scene, sw.method, sw.resolutions, overrides, given)
        against = reference_note(scene, sw.runs)
        lines += [f"Method `{sw.method}`:", "", table(header, rows), "",
                  f"Reproduce: `{command}`{against}", ""]
        if band is not None:
            verdict = check_band(band, sw.resolutions, errors_l2)
            missed = check_requirements(case.requirements, sw.runs[-1]["meta"])
            if missed:  # the band alone does not make the physics: a figure missed fails
                why = "; ".join(missed) if verdict.why == "within band" else \
                    "; ".join([verdict.why] + missed)
                verdict = dataclasses.replace(verdict, passed=False, verdict=FAIL, why=why)
            expected = band_in_words(band)
            status = verdict_label(verdict, case.predicted_failure)
            if preview:
                status += " (preview)"
            predicted = (f" Predicted to fail: {case.predicted_failure}."
                         if case.predicted_failure else "")
            local = ("" if math.isnan(verdict.local_order)
                     else f"; finest pair's local order {verdict.local_order:.2f}")
            lines += [f"Fitted {band.norm.upper()} order {verdict.order:.2f} ± "
                      f"{verdict.order_stderr:.2f}{local}; finest error "
                      f"{verdict.finest_error:.2e}; "
                      f"expected {expected}: **{status}** ({verdict.why}). {band.reason}"
                      f"{predicted}", ""]
            summary.append([case.title, sw.method, sw.resolutions[-1],
                            _fmt(verdict.finest_error), f"{verdict.order:.2f}", expected, status])
        else:
            summary.append([case.title, sw.method, sw.resolutions[-1],
                            _fmt(sw.errors("l2")[-1]), f"{sw.order('l2'):.2f}", "none",
                            OBSERVED])
    stem = case.key
    lines += gci_lines(scene, sweeps, fig_dir, stem)
    finest = [sw.runs[-1] for sw in sweeps]
    curves = [(f"{sw.method} N={run['n']}", run["profile"]["x"], run["profile"][field_name])
              for sw, run in zip(sweeps, finest)]
    reference = None
    if scene.exact is not None:
        x, y = _dense_exact(scene, finest)
        reference = ("exact", x, y)
    when = "steady state" if scene.steady else f"t = {scene.t_end:g}"
    position = "r" if scene.domain[1] else "x"
    counts = sorted({get_method(sw.method).resolution for sw in sweeps})
    drawn = [submit(figures, profile_figure, fig_dir / f"{stem}-profile.png",
                    f"{case.title}, {when}", curves, reference, field_name, position),
             submit(figures, convergence_figure, fig_dir / f"{stem}-convergence.png",
                    case.title, [(sw.method, sw.resolutions, sw.errors("l2")) for sw in sweeps],
                    (1, 2, 3), "l2", "; ".join(counts)),
             submit(figures, cost_figure, fig_dir / f"{stem}-cost.png", case.title,
                    [(sw.method, [r["wall_s"] for r in sw.runs], sw.errors("l2"))
                     for sw in sweeps])]
    if figures is None:
        for figure in drawn:
            figure.result()  # drawn here, now
    lines += [f"![profile](fig/{stem}-profile.png) ![convergence](fig/{stem}-convergence.png) "
              f"![cost](fig/{stem}-cost.png)", ""]
    return CaseResult(case, sweeps, "\n".join(lines), summary, drawn)


