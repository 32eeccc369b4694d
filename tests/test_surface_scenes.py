"""SPH with the calibrated surface term against the references on the five cooling scenes
(slab-radiative, slab-robin, sphere-radiative, sphere-robin, sphere-kramers); bands and caps
are the scenes' own."""

from __future__ import annotations

import numpy as np
import pytest

from sphverify.methods import solve
from sphverify.scene import make_scene
from sphverify.verify import errors_against, fit_order

#: fine enough that the references' own errors (below 1e-4) are far below the SPH errors
REFERENCE_RESOLUTION = 128


@pytest.fixture(autouse=True)
def _raise_on_float_warnings():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


def _l2(scene, solution, reference):
    return errors_against(solution, exact=scene.exact, reference=reference)["l2"]


CASES = [pytest.param("slab-radiative"), pytest.param("slab-robin"),
         pytest.param("sphere-radiative", marks=pytest.mark.slow),
         pytest.param("sphere-robin", marks=pytest.mark.slow),
         pytest.param("sphere-kramers", marks=pytest.mark.slow)]


@pytest.mark.parametrize("name", CASES)
def test_sph_against_reference_converges(name):
    # The surface term spreads the boundary flux over a layer of depth ~h and evaluates the
    # law at the layer's temperatures, not the boundary's: an O(h) error, first order (the
    # slabs measure 0.99 and 0.95). The spheres add the cut lattice's staircase surface: the
    # scene's band is wide and its cap is met already at the quick sweep's finest resolution.
    scene = make_scene(name)
    band = scene.band("sph")
    resolutions = scene.sweep_resolutions("sph", quick=True)
    reference = None
    if scene.exact is None:
        reference = solve(scene, scene.reference, REFERENCE_RESOLUTION)
    errors = [_l2(scene, solve(scene, "sph", n), reference) for n in resolutions]
    assert abs(fit_order(resolutions, errors).order - band.order) < band.tol
    assert errors[-1] < band.max_error


@pytest.mark.parametrize("name", ["slab-radiative", "slab-robin", "sphere-radiative",
                                  "sphere-robin", "sphere-kramers"])
def test_energy_budget_closes_on_every_scene(name):
    scene = make_scene(name, {"t_end": 0.02})
    sol = solve(scene, "sph", 20 if scene.kind == "slab" else 5)
    # antisymmetric pairs and the radiated energy marched with the integrator's own stage
    # weights: round-off (measured below 1e-14); 1e-10 leaves room for the sums' ordering
    assert sol.energy_error < 1e-10
