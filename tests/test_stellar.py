"""Lane-Emden polytropes and the radiative-star ODE (sphverify.stellar)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from sphverify.methods import resolve_options, solve
from sphverify.catalogue import make_scene
from sphverify.stellar import (
    StructureError,
    lane_emden,
    polytropic_structure,
    radiative_star,
    structure_residuals,
)
from sphverify.stellar.lane_emden import central_series, closed_form

TABLE = Path(__file__).resolve().parents[1] / "references" / "lane_emden_constants.csv"


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


def _table_rows():
    with open(TABLE) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


# ---- Lane-Emden -------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [0.0, 1.0, 5.0])
def test_theta_matches_closed_form(n):
    # rtol = 1e-13 and a few hundred steps: global error a few 1e-13, so 1e-10 has margin
    poly = lane_emden(n)
    theta, dtheta = closed_form(n)
    xi = np.linspace(0.0, poly.xi_max, 3001)
    assert np.max(np.abs(poly.theta(xi) - theta(xi))) < 1e-10
    assert np.max(np.abs(poly.dtheta(xi) - dtheta(xi))) < 1e-10


@pytest.mark.parametrize("n, xi1, mass", [(0.0, math.sqrt(6.0), 2.0 * math.sqrt(6.0)),
                                          (1.0, math.pi, math.pi)])
def test_surface_matches_closed_form(n, xi1, mass):
    # the surface is reached with theta as independent variable: no root-finding error
    poly = lane_emden(n)
    assert abs(poly.xi1 - xi1) < 1e-10
    assert abs(poly.mass_constant - mass) < 1e-10


def test_n5_has_no_finite_surface():
    poly = lane_emden(5.0)
    assert poly.xi1 == math.inf and not poly.has_surface
    assert poly.central_condensation == math.inf
    with pytest.raises(ValueError, match="no finite surface"):
        poly.star(1.0, 1.0)


@pytest.mark.parametrize("row", _table_rows(), ids=lambda row: f"n={row['n']}")
@pytest.mark.parametrize("column", ["xi1", "mass_constant", "central_condensation"])
def test_tabulated_constants(row, column):
    # to the printed digits: within one unit of the last printed digit (not half: the 1939
    # table's derived rho_c/rho_mean for n = 1.5, 5.99071, sits 0.55 units from the integrated
    # 5.9907045, a last-digit rounding of the table, and integrated errors here are ~1e-12)
    printed = row[column]
    decimals = len(printed.split(".")[1])
    value = getattr(lane_emden(float(row["n"])), column)
    assert abs(value - float(printed)) <= 10.0**-decimals


@pytest.mark.parametrize("k", range(4, 14))
def test_xi1_error_bounded_by_tolerance(k):
    # DOP853 controls the local error per step; over the ~10-100 steps to the surface the
    # global error stays within 100 rtol
    rtol = 10.0**-k
    assert abs(lane_emden(1.0, rtol=rtol).xi1 - math.pi) < 100.0 * rtol


def test_xi1_converges_with_tolerance():
    # error vs rtol on a log-log plot: bounded by 100 rtol (test above), but at loose rtol
    # DOP853's eighth-order steps often land far below it, which flattens the fit (measured
    # slope 0.61); a slope below 0.5 would mean the tolerance no longer controls the error
    rtols = 10.0 ** -np.arange(4, 13)
    errors = [abs(lane_emden(1.0, rtol=r).xi1 - math.pi) for r in rtols]
    slope = np.polyfit(np.log10(rtols), np.log10(errors), 1)[0]
    assert 0.5 < slope < 1.5


@pytest.mark.parametrize("n", [0.5, 1.5, 3.0, 4.5])
def test_series_satisfies_the_equation_near_the_centre(n):
    # residual of theta'' + 2 theta'/xi + theta^n from the series: O(xi^6) ~ 1e-12 at 1e-2
    xi = np.array([1e-2])
    theta, dtheta = central_series(xi, n)
    h = 1e-5
    second = (central_series(xi + h, n)[1] - central_series(xi - h, n)[1]) / (2 * h)
    assert abs(second + 2.0 * dtheta / xi + theta**n)[0] < 1e-9


@pytest.mark.parametrize("n", [-0.1, 5.01, math.nan])
def test_bad_index_rejected(n):
    with pytest.raises(ValueError, match="index n"):
        lane_emden(n)


@pytest.mark.parametrize("key", ["M", "R", "mu"])
def test_dimensional_profile_rejects_non_positive(key):
    with pytest.raises(ValueError, match=key):
        lane_emden(1.5).star(**{key: 0.0})


@pytest.mark.parametrize("n", [1.5, 3.0])
def test_dimensional_profile_is_hydrostatic(n):
    # m(R) = M by construction of alpha; dP/dr = -G m rho/r^2 by a 4th-order difference
    # (step 1e-4 R, error ~1e-14) against the dense solution: 1e-8 is the integrator's scale
    star = lane_emden(n).star(M=2.0, R=3.0, mu=0.6, G=1.0)
    assert abs(star.m(3.0) - 2.0) < 1e-10
    r, h = np.linspace(0.3, 2.7, 9), 3e-4
    dP = (star.P(r - 2 * h) - 8 * star.P(r - h) + 8 * star.P(r + h) - star.P(r + 2 * h)) / (12 * h)
    assert np.max(np.abs(dP + star.m(r) * star.rho(r) / r**2)) < 1e-8 * star.P_c / 3.0
    # ideal gas: P = (k/m_H) rho T / mu with k/m_H = 1
    assert np.allclose(star.P(r), star.rho(r) * star.T(r) / 0.6, rtol=1e-12)


@pytest.mark.parametrize("n", [1.0, 1.5, 3.0, 4.5])
def test_polytropic_eos_reproduces_lane_emden(n):
    # the structure integrator (mass + hydrostatic equations) with P = K rho^(1+1/n):
    # both sides are integrated at rtol 1e-12-1e-13, so a bound of 1e-8 has a wide margin
    K, rho_c = 0.7, 2.0
    model = polytropic_structure(n, K, rho_c)
    poly = lane_emden(n)
    alpha = math.sqrt((n + 1) * K * rho_c ** (1 / n - 1) / (4 * math.pi))
    mass = 4 * math.pi * alpha**3 * rho_c * poly.mass_constant
    assert abs(model.R / (alpha * poly.xi1) - 1) < 1e-8
    assert abs(model.M / mass - 1) < 1e-8
    r = np.linspace(0.0, model.R, 400)
    xi = np.minimum(r / alpha, poly.xi1)
    assert np.max(np.abs(model.rho(r) / rho_c - np.maximum(poly.theta(xi), 0) ** n)) < 1e-8


# ---- radiative star ---------------------------------------------------------------------------

HIGH_NU = 18.0  # CNO-cycle-like temperature sensitivity


@pytest.fixture(scope="module")
def default_star():
    return radiative_star()


@pytest.fixture(scope="module")
def default_bvp():
    return radiative_star(route="bvp")


@pytest.fixture(scope="module")
def cno_star():
    return radiative_star(nu=HIGH_NU)


#: bounds on the default star's residuals: 10x the measured values (mass 1.9e-10, hydrostatic
#: 2.5e-10, energy 1.6e-10, radiative 5.2e-9), rounded up; the margin covers rounding
#: differences between platforms, not a change of the model
RESIDUAL_BOUNDS = {"mass": 2e-9, "hydrostatic": 3e-9, "energy": 2e-9, "radiative": 6e-8}


@pytest.mark.parametrize("equation", ["mass", "hydrostatic", "energy", "radiative"])
def test_structure_residuals(default_star, equation):
    assert structure_residuals(default_star)[equation] < RESIDUAL_BOUNDS[equation]


@pytest.mark.parametrize("equation", ["hydrostatic", "radiative"])
def test_structure_residuals_bvp(default_bvp, equation):
    assert structure_residuals(default_bvp)[equation] < 1e-6


def test_luminosity_is_integral_of_energy_generation(default_star):
    # L(M) = int eps dm by adaptive quadrature of the dense profile; quadrature error 1e-12
    star = default_star
    p = star.params

    def dL(r):
        f = star.profile(np.array([r]))
        eps = star.eps0 * f["rho"][0] ** p["lam"] * f["T"][0] ** p["nu"]
        return 4 * math.pi * r**2 * f["rho"][0] * eps

    total, _ = quad(dL, 1e-9, p["R"] * (1 - 1e-9), limit=200, epsabs=0, epsrel=1e-12)
    assert abs(total / star.L_s - 1) < 1e-8


#: shooting (rtol 1e-12) against collocation (tol 1e-9, a different envelope depth): 10x the
#: measured relative differences (P_c 8.3e-12, T_c 1.3e-11, L_s 1.8e-13, eps0 5.8e-13),
#: rounded up. L_s and eps0 agree far better than the collocation tolerance, so a change of
#: solve_bvp's mesh could move them; the bound is meant to notice that
ROUTE_BOUNDS = {"P_c": 9e-11, "T_c": 2e-10, "L_s": 2e-12, "eps0": 6e-12}


@pytest.mark.parametrize("quantity", ["P_c", "T_c", "L_s", "eps0"])
def test_routes_agree_on_eigenvalues(default_star, default_bvp, quantity):
    a, b = getattr(default_star, quantity), getattr(default_bvp, quantity)
    assert abs(a / b - 1) < ROUTE_BOUNDS[quantity]


@pytest.mark.parametrize("field", ["rho", "T", "P", "m", "L"])
def test_routes_agree_on_profiles(default_star, default_bvp, field):
    r = np.linspace(0.01, 0.99, 99)
    a, b = default_star.profile(r)[field], default_bvp.profile(r)[field]
    assert np.max(np.abs(a - b)) < 1e-6 * np.max(np.abs(a))


def test_default_star_is_radiative(default_star):
    # the seed's choice: radiative throughout (grad_rad < 0.4 everywhere); measured max 0.361
    assert default_star.radiative_throughout
    assert np.max(default_star.grad_rad) < 0.4


def test_high_nu_star_has_convective_core(cno_star):
    # eps ~ T^18 concentrates L at the centre: L/m and so grad_rad exceed 0.4 there
    assert cno_star.convective_core
    assert 0.0 < cno_star.convective_core_radius < 0.5


def test_centre_boundary_conditions(default_star):
    # m(0) = L(0) = 0 on the integrated profile, not just in the centre row the solver writes:
    # near the centre m = (4 pi/3) rho_c r^3 (1 + O(r^2)) and L/m = eps_c (1 + O(r^2)), with
    # eps_c from the central rho and T. The relative deviations at 1e-3 and 1e-2 R (both past
    # the series' end at 1e-4 R) are measured -9.31e-6 / -9.31e-4 (m) and -3.97e-5 / -3.96e-3
    # (L/m): a ratio of 100 = (1e-2/1e-3)^2, so the profile tends to the boundary values as the
    # series says
    s, p = default_star, default_star.params
    eps_c = s.eps0 * s.rho_c ** p["lam"] * s.T_c ** p["nu"]
    deviations = []
    for r in (1e-3, 1e-2):
        f = s.profile(np.array([r]))
        m_series = 4.0 * math.pi / 3.0 * s.rho_c * r**3
        deviations.append((f["m"][0] / m_series - 1.0, f["L"][0] / f["m"][0] / eps_c - 1.0))
    (dm_small, dl_small), (dm_large, dl_large) = deviations
    # small, within 10x the measured values, at 1e-3 R
    assert abs(dm_small) < 1e-4 and abs(dl_small) < 4e-4
    # measured ratios 99.95 (m) and 99.76 (L/m); 1% allows the next, O(r^4), term
    assert abs(dm_large / dm_small / 100.0 - 1.0) < 1e-2
    assert abs(dl_large / dl_small / 100.0 - 1.0) < 1e-2


def test_surface_boundary_conditions(default_star):
    # P = T = 0 at R on the integrated profile: in 0.99-0.998 R (inside the inward leg, which
    # starts at 0.999 R) m and L equal M and L_s to 3e-9, so the radiative-zero solution
    # (Kippenhahn et al. 2012, section 11.2) holds there, written out here from the structure
    # equations: T = G M mu/((n_e + 1) R_gas) (1/r - 1/R), which vanishes at R, and
    # P = C T^(1 + n_e) with C = [(1 + a)/(4 + a - b) 64 pi sigma G M/(3 kappa0 (mu/R_gas)^a
    # L_s)]^(1/(1+a)), n_e = (3 - b)/(1 + a). Measured deviations <= 3.9e-10 (T) and 1.0e-9 (P),
    # of the order of the envelope's neglected mass 1 - m/M; bounds 10x those
    s, p = default_star, default_star.params
    n_e = (3.0 - p["b"]) / (1.0 + p["a"])
    r = np.linspace(0.99, 0.998, 9)
    f = s.profile(r)
    gas_factor = p["mu"] / p["gas_constant"]
    T_env = p["G"] * p["M"] * gas_factor / (n_e + 1.0) * (1.0 / r - 1.0 / p["R"])
    C = ((1.0 + p["a"]) / (4.0 + p["a"] - p["b"]) * 64.0 * math.pi * p["sigma"] * p["G"]
         * p["M"] / (3.0 * p["kappa0"] * gas_factor ** p["a"] * s.L_s)) ** (1.0 / (1.0 + p["a"]))
    assert np.max(np.abs(f["T"] / T_env - 1.0)) < 4e-9
    assert np.max(np.abs(f["P"] / (C * f["T"] ** (n_e + 1.0)) - 1.0)) < 1e-8
    # m just below the surface: the envelope above 0.999 R holds < 1e-10 of the mass
    assert abs(s.profile(np.array([0.999]))["m"][0] - 1.0) < 1e-10


def test_eddington_model_is_exact():
    # constant opacity and energy generation: the n = 3 polytrope solves the radiative
    # equations exactly (grad_rad = 1/4), so the solver must return it
    star = radiative_star(a=0.0, b=0.0, lam=0.0, nu=0.0)
    poly = lane_emden(3.0).star(1.0, 1.0)
    assert abs(star.P_c / poly.P_c - 1) < 1e-8
    assert np.max(np.abs(star.grad_rad - 0.25)) < 1e-8


@pytest.mark.parametrize("bad", [{"M": 0.0}, {"R": -1.0}, {"kappa0": 0.0}, {"sigma": math.nan}])
def test_bad_star_parameters_rejected(bad):
    kwargs = {"M": 1.0, "R": 1.0, **bad}
    with pytest.raises(ValueError, match=next(iter(bad))):
        radiative_star(**kwargs)


@pytest.mark.parametrize("bad", [{"b": 3.5}, {"a": -1.5}, {"nu": -2.0}])
def test_no_radiative_zero_solution(bad):
    with pytest.raises(StructureError):
        radiative_star(**bad)


@pytest.mark.slow
def test_unsolvable_exponent_ends_in_error_not_hang():
    # nu = 80: the continuation stalls; its solves are bounded, so this ends in an error
    # (after about 20 s)
    with pytest.raises(StructureError, match="no solution|did not converge"):
        radiative_star(nu=80.0, route="bvp")


def test_unknown_parameter_rejected():
    with pytest.raises(ValueError, match="unknown parameters"):
        radiative_star(opacity=1.0)


# ---- scenes and the ode method ----------------------------------------------------------------

@pytest.mark.parametrize("n", [0.0, 1.0, 5.0])
def test_ode_method_against_scene_exact(n):
    scene = make_scene("lane-emden", {"n": n})
    sol = solve(scene, "ode", 13)
    assert np.max(np.abs(sol.fields["theta"] - scene.exact(sol.x, sol.t))) < 1e-10
    assert np.all(sol.weights > 0)


@pytest.mark.parametrize("name, overrides, options", [("lane-emden", {"n": 3.0}, {}),
                                                      ("radiative-star", {}, {"route": "bvp"})])
def test_ode_method_is_steady_with_primary_field(name, overrides, options):
    scene = make_scene(name, overrides)
    sol = solve(scene, "ode", 8, options)
    assert math.isinf(sol.t) and scene.field in sol.fields and sol.cost.steps > 0


@pytest.mark.parametrize("name, overrides", [("lane-emden", {"n": 6.0}),
                                             ("radiative-star", {"M": -1.0})])
def test_bad_scene_parameters(name, overrides):
    with pytest.raises(ValueError, match=next(iter(overrides))):
        make_scene(name, overrides)


def test_bad_route_is_named():
    with pytest.raises(ValueError, match="'relax'"):
        resolve_options(make_scene("radiative-star"), "ode", {"route": "relax"})
