"""A self-gravitating n = 1.5 polytrope (gamma = 5/3, G = M = R = 1, dynamical time
sqrt(R^3/GM) = 1) under the moving-particle SPH: energy and momentum conservation of the
undamped system, damped relaxation to hydrostatic equilibrium, and the relaxation's
non-convergence error."""

import numpy as np
import pytest

from sphverify.sph.hydro import (Physics, RelaxationNotConverged, SelfGravity, adapt_smoothing,
                                 energies, evaluate, kdk_step, relax, time_step_limits)
from tests.test_hydro_helpers import Polytrope, polytrope_particles

POLY = Polytrope(1.5)
DIRECT = SelfGravity(method="direct")  # the tree's compile time is not cached (see gravity tests)


def march(p, physics, t_end):
    rates = evaluate(p, physics)
    e0 = energies(p, rates, physics)
    t = 0.0
    while t < t_end:
        dt = min(min(time_step_limits(rates, physics).values()), t_end - t)
        rates = kdk_step(p, rates, physics, dt)
        t += dt
    return e0, energies(p, rates, physics)


@pytest.fixture(scope="module", params=[1.0, 0.5], ids=["softening h", "softening h/2"])
def undamped(request):
    p = polytrope_particles(500, POLY)
    rng = np.random.default_rng(7)
    p.v = 0.05 * rng.standard_normal(p.x.shape)  # stir it: 0.05 of the escape speed ~ 1.4
    P0 = np.sum(p.m[:, None] * p.v, axis=0)
    L0 = np.sum(p.m[:, None] * np.cross(p.x, p.v), axis=0)
    gravity = SelfGravity(method="direct", softening=request.param)
    e0, e1 = march(p, Physics(gravity=gravity), 1.0)
    return p, P0, L0, e0, e1


def test_energy_drift_per_dynamical_time(undamped):
    # total energy K + U + Omega over one dynamical time, viscosity on, no damping: the
    # grad-h forces (pressure and the softening's zeta term) conserve E in continuous time,
    # so what is left is the leapfrog's O(dt^2) error: measured -8.1e-5 of |E| at the default
    # steps, -2.2e-5 at half of them (order 1.9). Without the zeta term it was 7.8e-3, the
    # same at half the step. With the softening length h/2 (its zeta term rederived for f h):
    # -6.8e-5, and -1.8e-5 at half the steps (order 1.9). Bound: 3e-4 for both
    p, _, _, e0, e1 = undamped
    assert abs(e1["E"] - e0["E"]) < 3e-4 * abs(e0["E"])


def test_linear_and_angular_momentum_conserved(undamped):
    # every force is a sum of antisymmetric pair terms: conserved to round-off accumulated over
    # the steps (1e-12 of the momentum scale sum m |v|)
    p, P0, L0, _, _ = undamped
    P = np.sum(p.m[:, None] * p.v, axis=0)
    L = np.sum(p.m[:, None] * np.cross(p.x, p.v), axis=0)
    scale = np.sum(p.m * np.linalg.norm(p.v, axis=1))
    assert np.abs(P - P0).max() < 1e-12 * scale
    assert np.abs(L - L0).max() < 1e-12 * scale


@pytest.fixture(scope="module")
def relaxed():
    # 2000 particles (~20 s on two shared cores, its users run with --runslow): the density
    # bound below needs h ~ 0.085; at 1000 particles the kernel's bias alone is ~-5% (measured
    # rms 5.3%), no margin under a 6% bound
    p = polytrope_particles(2000, POLY)
    result = relax(p, Physics(gravity=DIRECT, damping=0.1), kinetic_fraction=1e-4,
                   virial_tolerance=1e-2, t_max=10.0)
    return p, result


@pytest.mark.slow
def test_relaxed_particles_are_the_state_that_met_the_criteria(relaxed):
    # relax raises RelaxationNotConverged unless K/|Omega| and the virial ratio meet their
    # criteria, so those are not re-asserted from its history; recomputed from the returned
    # particles instead: their K and U are the last history entry's, and K over the
    # unsoftened |Omega| (a direct pair sum, larger than the softened one) is within 1e-4
    p, result = relaxed
    h = result.history
    K = 0.5 * np.sum(p.m * np.sum(p.v**2, axis=1))
    assert K == pytest.approx(h["K"][-1], rel=1e-12)
    assert np.sum(p.m * p.u) == pytest.approx(h["U"][-1], rel=1e-12)
    i, j = np.triu_indices(len(p.m), k=1)
    omega = -np.sum(p.m[i] * p.m[j] / np.linalg.norm(p.x[i] - p.x[j], axis=1))
    assert omega < h["Omega"][-1] < 0.0
    assert K < 1e-4 * abs(omega)


@pytest.mark.slow
def test_relaxed_polytrope_keeps_the_lane_emden_density(relaxed):
    # inner half of the radius, N ~ 2000: the SPH density is the profile smoothed by the kernel,
    # biased by <r^2>/6 lap(rho) = -0.9 h^2 rho_c / (4 alpha^2) ~ -3% at the centre
    # (h ~ 0.085, alpha = R/xi_1); the noise of a stretched glass adds ~1%. Bound: 6%
    p, _ = relaxed
    sol = adapt_smoothing(p.x, p.m, p.h)
    r = np.linalg.norm(p.x - np.average(p.x, axis=0, weights=p.m), axis=1)
    inner = r < 0.5 * POLY.R
    error = sol.rho[inner] / POLY.density(r[inner]) - 1.0
    assert np.sqrt(np.mean(error**2)) < 0.06
    assert np.abs(np.median(error)) < 0.06


@pytest.mark.slow
def test_relaxed_polytrope_stays_put(relaxed):
    # the half-mass radius of Lane-Emden n = 1.5 is 0.39 R (from m(r)); the relaxed star holds
    # it to 2%: the particles did not settle into another figure
    p, _ = relaxed
    r = np.sort(np.linalg.norm(p.x - np.average(p.x, axis=0, weights=p.m), axis=1))
    half = r[len(r) // 2]
    grid = np.linspace(0.01, 1.0, 2000)
    expected = np.interp(0.5, [POLY.mass(g) for g in grid], grid)
    assert abs(half / expected - 1.0) < 0.02


def test_relaxation_out_of_budget_raises_with_history():
    p = polytrope_particles(500, POLY)
    with pytest.raises(RelaxationNotConverged, match="did not converge") as info:
        relax(p, Physics(gravity=DIRECT, damping=0.1), max_steps=3)
    assert len(info.value.history["K"]) == 4  # the initial state and three steps


def test_relaxation_hook_runs_at_its_pauses_only():
    # a hook that reports no change: it runs every 4 steps (steps 4, 8, ...), never at the
    # start, and the budget's end is still a RelaxationNotConverged with its history
    p = polytrope_particles(500, POLY)
    calls = []
    with pytest.raises(RelaxationNotConverged):
        relax(p, Physics(gravity=DIRECT, damping=0.1), max_steps=10,
              hook=lambda q, rates: calls.append(len(calls)) and False, every=4)
    assert len(calls) == 2      # after steps 4 and 8 (step 10 is the budget's end)


@pytest.mark.parametrize("every", [0, 2.5])
def test_relaxation_hook_interval_must_be_a_positive_integer(every):
    with pytest.raises(ValueError, match="every"):
        relax(polytrope_particles(200, POLY), Physics(gravity=DIRECT, damping=0.1),
              hook=lambda q, rates: False, every=every)
