"""Brookshaw's 1D bar: convergence on uniform particles, the direct-source lattice error,
disordered particles, the double summation's non-decaying modes."""

import math

import numpy as np
import pytest

from sphverify.methods import resolve_options, solve
from sphverify.catalogue import make_scene
from sphverify.sph.kernels import get_kernel
from sphverify.verify import errors_against, fit_order

UNIFORM_N = [25, 50, 100, 200, 400]


BAR = make_scene("bar-steady")


def l2_error(options, n):
    solution = solve(BAR, "sph", n, options)
    return errors_against(solution, exact=BAR.exact)["l2"], solution


@pytest.mark.parametrize("kernel", ["cubic", "wendland-c2", "wendland-c4", "gaussian"])
def test_uniform_particles_converge_at_second_order(kernel):
    errors = [l2_error({"kernel": kernel}, n)[0] for n in UNIFORM_N]
    fit = fit_order(UNIFORM_N, errors)
    # smoothed source: the lattice error cancels; what is left is the O(h^2) error of the
    # odd mirror's kink in T'' at the walls
    assert abs(fit.order - 2.0) < 0.2
    assert errors[-1] < 1e-3


def test_direct_source_error_is_the_lattice_second_moment():
    # On a lattice (unit spacing, unit masses) the operator is (M / rho^2) d2/dx2 with M the
    # lattice sum of -x W'(x) and rho the lattice sum of W, while the source per unit mass is
    # S / rho: so T_sph = (rho / M) T, an error that does not shrink at fixed h / spacing.
    kernel = get_kernel("cubic")
    h = 1.5  # in spacings
    j = np.arange(1, 10)
    moment = 2.0 * np.sum(-j * kernel.dwdr(j, h, 1))
    density = kernel.w(0.0, h, 1) + 2.0 * np.sum(kernel.w(j, h, 1))
    predicted = abs(density / moment - 1.0)
    errors = [l2_error({"source": "direct"}, n)[0] for n in (100, 400)]
    # the walls add an O(h^2) part: at N = 400 it is below 1% of the plateau
    assert errors[-1] == pytest.approx(predicted, rel=0.01)
    assert errors[0] == pytest.approx(errors[-1], rel=0.05)


@pytest.mark.parametrize("n", [25, 50, 100, 200, 400])
def test_brookshaw_on_fractional_particles_stays_bounded(n):
    error, _ = l2_error({"placement": "frac"}, n)
    # measured 0.2 at worst (N = 50, where the three gap sizes are most uneven, 0.66-1.72
    # spacings): bounded, but not convergent at a fixed rate
    assert error < 0.25


def test_wider_kernel_shrinks_the_disorder_error():
    narrow = [l2_error({"placement": "frac", "h_factor": 1.5}, n)[0] for n in (50, 200)]
    wide = [l2_error({"placement": "frac", "h_factor": 3.0}, n)[0] for n in (50, 200)]
    assert all(w < 0.5 * s for w, s in zip(wide, narrow))


def marched(options, n):
    return solve(BAR, "sph", n, {"t_march": 0.01, **options})


@pytest.mark.parametrize("placement,tolerance", [
    # measured 2.1%: the lattice defect of the kernel's second moment (rho/M - 1 = 1.7% for
    # the cubic at h = 1.5 spacings, as for the direct source) plus the walls' O(h^2)
    ("uniform", 0.025),
    # measured 7.8%: disorder shifts the discrete rate by the operator's local error
    ("frac", 0.1),
])
def test_brookshaw_slowest_mode_decays_at_pi_squared(placement, tolerance):
    solution = marched({"placement": placement, "integrator": "euler"}, 100)
    # the bar's slowest mode sin(pi x) decays at k pi^2 / (rho c_v) = pi^2
    assert solution.meta["max_real_eigenvalue"] == pytest.approx(-math.pi**2, rel=tolerance)


def test_double_summation_has_a_zero_mode_on_a_lattice():
    solution = marched({"operator": "double-sum"}, 50)
    # the odd-even pattern has a zero SPH gradient, so nothing damps it: eigenvalue 0
    assert abs(solution.meta["max_real_eigenvalue"]) < 1e-10


@pytest.mark.parametrize("n", [25, 50, 100])
def test_double_summation_loses_damping_on_disordered_particles(n):
    double = marched({"operator": "double-sum", "placement": "frac"}, n)
    brookshaw = marched({"placement": "frac", "integrator": "modified-euler"}, n)
    # Brookshaw's slowest mode decays at ~pi^2; the double summation's slowest is within
    # 1% of that of not decaying at all (or grows), so errors are never damped out
    assert double.meta["max_real_eigenvalue"] > 0.01 * brookshaw.meta["max_real_eigenvalue"]


def test_double_summation_marched_misses_the_steady_state():
    error, solution = l2_error({"operator": "double-sum", "placement": "frac"}, 25)
    assert solution.meta["integrator"] == "modified-euler"
    # near-zero modes forced by the source drift far from the answer: error beyond 100%
    assert error > 1.0


def test_marched_brookshaw_reaches_the_direct_steady_solution():
    steady = solve(BAR, "sph", 50)
    run = solve(BAR, "sph", 50, {"integrator": "modified-euler"})
    # On uniform particles the operator is symmetric, so the distance to the steady state
    # (initially |T_steady|) decays at least as fast as its slowest mode, exp(lambda t);
    # Heun's factor per step differs from exp(lambda dt) by O((lambda dt)^3), a 1e-9 effect.
    bound = math.exp(run.meta["max_real_eigenvalue"] * run.t) * np.linalg.norm(steady.T)
    assert np.linalg.norm(run.T - steady.T) <= 1.01 * bound


@pytest.mark.parametrize("key,value,message", [
    ("placement", "spiral", "placement"),
    ("h_factor", -1.0, "h_factor"),
    ("kernel", "quartic", "kernel"),
    ("integrator", "rk45", "integrator"),
    ("cfl", 0.0, "cfl"),
])
def test_bad_options_are_named(key, value, message):
    with pytest.raises(ValueError, match=message):
        resolve_options(BAR, "sph", {key: value})


def test_double_summation_cannot_be_solved_steady():
    with pytest.raises(ValueError, match="time-marched"):
        resolve_options(BAR, "sph", {"operator": "double-sum", "integrator": "steady"})


def test_bad_scene_parameter_is_named():
    with pytest.raises(ValueError, match="'S' must be positive"):
        make_scene("bar-steady", {"S": -1.0})
