"""Thermal equilibrium on frozen particles: the steady energy equation solved for T.

With positions, masses, densities and smoothing lengths fixed, the SPH energy equation of the
radiating star is

.. math::

    c_v \\dot T_i = F_i(T) = \\sum_j c_{ij}(k_i + k_j)(T_j - T_i) + \\varepsilon_i(T_i)
    - \\frac{\\Lambda_i(T_i)}{\\rho_i},

Brookshaw's pair operator with the arithmetic mean (the same operator, pairs and weights as
:func:`sphverify.sph.conduction_rate`, which the moving particles use), :math:`k = k(T,\\rho)`,
generation :math:`\\varepsilon(\\rho, T)` per unit mass and a loss :math:`\\Lambda(T)` per
unit volume (the free-surface term, its surface frozen with the particles).
:func:`thermal_equilibrium` solves :math:`F(T) = 0` by pseudo-transient continuation:
backward-Euler steps :math:`T^{n+1} - \\Delta t\\,F(T^{n+1})/c_v = T^n`, each by Newton's
method on the sparse Jacobian (:class:`sphverify.sph.implicit.Newton`, the pair entries of
:func:`sphverify.sph.operator_choice.jacobian_entries` with :math:`k'(T)`, and the diagonal
:math:`\\varepsilon' - \\Lambda'/\\rho`), with :math:`\\Delta t` growing by
:data:`GROWTH` after every converged step and cut by :data:`CUT` after a failed one (a step
whose Newton iteration diverges, or leaves T non-positive, is retried from its start). A small
:math:`\\Delta t` follows the physical transient, which is robust where Newton's method alone
is not (:math:`\\varepsilon \\propto T^\\nu` with large :math:`\\nu`, and the stiff surface
term :math:`q\\sigma T^4/h`); as :math:`\\Delta t \\to \\infty` the step becomes Newton's
method on :math:`F = 0`, converging quadratically.

Conservation: :math:`m_i c_{ij}` is symmetric in i and j (:math:`c_{ij} \\propto m_j/(\\rho_i
\\rho_j)\\,W'_{ij}/r_{ij}`), so the pair term drops out of :math:`\\sum_i m_i F_i`, and

.. math::

    \\sum_i m_i F_i = \\sum_i m_i\\varepsilon_i - \\sum_i V_i\\Lambda_i
    = \\int\\varepsilon\\,dm - L, \\qquad V_i = m_i/\\rho_i .

The solve stops when :math:`\\sum_i m_i|F_i| \\le` ``tol`` :math:`\\int\\varepsilon\\,dm`,
so at its end :math:`|L/\\int\\varepsilon\\,dm - 1| \\le` ``tol``: the luminosity equals the
generation to the solve's tolerance (tested). A solve that does not get there within its
budget raises :class:`ThermalNotConverged` with its history, never returns NaN.

:func:`backward_euler` takes one physical backward-Euler step of the same frozen equation
(the SPH star's ``thermal = implicit`` path, once per KDK step): mass-weighted, it changes
the heat content by exactly :math:`\\Delta t(\\int\\varepsilon\\,dm - L)` at the new T (tested).

Neighbours: the pairs within the mean support :math:`q_s(h_i+h_j)/2` come from
:func:`frozen_neighbours`, the compiled cell-grid search of
:mod:`sphverify.sph.cell_search` with each particle's own radius :math:`q_s h_i`, unless
the caller passes a list. Not :func:`sphverify.sph.neighbours.find_neighbours`: its search
reaches :math:`q_s(h_i + \\max_j h_j)/2` from each particle and filters after, and in a star h
grows ten times from the centre to the envelope, so that radius reaches across most of the
star and the pass tests a large fraction of all N^2/2 pairs (the former kd-tree pass
built 0.78 of them at 3544 particles: 0.67 s of CPU, half of it the kernel's page faults,
against 0.024 s here; docs/notes/star-thermal-paths.md, "The pauses' neighbour search").
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy import sparse

from sphverify.sph.conduction import ConductionOperator
from sphverify.sph.hydro.relax import RelaxationNotConverged
from sphverify.sph.cell_search import candidates, cell_grid, symmetric_pairs
from sphverify.sph.implicit import ImplicitSolveError, Newton, SplitJacobian
from sphverify.sph.kernels import DEFAULT_KERNEL, get_kernel
from sphverify.sph.neighbours import NeighbourList, neighbours_from_pairs
from sphverify.sph.operator_choice import jacobian_entries
from sphverify.sph.validate import as_positions, as_smoothing_length

__all__ = ["ThermalLaws", "ThermalEquilibrium", "ThermalNotConverged", "FrozenThermal",
           "thermal_equilibrium", "backward_euler", "frozen_neighbours", "GROWTH", "CUT"]

#: pseudo-time step growth after a converged backward-Euler step
GROWTH = 4.0
#: pseudo-time step cut after a step whose Newton iteration failed
CUT = 0.25


def frozen_neighbours(x, h, *, kernel: str = DEFAULT_KERNEL) -> NeighbourList:
    """The :class:`~sphverify.sph.neighbours.NeighbourList` of particles ``x`` with smoothing
    lengths ``h``: every pair with :math:`|x_i - x_j| < q_s (h_i + h_j)/2` (the pair set of
    :func:`~sphverify.sph.neighbours.find_neighbours`), found by the compiled cell-grid
    search with particle i's own radius :math:`q_s h_i` (module doc: the cost does not grow
    with the largest h).

    A pair within the mean support lies within :math:`q_s\\max(h_i, h_j)`, so the row of
    the particle with the larger h holds it; each pair is kept once there (ties: the lower
    space index), written in both directions, and filtered to the mean support.
    """
    x = as_positions(x)
    h = as_smoothing_length(h, len(x))
    radius = get_kernel(kernel).support * h
    grid = cell_grid(x, radius)
    hs = h[grid.order]
    indptr, indices, r2 = candidates(grid, radius[grid.order])
    rows = np.repeat(np.arange(len(hs)), np.diff(indptr))
    once = (hs[rows] > hs[indices]) | ((hs[rows] == hs[indices]) & (rows < indices))
    counts = np.bincount(rows[once], minlength=len(hs))
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    both = symmetric_pairs(indptr, indices[once], r2[once])
    return neighbours_from_pairs(x, h, grid.order, *both, kernel=kernel)


class ThermalNotConverged(RelaxationNotConverged):
    """The steady solve did not converge (``history``: per step dt, residual, iterations)."""


@dataclass(frozen=True)
class ThermalLaws:
    """The thermal terms, each with its T-derivative at fixed density.

    ``conductivity(T, rho)``, ``conductivity_dT(T, rho)``; ``generation(rho, T)``,
    ``generation_dT(rho, T)`` per unit mass; ``cooling(T)``, ``cooling_dT(T)`` per unit
    volume on the frozen particles (a surface detected once, kept for the whole solve).
    """

    conductivity: Callable
    conductivity_dT: Callable
    generation: Callable
    generation_dT: Callable
    cooling: Callable
    cooling_dT: Callable


@dataclass(frozen=True)
class ThermalEquilibrium:
    """A converged steady solve: T, L, :math:`\\int\\varepsilon\\,dm`, the residual
    :math:`\\sum m|F|/\\int\\varepsilon dm`, pseudo-time steps, Newton iterations, wall."""

    T: np.ndarray
    luminosity: float
    generation: float
    residual: float
    steps: int
    iterations: int
    wall: float
    history: dict = field(repr=False)

    @property
    def balance(self) -> float:
        return self.luminosity / self.generation - 1.0


class FrozenThermal:
    """:math:`F(T)/c_v` and its sparse Jacobian on fixed particles (module doc)."""

    def __init__(self, x, m, rho, h, c_v: float, laws: ThermalLaws, *, kernel=DEFAULT_KERNEL,
                 neighbours=None):
        if neighbours is None:
            neighbours = frozen_neighbours(x, h, kernel=kernel)
        self.n = len(m)
        self.m, self.rho, self.c_v, self.laws = np.asarray(m, float), np.asarray(rho, float), \
            float(c_v), laws
        self.volume = self.m / self.rho
        op = ConductionOperator(x, self.m, h, kernel=kernel, mean="arithmetic",
                                neighbours=neighbours)
        # k = 1/2 makes k_i + k_j = 1: the geometric weights c_ij of the module doc
        i, j, c = op.brookshaw_coefficients(np.full(self.n, 0.5), self.rho)
        by_row = np.lexsort((j, i))
        self.i, self.j, self.c = i[by_row], j[by_row], c[by_row]
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(self.i, minlength=self.n))])

    def heating(self, T):
        """:math:`\\sum_j c_{ij}(k_i + k_j)(T_j - T_i)` (per unit mass)."""
        k = self.laws.conductivity(T, self.rho)
        terms = self.c * (k[self.i] + k[self.j]) * (T[self.j] - T[self.i])
        return np.bincount(self.i, weights=terms, minlength=self.n)

    def residual(self, T):
        """:math:`F_i(T)` (per unit mass and time)."""
        return (self.heating(T) + self.laws.generation(self.rho, T)
                - self.laws.cooling(T) / self.rho)

    def rate(self, T):
        """:math:`\\dot T = F/c_v`; NaN where T is not positive (Newton then fails cleanly
        and the step is retried shorter)."""
        if not np.all(T > 0):
            return np.full(self.n, np.nan)
        return self.residual(T) / self.c_v

    def jacobian(self, T):
        T = np.ascontiguousarray(T, dtype=float)
        if not np.all(T > 0):    # a Newton iterate left the physical range: cut the step
            raise ImplicitSolveError("thermal solve: a Newton iterate has T <= 0")
        k = np.ascontiguousarray(self.laws.conductivity(T, self.rho), dtype=float)
        dk = np.ascontiguousarray(self.laws.conductivity_dT(T, self.rho), dtype=float)
        off, diag = jacobian_entries(self.i, self.j, self.c, T, k, dk, False, self.n)
        matrix = sparse.csr_matrix((off / self.c_v, self.j, self.indptr),
                                   shape=(self.n, self.n))
        local = (self.laws.generation_dT(self.rho, T)
                 - self.laws.cooling_dT(T) / self.rho)
        return SplitJacobian(matrix, (diag + local) / self.c_v), np.zeros((0, self.n))

    def luminosity(self, T) -> float:
        return float(np.dot(self.volume, self.laws.cooling(T)))

    def generated(self, T) -> float:
        return float(np.dot(self.m, self.laws.generation(self.rho, T)))

    def relative_residual(self, T) -> float:
        """:math:`\\sum_i m_i|F_i| / \\int\\varepsilon\\,dm`, a bound on the balance."""
        return float(np.dot(self.m, np.abs(self.residual(T)))) / self.generated(T)


def thermal_equilibrium(x, m, rho, h, T0, c_v: float, laws: ThermalLaws, *, dt0: float,
                        kernel: str = DEFAULT_KERNEL, tol: float = 1e-8, max_steps: int = 200,
                        dt_max: float = 1e12, neighbours=None) -> ThermalEquilibrium:
    """Steady T of the frozen particles (module doc), from ``T0``, first pseudo-step ``dt0``;
    on ``neighbours`` (a list for (x, h)) when given, else on :func:`frozen_neighbours`.

    Raises :class:`ThermalNotConverged` (with the per-step history) when the residual is not
    below ``tol`` within ``max_steps`` pseudo-time steps (accepted and rejected), when the
    step falls below ``1e-8 dt0``, or when ``T0`` is not positive and finite.
    """
    start = time.perf_counter()
    T = np.array(T0, dtype=float)
    history = {key: [] for key in ("dt", "residual", "accepted", "iterations")}
    if not (np.all(np.isfinite(T)) and np.all(T > 0)):
        raise ThermalNotConverged("thermal solve: the starting temperature must be positive "
                                  "and finite", history)
    if not (dt0 > 0 and math.isfinite(dt0)):
        raise ValueError(f"first pseudo-time step must be positive, got {dt0!r}")
    system = FrozenThermal(x, m, rho, h, c_v, laws, kernel=kernel, neighbours=neighbours)
    newton = Newton(system.rate, system.jacobian, tol=1e-12, max_iter=12, diverging=True)
    dt, steps = float(dt0), 0
    res = system.relative_residual(T)
    while res > tol:
        if steps >= max_steps or dt < 1e-8 * dt0:
            raise ThermalNotConverged(
                f"thermal solve did not converge: residual {res:.3e} (tolerance {tol:.1e}) "
                f"after {steps} pseudo-time steps, last step {dt:.3g}", history)
        steps += 1
        before = newton.iterations
        try:
            with np.errstate(all="ignore"):
                new = newton.solve(T, dt, T)
            ok = bool(np.all(new > 0) and np.all(np.isfinite(new)))
        except ImplicitSolveError:
            ok = False
        history["dt"].append(dt)
        history["iterations"].append(newton.iterations - before)
        history["accepted"].append(ok)
        if ok:
            T = new
            res = system.relative_residual(T)
            dt = min(GROWTH * dt, dt_max)
        else:
            dt *= CUT
        history["residual"].append(res)
    L, G = system.luminosity(T), system.generated(T)
    return ThermalEquilibrium(T=T, luminosity=L, generation=G, residual=res, steps=steps,
                              iterations=newton.iterations, wall=time.perf_counter() - start,
                              history={k: np.asarray(v) for k, v in history.items()})


def backward_euler(system: FrozenThermal, T0, dt: float, *, tol: float = 1e-10,
                   max_halvings: int = 4):
    """One backward-Euler step of the frozen energy equation,
    :math:`T - \\Delta t\\,F(T)/c_v = T_0`, by Newton's method on the sparse Jacobian, from
    ``T0``; returns (T, Newton iterations). A step whose Newton iteration fails (or leaves T
    non-positive) is taken as two half steps, at most ``max_halvings`` times deep; beyond that
    :class:`ThermalNotConverged` is raised (never a NaN)."""
    T0 = np.array(T0, dtype=float)
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"backward-Euler step must be positive, got {dt!r}")
    newton = Newton(system.rate, system.jacobian, tol=tol, max_iter=12)

    def advance(T, step, depth):
        try:
            with np.errstate(all="ignore"):
                new = newton.solve(T, step, T)
            if np.all(new > 0) and np.all(np.isfinite(new)):
                return new
        except ImplicitSolveError:
            pass
        if depth >= max_halvings:
            raise ThermalNotConverged(
                f"backward-Euler thermal step did not converge at dt = {step:.3g} "
                f"(after {depth} halvings of {dt:.3g})", {})
        return advance(advance(T, 0.5 * step, depth + 1), 0.5 * step, depth + 1)

    T = advance(T0, float(dt), 0)
    return T, newton.iterations
