"""The surface law at the extrapolated surface temperature (SPH option flux_at = "surface"):
the extrapolation solves the boundary condition, the energy budget still closes, and the SPH
sphere converges with it where Brookshaw's term stalls."""

from __future__ import annotations

import numpy as np
import pytest

from sphverify.methods import solve
from sphverify.catalogue import make_scene
from sphverify.sph.bodies import ball_lattice
from sphverify.sph.radiating import ball_body
from sphverify.verify import errors_against, fit_order
from sphverify.sph.surface import SurfaceSettings


def _ball(law, k=1.0):
    x, d = ball_lattice(6)
    coefficient = 1.0 if law == "radiative" else 2.0
    return ball_body(x, d, h_factor=1.5, rho=1.0, c_v=1.0, kernel="cubic", mean="arithmetic",
                     surface=SurfaceSettings(law=law, coefficient=coefficient,
                                          T_ext=0.1, lattice_h_factor=1.5),
                     conductivity=lambda T: np.full_like(T, k), flux_at="surface")


@pytest.mark.parametrize("law", ["robin", "radiative"])
def test_surface_temperature_solves_the_boundary_condition(law, rng):
    body = _ball(law, k=0.7)
    T = rng.uniform(0.5, 1.0, body.n)
    Ts, dTs = body.surface_temperature(T)
    F, dF = body._flux_law()
    # T = T_s + z F(T_s)/k: Newton's residual, to round-off
    np.testing.assert_allclose(Ts + body.depth * F(Ts) / 0.7, T, rtol=0, atol=1e-13)
    # cooler than the particle (heat flows out), warmer than the ambient 0.1
    assert np.all(Ts <= T + 1e-15) and np.all(Ts > 0.1)
    # dT_s/dT = 1 / (1 + z F'(T_s)/k), checked by a finite difference (step 1e-7: error 1e-7)
    Ts2, _ = body.surface_temperature(T + 1e-7)
    np.testing.assert_allclose((Ts2 - Ts) / 1e-7, dTs, rtol=1e-5)


@pytest.mark.parametrize("integrator", ["modified-euler", "tr-bdf2"])
@pytest.mark.parametrize("name", ["slab-radiative", "sphere-robin", "sphere-kramers"])
def test_energy_budget_closes(name, integrator):
    scene = make_scene(name, {"t_end": 0.02})
    options = {"flux_at": "surface", "integrator": integrator}
    if integrator == "tr-bdf2":  # the implicit step count; an explicit march takes its own
        options["n_steps"] = 8
    sol = solve(scene, "sph", 20 if scene.kind == "slab" else 5, options)
    # the rate and the luminosity use the same cooling, so the budget closes as before:
    # round-off and Newton's tolerance, measured below 1e-14
    assert sol.energy_error < 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("name", ["sphere-robin", "sphere-radiative"])
def test_sphere_converges_with_the_flux_at_the_surface_temperature(name):
    scene = make_scene(name)
    reference = None if scene.exact is not None else solve(scene, scene.reference, 128)
    resolutions = (6, 8, 12, 16)
    errors = {flux_at: [errors_against(solve(scene, "sph", n, {"flux_at": flux_at,
                                                               "integrator": "tr-bdf2",
                                                               "n_steps": 16}),
                                       exact=scene.exact, reference=reference)["l2"]
                        for n in resolutions]
              for flux_at in ("particle", "surface")}
    # measured: Brookshaw's term 6.1e-2 .. 2.3e-2 (sphere-robin), order 0.9; at the surface
    # temperature 7.6e-3 .. 1.7e-3, order 1.5 (sphere-radiative 2.7e-3 .. 6.2e-4)
    assert fit_order(resolutions, errors["surface"]).order > 1.2
    assert errors["surface"][-1] < 2.5e-3
    # at every resolution at least 5 times closer than Brookshaw's term
    assert all(s < 0.2 * p for s, p in zip(errors["surface"], errors["particle"]))
