"""The grid references where their nonlinear solves are hard: the Zel'dovich front on fine
grids (damped Newton), the T^4 extreme (rejected steps) and a body starting at T0 = 0."""

import math

import numpy as np
import pytest
from scipy import sparse

from sphverify.grid.problem import round_off_clipped
from sphverify.grid.skfem_solver import damped_newton
from sphverify.grid.timestepping import StageFailure
from sphverify.catalogue import expectation, make_scene
from tests.test_grid_helpers import observed_order, relative_l2, run

SLOW = pytest.mark.slow


# -- damped Newton ---------------------------------------------------------------------------

def _arctan(x):
    return np.arctan(x), sparse.csc_matrix(1.0 / (1.0 + x**2))


def test_damped_newton_converges_where_the_full_step_diverges():
    """Newton on arctan(x) = 0 from x = 2 diverges undamped (|x| grows past 1.39 each step:
    2 -> -3.54 -> 13.95); the line search reaches the root to the tolerance asked."""
    x0 = np.array([2.0])
    x_full = x0 - _arctan(x0)[0] * (1.0 + x0**2)
    assert abs(x_full[0]) > abs(x0[0])  # the undamped step moves away
    root, iterations = damped_newton(_arctan, x0, tol=1e-12, max_iter=50)
    assert abs(root[0]) < 1e-12
    assert iterations < 15


def test_damped_newton_keeps_the_full_step_near_the_root():
    """From x = 0.5 the full step is accepted every time: arctan's Newton map is cubic at 0
    (x -> -2x^3/3), so 0.5, -0.079, 3e-4, -2e-11, 0, and the fifth iteration's update is the
    first below 1e-12. A damped step anywhere would take more."""
    root, iterations = damped_newton(_arctan, np.array([0.5]), tol=1e-12, max_iter=50)
    assert abs(root[0]) < 1e-12
    assert iterations == 5


def test_damped_newton_without_an_admissible_decrease_is_a_stage_failure():
    """A residual with no root (exp(x) + 1): Newton runs to x -> -inf until its Jacobian
    e^x underflows; the solver says so as a stage failure, it does not loop or leak
    SuperLU's error."""
    def residual(x):
        return np.exp(x) + 1.0, sparse.csc_matrix(np.exp(x))

    with pytest.raises(StageFailure, match="no decrease|did not converge|linear solve failed"):
        damped_newton(residual, np.array([0.0]), tol=1e-12, max_iter=50)


# -- the Zel'dovich wave on fine grids --------------------------------------------------------

def _zeldovich_error(method, n):
    scene = make_scene("zeldovich-planar")
    solution = run("zeldovich-planar", method, n)
    return solution, relative_l2(solution, lambda x: scene.exact(x, scene.t_end))


def test_zeldovich_p1_converges_at_300_elements():
    """At 300 P1 elements the undamped Newton failed in the first backward-Euler half step of
    the 50-step Richardson march (update 3.3 on a peak of 1.53). Damped, it converges; the
    budget closes to the Newton tolerance (1e-10 on the update, few steps: < 1e-9), and the
    error lies between those measured at 200 and 400 elements (2.74e-3, 1.50e-3)."""
    solution, error = _zeldovich_error("skfem", 300)
    assert solution.energy_error < 1e-9
    assert 1.5e-3 < error < 2.74e-3, error


ZELDOVICH_RESOLUTIONS = (50, 100, 200, 400, 800)


@SLOW
@pytest.mark.parametrize("method", ["skfem", "skfem-p2"])
def test_zeldovich_converges_from_50_to_800_elements(method):
    """P1 and P2 with the scene's defaults on 50..800 elements: every run converges, each
    error is below the one on half the elements, and the fitted order is the front's
    1/n + 1/2 = 0.9 within the scene's band (measured 0.83 for P1, 0.84 for P2: the time
    error of the fixed 100 or 400 steps, 2.8e-4 and 6.5e-5 at 800, starts to show)."""
    band = expectation(make_scene("zeldovich-planar")).bands[method]
    errors = []
    for n in ZELDOVICH_RESOLUTIONS:
        solution, error = _zeldovich_error(method, n)
        assert solution.energy_error < 1e-9, (n, solution.energy_error)
        errors.append(error)
    assert all(b < a for a, b in zip(errors, errors[1:])), errors
    order = observed_order(ZELDOVICH_RESOLUTIONS, errors)
    assert abs(order - band.order) <= band.tol, (order, errors)


# -- the T^4 extreme: rejected steps ----------------------------------------------------------

EXTREME = {"T0": 10.0, "T_ext": 0.1, "sigma": 100.0}


@pytest.mark.parametrize("scene_name", ["slab-radiative", "sphere-radiative"])
def test_sdirk3_rejects_the_steps_whose_stage_leaves_the_radiative_law(scene_name):
    """T0 = 10 radiating into T_ext = 0.1 at sigma = 100 (16 P1 elements, the default 26
    graded SDIRK steps): the first step's last stage has no solution with T >= 0 at the face
    (it would be -1.56 there), so steps are rejected and halved; the run then ends inside
    the maximum principle's bounds T_ext < T < T0 and its budget closes (< 1e-9)."""
    solution = run(scene_name, "skfem", 16, **EXTREME)
    T = solution.fields["T"]
    assert solution.meta["rejected_steps"] > 0
    assert EXTREME["T_ext"] < T.min() and T.max() < EXTREME["T0"], (T.min(), T.max())
    assert solution.energy_error < 1e-9


def test_smooth_runs_reject_no_step():
    """The default radiating sphere: no stage fails, so no step is shortened and the
    scheme keeps its order (test_grid_convergence's sdirk3 order test)."""
    assert run("sphere-radiative", "skfem", 16).meta["rejected_steps"] == 0


# -- a body at T0 = 0 heated from outside -----------------------------------------------------

ZERO_START = [pytest.param(s, m, marks=SLOW if m == "fipy" and "radiative" in s else ())
              for s in ("slab-robin", "sphere-robin", "slab-radiative", "sphere-radiative")
              for m in ("skfem", "fipy")]


@pytest.mark.parametrize("scene_name,method", ZERO_START)
def test_a_body_at_zero_temperature_heats_up(scene_name, method):
    """T0 = 0, T_ext = 0.1: the energy error is relative to the budget's scale (here the
    energy gained), not to E(0) = 0, and closes to round-off (< 1e-12); a round-off below
    zero is a zero temperature, not a refusal. The body stays within [0, T_ext] (maximum
    principle) up to 1e-6 T_ext, far above the SDIRK undershoot ahead of the heating
    (1.7e-9 T_ext measured on 16 cells) and far below any physical temperature."""
    solution = run(scene_name, method, 8, T0=0.0)
    T = solution.fields["T"]
    T_ext = 0.1
    assert math.isfinite(solution.energy_error) and solution.energy_error < 1e-12
    assert T.min() >= -1e-6 * T_ext and T.max() <= (1.0 + 1e-6) * T_ext, (T.min(), T.max())
    # it did heat: 0.049-0.054 at t_end by Robin, 4.9e-5 by sigma T_ext^4 = 1e-4 (measured)
    assert T.max() > 0.0


@pytest.mark.parametrize("method", ["skfem", "fipy"])
def test_zero_start_matches_the_eigen_series(method):
    """The heated slab is the cooling slab mirrored (linear): the exact series holds it to
    the same second-order error on 8 cells (3.07e-3 skfem, 3.11e-3 fipy measured; the
    scene's band 1e-2)."""
    scene = make_scene("slab-robin", {"T0": 0.0})
    error = relative_l2(run("slab-robin", method, 8, T0=0.0),
                        lambda x: scene.exact(x, scene.t_end))
    assert error < 1e-2, error


def test_nothing_to_heat_or_cool_has_no_energy_error():
    """T0 = T_ext = 0: every term of the budget is zero, the error is 0 (not 0/0)."""
    solution = run("slab-robin", "skfem", 8, T0=0.0, T_ext=0.0)
    assert solution.energy_error == 0.0
    assert np.all(solution.fields["T"] == 0.0)


def test_round_off_below_zero_reads_as_zero_and_below_it_is_refused():
    """The clip is 1e-9 of the temperature scale: -1e-12 of it reads as T = 0; -1e-3 of it is
    a negative temperature the law names."""
    def law(T):
        if np.any(T < 0):
            raise ValueError(f"temperature T must be non-negative, got {T.min()!r}")
        return T**4

    clipped = round_off_clipped(law, 0.1)
    assert clipped(np.array([-1e-13, 0.05]))[0] == 0.0
    with pytest.raises(ValueError, match="-0.0001"):
        clipped(np.array([-1e-4]))
