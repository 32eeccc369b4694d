"""Spatial and temporal convergence of the grid references (FiPy, scikit-fem P1/P2).

Fast cases isolate the spatial error by comparing with a skfem-p2 run 8 times finer that uses
the same time steps: the time error is then common to both and cancels to O(h^p dt^2). The
slow cases check the scenes' own defaults against the exact solution, as the report does.
"""

import numpy as np
import pytest

from sphverify.catalogue import expectation, make_scene
from tests.test_grid_helpers import as_function, observed_order, relative_l2, run


COARSE = (8, 16, 32)
REFERENCE_RESOLUTION = 256
FAST_STEPS = 20

SLOW = pytest.mark.slow
SPATIAL = [pytest.param(scene, method, marks=SLOW if (method.startswith("fipy") and
                                                      scene == "slab-radiative") else ())
           for scene in ("slab-radiative", "sphere-radiative")
           for method in ("fipy", "fipy-naive", "skfem", "skfem-p2")]


@pytest.mark.parametrize("scene_name,method", SPATIAL)
def test_spatial_order_same_time_steps(scene_name, method):
    # the same Crank-Nicolson steps for all: the time error is common to both and cancels
    steps = dict(n_steps=FAST_STEPS, time_scheme="crank-nicolson",
                 time_grading=1.0)
    band = expectation(make_scene(scene_name)).bands[method]
    reference = as_function(run(scene_name, "skfem-p2", REFERENCE_RESOLUTION, **steps))
    errors = [relative_l2(run(scene_name, method, n, **steps), reference) for n in COARSE]
    order = observed_order(COARSE, errors)
    # the band of the scene: 2 +- 0.2 (fipy, skfem), 1 +- 0.2 (fipy-naive), 3 +- 0.3 (P2)
    assert abs(order - band.order) <= band.tol, (order, errors)
    # the 8x finer reference contributes (1/8)^p of the finest error at most
    assert errors[-1] < band.max_error


ZELDOVICH_FAST = [("zeldovich-planar", "skfem"), ("zeldovich-spherical", "skfem")]
ZELDOVICH_SLOW = [("zeldovich-planar", "fipy"), ("zeldovich-spherical", "fipy"),
                  ("zeldovich-planar", "skfem-p2"), ("zeldovich-spherical", "skfem-p2")]


def _zeldovich_order(scene_name, method):
    scene = make_scene(scene_name)
    band = expectation(scene).bands[method]
    resolutions = expectation(scene).quick_resolutions
    errors = [relative_l2(run(scene_name, method, n), lambda x: scene.exact(x, scene.t_end))
              for n in resolutions]
    order = observed_order(resolutions, errors)
    # the front limits the order to about 1/n + 1/2 = 0.9 (band 0.9 +- 0.25, see the scene)
    assert abs(order - band.order) <= band.tol, (order, errors)
    assert errors[-1] < band.max_error


@pytest.mark.parametrize("scene_name,method", ZELDOVICH_FAST)
def test_zeldovich_order(scene_name, method):
    _zeldovich_order(scene_name, method)


@pytest.mark.slow
@pytest.mark.parametrize("scene_name,method", ZELDOVICH_SLOW)
def test_zeldovich_order_slow(scene_name, method):
    _zeldovich_order(scene_name, method)


EXACT_SLOW = [(scene, method) for scene in ("slab-robin", "sphere-robin")
              for method in ("fipy", "fipy-naive", "skfem", "skfem-p2")]


@pytest.mark.slow
@pytest.mark.parametrize("scene_name,method", EXACT_SLOW)
def test_spatial_order_against_exact_with_scene_defaults(scene_name, method):
    """The report's sweep: defaults (time error negligible) against the eigen-series."""
    scene = make_scene(scene_name)
    band = expectation(scene).bands[method]
    errors = [relative_l2(run(scene_name, method, n), lambda x: scene.exact(x, scene.t_end))
              for n in expectation(scene).resolutions]
    order = observed_order(expectation(scene).resolutions, errors)
    assert abs(order - band.order) <= band.tol, (order, errors)
    assert errors[-1] < band.max_error


@pytest.mark.parametrize("scene_name,method", [
    pytest.param(s, m, marks=SLOW if m == "fipy" else ())
    for s in ("slab-robin", "sphere-robin") for m in ("fipy", "skfem")])
def test_finest_resolution_matches_eigen_series(scene_name, method):
    """Both references reproduce the exact series to 1e-5 relative L2 at 128 cells: the
    second-order error there is 3.7e-6-7.1e-6 and the time error of the 102 SDIRK steps
    chosen for 128 cells 5e-8-6e-8 (measured)."""
    scene = make_scene(scene_name)
    solution = run(scene_name, method, 128)
    assert relative_l2(solution, lambda x: scene.exact(x, scene.t_end)) < 1e-5


TIME_CASES = [("skfem", "backward-euler", 1.0), ("skfem", "crank-nicolson", 2.0),
              pytest.param("fipy", "backward-euler", 1.0, marks=SLOW),
              pytest.param("fipy", "crank-nicolson", 2.0, marks=SLOW)]


@pytest.mark.parametrize("method,scheme,expected", TIME_CASES)
def test_time_order(method, scheme, expected):
    """Fixed grid (16 cells), steps 8, 16, 32 against 512 steps on the same grid, so only
    the time error is measured; 512 keeps the reference's own error at (32/512)^p of the
    finest: a 6 % bias of the backward-Euler slope, 0.4 % for Crank-Nicolson."""
    scene_name = "slab-robin" if method == "fipy" else "sphere-radiative"
    steps = (8, 16, 32)
    reference = run(scene_name, method, 16, time_scheme=scheme, n_steps=512, time_grading=1.0)
    errors = [relative_l2(run(scene_name, method, 16, time_scheme=scheme, n_steps=n,
                              time_grading=1.0),
                          lambda x: np.interp(x, reference.x, reference.T)) for n in steps]
    order = observed_order(steps, errors)
    assert abs(order - expected) <= 0.2, (order, errors)


def test_sdirk3_time_order_and_error_estimate():
    """Alexander's SDIRK (shared by both solvers; skfem P1 here) on 16 cells of the radiating
    sphere, steps graded t ~ (j/N)^2, 8, 16, 32 against 256 steps (whose own error is
    (32/256)^3 = 0.2 % of the finest): order 3 within 0.3 (stage order 1 costs a little on
    the stiff boundary: 2.86 measured), and the
    half-step Richardson estimate recorded in the run's meta within a factor 2 of the time
    error it estimates (0.80-0.92 measured)."""
    steps = (8, 16, 32)
    settings = dict(time_scheme="sdirk3", time_grading=2.0)
    reference = run("sphere-radiative", "skfem", 16, n_steps=256, **settings)
    runs = [run("sphere-radiative", "skfem", 16, n_steps=n, **settings) for n in steps]
    errors = [relative_l2(r, lambda x: np.interp(x, reference.x, reference.T)) for r in runs]
    order = observed_order(steps, errors)
    assert abs(order - 3.0) <= 0.3, (order, errors)
    for r, error in zip(runs, errors):
        assert 0.5 < r.meta["time_error_l2"] / error < 2.0, (r.meta["time_error_l2"], error)
