"""Finite-volume reference solver on FiPy's ``Grid1D`` / ``SphericalGrid1D``.

Cell-centred finite volumes (Guyer, Wheeler & Warren, "FiPy: Partial Differential Equations
with Python", *Comput. Sci. Eng.* 11 (2009) 6): FiPy's ``DiffusionTerm`` carries the interior
face fluxes :math:`-k_f (T_j - T_i)/\\Delta r` with :math:`k_f = k(\\tfrac12 (T_i + T_j))`, which
keeps the front of a degenerate (:math:`k(0) = 0`) heat wave moving where a harmonic mean
would stop it. The outward boundary flux :math:`q(T_b)` enters the last cell as a source
:math:`-A_b q(T_b)/V_N`, linearised about the latest sweep in the boundary cell's value,

.. math::

    q(T_b) \\approx q(T_b^*) + q'(T_b^*)\\, \\frac{dT_b}{dT_N} (T_N - T_N^*),

with an implicit part (``ImplicitSourceTerm``) and the rest explicit; sweeps repeat until the
update is below the tolerance. Cells store heat in their exact shell volumes
(:func:`shell_volumes`), not in ``SphericalGrid1D``'s midpoint volumes, so a uniform sphere
loses heat at the exact rate of its surface.

The face value :math:`T_b` decides the order. FiPy's natural idiom takes the boundary cell's
value, :math:`T_b = T_N` (method ``fipy-naive``): that value sits half a cell inside, an
:math:`O(\\Delta r)` error in the boundary flux, so the scheme is first order. Method ``fipy``
closes the half cell between the centre and the face with the boundary condition itself,

.. math::

    T_b = T_N - \\frac{\\Delta r}{2}\\, \\frac{q(T_b)}{k(T_N)},

(a one-sided difference :math:`-k (T_b - T_N)/(\\Delta r/2) = q(T_b)`, the half-cell
resistance in series with the surface: Patankar, *Numerical Heat Transfer and Fluid Flow*,
1980, section 4.2-4.3), whose error is :math:`O(\\Delta r^2)`, and the scheme second order. It
is solved for :math:`T_b` by scalar Newton; for a Robin law with constant :math:`k` it is
linear, :math:`q = H (T_N - T_{ext})/(1 + H \\Delta r/(2k))`, and one solve per step is exact.
"""

from __future__ import annotations

import warnings

import numpy as np

with warnings.catch_warnings():
    # FiPy 4.0.3 imports numpy.core, deprecated in numpy 2
    warnings.simplefilter("ignore", DeprecationWarning)
    import fipy

from sphverify.grid.problem import DiffusionProblem, GridRun
from sphverify.grid.timestepping import StageFailure, march

__all__ = ["solve_fipy", "FACE_RULES", "half_cell_face_value", "shell_volumes"]

#: how the boundary face temperature is obtained from the boundary cell
FACE_RULES = ("half-cell", "cell")


#: Gauss-Legendre nodes and weights on [0, 1] for the conductivity integral of the half cell
_GL_X, _GL_W = np.polynomial.legendre.leggauss(4)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W


def _mean_conductivity(conductivity, Tb: float, TN: float) -> float:
    """:math:`\\frac{1}{T_N - T_b}\\int_{T_b}^{T_N} k\\, dT` by 4-point Gauss–Legendre."""
    return float(np.dot(_GL_W, conductivity(Tb + (TN - Tb) * _GL_X)))


def half_cell_face_value(T_cell: float, width: float, conductivity, flux, flux_dT,
                         tol: float = 1e-14) -> tuple[float, float]:
    """Face temperature :math:`T_b` of the half cell between the boundary cell's centre and the
    face, and :math:`dT_b/dT_N`.

    The half cell carries the boundary flux steadily, so Kirchhoff's integral of the
    conductivity across it balances the flux:

    .. math::

        \\int_{T_b}^{T_N} k(T)\\, dT = w\\, q(T_b), \\qquad
        \\frac{dT_b}{dT_N} = \\frac{k(T_N)}{k(T_b) + w\\, q'(T_b)},

    with ``width`` :math:`w = \\Delta r/2` (Patankar 1980, section 4.2). For constant :math:`k`
    this is :math:`T_b + (w/k) q(T_b) = T_N`. (Weighting the flux by :math:`(R/r)^2` across a
    spherical half cell, :math:`w = (\\Delta r/2) R/r_N`, was measured to double the error of
    the radiating sphere on 8 cells: the cell value is a volume average, not a point value.)
    With :math:`k' \\ge 0` and :math:`q', q'' \\ge 0` the residual is concave and decreasing
    in :math:`T_b`, so Newton from :math:`T_b = T_N` (above the root when
    :math:`q(T_N) \\ge 0`) decreases monotonically onto it.
    """
    Tb = T_cell
    for _ in range(100):
        q = flux(np.array([Tb]))[0]
        dq = flux_dT(np.array([Tb]))[0]
        kb = conductivity(np.array([Tb]))[0]
        residual = (T_cell - Tb) * _mean_conductivity(conductivity, Tb, T_cell) - width * q
        update = residual / (kb + width * dq)
        Tb += update
        if abs(update) <= tol * max(abs(T_cell), 1e-300):
            break
    else:
        raise RuntimeError(f"half-cell face value did not converge from T_N={T_cell!r}")
    dq = flux_dT(np.array([Tb]))[0]
    kb = conductivity(np.array([Tb]))[0]
    kN = conductivity(np.array([T_cell]))[0]
    return Tb, kN / (kb + width * dq)


def shell_volumes(problem: DiffusionProblem, n: int) -> np.ndarray:
    """Exact cell volumes without the :math:`4\\pi`: :math:`(r_{out}^3 - r_{in}^3)/3` on the
    sphere, :math:`\\Delta x` on the slab.

    ``SphericalGrid1D`` takes the midpoint value :math:`r_c^2 \\Delta r`, short of the shell
    by :math:`\\Delta r^3/12` per cell (a quarter of the centre cell), while its face areas
    :math:`r_f^2` are exact. Those volumes hold :math:`\\Delta r^2/(4R^2)` too little heat
    against the exact surface, so a uniform sphere cools that much too fast: 0.4% on 8 cells,
    more than the :math:`O(Bi)` internal gradient of a lumped body.
    """
    edges = np.linspace(0.0, problem.extent, n + 1)
    return np.diff(edges**3) / 3.0 if problem.radial else np.diff(edges)


def _mesh(problem: DiffusionProblem, n: int):
    dr = problem.extent / n
    if problem.radial:
        return fipy.SphericalGrid1D(nr=n, dr=dr)
    return fipy.Grid1D(nx=n, dx=dr)


def face_conductivity(conductivity, T: np.ndarray) -> np.ndarray:
    """Conductivity on the n + 1 faces: on an interior face the mean of :math:`k` over the
    temperatures of its two cells, :math:`\\int_{T_i}^{T_j} k\\, dT / (T_j - T_i)` (Kirchhoff's
    integral, 4-point Gauss–Legendre; :math:`k(T_i)` when the two agree), which makes the
    two-point flux exact for a steady planar profile. The two exterior faces carry no
    diffusive flux (FiPy's default no-flux condition), so their value is immaterial."""
    T = np.asarray(T, dtype=float)
    left, right = T[:-1, None], T[1:, None]
    interior = (conductivity(left + (right - left) * _GL_X[None, :]) @ _GL_W)
    return np.concatenate((conductivity(T[:1]), interior, conductivity(T[-1:])))


def solve_fipy(problem: DiffusionProblem, resolution: int, face_rule: str) -> GridRun:
    """Solve ``problem`` on ``resolution`` cells (see module)."""
    n = resolution
    if face_rule not in FACE_RULES:
        raise ValueError(f"face_rule must be one of {FACE_RULES}, got {face_rule!r}")
    mesh = _mesh(problem, n)
    centres = np.asarray(mesh.cellCenters.value[0], dtype=float)
    volumes = np.asarray(mesh.cellVolumes, dtype=float)
    areas = np.asarray(mesh._faceAreas, dtype=float)
    spacing = problem.extent / n
    # FiPy's spherical grid omits the 4 pi of areas and volumes; put it back for the budget
    solid = 4.0 * np.pi if problem.radial else 1.0
    shells = shell_volumes(problem, n)
    boundary_weight = areas[-1] / volumes[-1]
    # FiPy integrates every term over its own cell volume, so the storage coefficient per
    # FiPy volume that holds the exact shell's heat is rho c_v V_shell / V_fipy
    storage = fipy.CellVariable(mesh=mesh, value=problem.heat_capacity * shells / volumes)

    T = fipy.CellVariable(mesh=mesh, value=problem.initial(centres), hasOld=True)
    k_face = fipy.FaceVariable(mesh=mesh, value=0.0)
    implicit_coeff = fipy.CellVariable(mesh=mesh, value=0.0)
    explicit_source = fipy.CellVariable(mesh=mesh, value=0.0)
    equation = (fipy.TransientTerm(coeff=storage, var=T)
                == fipy.DiffusionTerm(coeff=k_face, var=T)
                + fipy.ImplicitSourceTerm(coeff=implicit_coeff, var=T)
                + explicit_source)
    # the default LU criterion stops refinement early and can stall sweeps near 1e-6
    solver = fipy.LinearLUSolver(tolerance=1e-14, iterations=10)

    half_width = 0.5 * spacing

    def boundary_state(values):
        """Face temperature and its derivative in the boundary cell's temperature."""
        if face_rule == "cell":
            return values[-1], 1.0
        return half_cell_face_value(values[-1], half_width, problem.conductivity,
                                    problem.flux, problem.flux_dT)

    def boundary_flux(values):
        return float(problem.flux(np.array([boundary_state(values)[0]]))[0])

    def conduction(values):
        """Explicit div(k grad T) per cell with FiPy's own two-point fluxes."""
        face_k = face_conductivity(problem.conductivity, values)
        flux = np.zeros(n + 1)
        flux[1:-1] = -face_k[1:-1] * np.diff(values) / spacing
        return (areas[:-1] * flux[:-1] - areas[1:] * flux[1:]) / volumes

    def luminosity(values):
        if problem.flux is None:
            return 0.0
        return problem.surface_area * boundary_flux(values)

    def energy(values):
        return solid * problem.heat_capacity * float(np.dot(shells, values))

    # a Robin law with constant k gives a face flux linear in T_N for both face rules
    linear = problem.constant_conductivity and problem.linear_flux

    def tendency(values):
        """F(T) per FiPy cell volume: conduction and the boundary loss (storage dT/dt = F)."""
        rate = conduction(values)
        if problem.flux is not None:
            rate[-1] -= boundary_weight * boundary_flux(values)
        return rate

    def stage(T_base, dt, gamma, explicit):
        """Solve storage (Y - T_base)/dt = gamma F(Y) + explicit by sweeps from T_base; a
        sweep outside the laws' domain (a negative face temperature) or no convergence is a
        :class:`StageFailure` (the march halves the step)."""
        T.setValue(T_base)
        T.updateOld()
        scale = max(float(np.max(np.abs(T_base))), problem.temperature_scale, 1e-300)
        current = T_base.copy()
        for sweep in range(1, problem.max_iter + 1):
            try:
                k_face.setValue(gamma * face_conductivity(problem.conductivity, current))
                source = np.zeros(n) + explicit
                coeff = np.zeros(n)
                if problem.flux is not None:
                    Tb, dTb = boundary_state(current)
                    q = problem.flux(np.array([Tb]))[0]
                    dq = problem.flux_dT(np.array([Tb]))[0] * dTb
                    coeff[-1] = -gamma * boundary_weight * dq
                    source[-1] -= gamma * boundary_weight * (q - dq * current[-1])
            except (ValueError, RuntimeError) as err:
                raise StageFailure(f"fipy ({face_rule} face): sweep {sweep} left the laws' "
                                   f"domain: {err}") from err
            implicit_coeff.setValue(coeff)
            explicit_source.setValue(source)
            equation.solve(var=T, dt=dt, solver=solver)
            new = np.array(T.value, dtype=float)
            change = float(np.max(np.abs(new - current)))
            current = new
            if linear or change <= problem.tol * scale:
                return current, sweep
        raise StageFailure(f"fipy ({face_rule} face): sweeps did not converge in "
                           f"{problem.max_iter} iterations (last change {change:.3e})")

    result, time_error = march(problem, np.array(T.value, dtype=float), stage, tendency,
                               luminosity, energy, samples=lambda values: values,
                               weights=solid * shells)
    return GridRun(
        x=centres, T=result.T, weights=solid * shells, dof=n, march=result,
        meta={"time_scheme": problem.scheme, "n_steps": problem.n_steps,
              "time_grading": problem.grading, "time_error_l2": time_error,
              "sweeps": result.evaluations, "rejected_steps": result.control["rejected_steps"],
              "boundary_face": face_rule,
              "points": "cell centres", "linear_solver": "LinearLUSolver(tol=1e-14)"},
    )
