"""Radiative star options: radiation pressure and the photospheric surface."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from sphverify.methods import resolve_options, solve
from sphverify.catalogue import make_scene
from sphverify.stellar import eddington_beta, lane_emden, radiative_star, structure_residuals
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
def test_without_radiation_beta_is_one_and_grad_ad_two_fifths(route):
    # a_rad = 0 (the default): no radiation pressure, so P_gas/P = 1 and the adiabatic
    # gradient is the monatomic ideal gas's (gamma - 1)/gamma = 2/5 at every point
    gas = radiative_star(route=route)
    assert np.all(gas.beta == 1.0) and np.all(gas.grad_ad == 0.4)


def test_radiation_effect_is_linear_in_a_rad(radiating):
    # the a_rad = 0 model (the equation of state's pure-gas branch) must be the limit of the
    # radiating ones: to first order in 1 - beta ~ 1e-5 every change is proportional to
    # a_rad, so a tenth of A_RAD gives a tenth of the change. Measured ratios 10 to within
    # 6e-5 to 1.1e-4 (eigenvalues) and 6.5e-5 (1 - beta, pointwise), the second-order term;
    # bound 1e-3, 10x the largest
    gas, strong = radiative_star(), radiating["shooting"]
    weak = radiative_star(a_rad=A_RAD / 10.0)
    for q in ("P_c", "T_c", "L_s", "eps0"):
        change = getattr(strong, q) / getattr(gas, q) - 1.0
        ratio = change / (getattr(weak, q) / getattr(gas, q) - 1.0)
        assert abs(ratio / 10.0 - 1.0) < 1e-3, q
    ratio = (1.0 - strong.beta[:-1]) / (1.0 - weak.beta[:-1])
    assert np.max(np.abs(ratio / 10.0 - 1.0)) < 1e-3


@pytest.mark.parametrize("quantity", ["P_c", "T_c", "L_s", "eps0"])
def test_routes_agree_with_radiation(radiating, quantity):
    # bound 1e-6; measured 1e-9 to 6e-9 (envelope starts at different depths)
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
    # bound 1e-6; measured <= 5e-8 (the radiative-transfer one of the bvp route)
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
    # limits of the gas + radiation gradient (Kippenhahn et al. 2012, chapter 13): the
    # monatomic gas's 2/5 and the photon gas's 1/4 (gamma = 4/3)
    assert adiabatic_gradient(1.0) == 0.4 and adiabatic_gradient(0.0) == 0.25
    star = radiating["shooting"]
    assert np.all(star.grad_ad < 0.4)
    # on the star, the unsimplified form of Kippenhahn et al. (2012, chapter 13),
    # [1 + (1-beta)(4+beta)/beta^2]/[5/2 + 4(1-beta)(4+beta)/beta^2], with beta from the
    # model's own P and T, beta = 1 - a_rad T^4/(3P) (the surface row, P = 0, excluded);
    # the two forms agree to rounding (measured 2.8e-16, five units in the last place of 0.4;
    # bound 2e-15)
    beta = 1.0 - A_RAD * star.T[:-1] ** 4 / (3.0 * star.P[:-1])
    x = (1.0 - beta) * (4.0 + beta) / beta**2
    assert np.max(np.abs(star.grad_ad[:-1] - (1.0 + x) / (2.5 + 4.0 * x))) < 2e-15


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
    # P kappa = (2/3) g at r = R, with Kramers kappa = kappa0 rho T^b and rho = mu P/(R_gas T)
    # (a = 1, no radiation pressure), has the closed form P^2 = 2 g R_gas T^(1-b)/(3 mu kappa0):
    # an independent check of the photosphere's Newton iteration in ln P_gas. Measured 2e-15;
    # bound 1e-13, rounding of T^(1-b) and the square root
    s, p = photospheric, photospheric.params
    assert p["a"] == 1.0 and p["a_rad"] == 0.0
    g = p["G"] * p["M"] / p["R"] ** 2
    closed = math.sqrt(2.0 * g * p["gas_constant"] * s.T[-1] ** (1.0 - p["b"])
                       / (3.0 * p["mu"] * p["kappa0"]))
    assert abs(s.P[-1] / closed - 1) < 1e-13


def test_photospheric_temperature(photospheric):
    # T^4 = L/(4 pi R^2 sigma): the surface radiates what the interior generates, L = int eps
    # dm, integrated here by adaptive quadrature of the dense profile (energy conservation,
    # independent of the luminosity eigenvalue the surface row is computed from). Measured
    # 4e-13; bound 5e-12, about 10x that (the quadrature asks for 1e-12)
    s, p = photospheric, photospheric.params

    def dL(r):
        f = s.profile(np.array([r]))
        rho, T = f["rho"][0], f["T"][0]
        return 4.0 * math.pi * r**2 * rho * s.eps0 * rho ** p["lam"] * T ** p["nu"]

    generated, _ = quad(dL, 1e-9, p["R"] * (1 - 1e-9), limit=200, epsabs=0, epsrel=1e-12)
    assert abs(s.T[-1] ** 4 * 4 * math.pi * p["R"] ** 2 * p["sigma"] / generated - 1) < 5e-12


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
                                             ({"surface": "grey"}, "surface")])
def test_bad_scene_options(overrides, word):
    with pytest.raises(ValueError, match=word):
        make_scene("radiative-star", overrides)


def test_photosphere_needs_the_shooting_route():
    scene = make_scene("radiative-star", {"surface": "photosphere"})
    with pytest.raises(ValueError, match="photosphere"):
        resolve_options(scene, "ode", {"route": "bvp"})


def test_scene_with_photosphere_solves():
    scene = make_scene("radiative-star", {"surface": "photosphere", "kappa0": OPAQUE,
                                          "sigma": OPAQUE})
    sol = solve(scene, "ode", 8)
    assert sol.meta["radiative_throughout"] and np.all(sol.fields["T"] > 0)
