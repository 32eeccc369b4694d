"""Radiative star options: radiation pressure and the photospheric surface (issue 5)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphverify.methods import solve
from sphverify.scene import make_scene
from sphverify.stellar import lane_emden, radiative_star, structure_residuals
from sphverify.stellar import eddington_beta
from sphverify.stellar.structure import adiabatic_gradient

A_RAD = 1e-3      # 1 - beta ~ 1e-5 to 6e-5 in the default star: a small but resolved effect
OPAQUE = 1e8      # kappa0 = sigma = 1e8: the default zero-surface model, T_eff/T_c = 2e-3
FIELDS = ("rho", "T", "P", "m", "L")


def _envelope_index(star):
    # n_e of P ~ T^(1 + n_e) in the radiative-zero envelope (Kramers: 3.25)
    a, b = star.params["a"], star.params["b"]
    return (4.0 + a - b) / (1.0 + a) - 1.0


@pytest.fixture(scope="module")
def radiating():
    return {route: radiative_star(route=route, a_rad=A_RAD) for route in ("shooting", "bvp")}


@pytest.fixture(scope="module")
def photospheric():
    return radiative_star(surface="photosphere", kappa0=OPAQUE, sigma=OPAQUE)


# ---- radiation pressure -----------------------------------------------------------------------

@pytest.mark.parametrize("route", ["shooting", "bvp"])
def test_zero_radiation_constant_changes_nothing(route):
    # a_rad = 0 takes the pure-gas branch of the equation of state: bitwise the same model
    off, default = radiative_star(route=route, a_rad=0.0), radiative_star(route=route)
    for name in ("r", "m", "P", "T", "L", "rho", "grad_rad", "kappa", "eps"):
        assert np.array_equal(getattr(off, name), getattr(default, name)), name
    assert np.all(off.beta == 1.0) and np.all(off.grad_ad == 0.4)


@pytest.mark.parametrize("quantity", ["P_c", "T_c", "L_s", "eps0"])
def test_routes_agree_with_radiation(radiating, quantity):
    # the 1e-6; measured 1e-9 to 6e-9 (envelope starts at different depths)
    a, b = (getattr(radiating[k], quantity) for k in ("shooting", "bvp"))
    assert abs(a / b - 1) < 1e-6


@pytest.mark.parametrize("field", FIELDS)
def test_route_profiles_agree_with_radiation(radiating, field):
    r = np.linspace(0.01, 0.99, 99)
    a, b = (radiating[k].profile(r)[field] for k in ("shooting", "bvp"))
    assert np.max(np.abs(a - b)) < 1e-6 * np.max(np.abs(a))


@pytest.mark.parametrize("route", ["shooting", "bvp"])
@pytest.mark.parametrize("equation", ["hydrostatic", "radiative"])
def test_residuals_with_radiation(radiating, route, equation):
    # the bound; measured <= 5e-8 (the radiative-transfer one of the bvp route)
    assert structure_residuals(radiating[route])[equation] < 1e-6


def test_radiation_shifts_the_model_by_its_pressure_fraction(radiating):
    # at fixed P, T the gas carries beta of P: the eigenvalues move by O(1 - beta) ~ 1e-5,
    # not more (measured P_c -7e-6, T_c -2e-5)
    star, gas = radiating["shooting"], radiative_star()
    for q in ("P_c", "T_c"):
        assert 0.0 < 1.0 - getattr(star, q) / getattr(gas, q) < 1e-4


def test_beta_falls_towards_the_centre_in_the_core(radiating):
    # P_rad/P_gas ~ T^3/rho: in the core, where nu = 4 makes the structure less condensed
    # than n = 3, T^3/rho rises inwards, so beta falls towards the centre (beta peaks
    # near 0.4 R)
    star = radiating["shooting"]
    core = star.r < 0.3
    assert np.all(np.diff(star.beta[core]) > 0)
    assert np.all(star.beta < 1.0)


def test_beta_in_the_envelope_follows_the_envelope_index(radiating):
    # outside the core m ~ M and L ~ L_s, so P ~ T^(n_e + 1) and 1 - beta = a T^4/(3P) ~
    # T^(3 - n_e) = T^-0.25 for Kramers: beta falls outwards there; the fit over 0.9-0.99 R
    # (where m, L differ from M, L_s by < 1e-6) measures -0.24999
    star = radiating["shooting"]
    sel = (star.r > 0.9) & (star.r < 0.99)
    slope = np.polyfit(np.log(star.T[sel]), np.log(1.0 - star.beta[sel]), 1)[0]
    assert abs(slope - (3.0 - _envelope_index(star))) < 1e-3


def test_adiabatic_gradient_of_the_mixture(radiating):
    # limits of the gas + radiation gradient (Kippenhahn et al. 2012, chapter 13)
    assert adiabatic_gradient(1.0) == 0.4 and adiabatic_gradient(0.0) == 0.25
    star = radiating["shooting"]
    assert np.all(star.grad_ad < 0.4)
    assert np.array_equal(star.convective, star.grad_rad > star.grad_ad)


@pytest.mark.parametrize("M", [1.0, 2.0])
def test_eddington_standard_model_with_radiation(M):
    # constant kappa and eps: P_rad/P = a kappa0 eps0/(16 pi sigma G) is the same at every
    # radius, so beta is constant and the star is the n = 3 polytrope; beta solves
    # Eddington's quartic 1 - beta = c beta^4, c = pi a G^3 M^2 mu^4/(48 omega_3^2 R_gas^4)
    # (0.003 (M/M_sun)^2 mu^4 in solar units). a_rad = 1 gives 1 - beta = 0.015 (M = 1),
    # 0.055 (M = 2). The solver integrates the equations (rtol 1e-12), so beta and P_c
    # reach 1e-8, the bound of the gas-only Eddington check
    star = radiative_star(M, 1.0, a=0.0, b=0.0, lam=0.0, nu=0.0, a_rad=1.0)
    omega3 = lane_emden(3.0).mass_constant
    c = math.pi * M**2 / (48.0 * omega3**2)
    beta = eddington_beta(c)
    assert abs(1.0 - beta - c * beta**4) < 1e-15
    assert np.max(np.abs(star.beta[:-1] - beta)) < 1e-8
    assert abs(star.P_c / lane_emden(3.0).star(M, 1.0).P_c - 1) < 1e-8
    assert np.max(np.abs(star.grad_rad - 0.25)) < 1e-8


@pytest.mark.parametrize("bad", [-1e-3, math.nan, math.inf])
def test_bad_radiation_constant_rejected(bad):
    with pytest.raises(ValueError, match="a_rad"):
        radiative_star(a_rad=bad)


# ---- photospheric surface ---------------------------------------------------------------------

def test_photospheric_pressure(photospheric):
    # P = (2/3) g/kappa at r = R: the surface row is the photosphere's own Newton solution
    # (converged to 1e-12 in ln P), so the relation holds to rounding
    s, p = photospheric, photospheric.params
    g = p["G"] * p["M"] / p["R"] ** 2
    assert abs(s.P[-1] * s.kappa[-1] / (2.0 * g / 3.0) - 1) < 1e-8


def test_photospheric_temperature(photospheric):
    # T^4 = L/(4 pi R^2 sigma) with L the surface luminosity eigenvalue
    s, p = photospheric, photospheric.params
    assert abs(s.T[-1] ** 4 * 4 * math.pi * p["R"] ** 2 * p["sigma"] / s.L_s - 1) < 1e-8


def test_photospheric_model_is_continuous_at_the_surface(photospheric):
    # the inward leg starts at R from (M, P_ph, L_s, T_eff): the dense profile meets it
    s = photospheric
    near = s.profile(np.array([s.params["R"] * (1 - 1e-9)]))
    assert abs(near["T"][0] / s.T[-1] - 1) < 1e-6 and abs(near["P"][0] / s.P[-1] - 1) < 1e-6


@pytest.mark.parametrize("equation", ["mass", "hydrostatic", "energy", "radiative"])
def test_photospheric_residuals(photospheric, equation):
    # measured <= 1.2e-8 (radiative transfer)
    assert structure_residuals(photospheric)[equation] < 1e-6


def test_photosphere_moves_the_model_like_a_larger_radius(photospheric):
    # below the photosphere the model is the zero-surface one of a star about
    # dR = (n_e + 1) R_gas T_eff R^2/(G M mu) larger (its envelope T = k(1/r - 1/R') reaches
    # T_eff at R), and T_c ~ 1/R by homology. The photospheric pressure, which differs from
    # the envelope's at T_eff, adds a correction of the same order: measured 7.6% at
    # T_eff/T_c = 2e-3 and 8.2% at 2e-4, hence 15%
    s = photospheric
    zero = radiative_star(kappa0=OPAQUE, sigma=OPAQUE)
    dR = (_envelope_index(s) + 1.0) * s.T[-1]
    predicted = 1.0 / (1.0 + dR) - 1.0
    assert abs((s.T_c / zero.T_c - 1) / predicted - 1) < 0.15


@pytest.mark.slow
def test_photospheric_model_approaches_the_zero_surface_one():
    # opaquer stars (kappa0 and sigma x 1e4, T_eff x 1e-1): the change of T_c falls in
    # proportion to T_eff/T_c (measured ratio of the two relative changes 0.1001)
    changes = []
    for factor in (OPAQUE, 1e4 * OPAQUE):
        ph = radiative_star(surface="photosphere", kappa0=factor, sigma=factor)
        zero = radiative_star(kappa0=factor, sigma=factor)
        changes.append((1 - ph.T_c / zero.T_c) / (ph.T[-1] / ph.T_c))
    assert abs(changes[1] / changes[0] - 1) < 0.1


def test_photosphere_not_offered_by_collocation():
    with pytest.raises(ValueError, match="shooting route only"):
        radiative_star(route="bvp", surface="photosphere")


def test_unknown_surface_rejected():
    with pytest.raises(ValueError, match="'grey'"):
        radiative_star(surface="grey")


# ---- the radiative-star scene -----------------------------------------------------------------

@pytest.mark.parametrize("overrides, word", [({"a_rad": -1.0}, "a_rad"),
                                             ({"surface": "grey"}, "surface"),
                                             ({"surface": "photosphere", "route": "bvp"},
                                              "surface")])
def test_bad_scene_options(overrides, word):
    with pytest.raises(ValueError, match=word):
        make_scene("radiative-star", overrides)


def test_scene_with_photosphere_solves():
    scene = make_scene("radiative-star", {"surface": "photosphere", "kappa0": OPAQUE,
                                          "sigma": OPAQUE})
    sol = solve(scene, "ode", 8)
    assert sol.meta["radiative_throughout"] and np.all(sol.fields["T"] > 0)
