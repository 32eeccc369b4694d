"""The star computes only the terms its scene names (sphverify/methods/star.py).

``radiating = false`` drops the three thermal terms from sph-star: the relaxation is then the
hydrostatic figure at fixed entropy, with no conduction, generation or surface loss evaluated
and no thermal option accepted.
"""

from dataclasses import replace

import pytest

import sphverify.methods.star as star
from sphverify.catalogue import make_scene
from sphverify.methods import resolve_options, solve


def test_a_star_without_thermal_terms_computes_none(monkeypatch):
    scene = make_scene("sph-star", {"radiating": False})
    assert not any(scene.has(term) for term in star.THERMAL_TERMS)

    def no_laws(*args, **kwargs):
        raise AssertionError("the thermal laws were built for a scene without thermal terms")

    seen = {}

    def spy(particles, physics, laws, *args, **kwargs):
        seen.update(physics=physics, laws=laws)
        return relax(particles, physics, laws, *args, **kwargs)

    relax = star.relax_star
    monkeypatch.setattr(star, "StarLaws", no_laws)
    monkeypatch.setattr(star, "relax_star", spy)
    # the former K/|Omega| criterion: 300 particles settle to 2.6e-6 by t = 40, not 1e-6
    solution = solve(scene, "sph", 300, {"kinetic_fraction": 1e-4})
    physics = seen["physics"]
    assert seen["laws"] is None
    assert physics.conductivity is None and physics.generation is None \
        and physics.cooling is None
    assert physics.gravity is not None and physics.damping is not None
    meta = solution.meta
    assert "luminosity" not in meta and "thermal_solves" not in meta
    assert meta["terms"] == ["hydro", "gravity", "damping"]
    # no balance was measured (NaN, null in a record): the hydro criteria stopped it
    assert all(value is None or value != value for value in meta["history"]["balance"])


def test_the_thermal_options_apply_only_where_the_scene_radiates():
    hydrostatic = make_scene("sph-star", {"radiating": False})
    for option in star.THERMAL_OPTIONS:
        assert option not in resolve_options(hydrostatic, "sph")
    with pytest.raises(ValueError, match="no option 'thermal'"):
        resolve_options(hydrostatic, "sph", {"thermal": "split"})
    radiating = resolve_options(make_scene("sph-star"), "sph")
    # the default split path: no thermal_speedup (its march carries no thermal term)
    assert set(star.THERMAL_OPTIONS) - {"thermal_speedup"} <= set(radiating)


def test_some_thermal_terms_alone_are_refused_by_name():
    # generation without the surface loss (or the reverse) has no equilibrium to relax to
    scene = make_scene("sph-star")
    partial = replace(scene, terms=tuple(t for t in scene.terms if t != "radiative-boundary"))
    with pytest.raises(ValueError, match="radiative-boundary"):
        resolve_options(partial, "sph")


def test_a_display_option_reaches_the_run_but_not_its_record(monkeypatch):
    # progress shapes no result: it is left out of the record and the store key, and the run
    # still sees the value given (a bar on the relaxation)
    import sphverify.methods.sph as sph_adapter

    class Seen(Exception):
        pass

    def spy(scene, n, options):
        raise Seen(dict(options))

    monkeypatch.setitem(sph_adapter._SETUPS, "sph-star", spy)
    scene = make_scene("sph-star")
    with pytest.raises(Seen) as seen:
        solve(scene, "sph", 500, {"progress": True})
    assert seen.value.args[0]["progress"] is True
    assert "progress" not in resolve_options(scene, "sph", {"progress": True})
