"""SPH cooling runs at the edges of their inputs: a start at T0 = 0 (an energy budget with a
scale that is not zero), stiff surfaces met before the work (an explicit march refused above
its budget, naming the implicit integrators) and TR-BDF2 kept positive where its trapezoidal
stage is not."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy import sparse

from sphverify.sph.bar import minimum_particles, solve_bar
from sphverify.sph.bodies import ball_lattice
from sphverify.sph.implicit import (GAMMA, InadmissibleStateError, Newton, admissible_step,
                                    tr_bdf2_step)
from sphverify.sph.integrate import EXPLICIT_BUDGET_S, check_explicit_budget, explicit_cost
from sphverify.sph.kernels import get_kernel
from sphverify.sph.particles import place_on_interval
from sphverify.sph.radiating import ball_body, energy_scale, march_cooling, slab_body
from sphverify.sph.surface import SurfaceSettings


def _slab(n=16, H=2.0, T_ext=0.1):
    return slab_body(n, 1.0, h_factor=1.5, rho=1.0, c_v=1.0, kernel="cubic", mean="arithmetic",
                     surface=SurfaceSettings(law="robin", coefficient=H,
                                          T_ext=T_ext, lattice_h_factor=1.5),
                     conductivity=lambda T: np.ones_like(T))


def _ball(n=6, law="radiative", coefficient=100.0, T_ext=0.1):
    x, d = ball_lattice(n)
    return ball_body(x, d, h_factor=1.5, rho=1.0, c_v=1.0, kernel="cubic", mean="arithmetic",
                     surface=SurfaceSettings(law=law, coefficient=coefficient,
                                          T_ext=T_ext, lattice_h_factor=1.5),
                     conductivity=lambda T: np.ones_like(T))


# -- the energy budget from T0 = 0 ----------------------------------------------------------

def test_energy_error_from_zero_is_finite_and_closes():
    body = _slab()
    run = march_cooling(body, np.zeros(body.n), 0.2, body.stable_step(0.1, 0.4))
    # the body warms from 0 towards T_ext = 0.1 (the luminosity is negative: heat flows in)
    assert np.all(run.luminosity[1:] < 0) and np.all(run.T > 0)
    # the budget closes to round-off (the pair term conserves sum m c_v T; the gained energy is
    # integrated with the same stages), now measured against the energy at T_ext (0.1 here),
    # not against E(0) = 0: a few ulps of 0.1
    assert np.isfinite(run.energy_error) and run.energy_error < 1e-13
    scale = energy_scale(body, np.zeros(body.n), run.times, run.luminosity)
    assert scale == pytest.approx(0.1 * body.mass.sum(), rel=1e-12)  # E(T_ext) > gained


def test_energy_scale_is_the_initial_energy_when_cooling():
    # cooling from 1 towards 0.1 exchanges at most 0.9 E(0): the scale stays |E(0)|, so the
    # figure reported for every default run is unchanged
    body = _slab()
    T0 = np.ones(body.n)
    run = march_cooling(body, T0, 0.2, body.stable_step(1.0, 0.4))
    assert energy_scale(body, T0, run.times, run.luminosity) == body.energy(T0)


def test_energy_error_of_a_body_at_zero_everywhere_is_zero():
    body = _slab(T_ext=0.0)
    run = march_cooling(body, np.zeros(body.n), 0.2, body.stable_step(1.0, 0.4))
    # nothing moves: T stays exactly 0, the residual is exactly 0 and the scale falls back to 1
    assert np.all(run.T == 0.0) and run.energy_error == 0.0
    assert energy_scale(body, np.zeros(body.n), run.times, run.luminosity) == 1.0


# -- the explicit budget ---------------------------------------------------------------------

def test_stiff_robin_surface_is_refused_before_the_march(monkeypatch):
    body = _slab(H=1e6)
    dt = body.stable_step(1.0, 0.4)
    steps = int(np.ceil(0.2 / dt * (1 - 1e-12)))
    # the explicit limit shrinks as 1/H: ~3.3e6 steps, above the budget at 0.3 ms a step
    assert explicit_cost(steps, 2, body.neighbours.n_pairs) > EXPLICIT_BUDGET_S

    def no_rate(T):
        raise AssertionError("the march started")

    monkeypatch.setattr(body, "rate", no_rate)
    with pytest.raises(ValueError, match=re.escape(f"{steps:.3g} steps") + r".*integrator=backward-euler or "
                                         r"tr-bdf2") as refused:
        march_cooling(body, np.ones(body.n), 0.2, dt)
    assert "\n" not in str(refused.value)


def test_default_runs_are_far_inside_the_budget():
    # slab-robin at its finest sweep resolution (200 particles) and the defaults: ~3e4 steps
    body = _slab(n=200)
    dt = body.stable_step(1.0, 0.4)
    steps = check_explicit_budget(0.2, dt, 2, body.neighbours.n_pairs, what="x", remedy="y")
    assert explicit_cost(steps, 2, body.neighbours.n_pairs) < 0.2 * EXPLICIT_BUDGET_S


def test_the_budget_refuses_an_infinite_step_count():
    with pytest.raises(ValueError, match="no finite number of steps"):
        check_explicit_budget(1.0, 1e-320, 2, 10, what="x", remedy="y")


# -- TR-BDF2 kept positive --------------------------------------------------------------------

def test_admissible_step_on_a_stiff_decay():
    # y' = -lam y, lam dt = 1e4: the trapezoidal stage's factor (1 - z/2)/(1 + z/2), z =
    # gamma lam dt, is -0.997, so the plain step's stage is negative; exact: y = e^-1e4 ~ 0
    lam, dt = 1e4, 1.0
    J = sparse.csr_matrix(np.array([[-lam]]))

    def rate(y):
        return -lam * y

    newton = Newton(rate, (J, np.zeros((0, 1))))
    a_dt = 0.5 * GAMMA * dt
    stage = newton.solve(np.array([1.0 + a_dt * rate(1.0)]), a_dt, np.array([1.0]))
    assert stage[0] == pytest.approx((1 - lam * a_dt) / (1 + lam * a_dt)) and stage[0] < -0.99

    def watched(y):  # as march_cooling's rate: a state below zero is refused
        if y[0] < 0:
            raise InadmissibleStateError(f"y = {y[0]:.3g}")
        return rate(y)

    newton = Newton(watched, (J, np.zeros((0, 1))))
    new, _, rejected = admissible_step(tr_bdf2_step, newton, np.array([1.0]), dt,
                                       lambda y: bool(y[0] >= 0))
    # the decay (exact e^-1e4) to below 1e-6 of the start: 16 halves still see lam dt = 625,
    # so each level is rejected (1 + 2 + 4 + 8 + 16 = 31) and backward Euler takes all 16
    assert 0.0 <= new[0] < 1e-6
    assert rejected == 31


def test_tr_bdf2_stays_positive_on_the_t4_extreme():
    # sphere-radiative's extreme: T0 = 10 against T_ext = 0.1 with sigma = 100, 16 fixed steps
    # (the surface's stiffness 4 sigma T^3 q/(rho c_v h) ~ 2e6 against dt = 6e-3: the
    # trapezoidal stage alone swung to T = -16 before the steps were retaken in halves)
    body = _ball(5)
    T0 = np.full(body.n, 10.0)
    run = march_cooling(body, T0, 0.1, 0.1 / 16, "tr-bdf2")
    # the maximum principle: T within [T_ext, T0]
    assert np.all(run.T >= 0.1) and np.all(run.T <= 10.0)
    assert run.control["rejected"] >= 1
    # and still the accurate one: against TR-BDF2 by error estimate (tol 1e-7: 785 steps; at
    # 1e-8 the figures below move in their third digit), 16 steps are 7.6e-4 off (backward
    # Euler at 16 steps: 9.1e-2, first order through the whole run); 2.5 times kept
    reference = march_cooling(body, T0, 0.1, 1e-6, "tr-bdf2", tol=1e-7)
    error = np.linalg.norm(run.T - reference.T) / np.linalg.norm(reference.T)
    euler = march_cooling(body, T0, 0.1, 0.1 / 16, "backward-euler")
    error_euler = np.linalg.norm(euler.T - reference.T) / np.linalg.norm(reference.T)
    assert error < 2e-3 and error < 0.05 * error_euler, (error, error_euler)
    # the budget still closes: each sub-step integrates the radiated energy with its stages
    assert run.energy_error < 1e-12


def test_tr_bdf2_stays_positive_on_a_stiff_robin_surface():
    # sphere-robin at H = 1e6 (the remedy the explicit budget names), 64 fixed steps
    body = _ball(law="robin", coefficient=1e6)
    run = march_cooling(body, np.ones(body.n), 0.1, 0.1 / 64, "tr-bdf2")
    assert np.all(run.T >= 0.1) and np.all(run.T <= 1.0)


def test_a_smooth_run_takes_no_halved_step():
    # slab-robin's default start (T0 = 1, H = 2): no stage leaves [0, 2], so the steps
    # are TR-BDF2's own and its second order stands (tests/test_implicit.py test_order_in_time)
    body = _slab()
    run = march_cooling(body, np.ones(body.n), 0.2, 0.2 / 8, "tr-bdf2")
    assert run.control == {"rejected": 0}


# -- the bar's smallest set-up ------------------------------------------------------------------

@pytest.mark.parametrize("kernel,h_factor,operator,need", [
    ("cubic", 1.5, "brookshaw", 3),        # support 2 h = 3 spacings must fit in the bar
    ("cubic", 2.0, "brookshaw", 4),
    ("gaussian", 1.5, "brookshaw", 5),     # support 3 h = 4.5 spacings
    ("cubic", 1.5, "double-sum", 6),       # mirrors two supports deep: 6 spacings
])
def test_the_bar_below_its_smallest_set_up_is_refused(kernel, h_factor, operator, need):
    assert minimum_particles(h_factor, get_kernel(kernel).support,
                             2 if operator != "brookshaw" else 1) == need
    integrator = "steady" if operator == "brookshaw" else "modified-euler"
    with pytest.raises(ValueError, match=f"at least {need} particles") as refused:
        solve_bar(place_on_interval("uniform", need - 1), kernel=kernel, h_factor=h_factor,
                  operator=operator, integrator=integrator)
    assert "\n" not in str(refused.value)
    run = solve_bar(place_on_interval("uniform", need), kernel=kernel, h_factor=h_factor,
                    operator=operator, integrator=integrator, t_end=0.05)
    assert np.all(np.isfinite(run.T))


@pytest.mark.parametrize("n", [3, 4, 8])
def test_the_smallest_bars_are_positive(n):
    # T'' = -1 with T(0) = T(1) = 0 is positive inside; Brookshaw's operator with a full
    # support of mirrors is an M-matrix (positive pair weights), so T > 0 from n = 3 on
    # (at n = 2 the missing images of images gave T = -0.0625)
    run = solve_bar(place_on_interval("uniform", n))
    assert np.all(run.T > 0)
