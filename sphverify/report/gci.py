"""A case's grid convergence index table and the reference its errors are measured against.

The numbers come from :mod:`sphverify.verify.gci` (the functional, Richardson's order,
the extrapolated value, the GCI); this module only lays them out: one row per grid method
(the three finest resolutions of its sweep), the data written beside the table as CSV in the
report's ``fig/`` folder, and, where the case's reference is a pinned file
(:mod:`sphverify.pinned`), the file named with its settings and its estimated error.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from sphverify.cases.diffusion import GRID_METHODS
from sphverify.pinned import load_pinned, pinned_summary
from sphverify.report.render import table
from sphverify.verify.gci import FUNCTIONAL, GCIRow, gci_row, scene_exact_mean, volume_mean

__all__ = ["gci_rows", "gci_lines", "reference_lines", "gci_table", "GCI_HEADER"]


def _mean_of(run: dict) -> float | None:
    return (run.get("functionals") or {}).get("volume_mean")


def _target(scene, sweeps) -> tuple[float | None, str]:
    """The functional's exact value (or the pinned reference's) and what it is: ``"exact"``,
    ``"reference"`` (the pinned file's) or ``""`` (none)."""
    if scene.exact is not None:
        t = sweeps[0].runs[-1]["t"]
        return scene_exact_mean(scene, math.inf if t is None else t), "exact"
    if any((run.get("reference") or {}).get("source") == "pinned"
           for sw in sweeps for run in sw.runs):
        pinned = load_pinned(scene)
        if pinned is not None:
            return volume_mean(pinned.fields[scene.field], pinned.weights), "reference"
    return None, ""


def gci_rows(scene, sweeps) -> tuple[list[tuple[str, GCIRow]], str]:
    """``(method, row)`` for each grid method's sweep, and what the rows' ``exact`` value is
    (``"exact"``, ``"reference"`` for the pinned file's, or ``""`` when there is none)."""
    grid = [sw for sw in sweeps if sw.method in GRID_METHODS]
    if not grid:
        return [], ""
    target, source = _target(scene, grid)
    rows = [(sw.method, gci_row(sw.resolutions, [_mean_of(run) for run in sw.runs], target))
            for sw in grid]
    return rows, source


def _value(v: float | None) -> str:
    return "-" if v is None else format(v, ".11g")


def _percent(v: float | None) -> str:
    return "-" if v is None else format(100.0 * v, ".2e")


GCI_HEADER = ["method", "N (fine, medium, coarse)", "⟨T⟩ fine", "⟨T⟩ medium", "⟨T⟩ coarse",
              "r", "observed p", "extrapolated ⟨T⟩", "{target} ⟨T⟩", "GCI_fine (%)",
              "GCI_23/(r^p GCI_12)", "p, next coarser three", "error of ⟨T⟩ fine (%)",
              "GCI_fine bounds it"]


def gci_table(rows: list[tuple[str, GCIRow]], source: str) -> tuple[list[str], list[list[str]]]:
    """The markdown header and cells of the rows; a row whose order cannot be observed carries
    its words in the order's cell and no numbers after it."""
    header = [h.format(target=source or "exact") for h in GCI_HEADER]
    cells = []
    for method, row in rows:
        values = list(row.values) + [None] * (3 - len(row.values))
        line = [f"`{method}`", ", ".join(str(n) for n in row.resolutions),
                *(_value(v) for v in values),
                "-" if row.ratio is None else format(row.ratio, ".3g")]
        study = row.study
        if study is None:
            line += [row.status, "-", _value(row.exact), "-", "-", "-",
                     _percent(row.true_error), "-"]
        else:
            line += [format(study.order, ".2f"), _value(study.extrapolated), _value(row.exact),
                     _percent(study.gci_fine), format(study.asymptotic, ".6f"),
                     "-" if row.coarser_order is None else format(row.coarser_order, ".2f"),
                     _percent(row.true_error),
                     "-" if row.bounded is None else ("yes" if row.bounded else "no")]
        cells.append(line)
    return header, cells


def _write_csv(path: Path, rows: list[tuple[str, GCIRow]], source: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    records = [{"functional": FUNCTIONAL, "method": method, **row.as_dict(),
                "target": source or None} for method, row in rows]
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(records[0]))
        writer.writeheader()
        for record in records:
            writer.writerow({k: "" if v is None else (repr(v) if isinstance(v, float) else v)
                             for k, v in record.items()})
    return path


def gci_lines(scene, sweeps, fig_dir: Path, stem: str) -> list[str]:
    """The GCI table of a case's grid sweeps (none without one), its data written to
    ``fig_dir/STEM-gci.csv`` and linked."""
    rows, source = gci_rows(scene, sweeps)
    if not rows:
        return []
    path = _write_csv(fig_dir / f"{stem}-gci.csv", rows, source)
    t = sweeps[0].runs[-1]["t"]
    when = "the steady state" if t is None else f"t = {t:g}"
    safety = next((row.study.safety for _, row in rows if row.study is not None), 1.25)
    target = {"exact": "beside it the exact value (the closed form integrated to 1e-12)",
              "reference": "beside it the pinned reference's value (the pinned file named above)",
              "": "the scene has no exact value"}[source]
    header, cells = gci_table(rows, source)
    return [f"Grid convergence index (Roache; ASME V&V 20) of the volume-weighted mean "
            f"temperature ⟨T⟩ = ∫T dV / ∫dV at {when}, the thermal energy left per unit heat "
            f"capacity, from each method's three finest resolutions: observed order p by "
            f"Richardson, the extrapolated value, GCI_fine with safety factor {safety:g}, and "
            f"GCI_23/(r^p GCI_12), near 1 in the asymptotic range (with p observed on the "
            f"same three it is ⟨T⟩ fine / ⟨T⟩ medium identically, so it is near 1 by "
            f"construction; where the sweep has a fourth resolution, the order observed on "
            f"the next coarser three is beside it, the check that can fail); {target}, so that "
            f"the fine value's error can be set against GCI_fine. "
            f"Data: [{path.name}](fig/{path.name}).", "",
            table(header, cells), ""]


def _number(v: Any) -> str:
    return "-" if v is None else (format(v, ".2e") if isinstance(v, float) else str(v))


def reference_lines(scene, sweeps) -> list[str]:
    """What a case without a closed form is measured against: the pinned file (path, method,
    resolution and settings, estimated error as the file records it), or the run computed
    for the report."""
    sources = {}
    for sw in sweeps:
        for run in sw.runs:
            reference = run.get("reference") or {}
            if reference.get("source") in ("pinned", "computed"):
                sources.setdefault(reference["source"], reference)
    lines = []
    if "pinned" in sources:
        info = pinned_summary(scene.name)
        if info is not None and Path(info["file"]).name == sources["pinned"]["file"]:
            options = ", ".join(f"`{k} = {v}`" for k, v in info["options"].items())
            error = info["estimated_error"]
            luminosity = ("" if error.get("luminosity_order") is None
                          else f" (order {error['luminosity_order']:.2f})")
            lines += [f"Reference: the pinned file `{info['file']}`, method "
                      f"`{info['method']}` at N = {info['resolution']} ({info['dof']} degrees "
                      f"of freedom) to t = {info['t']:g} in {info['n_steps']} "
                      f"{info['time_scheme']} steps graded {info['time_grading']:g}; options "
                      f"{options}; made by code {info['code']['fingerprint']} (git "
                      f"{info['code']['git_commit'][:10]}). Its estimated error, as the file "
                      f"records it: time {_number(error.get('time_l2'))} and space "
                      f"{_number(error.get('space_l2'))} (relative L2; observed order "
                      f"{error['observed_order']:.2f}), GCI of the final luminosity "
                      f"{_number(error.get('luminosity_gci'))}{luminosity}.", ""]
    if "computed" in sources:
        computed = sources["computed"]
        lines += [f"Reference: `{computed['method']}` at N = {computed['n']}, computed for "
                  f"this report (no pinned file holds these parameters).", ""]
    return lines
