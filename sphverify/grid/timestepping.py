"""The time loop shared by the grid solvers, with its energy budget and time-error estimate.

A solver writes its semi-discrete system as :math:`M\\, dT/dt = F(T)` (:math:`M` its mass or
volume matrix, :math:`F` conduction plus boundary flux) and supplies

- ``stage(T_base, dt, gamma, explicit) -> (Y, iterations)`` solving the implicit stage
  :math:`M (Y - T_b)/\\Delta t = \\gamma F(Y) + e`, with :math:`e` a known vector;
- ``tendency(T)``: :math:`F(T)`;
- ``luminosity(T)``, the power leaving through the boundary, and ``energy(T)``,
  :math:`\\mathbf{1}^T M T`.

Every scheme is a diagonally implicit Runge–Kutta method (Butcher table :math:`a_{ij}`,
:math:`b_j`, all stiffly accurate, :math:`b_j = a_{sj}`): stage :math:`i` is
``stage(T^n, dt, a_ii, sum_{j<i} a_ij F(Y_j))`` and :math:`T^{n+1} = Y_s`.

- ``backward-euler``: one stage, first order.
- ``crank-nicolson``: the trapezoid rule (an explicit first stage), second order; its first
  step is replaced by two backward-Euler half steps (Rannacher 1984, *Numer. Math.* 43, 309),
  which damps the stiff modes the uniform start excites and keeps second order.
- ``sdirk3``: Alexander's three-stage, L-stable, stiffly accurate SDIRK of order 3
  (R. Alexander, *SIAM J. Numer. Anal.* 14 (1977) 1006; Hairer & Wanner, *Solving ODEs II*,
  section IV.6, table 6.5): :math:`\\gamma = 0.4358665215`, every stage one Newton solve with
  the same :math:`\\gamma`.

The conduction operator conserves energy (:math:`\\mathbf{1}^T F(T) = -L(T)`), so

.. math::

    E^N - E^0 + \\sum_n \\Delta t_n \\sum_j b_j L(Y_j) = 0

up to the nonlinear-solver tolerance: the luminosity integral uses each scheme's own weights.

The energy error is that sum relative to the budget's scale, the largest of :math:`|E^0|`,
:math:`|E^N|`, :math:`\\sum_n \\Delta t_n \\sum_j b_j |L(Y_j)|` and the energy of the body at the
problem's temperature scale (``problem.temperature_scale``: the initial and the external
temperatures), so a body that starts at :math:`T = 0` and is heated from outside has a
finite error, not a division by zero.

Time levels :math:`t_j = t_0 + (t_{end} - t_0)(j/N)^g` with grading :math:`g \\ge 1` concentrate
steps at the start, where the uniform initial state, incompatible with the cooling boundary,
relaxes fastest.

**Rejected steps.** A step whose implicit stage has no solution (the solver raises
:class:`StageFailure`: Newton finds no admissible iterate, or does not converge) is rejected
and replaced by two half steps of the same scheme, recursively down to 1/4096 of the step
(:data:`MAX_HALVINGS`). The exact solution of these problems
stays positive, so a small enough step always has a stage solution in the laws' domain; the
schemes are not positivity preserving above a step limit, however: on slab-radiative at
:math:`T_0 = 10`, :math:`T_{ext} = 0.1`, :math:`\\sigma = 100` (16 P1 elements, 26 graded
steps) the third SDIRK stage of the first step, :math:`\\Delta t = 3.0\\times10^{-4}`, would
put the radiating face at :math:`T = -1.56` (its combination weight :math:`b_2 = -0.645` is
negative), where :math:`\\sigma T^4` is not a cooling law. A rejection only shortens the steps
where a stage fails, so a smooth problem, on which none fails, keeps the scheme's order; the
count is ``March.control["rejected_steps"]``.
"""

from __future__ import annotations

import math

import numpy as np
from tqdm import tqdm

from sphverify.grid.problem import DiffusionProblem
from sphverify.march import March

__all__ = ["march", "tableau", "step_sizes", "ORDER", "StageFailure", "MAX_HALVINGS"]

_GAMMA = 0.43586652150845899941601945  # root of x^3 - 3x^2 + 3x/2 - 1/6 in (1/6, 1/2)
_TAU = 0.5 * (1.0 + _GAMMA)
_B1 = -(6.0 * _GAMMA**2 - 16.0 * _GAMMA + 1.0) / 4.0
_B2 = (6.0 * _GAMMA**2 - 20.0 * _GAMMA + 5.0) / 4.0

#: Butcher tables (a_ij rows, lower triangle with the diagonal) of the schemes
_TABLES = {
    "backward-euler": ((1.0,),),
    "crank-nicolson": ((0.0,), (0.5, 0.5)),
    "sdirk3": ((_GAMMA,), (_TAU - _GAMMA, _GAMMA), (_B1, _B2, _GAMMA)),
}
#: classical order of each scheme
ORDER = {"backward-euler": 1, "crank-nicolson": 2, "sdirk3": 3}
#: how many times a rejected step is halved before the march gives up (a factor 4096)
MAX_HALVINGS = 12


class StageFailure(FloatingPointError):
    """An implicit stage the solver could not solve: the step is rejected and halved."""


def tableau(scheme: str) -> tuple[tuple[float, ...], ...]:
    """The rows :math:`(a_{i1}, ..., a_{ii})` of ``scheme``'s Butcher table."""
    if scheme not in _TABLES:
        raise ValueError(f"time scheme must be one of {tuple(_TABLES)}, got {scheme!r}")
    return _TABLES[scheme]


def step_sizes(t0: float, t_end: float, n_steps: int, grading: float) -> np.ndarray:
    """The :math:`N` graded steps from ``t0`` to ``t_end`` (see module)."""
    s = np.linspace(0.0, 1.0, n_steps + 1) ** grading
    return np.diff(t0 + (t_end - t0) * s)


def _steps(problem: DiffusionProblem, n_steps: int):
    """``(dt, scheme)`` pairs: Crank–Nicolson's first step as two backward-Euler halves."""
    steps = step_sizes(problem.t0, problem.t_end, n_steps, problem.grading)
    if problem.scheme != "crank-nicolson":
        return [(float(dt), problem.scheme) for dt in steps]
    first = 0.5 * float(steps[0])
    return ([(first, "backward-euler"), (first, "backward-euler")]
            + [(float(dt), "crank-nicolson") for dt in steps[1:]])


def _step(table, T, dt, stage, tendency, luminosity):
    """One step of the scheme with Butcher rows ``table``: the new state, the Newton
    iterations, and the step's radiated energy by the scheme's weights."""
    rates, powers, iterations = [], [], 0
    for i, row in enumerate(table):
        explicit = sum((a * F for a, F in zip(row[:-1], rates)), 0.0)
        if row[-1] == 0.0:  # an explicit first stage: the step's start
            Y, its = T, 0
        else:
            Y, its = stage(T, dt, row[-1], explicit)
        iterations += its
        if i < len(table) - 1:
            rates.append(tendency(Y))
            powers.append(luminosity(Y))
    powers.append(luminosity(Y))
    return Y, iterations, powers


def _march(problem: DiffusionProblem, T: np.ndarray, n_steps: int, stage, tendency,
           luminosity, energy) -> March:
    t = problem.t0
    times, lum = [t], [luminosity(T)]
    radiated = radiated_abs = 0.0
    energy0 = energy(T)
    iterations = rejected = taken = 0
    # a stack of (dt, scheme, halvings): a rejected step returns as two halves
    pending = [(dt, scheme, 0) for dt, scheme in reversed(_steps(problem, n_steps))]
    with tqdm(total=len(pending), desc="time steps", disable=not problem.progress,
              leave=False) as bar:
        while pending:
            dt, scheme, halvings = pending.pop()
            table = tableau(scheme)
            try:
                Y, its, powers = _step(table, T, dt, stage, tendency, luminosity)
            except StageFailure as failure:
                if halvings >= MAX_HALVINGS:
                    raise StageFailure(f"{failure} at t = {t:.6g}, after {halvings} halvings of "
                                       f"the step (now {dt:.3g})") from failure
                rejected += 1
                pending += [(0.5 * dt, scheme, halvings + 1)] * 2
                continue
            iterations += its
            taken += 1
            bar.update(0.5 ** halvings)  # a step halved h times is that part of a planned step
            T = Y
            t += dt
            times.append(t)
            lum.append(powers[-1])
            radiated += dt * sum(b * L for b, L in zip(table[-1], powers))
            radiated_abs += dt * sum(abs(b * L) for b, L in zip(table[-1], powers))
    energy_end = energy(T)
    at_scale = abs(energy(np.full_like(T, problem.temperature_scale)))
    scale = max(abs(energy0), abs(energy_end), radiated_abs, at_scale)
    residual = abs(energy_end - energy0 + radiated)
    energy_error = residual / scale if scale > 0.0 else 0.0  # all terms zero: T = 0 throughout
    return March(T=T, t=t, steps=taken, evaluations=iterations, times=np.array(times),
                 luminosity=np.array(lum), energy_error=float(energy_error),
                 radiated=float(radiated), control={"rejected_steps": rejected})


def march(problem: DiffusionProblem, T: np.ndarray, stage, tendency, luminosity, energy,
          samples=None, weights=None) -> tuple[March, float | None]:
    """Advance ``T`` from ``problem.t0`` to ``problem.t_end`` (see module).

    With ``samples`` (dofs -> values at the sample points) and their ``weights``, and
    ``problem.estimate_time_error``, the march is repeated with half the steps (the same
    grading) and the time error of the full march estimated by Richardson's rule,
    :math:`\\|T_N - T_{N/2}\\| / (2^p - 1)` in the relative volume-weighted L2 norm,
    :math:`p` the scheme's order. Returns the march and that estimate (None when not made).
    """
    result = _march(problem, T, problem.n_steps, stage, tendency, luminosity, energy)
    if samples is None or not problem.estimate_time_error or problem.n_steps < 2:
        return result, None
    half = _march(problem, T, problem.n_steps // 2, stage, tendency, luminosity, energy)
    # halving a graded grid: the N/2 levels are every other level of the N grid when N is even
    fine, coarse = samples(result.T), samples(half.T)
    ratio = problem.n_steps / (problem.n_steps // 2)
    norm = math.sqrt(float(np.sum(weights * fine**2)))
    difference = math.sqrt(float(np.sum(weights * (fine - coarse) ** 2)))
    # T = 0 throughout (nothing to heat or cool): both marches agree exactly
    estimate = difference / norm if norm > 0.0 else (0.0 if difference == 0.0 else math.inf)
    return result, estimate / (ratio ** ORDER[problem.scheme] - 1.0)
