"""Finite-element reference solver with scikit-fem on ``MeshLine``, P1 or P2.

Galerkin weak form with the radial weight :math:`w = 4\\pi r^2` (sphere) or :math:`w = 1`
(slab), test functions :math:`v` (Gockenbach, *Understanding and Implementing the Finite
Element Method*, 2006; scikit-fem: Gustafsson & McBain, *JOSS* 5 (2020) 2369):

.. math::

    \\int \\rho c_v \\partial_t T\\, v\\, w\\, dr + \\int k(T)\\, T' v'\\, w\\, dr
        + \\left[ w\\, q(T)\\, v \\right]_{r = \\ell} = 0,

the symmetry condition at :math:`r = 0` being natural (and :math:`w(0) = 0` for the sphere).
The boundary term is a linear form on a ``FacetBasis`` of the facet at :math:`r = \\ell`.
Each implicit stage of the time scheme (:mod:`sphverify.grid.timestepping`) is solved by
Newton's method with the exact Jacobian
:math:`M/\\Delta t + \\gamma (K(T) + K'(T) + B'(T))`, where
:math:`K'` carries :math:`\\int k'(T)\\, \\delta T\\, T' v' w`.

The solution is reported at Gauss points of every element with the quadrature weights (times
:math:`w`), so the discrete volume-weighted norms of :mod:`sphverify.verify` are the
:math:`L^2` norm of the finite-element function itself: nodal values would show the 1D
superconvergence at element ends (:math:`O(h^4)` for P2) instead of the :math:`L^2` order.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse.linalg import splu
from skfem import (Basis, BilinearForm, ElementLineP1, ElementLineP2, FacetBasis, LinearForm,
                   MeshLine, asm)
from skfem.helpers import dot, grad

from sphverify.grid.problem import DiffusionProblem, GridRun
from sphverify.grid.timestepping import StageFailure, march

__all__ = ["solve_skfem", "damped_newton", "ELEMENTS"]

ELEMENTS = {1: ElementLineP1, 2: ElementLineP2}
#: Gauss points per element for the reported samples: exact for the mass of degree 2p
_SAMPLE_POINTS = {1: 3, 2: 4}


def _radial_weight(problem: DiffusionProblem):
    if problem.radial:
        return lambda x: 4.0 * math.pi * x[0] ** 2
    return lambda x: np.ones_like(x[0])


def _gauss_samples(problem: DiffusionProblem, n: int, order: int):
    """Gauss–Legendre points of each element and their weights times the radial weight."""
    xi, wi = np.polynomial.legendre.leggauss(_SAMPLE_POINTS[order])
    edges = np.linspace(0.0, problem.extent, n + 1)
    half = 0.5 * np.diff(edges)[:, None]
    x = (0.5 * (edges[1:] + edges[:-1])[:, None] + half * xi[None, :]).ravel()
    weights = (half * wi[None, :]).ravel()
    if problem.radial:
        weights = weights * 4.0 * math.pi * x**2
    return x, weights


#: Armijo's sufficient decrease of the residual norm, and the smallest damping tried
_ARMIJO = 1e-4
_MIN_DAMPING = 2.0**-30


def damped_newton(residual, T, tol: float, max_iter: int, exact_first_step: bool = False,
                  name: str = "Newton"):
    """Solve ``residual(T)[0] = 0`` by Newton's method damped with a backtracking line search;
    returns the root and the iteration count, or raises
    :class:`~sphverify.grid.timestepping.StageFailure` (the march then halves the step).

    ``residual(T)`` returns the residual vector and its (sparse) Jacobian. The full Newton
    step is taken whenever it reduces the residual's Euclidean norm by Armijo's factor
    :math:`1 - 10^{-4}\\lambda`; otherwise the step length :math:`\\lambda` is halved until
    it does (Dennis & Schnabel, *Numerical Methods for Unconstrained Optimization and
    Nonlinear Equations*, 1983, section 6.3). Near the root the full step is always
    accepted, so convergence stays quadratic. Converged when the full Newton step is at most
    ``tol`` in the maximum norm.

    Why damping: on a heat wave with :math:`k = k_0 T^n` the Jacobian is degenerate ahead of
    the front (:math:`k = k' = 0` there), so the linearised stage cannot carry heat past the
    first cold node and the undamped step piles it there. On zeldovich-planar (P1, 300
    elements, first backward-Euler half step :math:`\\Delta t = 3.3\\times10^{-3}`) the first
    full step lifts the front node from 0 to 1.93, above the wave's peak 1.53, and the
    residual grows from 1.26 to 1.8e3; the undamped iteration then wanders (updates 1-50) and
    never converges. The line search shortens exactly those steps.
    """
    T = np.array(T, dtype=float, copy=True)
    R, J = residual(T)
    norm = float(np.linalg.norm(R))
    change = math.inf
    for iteration in range(1, max_iter + 1):
        try:
            update = splu(J.tocsc()).solve(R)
        except RuntimeError as err:  # SuperLU: a singular stage matrix
            raise StageFailure(f"{name}: Newton's linear solve failed: {err}") from err
        change = float(np.max(np.abs(update)))
        if exact_first_step:
            return T - update, iteration
        if change <= tol:
            return T - update, iteration
        damping = 1.0
        while True:
            trial = T - damping * update
            try:
                R_trial, J_trial = residual(trial)
                trial_norm = float(np.linalg.norm(R_trial))
            except ValueError:  # a trial outside a law's domain (T < 0 at a radiating face)
                trial_norm = math.inf
            if trial_norm <= (1.0 - _ARMIJO * damping) * norm:
                break
            damping *= 0.5
            if damping < _MIN_DAMPING:
                raise StageFailure(f"{name}: Newton's line search found no decrease of the "
                                   f"residual {norm:.3e} (iteration {iteration})")
        T, R, J, norm = trial, R_trial, J_trial, trial_norm
    raise StageFailure(f"{name}: Newton did not converge in {max_iter} iterations "
                       f"(last update {change:.3e})")


def solve_skfem(problem: DiffusionProblem, resolution: int, order: int) -> GridRun:
    """Solve ``problem`` on ``resolution`` elements of degree ``order`` (see module)."""
    n = resolution
    extent = problem.extent
    mesh = MeshLine(np.linspace(0.0, extent, n + 1)).with_boundaries({
        "centre": lambda x: np.isclose(x[0], 0.0),
        "surface": lambda x: np.isclose(x[0], extent),
    })
    element = ELEMENTS[order]()
    basis = Basis(mesh, element, intorder=2 * order + 2)
    surface = FacetBasis(mesh, element, facets=mesh.boundaries["surface"])
    weight = _radial_weight(problem)
    rc = problem.heat_capacity

    @BilinearForm
    def mass(u, v, w):
        return rc * u * v * weight(w.x)

    @BilinearForm
    def stiffness(u, v, w):
        return problem.conductivity(np.asarray(w["T"])) * dot(grad(u), grad(v)) * weight(w.x)

    @BilinearForm
    def stiffness_tangent(u, v, w):
        # d/dT of k(T) T' v' in the direction u
        return (problem.conductivity_dT(np.asarray(w["T"])) * u * dot(grad(w["T"]), grad(v))
                * weight(w.x))

    @LinearForm
    def surface_flux(v, w):
        return problem.flux(np.asarray(w["T"])) * v * weight(w.x)

    @BilinearForm
    def surface_flux_tangent(u, v, w):
        return problem.flux_dT(np.asarray(w["T"])) * u * v * weight(w.x)

    M = asm(mass, basis).tocsc()
    ones = np.ones(basis.N)
    energy_weights = M.T @ ones
    K_const = asm(stiffness, basis, T=basis.interpolate(ones)).tocsc() \
        if problem.constant_conductivity else None

    def operator(T):
        """R(T) = K(T) T + B(T) and its Jacobian."""
        if K_const is not None:
            K = K_const
            J = K_const
        else:
            field = basis.interpolate(T)
            K = asm(stiffness, basis, T=field)
            J = K + asm(stiffness_tangent, basis, T=field)
        R = K @ T
        if problem.flux is not None:
            face = surface.interpolate(T)
            R = R + asm(surface_flux, surface, T=face)
            J = J + asm(surface_flux_tangent, surface, T=face)
        return R, J

    def luminosity(T):
        if problem.flux is None:
            return 0.0
        face = surface.interpolate(T)
        return float(np.sum(asm(surface_flux, surface, T=face)))

    def energy(T):
        return float(energy_weights @ T)

    linear = problem.constant_conductivity and problem.linear_flux

    def tendency(T):
        """F(T) = -R(T): M dT/dt = F(T)."""
        return -operator(T)[0]

    def stage(T_base, dt, gamma, explicit):
        """Solve M (Y - T_base)/dt = gamma F(Y) + explicit by damped Newton from T_base (see
        :func:`damped_newton`)."""
        def residual(T):
            R, J = operator(T)
            return M @ (T - T_base) / dt + gamma * R - explicit, (M / dt + gamma * J)

        scale = max(float(np.max(np.abs(T_base))), problem.temperature_scale, 1e-300)
        # with constant k and a linear flux the first Newton step is the exact solve
        return damped_newton(residual, T_base, problem.tol * scale, problem.max_iter,
                             exact_first_step=linear, name=f"skfem P{order}")

    T_init = problem.initial(basis.doflocs[0])
    x, weights = _gauss_samples(problem, n, order)
    probes = basis.probes(x[None, :])
    result, time_error = march(problem, T_init, stage, tendency, luminosity, energy,
                               samples=lambda T: probes @ T, weights=weights)
    return GridRun(
        x=x, T=probes @ result.T, weights=weights, dof=basis.N, march=result,
        meta={"time_scheme": problem.scheme, "n_steps": problem.n_steps,
              "time_grading": problem.grading, "time_error_l2": time_error,
              "newton_iterations": result.evaluations,
              "rejected_steps": result.control["rejected_steps"], "element": f"P{order}",
              "points": f"{_SAMPLE_POINTS[order]} Gauss points per element"},
    )
