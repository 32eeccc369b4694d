"""Every registered scene with every one of its methods, through the public pipeline: solve at
the scene's smallest quick resolution (with its quick parameters), measure against the exact
solution or the scene's reference, store, and check the record."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphverify.methods import get_method, method_names, option_table, resolve_options, solve
from sphverify.catalogue import expectation, make_scene, scene_names
from sphverify.store import ResultStore, run_key
from sphverify.sweep import planned_reference, record_of, reference_for

PAIRS = [(name, method) for name in scene_names() for method in make_scene(name).methods]
#: run with --runslow: the SPH star's smallest quick resolution relaxes 1000 particles (25-45 s
#: on the hydrostatic path, docs/star-section.md); FiPy on the Zel'dovich waves, the lumped
#: cooling and the Kramers sphere, and P2 on the spherical wave (20-90 s each on two shared
#: cores). FiPy and FiPy-naive stay in the default suite on the radiative and Robin slabs and
#: spheres, and every scene keeps its skfem run
SLOW_PAIRS = {("sph-star", "sph"), ("zeldovich-spherical", "skfem-p2")} | {
    (scene, method) for scene in ("zeldovich-planar", "zeldovich-spherical", "lumped-cooling",
                                  "sphere-kramers") for method in ("fipy", "fipy-naive")}


def _quick(name):
    return make_scene(name, dict(make_scene(name).quick_params))


#: options given to a pair's smoke run (none: every pair runs its defaults; the SPH star's is
#: the balanced star, about 35 s at its quick 1000 particles)
SMOKE_OPTIONS: dict = {}


def _applying(scene, method, recorded):
    """The names of the declared options that the set-up of ``recorded`` reads: each option
    whose own ``applies`` holds on the record's options (the others at their defaults)."""
    table = option_table(scene, method)
    if table is None:
        return set(get_method(method).defaults(scene))
    full = {**table.defaults(), **recorded}
    return {o.name for o in table if o.shapes_result and o.applies(full)}


@pytest.mark.parametrize("name,method", [
    pytest.param(s, m, id=f"{s}-{m}", marks=[pytest.mark.slow] if (s, m) in SLOW_PAIRS else [])
    for s, m in PAIRS])
def test_every_scene_and_method_runs_and_is_measured(name, method, tmp_path):
    scene = _quick(name)
    given = SMOKE_OPTIONS.get((name, method), {})
    options = resolve_options(scene, method, given)
    n = expectation(scene).sweep_resolutions(method, quick=True, options=options)[0]
    solution = solve(scene, method, n, given)
    assert solution.method == method and solution.resolution == n
    # the record holds exactly the declared options its set-up reads, with the values given
    recorded = dict(solution.options)
    table = option_table(scene, method)
    declared = set(recorded) if table is None else set(recorded) & set(table.names())
    assert declared == _applying(scene, method, recorded), (recorded, options)
    assert all(recorded[key] == value for key, value in given.items()), (recorded, given)
    values = solution.fields[scene.field]
    assert values.shape == solution.x.shape == solution.weights.shape
    assert np.all(solution.weights > 0)
    record = record_of(solution, scene, reference_for(scene, quick=True))
    # at the coarsest quick resolution every default method is within 10% of the answer
    # (the largest, SPH on a 6-per-radius sphere, measures 6%): a wrong sign, unit or
    # missing term is not
    assert 0.0 <= record["errors"]["l2"] < 0.1
    store = ResultStore(tmp_path / "runs.sqlite")
    key = run_key(scene.name, method, n, scene.params, options, record["reference"])
    store.put(key, record)
    assert store.get(key)["errors"] == pytest.approx(record["errors"])


@pytest.mark.parametrize("name", scene_names())
def test_every_scene_names_a_band_and_a_reference(name):
    scene = make_scene(name)
    assert set(scene.methods) <= set(method_names())
    assert scene.exact is not None or scene.reference in scene.methods
    for method in scene.methods:
        band = expectation(scene).band(method, resolve_options(scene, method))
        if method != "exact":
            assert band is not None, f"{name}: {method} has no band"
        if band is not None:
            assert band.reason and (band.order is not None or math.isfinite(band.max_error))


@pytest.mark.parametrize("name", scene_names())
def test_method_options_enter_the_store_key(name):
    scene = make_scene(name)
    method = scene.methods[0]
    options = resolve_options(scene, method)
    against = planned_reference(scene)
    key = run_key(scene.name, method, 8, scene.params, options, against)
    assert key != run_key(scene.name, method, 8, scene.params, {**options, "extra": 1}, against)
