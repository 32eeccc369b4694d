"""What the grid solvers need of a diffusion problem: its laws, boundary, interval and steps.

Both reference solvers (FiPy finite volumes, scikit-fem finite elements) discretise

.. math::

    \\rho c_v \\frac{\\partial T}{\\partial t}
        = \\frac{1}{r^{m}} \\frac{\\partial}{\\partial r}\\left(r^{m} k(T)
          \\frac{\\partial T}{\\partial r}\\right), \\qquad 0 < r < \\ell,

with :math:`m = 0` (slab, planar) or :math:`m = 2` (sphere, spherical), symmetry
:math:`\\partial_r T = 0` at :math:`r = 0`, and at :math:`r = \\ell` either no flux or the
outward flux :math:`-k\\,\\partial_r T = q(T)` of a Robin or radiative law
(:mod:`sphverify.physics`). :class:`DiffusionProblem` holds those laws as functions of T, so
the solvers read no parameter names; each solver returns a :class:`GridRun`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from sphverify.march import March

__all__ = ["DiffusionProblem", "GridRun", "SCHEMES", "ROUND_OFF", "round_off_clipped"]

#: the time schemes of :mod:`sphverify.grid.timestepping`
SCHEMES = ("backward-euler", "crank-nicolson", "sdirk3")

Law = Callable[[np.ndarray], np.ndarray]

#: temperatures down to -ROUND_OFF times the temperature scale are round-off of a zero
#: temperature: the stage solves' own error, the unit round-off times the condition number of
#: the stage matrix (below 1e6 on these grids), is under 1e-10 of the scale, and 1e-9 of it
#: is no physical temperature
ROUND_OFF = 1e-9


def round_off_clipped(law: Law, scale: float) -> Law:
    """``law`` evaluated at :math:`\\max(T, 0)` where :math:`T \\ge -10^{-9}` ``scale``
    (:data:`ROUND_OFF`): a temperature that far below zero is zero, not a refusal. A lower
    one is passed on, so the law refuses it with its value."""
    floor = -ROUND_OFF * scale

    def clipped(T):
        T = np.asarray(T, dtype=float)
        return law(np.where((T < 0.0) & (T >= floor), 0.0, T))

    return clipped


@dataclass(frozen=True)
class DiffusionProblem:
    """A 1D (planar or radial) diffusion problem, ready for a grid solver.

    Attributes
    ----------
    radial : True for spherical symmetry (weight :math:`4\\pi r^2`), False for a slab.
    extent : :math:`L` or :math:`R`.
    heat_capacity : :math:`\\rho c_v` (per unit volume).
    conductivity, conductivity_dT : :math:`k(T)` and :math:`dk/dT`.
    constant_conductivity : whether :math:`k` is independent of :math:`T` (then solvers
        assemble the diffusion operator once).
    flux, flux_dT : outward boundary flux per unit area :math:`q(T)` and :math:`dq/dT` at
        :math:`r = \\ell`; None for an insulated boundary.
    linear_flux : whether :math:`q` is linear in :math:`T` (Robin, or no flux).
    initial : :math:`T(r, t_0)`.
    t0, t_end, n_steps, scheme : time interval, number of steps, one of :data:`SCHEMES`.
    grading : time levels :math:`t_j = t_0 + (t_{end} - t_0) (j/N)^{g}`; :math:`g > 1`
        concentrates steps where the solution relaxes from its start fastest.
    tol, max_iter : nonlinear (Newton or sweep) tolerance on the update relative to the
        temperature scale, and the iteration cap.
    estimate_time_error : repeat the march with half the steps and report Richardson's
        estimate of the time error (:func:`sphverify.grid.timestepping.march`).
    progress : a tqdm bar over the time steps (display only).
    temperature_scale : the largest temperature the problem's data name (initial and
        external), :math:`\\ge 0`: the scale of the nonlinear tolerance and of the energy
        error when the state itself is zero (a body at :math:`T_0 = 0` heated from outside),
        and of the round-off allowed below zero (:func:`round_off_clipped`).
    """

    radial: bool
    extent: float
    heat_capacity: float
    conductivity: Law
    conductivity_dT: Law
    constant_conductivity: bool
    flux: Law | None
    flux_dT: Law | None
    linear_flux: bool
    initial: Callable[[np.ndarray], np.ndarray]
    t0: float
    t_end: float
    n_steps: int
    scheme: str
    grading: float
    tol: float
    max_iter: int
    estimate_time_error: bool = False
    progress: bool = False
    temperature_scale: float = 0.0

    def __post_init__(self):
        if not (math.isfinite(self.temperature_scale) and self.temperature_scale >= 0.0):
            raise ValueError(f"temperature_scale must be finite and non-negative, got "
                             f"{self.temperature_scale!r}")
        if self.scheme not in SCHEMES:
            raise ValueError(f"time scheme must be one of {SCHEMES}, got {self.scheme!r}")
        if isinstance(self.n_steps, bool) or not isinstance(self.n_steps, int) \
                or self.n_steps < 1:
            raise ValueError(f"n_steps must be a positive integer, got {self.n_steps!r}")
        if not (self.grading >= 1.0) or not math.isfinite(self.grading):
            raise ValueError(f"time grading must be finite and >= 1, got {self.grading!r}")

    @property
    def surface_area(self) -> float:
        """Area of the boundary at :math:`r = \\ell`: 1 per unit area for a slab,
        :math:`4\\pi R^2` for a sphere, so luminosity is power per unit area or total."""
        return 4.0 * math.pi * self.extent**2 if self.radial else 1.0


@dataclass(frozen=True)
class GridRun:
    """A grid solver's answer: temperatures ``T`` at the sample points ``x`` with the volume
    ``weights`` each stands for, the degrees of freedom, the march and solver facts."""

    x: np.ndarray
    T: np.ndarray
    weights: np.ndarray
    dof: int
    march: March
    meta: dict

