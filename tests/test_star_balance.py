"""The balanced star's grey surface layer (``surface_flux = grey``; docs/notes/star-grey-layer.md,
docs/notes/star-balance.md, issue 23)."""

import numpy as np
import pytest
from scipy import integrate

from sphverify.catalogue import make_scene
from sphverify.methods import solve
from sphverify.sph.hydro.star import StarLaws, grey_depth, grey_depth_factor


@pytest.mark.parametrize("a, b", [(0.0, 0.0), (1.0, -3.5), (0.5, -2.0)])
def test_the_grey_depth_is_the_optical_depth_of_a_zero_surface_grey_atmosphere(a, b):
    # plane-parallel, constant g, T^4 = 3/4 T_eff^4 tau, dP/dtau = g/kappa, P(0) = 0, ideal gas
    # (R/mu = 1), kappa = rho^a T^b: integrated numerically, c_ab kappa P/g is tau itself
    g, T_eff = 2.0, 0.3
    T = lambda tau: (0.75 * T_eff**4 * tau) ** 0.25  # noqa: E731

    def rhs(tau, P):   # kappa = P^a T^(b - a) with rho = P/T
        return [g / (max(P[0], 1e-300) ** a * T(tau) ** (b - a))]

    # start from the analytic small-tau solution: P^(a+1) = (a+1) g (4/3)^... via the
    # factor's own relation, kappa P/g = tau/c_ab, so P0 solves P^(a+1) T^(b-a) = g tau0/c_ab
    tau0, c = 1e-8, grey_depth_factor(a, b)
    P0 = (g * tau0 / c / T(tau0) ** (b - a)) ** (1.0 / (a + 1.0))
    taus = np.array([1e-4, 1e-2, 0.1, 1.0, 10.0])
    sol = integrate.solve_ivp(rhs, (tau0, taus[-1]), [P0], t_eval=taus, rtol=1e-10,
                              atol=1e-300)
    P = sol.y[0]
    kappa = (P / T(taus)) ** a * T(taus) ** b
    assert np.allclose(c * kappa * P / g, taus, rtol=1e-6)


def test_the_grey_depth_reads_the_reference_stars_optical_depth_near_its_surface():
    # the ODE star (zero surface) from its own rho, T, m: c kappa P/g against int kappa rho dr;
    # measured 0.80, 0.84, 0.88, 0.92, 0.94 of it at r = 0.5, 0.6, 0.7, 0.8, 0.9 R (flux and
    # gravity not constant over the atmosphere): within 20 % from one half of the radius out
    scene = make_scene("sph-star")
    ref, p = scene.exact, scene.params
    grid = np.linspace(0.0, 1.0 - 1e-6, 4001)
    prof = ref.profile(grid)
    dtau = p["kappa0"] * prof["rho"] ** (1 + p["a"]) * np.maximum(prof["T"], 1e-30) ** p["b"]
    tau = integrate.cumulative_trapezoid(dtau[::-1], -grid[::-1], initial=0.0)[::-1]
    r = np.array([0.5, 0.6, 0.7, 0.8, 0.9])
    o = ref.profile(r)
    kappa = p["kappa0"] * o["rho"] ** p["a"] * o["T"] ** p["b"]
    estimate = grey_depth_factor(p["a"], p["b"]) * kappa * o["rho"] * o["T"] / (o["m"] / r**2)
    ratio = estimate / np.interp(r, grid, tau)
    assert np.all((ratio > 0.8) & (ratio < 1.0)) and np.all(np.diff(ratio) > 0)


def _ball():
    from sphverify.sph.glass import glass_ball
    from sphverify.sph.hydro import adapt_smoothing
    x, spacing = glass_ball(8)
    m = np.full(len(x), spacing**3)
    sol = adapt_smoothing(x, m, np.full(len(x), 1.2 * spacing), eta=1.0)
    return x, m, sol


@pytest.mark.parametrize("offset", [0.0, 2.0 / 3.0])
def test_the_grey_layer_is_the_photospheres_loss_times_its_depth_weight(offset):
    # a uniform ball: the grey loss is the photosphere's times 4/(3 (tau_i + c)), tau_i of
    # grey_depth; the frozen laws give the march's loss and its T-derivative (a central
    # difference), and at c = 0 the loss scales as T^(3 - b) (tau ~ T^(1 + b) at fixed rho)
    scene = make_scene("sph-star")
    x, m, sol = _ball()
    T = np.full(len(x), 0.05)
    photo = StarLaws(scene.params, scene.exact.eps0, photosphere=True)
    grey = StarLaws(scene.params, scene.exact.eps0, grey=offset)
    base = photo.cooling(x, m, sol.rho, sol.h, T)
    loss = grey.cooling(x, m, sol.rho, sol.h, T)
    tau = grey_depth(x, m, sol.rho, T, scene.params)
    assert np.allclose(loss, base * 4.0 / (3.0 * (tau + offset)), rtol=1e-12, atol=0)
    assert grey.photosphere and np.array_equal(loss > 0, base > 0)
    frozen = grey.frozen(x, m, sol.rho, sol.h)
    assert np.allclose(frozen.cooling(T), loss, rtol=1e-12, atol=0)
    d = 1e-6 * T
    numeric = (frozen.cooling(T + d) - frozen.cooling(T - d)) / (2 * d)
    assert np.allclose(frozen.cooling_dT(T), numeric, rtol=1e-6, atol=0)
    if offset == 0.0:
        b = scene.params["b"]
        hot = grey.cooling(x, m, sol.rho, sol.h, 2.0 * T)
        radiating = loss > 0
        assert np.allclose(hot[radiating] / loss[radiating], 2.0 ** (3.0 - b), rtol=1e-10)


def test_a_negative_grey_offset_is_refused_and_the_offset_needs_the_grey_layer():
    scene = make_scene("sph-star")
    with pytest.raises(ValueError, match="grey layer offset"):
        StarLaws(scene.params, scene.exact.eps0, grey=-0.1)
    with pytest.raises(ValueError, match="grey_offset"):
        solve(scene, "sph", 500, {"surface_flux": "photosphere", "grey_offset": 0.5})


@pytest.mark.slow
def test_the_grey_layer_keeps_the_balanced_star_from_lifting_off():
    # the balanced star at 1000 particles (split, eta 0.95, softening 0.5): with the
    # photosphere flux R_sph = 0.70 R_ode, with the zero-surface grey layer 0.61 (measured;
    # the hydrostatic star's 0.59), the balance within 1 %
    sol = solve(make_scene("sph-star"), "sph", 1000,
                {"thermal": "split", "warm_start": True, "eta": 0.95, "softening": 0.5,
                 "surface_flux": "grey"})
    meta = sol.meta
    assert abs(meta["luminosity"] / meta["generation"] - 1.0) < 0.01
    assert meta["radius"] < 0.65 * meta["radius_ode"]


@pytest.mark.slow
def test_the_balanced_star_stays_put_in_free_evolution():
    # a radiating equilibrium is an equilibrium: 10 dynamical times without the damping
    # (hydrodynamics at fixed entropy, as the split path marches) move R_90 and the
    # central density by less than 1 % (issue 23's figure; measured at 1000 particles with
    # the default star: 0.37 % and 0.42 % at most over the march, 75 s)
    meta = solve(make_scene("sph-star"), "sph", 1000, {"free_time": 10.0}).meta
    free = meta["free_evolution"]
    assert free["duration"] == 10.0 and free["steps"] > 100
    assert free["R90_drift_max"] < 0.01, free
    assert free["rho_c_drift_max"] < 0.01, free
