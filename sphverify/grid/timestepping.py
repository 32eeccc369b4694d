"""The theta-scheme time loop shared by the grid solvers, with its energy budget.

A solver supplies ``step(T_old, dt, theta) -> (T_new, iterations)`` solving

.. math::

    M \\frac{T^{n+1} - T^n}{\\Delta t} + \\theta\\, R(T^{n+1}) + (1 - \\theta)\\, R(T^n) = 0,

where :math:`M` is its (mass or volume) matrix and :math:`R` its conduction plus boundary-flux
operator, and ``luminosity(T)``, the power leaving through the boundary, and ``energy(T)``,
:math:`\\mathbf{1}^T M T`. The discrete conduction operator conserves energy
(:math:`\\mathbf{1}^T R = 0` apart from the boundary), so

.. math::

    E^N - E^0 + \\sum_n \\Delta t \\left[\\theta L^{n+1} + (1 - \\theta) L^n\\right] = 0

up to the nonlinear-solver tolerance: the luminosity integral uses the scheme's own quadrature
(the rectangle rule for backward Euler, the trapezoid rule for Crank–Nicolson).
"""

from __future__ import annotations

import numpy as np

from sphverify.grid.problem import DiffusionProblem, time_levels
from sphverify.march import March

__all__ = ["march"]


def march(problem: DiffusionProblem, T: np.ndarray, step, luminosity, energy) -> March:
    """Advance ``T`` from ``problem.t0`` to ``problem.t_end`` (see module)."""
    t = problem.t0
    times, lum = [t], [luminosity(T)]
    radiated = 0.0
    energy0 = energy(T)
    iterations = 0
    levels = time_levels(problem)
    for dt, theta in levels:
        T, its = step(T, dt, theta)
        iterations += its
        t += dt
        times.append(t)
        lum.append(luminosity(T))
        radiated += dt * (theta * lum[-1] + (1.0 - theta) * lum[-2])
    energy_error = abs(energy(T) - energy0 + radiated) / abs(energy0)
    return March(T=T, t=t, steps=len(levels), evaluations=iterations, times=np.array(times),
                 luminosity=np.array(lum), energy_error=float(energy_error),
                 radiated=float(radiated))
