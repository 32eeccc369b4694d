"""The glass ball (a periodic tile relaxed to a density tolerance, stacked and cut) and the
surface function's floor, which keeps a glass's interior from radiating."""

import numpy as np
import pytest
from scipy import integrate

from sphverify.methods import solve
from sphverify.catalogue import make_scene
from sphverify.sph.density import summation_density
from sphverify.sph.glass import GlassNotRelaxed, glass_ball, relaxed_tile
from sphverify.sph.surface import SurfaceTerm
from sphverify.sph.surface.calibration import (calibration_constant, floor_factor,
                                               half_space_profile, surface_function)
from sphverify.sweep import run_case
from sphverify.verify import fit_order

H_FACTOR = 1.5


def _interior_density(n):
    x, d = glass_ball(n)
    h = H_FACTOR * d
    rho = summation_density(x, d**3, h)
    inner = np.linalg.norm(x, axis=1) < 1.0 - 2.0 * h  # full kernel support inside
    return rho[inner]


@pytest.mark.parametrize("n", [8, 16])
def test_glass_ball_interior_is_uniform_at_every_resolution(n):
    # the tile is relaxed to an rms density scatter of 2.5e-3; stacking copies is seamless
    # (periodic), so the ball's interior has the tile's statistics at every n. The old glass,
    # relaxed inside the ball, had mean 0.916 / 0.989 and scatter 1.7% / 4.0% at n = 8 / 16.
    rho = _interior_density(n)
    assert abs(rho.mean() - 1.0) < 3e-3    # measured 0.9997 (the tile mean)
    assert rho.std() / rho.mean() < 3e-3   # measured 2.4e-3, 2.5e-3: the tile tolerance


def test_glass_tile_that_cannot_relax_raises_with_its_history():
    # a "did not converge" error: a FloatingPointError, which the CLI reports as one line
    with pytest.raises(FloatingPointError,
                       match=r"scatter .* after 5 iterations, tolerance") as err:
        relaxed_tile(8, tolerance=1e-5, max_iterations=5)
    assert isinstance(err.value, GlassNotRelaxed)
    with pytest.raises(ValueError, match="density tolerance"):
        relaxed_tile(8, tolerance=0.0)


@pytest.mark.parametrize("floor", [0.05, 0.1, 0.3])
def test_floor_keeps_a_flat_layer_exact(floor):
    # int max(q(z) - q_f, 0) dz times the factor is 1 (h = 1): checked here by a trapezoid
    # rule on a fine grid of the half-space profile, independent of the module's quadrature
    C = calibration_constant("cubic", 3)
    z = np.linspace(0.0, 2.0, 4001)
    q = np.array([C * half_space_profile("cubic", 3, "first-moment", s) for s in z])
    kept = integrate.trapezoid(np.maximum(q - floor, 0.0), z)
    assert kept * floor_factor("cubic", 3, "first-moment", floor) == pytest.approx(1.0, abs=1e-5)


def test_floor_rejects_values_at_or_above_the_surface_peak():
    n = np.ones((3, 3))
    with pytest.raises(ValueError, match="surface floor"):
        surface_function(n, floor=1.6)  # the flat surface's q is 1.476 (cubic, 3D)
    with pytest.raises(ValueError, match="surface floor"):
        surface_function(n, floor=-0.1)


def _interior_share(n, floor):
    x, d = glass_ball(n)
    h = H_FACTOR * d
    volume = np.full(len(x), d**3)
    term = SurfaceTerm.build(x, volume, h, law="robin", coefficient=1.0,
                             lattice_h_factor=H_FACTOR, curvature_radius=1.0, q_floor=floor)
    inner = np.linalg.norm(x, axis=1) < 1.0 - 2.0 * h
    w = volume * term.q / h
    return w[inner].sum() / w.sum(), w.sum() / (4.0 * np.pi)


def test_glass_interior_radiates_without_a_floor_and_not_with_one():
    # without a floor the interior's noise (q ~ 0.02) radiates a share growing with n
    # (measured 7.6e-3, 3.2e-2 at n = 8, 16): the SPH sphere's error then grows with n
    share8, _ = _interior_share(8, 0.0)
    share16, _ = _interior_share(16, 0.0)
    assert share16 > 2.0 * share8 > 0.0
    for n in (8, 16):
        share, luminosity = _interior_share(n, 0.1)
        assert share == 0.0
        # the ball radiates 4 pi R^2 H T to the glass's quadrature error (measured -0.55%,
        # -0.48%): the floor is calibrated on the flat layer and the ball's curvature
        assert luminosity == pytest.approx(1.0, abs=0.01)


@pytest.mark.slow
def test_sphere_on_glass_converges_with_the_floor():
    # sphere-robin on the glass, law at the extrapolated surface temperature, q floor 0.1
    # (auto on a glass): measured L2 6.8e-3, 5.2e-3, 3.8e-3, 3.2e-3 at n = 8, 12, 16, 24
    # (order 0.69); without the floor the error grew with n (5.4e-3 .. 2.3e-2)
    scene = make_scene("sphere-robin")
    options = {"placement": "glass", "flux_at": "surface", "integrator": "tr-bdf2",
               "n_steps": 16}
    ns = [8, 12, 16, 24]
    errors = [run_case(scene, "sph", n, options)["errors"]["l2"] for n in ns]
    order = fit_order(ns, errors).order
    assert errors[-1] < 4e-3
    assert order > 0.5, (ns, errors, order)
    assert solve(scene, "sph", 8, options).options["q_floor"] == 0.1
