"""SPH with the calibrated surface term against the references on the five cooling scenes
(slab-radiative, slab-robin, sphere-radiative, sphere-robin, sphere-kramers); bands and caps
are the scenes' own."""

from __future__ import annotations

import numpy as np
import pytest

from sphverify.methods import solve
from sphverify.catalogue import expectation, make_scene
from sphverify.verify import check_band, errors_against

#: fine enough that the references' own errors (below 1e-4) are far below the SPH errors
REFERENCE_RESOLUTION = 128


@pytest.fixture(autouse=True)
def _raise_on_float_warnings():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


def _l2(scene, solution, reference):
    return errors_against(solution, exact=scene.exact, reference=reference)["l2"]


#: slab-radiative takes ~60 s on two shared cores: slab-robin is the default suite's case
CASES = [pytest.param("slab-radiative", marks=pytest.mark.slow), pytest.param("slab-robin"),
         pytest.param("sphere-radiative", marks=pytest.mark.slow),
         pytest.param("sphere-robin", marks=pytest.mark.slow),
         pytest.param("sphere-kramers", marks=pytest.mark.slow)]


@pytest.mark.parametrize("name", CASES)
def test_sph_against_reference_converges(name):
    # The surface term spreads the boundary flux over a layer of depth ~h and evaluates the
    # law at the layer's temperatures, not the boundary's: an O(h) error, first order (the
    # slabs measure 0.99 and 0.95 and pass their band). The spheres reach first order on the
    # coarse pairs and then flatten on the lattice cut to a ball (docs/notes/
    # sphere-convergence.md: 6..12 per radius, local orders 1.20, 0.72, 0.10 on sphere-robin):
    # their verdict is first order reached, then stalled, never a wrong order.
    scene = make_scene(name)
    band = expectation(scene).band("sph")
    resolutions = expectation(scene).sweep_resolutions("sph", quick=True)
    reference = None
    if scene.exact is None:
        reference = solve(scene, scene.reference, REFERENCE_RESOLUTION)
    errors = [_l2(scene, solve(scene, "sph", n), reference) for n in resolutions]
    verdict = check_band(band, resolutions, errors)
    expected = ("PASS",) if scene.kind == "slab" else ("PASS", "STALLED")
    assert verdict.verdict in expected, (verdict.why, errors)
    assert all(a > b for a, b in zip(errors, errors[1:])), errors   # refining always helps


@pytest.mark.parametrize("name", ["slab-radiative", "slab-robin", "sphere-radiative",
                                  "sphere-robin", "sphere-kramers"])
def test_energy_budget_closes_on_every_scene(name):
    scene = make_scene(name, {"t_end": 0.02})
    sol = solve(scene, "sph", 20 if scene.kind == "slab" else 5)
    # antisymmetric pairs and the radiated energy marched with the integrator's own stage
    # weights: round-off (measured below 1e-14); 1e-10 leaves room for the sums' ordering
    assert sol.energy_error < 1e-10
