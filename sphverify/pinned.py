"""Pinned reference solutions: high-resolution runs stored in ``references/``, with provenance.

A scene without a closed form is measured against its reference method at a fine resolution.
Recomputing that run for every report costs minutes; a pinned reference is the run itself,
stored once as a small JSON file (``references/pinned-SCENE.json``) holding

- ``profile`` {``x``, ``T``}: the final temperature at the run's sample points (skfem-p2: four
  Gauss points per element), and ``luminosity`` {``t``, ``L``} (every ``stride``-th level);
- the scene ``params``, ``method``, its ``options`` (the grid method's time settings:
  scheme, grading, step count, 0 for one chosen by the resolution), ``resolution``, the steps
  taken (``n_steps``, ``time_scheme``, ``time_grading``) and the code version (``code``: the
  package's source fingerprint and the git commit) that made it;
- ``estimated_error``: the time error (the run's half-step Richardson estimate), the spatial
  error :math:`\\|T_N - T_{N/2}\\|/(2^p - 1)` (relative L2; :math:`p` the observed order of the
  three finest runs), and Roache's GCI (fine grid, safety factor 1.25) of the final luminosity
  (or, where the three agree to round-off and no order can be observed, their spread).

:func:`load_pinned` returns it as a :class:`~sphverify.solution.Solution` when the scene's
parameters are the pinned ones and the reference method's default options the pinned
options, so :func:`sphverify.sweep.reference_for` uses it instead of a new run.
``python -m sphverify.pinned SCENE`` regenerates a file (slow: minutes).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from sphverify.scene import Scene
from sphverify.catalogue import make_scene
from sphverify.solution import Cost, Solution

__all__ = ["pinned_path", "load_pinned", "pinned_summary", "make_pinned", "PINNED_RESOLUTION"]

#: resolution of the pinned runs: twice the reference the report would otherwise compute
PINNED_RESOLUTION = 512
_LUMINOSITY_STRIDE = 8


def pinned_path(name: str) -> Path:
    """Where the pinned reference of scene ``name`` lives: ``references/`` of the source tree
    this module belongs to, else the installed ``sphverify.references`` data."""
    filename = f"pinned-{name}.json"
    local = Path(__file__).resolve().parents[1] / "references" / filename
    if local.exists():
        return local
    from importlib.resources import files
    return Path(str(files("sphverify.references") / filename))


def pinned_summary(name: str) -> dict | None:
    """What the pinned reference file of scene ``name`` records about itself, without its
    profile and luminosity: ``file`` (its path relative to the repository, or the installed
    package data's path), ``method``, ``resolution``, ``dof``, ``t``, ``options``, the steps
    taken (``n_steps``, ``time_scheme``, ``time_grading``), ``params``, ``code`` and
    ``estimated_error``; None when there is no such file."""
    path = pinned_path(name)
    if not path.exists():
        return None
    data = json.loads(path.read_text())
    root = Path(__file__).resolve().parents[1]
    try:
        shown = path.resolve().relative_to(root).as_posix()
    except ValueError:  # installed: the package data's own path
        shown = str(path)
    return {"file": shown, **{key: value for key, value in data.items()
                              if key not in ("profile", "luminosity")}}


def _same(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    return set(a) == set(b) and all(
        (isinstance(a[k], float) and isinstance(b[k], (int, float))
         and math.isclose(a[k], b[k], rel_tol=1e-12)) or a[k] == b[k] for k in a)


def load_pinned(scene: Scene, min_resolution: int = 0) -> Solution | None:
    """The pinned reference of ``scene`` as a Solution, or None when there is none, when it was
    made with other parameters, or at a resolution below ``min_resolution``."""
    path = pinned_path(scene.name)
    if not path.exists():
        return None
    data = json.loads(path.read_text())
    if not _same(dict(scene.params), data["params"]) or data["resolution"] < min_resolution:
        return None
    from sphverify.methods import resolve_options

    if not _same(resolve_options(scene, data["method"]), data["options"]):
        return None  # the reference method's defaults are not the pinned run's
    x = np.asarray(data["profile"]["x"], dtype=float)
    t, L = (np.asarray(data["luminosity"][k], dtype=float) for k in ("t", "L"))
    return Solution(
        scene=scene.name, method=data["method"], resolution=data["resolution"],
        params=dict(scene.params), x=x, fields={"T": np.asarray(data["profile"]["T"])},
        weights=np.asarray(data["profile"]["weights"], dtype=float), t=data["t"],
        cost=Cost(wall_s=0.0, steps=data["n_steps"], dof=data["dof"]), luminosity=(t, L),
        meta={"pinned": str(path.name), "estimated_error": data["estimated_error"],
              "code": data["code"]})


def _relative_l2(fine: Solution, coarse: Solution) -> float:
    from sphverify.verify import errors_against
    return errors_against(coarse, reference=fine)["l2"]


def make_pinned(name: str, resolution: int = PINNED_RESOLUTION, solutions=None) -> dict:
    """Solve scene ``name`` by its reference method at ``resolution``, ``resolution/2`` and
    ``resolution/4`` (or take ``solutions``, finest first) and return the pinned record."""
    from sphverify.methods import solve
    from sphverify.store import code_fingerprint, git_commit
    from sphverify.verify import richardson

    scene = make_scene(name)
    if solutions is None:
        solutions = [solve(scene, scene.reference, n)
                     for n in (resolution, resolution // 2, resolution // 4)]
    fine, medium, coarse = solutions
    e_medium, e_coarse = _relative_l2(fine, medium), _relative_l2(fine, coarse)
    # e_coarse ~ |T_4h - T_h| = (4^p - 1) E_h, e_medium ~ (2^p - 1) E_h: solve for p
    p = math.log2(e_coarse / e_medium - 1.0)
    luminosity = [s.luminosity[1][-1] for s in solutions]
    try:
        study = richardson(*luminosity, 2.0)
        gci, gci_order = study.gci_fine, study.order
    except ValueError:
        # converged to round-off: no order can be observed; the spread of the three values
        # bounds the fine one's error
        gci = (max(luminosity) - min(luminosity)) / abs(luminosity[0])
        gci_order = None
    commit = git_commit()
    t, L = fine.luminosity
    keep = np.r_[np.arange(0, len(t) - 1, _LUMINOSITY_STRIDE), len(t) - 1]
    return {
        "scene": name, "params": dict(scene.params), "method": fine.method,
        "options": dict(fine.options), "resolution": fine.resolution, "dof": fine.cost.dof,
        "t": fine.t,
        "n_steps": fine.meta["n_steps"], "time_scheme": fine.meta["time_scheme"],
        "time_grading": fine.meta["time_grading"],
        "code": {"fingerprint": code_fingerprint(), "git_commit": commit},
        "estimated_error": {
            "time_l2": fine.meta["time_error_l2"],
            "space_l2": e_medium / (2.0**p - 1.0), "observed_order": p,
            "luminosity_gci": gci, "luminosity_order": gci_order,
        },
        "profile": {"x": fine.x.tolist(), "T": fine.T.tolist(),
                    "weights": fine.weights.tolist()},
        "luminosity": {"t": t[keep].tolist(), "L": L[keep].tolist(),
                       "stride": _LUMINOSITY_STRIDE},
    }


def write_pinned(record: dict) -> Path:
    path = Path(__file__).resolve().parents[1] / "references" / f"pinned-{record['scene']}.json"
    from sphverify.store import jsonable
    path.write_text(json.dumps(jsonable(record), separators=(",", ":"), allow_nan=False) + "\n")
    return path


if __name__ == "__main__":  # pragma: no cover - slow regeneration
    for scene_name in sys.argv[1:]:
        print(write_pinned(make_pinned(scene_name)))
