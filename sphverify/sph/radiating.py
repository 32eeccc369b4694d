"""SPH set-ups of radiating (and Robin-cooled) slabs and spheres, Brookshaw (1994) section 5.

Fixed particles, given uniform density :math:`\\rho`, masses :math:`m = \\rho V`, and

.. math::

    c_v \\dot T_i = \\left[\\frac{1}{\\rho}\\nabla\\cdot(k\\nabla T)\\right]_i - \\frac{\\Lambda_i}{\\rho},
    \\qquad \\Lambda_i = q_i\\,\\sigma (T_i^4 - T_{ext}^4)/h \\ \\text{or}\\ q_i H (T_i - T_{ext})/h,

Brookshaw's pair operator plus the calibrated surface term (:mod:`sphverify.sph.surface`).

- :func:`slab_body`: ``n`` particles across :math:`[0, L]` (1D lattice, cell-centred),
  insulated mirror particles at :math:`x = 0`, the free surface at :math:`x = L`; luminosity
  per unit area.
- :func:`ball_body`: any particle set of a ball (:mod:`sphverify.sph.bodies`); total
  luminosity.

Energy budget: the state is marched together with the radiated energy
:math:`E_{rad} = \\int L\\, dt` (:math:`\\dot E_{rad} = L`), so the integrator applies the same
stage weights to both; the pair term conserves :math:`\\sum m c_v T` exactly, so
:math:`E(t) - E(0) + E_{rad}(t)` closes to round-off.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy import sparse
from scipy.sparse import linalg as splinalg
from tqdm import tqdm

from sphverify import physics
from sphverify.march import March
from sphverify.sph.boundary import Wall, mirror
from sphverify.sph.implicit import (InadmissibleStateError, Newton, SplitJacobian,
                                    admissible_step, march_adaptive)
from sphverify.sph.integrate import (INTEGRATORS, check_explicit_budget, evaluations_per_step,
                                     explicit_step)
from sphverify.sph.kernels import get_kernel
from sphverify.sph.neighbours import find_neighbours
from sphverify.sph.operator import conduction_operator
from sphverify.sph.operator_choice import OPERATORS, jacobian_entries, renormalisation_scale
from sphverify.sph.surface import SurfaceSettings, SurfaceTerm

__all__ = ["RadiatingBody", "FLUX_AT", "slab_body", "ball_body", "march_cooling", "energy_scale"]


class RadiatingBody:
    """Fixed particles of uniform density with Brookshaw's operator and the surface term;
    ``rate`` is :math:`dT/dt` of the real particles.

    Attributes: ``n`` real particles at ``x``, ``h``, ``volume`` and ``mass`` (real), ``surface``
    (:class:`SurfaceTerm`), ``energy(T)``, ``luminosity(T)``, ``stable_step``.

    Parameters
    ----------
    x_all : positions of the real particles, then of their ghosts, (N, d).
    n_real : number of real particles.
    volume_all : particle volumes (N,).
    h : smoothing length.
    rho, c_v : density and heat capacity.
    kernel, mean : kernel name and mean of k in the pair term.
    surface : the surface term's :class:`~sphverify.sph.surface.SurfaceSettings`.
    conductivity : ``k(T)`` (array in, array out).
    ghost_source : ghost -> real index for insulated mirrors, or None.
    conductivity_dT : ``dk/dT`` (array in, array out), or None when k does not depend on T.
    operator : ``"brookshaw"`` (the paper's pair weights) or ``"renormalised"`` (the weights
        renormalised by the second moment where the neighbourhood is full,
        :func:`~sphverify.sph.operator_choice.renormalisation_scale`; still conservative).
    depth : depth :math:`z_i` of each real particle below the free surface, or None. Given,
        the surface law is evaluated at the surface temperature :math:`T_{s,i}` extrapolated
        from the particle by the boundary condition itself,
        :math:`T_i = T_{s,i} + z_i F(T_{s,i})/k_i` (:meth:`surface_temperature`); None keeps
        Brookshaw's term, the law at the particle's own temperature.
    """

    def __init__(self, x_all, n_real, volume_all, h, rho, c_v, kernel, mean,
                 surface: SurfaceSettings, conductivity, ghost_source=None,
                 conductivity_dT=None, depth=None, operator: str = OPERATORS[0]):
        if operator not in OPERATORS:
            raise ValueError(f"unknown operator {operator!r}; known operators: {OPERATORS}")
        self.n = n_real
        self.h = h
        self.x = x_all[:n_real]
        self.rho, self.c_v = rho, c_v
        self.conductivity = conductivity          # T -> k (array)
        self.conductivity_dT = conductivity_dT    # T -> dk/dT, None for constant k
        self.mean = mean
        self.ghost_source = ghost_source          # ghost -> real index (insulated mirrors)
        neighbours = find_neighbours(x_all, h, kernel=kernel)
        self.neighbours = neighbours
        m_all = rho * volume_all
        self.volume = volume_all[:n_real].copy()
        self.mass = m_all[:n_real].copy()
        self._rho_all = np.full(len(x_all), rho)
        # fixed particles: the pair weights are computed once (sphverify.sph.operator)
        self.op = conduction_operator(x_all, m_all, self._rho_all, h, kernel=kernel,
                                      mean=mean, neighbours=neighbours)
        self.surface = SurfaceTerm.build(x_all, volume_all, h, n_real=n_real, kernel=kernel,
                                         neighbours=neighbours, **surface.keywords())
        self.operator = operator
        if operator == "renormalised":
            self.op = self.op.renormalise(renormalisation_scale(
                self.op.second_moments(), self.surface.q, self.x.shape[1], ghost_source))
        self._constant_heating = None
        if conductivity_dT is None:  # k independent of T: kappa_ij folded into the weights
            k = conductivity(np.ones(len(x_all)))
            if not np.array_equal(k, conductivity(np.full(len(x_all), 2.0))):
                raise ValueError("the conductivity depends on T: pass its derivative "
                                 "conductivity_dT (None means a constant k)")
            k = float(k[0]) if np.all(k == k[0]) else k
            self._constant_heating = self.op.rate_function(k)
        if depth is not None and self.surface.law == "paper":
            raise ValueError("the surface temperature is extrapolated with a boundary law "
                             "(radiative or robin), not with the paper's q k T/h^2 form")
        self.depth = None if depth is None else np.maximum(np.asarray(depth, float), 0.0)

    def extend(self, T):
        if self.ghost_source is None:
            return T
        return np.concatenate([T, T[self.ghost_source]])   # insulated: ghosts copy T

    def heating(self, T):
        """:math:`[\\nabla\\cdot(k\\nabla T)/\\rho]_i` of the real particles."""
        T_all = self.extend(T)
        if self._constant_heating is not None:
            return self._constant_heating(T_all)[:self.n]
        return self.op.rate(T_all, self.conductivity(T_all))[:self.n]

    def _flux_law(self):
        """The boundary flux per unit area :math:`F(T)` of the surface law and :math:`F'(T)`."""
        law, c, T_ext = self.surface.law, self.surface.coefficient, self.surface.T_ext
        if law == "robin":
            return (lambda T: physics.robin_flux(T, c, T_ext),
                    lambda T: physics.robin_flux_dT(T, c, T_ext))
        return (lambda T: physics.radiative_flux(T, c, T_ext),
                lambda T: physics.radiative_flux_dT(T, c, T_ext))

    def surface_temperature(self, T):
        """:math:`(T_s, \\partial T_s/\\partial T)`: the temperature the surface law sees.

        Without a depth, the particle's own (Brookshaw 1994). With one, the surface
        temperature under each particle: near a free surface T rises inwards with the
        gradient :math:`F(T_s)/k`, so :math:`T_s + z F(T_s)/k = T` (k at the particle),
        solved by Newton's method (monotone: the left side is increasing and convex in
        :math:`T_s` for the radiative law, linear for Robin's).
        """
        if self.depth is None:
            return T, np.ones_like(T)
        F, dF = self._flux_law()
        k = self.conductivity(T)
        ratio = self.depth / k
        Ts = np.array(T, dtype=float)
        for _ in range(60):
            slope = 1.0 + ratio * dF(np.maximum(Ts, 0.0))
            change = (Ts + ratio * F(np.maximum(Ts, 0.0)) - T) / slope
            Ts = Ts - change
            if np.max(np.abs(change)) <= 1e-14 * max(1.0, float(np.max(np.abs(T)))):
                break
        else:
            raise FloatingPointError("surface temperature: Newton's method did not converge")
        # d/dT of T_s + (z/k(T)) F(T_s) = T, with k taken at the particle's T
        numerator = 1.0
        if self.conductivity_dT is not None:  # (a particle at depth 0 has ratio 0: T_s = T)
            numerator = 1.0 + ratio * F(np.maximum(Ts, 0.0)) * self.conductivity_dT(T) / k
        return Ts, numerator / (1.0 + ratio * dF(np.maximum(Ts, 0.0)))

    def cooling(self, T):
        """:math:`\\Lambda_i` per unit volume, the law at the surface temperature."""
        k = self.conductivity(T) if self.surface.law == "paper" else None
        return self.surface.rate(self.surface_temperature(T)[0], k)

    def rate(self, T):
        return (self.heating(T) - self.cooling(T) / self.rho) / self.c_v

    def luminosity(self, T) -> float:
        return float(np.dot(self.volume, self.cooling(T)))

    def cooling_dT(self, T):
        """:math:`\\partial\\Lambda_i/\\partial T_i` (the paper's law at fixed k)."""
        k = self.conductivity(T) if self.surface.law == "paper" else None
        Ts, dTs = self.surface_temperature(T)
        return self.surface.rate_dT(Ts, k) * dTs

    def energy(self, T) -> float:
        return float(np.sum(self.mass * self.c_v * T))

    @property
    def linear(self) -> bool:
        """Whether ``rate`` is linear in T (constant k and a linear cooling law)."""
        return self.conductivity_dT is None and self.surface.law == "robin"

    @property
    def symmetric(self) -> bool:
        """Whether the Jacobian is symmetric: equal pair weights both ways (no mirrors folded
        into columns, uniform masses and density) and k independent of T."""
        return self.ghost_source is None and self.conductivity_dT is None

    def _pair_geometry(self):
        """Real rows i (sorted), their neighbours' real columns j (a ghost maps to its source)
        and the geometric weights :math:`g_{ij}` of :math:`\\dot u_i = \\sum_j g_{ij}\\kappa_{ij}
        (T_j - T_i)`, computed once, with the row pointers of a CSR matrix on these pairs."""
        if not hasattr(self, "_geometry"):
            i, j, g = self.op.pairs()
            real = i < self.n
            i, j, g = i[real], j[real], g[real]
            if self.ghost_source is not None:
                j = np.where(j < self.n, j, self.ghost_source[np.maximum(j - self.n, 0)])
            by_row = np.argsort(i, kind="stable")
            i, j, g = i[by_row], j[by_row], g[by_row]
            indptr = np.concatenate([[0], np.cumsum(np.bincount(i, minlength=self.n))])
            self._geometry = (i, j, g, indptr)
        return self._geometry

    def jacobian(self, T) -> sparse.csr_matrix:
        """:math:`\\partial\\dot T_i/\\partial T_j` of :meth:`rate` (sparse, n x n): the pair
        weights with the mean's derivative through :math:`k(T)`, and the surface term's own
        stiffness on the diagonal (the paper's law differentiated at fixed k)."""
        return self.jacobian_split(T).tocsr()

    def jacobian_split(self, T) -> SplitJacobian:
        """:meth:`jacobian` as its off-diagonal pair part and its diagonal, the pair part one
        matrix for the whole run when k does not depend on T."""
        surface = -self.cooling_dT(T) / (self.rho * self.c_v)
        if self.conductivity_dT is None:
            if not hasattr(self, "_conduction_split"):
                self._conduction_split = self._pair_jacobian(T)
            off, diag = self._conduction_split
        else:
            off, diag = self._pair_jacobian(T)
        return SplitJacobian(off, diag + surface)

    def _pair_jacobian(self, T) -> tuple[sparse.csr_matrix, np.ndarray]:
        """The conduction part of :meth:`jacobian`, divided by :math:`c_v`: its off-diagonal
        matrix (duplicates of a pair folded by a mirror summed in products) and its diagonal."""
        i, j, g, indptr = self._pair_geometry()
        k = np.ascontiguousarray(self.conductivity(T), dtype=float)
        dk = (np.zeros(self.n) if self.conductivity_dT is None
              else np.ascontiguousarray(self.conductivity_dT(T), dtype=float))
        off, diag = jacobian_entries(i, j, g, np.ascontiguousarray(T, dtype=float), k, dk,
                                      self.mean == "harmonic", self.n)
        matrix = sparse.csr_matrix((off / self.c_v, j, indptr), shape=(self.n, self.n))
        return matrix, diag / self.c_v

    def luminosity_dT(self, T) -> np.ndarray:
        """:math:`\\partial L/\\partial T_i = V_i\\,\\partial\\Lambda_i/\\partial T_i`."""
        return self.volume * self.cooling_dT(T)

    def stable_step(self, T_max: float, cfl: float, interval: float = 2.0) -> float:
        """:math:`\\Delta t = \\beta\\,\\mathrm{cfl} / \\max_i (2 A_{ii} + s_i)`: Gershgorin's bound
        on the Jacobian (pair diagonal :math:`A_{ii}` at the hottest k, surface stiffness
        :math:`s_i = \\partial_T\\Lambda_i/(\\rho c_v)`) for an integrator stable on the real
        interval :math:`[-\\beta, 0]` (``interval``): Euler and Heun need
        :math:`\\Delta t|\\lambda| \\le 2`, RKL2 with s stages :math:`(s^2 + s - 2)/2`."""
        if not (interval > 0 and np.isfinite(interval)):
            raise ValueError(f"stability interval must be positive and finite, got {interval!r}")
        T_hot = np.full(self.op.n, T_max)
        diag = -self.op.matrix(self.conductivity(T_hot)).diagonal()[:self.n] / self.c_v
        k = self.conductivity(T_hot[:self.n]) if self.surface.law == "paper" else None
        s = self.surface.rate_dT(T_hot[:self.n], k) / (self.rho * self.c_v)
        return interval * cfl / float(np.max(2.0 * diag + s))

    def sharp_step(self, T_max: float, interval: float = 2.0) -> float:
        """:math:`\\beta/|\\lambda|_{max}` of the Jacobian at the uniform state
        :math:`T = T_{max}` (the hottest state, where :meth:`stable_step` takes its bound too):
        the conduction's spectrum widened by the surface's stiffness
        :math:`\\partial_T(q\\sigma T^4)/(\\rho c_v h) = 4 q\\sigma T^3/(\\rho c_v h)` on the
        surface particles' diagonal. It is the sharp limit on a real spectrum (a symmetric Jacobian);
        on a complex one a step above it is certainly unstable for Euler. All eigenvalues
        (dense) up to 2000 particles, ARPACK's largest in magnitude beyond."""
        if not (interval > 0 and np.isfinite(interval)):
            raise ValueError(f"stability interval must be positive and finite, got {interval!r}")
        J = self.jacobian(np.full(self.n, float(T_max)))
        if self.n <= 2000:
            radius = float(np.abs(np.linalg.eigvals(J.toarray())).max())
        elif self.symmetric:
            radius = float(np.abs(splinalg.eigsh(J, k=1, which="LM", tol=1e-8,
                                                 return_eigenvectors=False)).max())
        else:
            radius = float(np.abs(splinalg.eigs(J, k=1, which="LM", tol=1e-8,
                                                return_eigenvectors=False)).max())
        return interval / radius


#: where the surface law is evaluated; the first, Brookshaw's (at the particle), is the default
FLUX_AT = ("particle", "surface")


def _depth(flux_at: str, depth: np.ndarray):
    if flux_at not in FLUX_AT:
        raise ValueError(f"flux_at must be one of {FLUX_AT}, got {flux_at!r}")
    return depth if flux_at == "surface" else None


def slab_body(n: int, L: float, *, h_factor: float, rho: float, c_v: float, kernel: str,
              mean: str, surface: SurfaceSettings, conductivity, conductivity_dT=None,
              flux_at: str = FLUX_AT[0], operator: str = OPERATORS[0]) -> RadiatingBody:
    """A slab of ``n`` lattice particles across :math:`[0, L]`, insulated mirrors at 0 and the
    free surface at L; positions of the real particles are ``body.x``. ``flux_at``:
    ``"particle"`` (Brookshaw's term) or ``"surface"`` (the law at the surface temperature
    extrapolated over the depth L - x); ``operator`` one of
    :data:`~sphverify.sph.operator_choice.OPERATORS`."""
    dx = L / n
    x = (np.arange(n) + 0.5)[:, None] * dx
    h = h_factor * dx
    mirrors = mirror(x, [Wall(0, 0.0, "insulated")], width=get_kernel(kernel).support * h)
    x_all = np.concatenate([x, mirrors.x])
    body = RadiatingBody(x_all, n, np.full(len(x_all), dx), h, rho, c_v, kernel, mean,
                         surface, conductivity, ghost_source=mirrors.source,
                         conductivity_dT=conductivity_dT,
                         depth=_depth(flux_at, L - x[:, 0]), operator=operator)
    return body


def ball_body(x: np.ndarray, spacing: float, *, h_factor: float, rho: float, c_v: float,
              kernel: str, mean: str, surface: SurfaceSettings, conductivity,
              conductivity_dT=None, curvature: bool = True,
              flux_at: str = FLUX_AT[0], operator: str = OPERATORS[0]) -> RadiatingBody:
    """A ball of particles ``x`` (N, 3) of volume ``spacing**3`` each; with ``curvature`` the
    surface term is corrected for the body's radius (the sphere of the particles' volume);
    ``flux_at`` as for :func:`slab_body`, the depth below that sphere; ``operator`` as for
    :func:`slab_body`."""
    volume = np.full(len(x), spacing**3)
    radius = (3.0 * volume.sum() / (4.0 * np.pi)) ** (1 / 3)
    if curvature:
        surface = replace(surface, curvature_radius=radius)
    depth = _depth(flux_at, radius - np.linalg.norm(x, axis=1))
    body = RadiatingBody(x, len(x), volume, h_factor * spacing, rho, c_v, kernel, mean,
                         surface, conductivity, conductivity_dT=conductivity_dT, depth=depth,
                         operator=operator)
    return body


def _state_jacobian(system: RadiatingBody):
    """``state -> (J, dL/dT)``: the Jacobian of T's rate and the radiated energy's row."""

    def jacobian(state):
        T = state[:system.n]
        return system.jacobian_split(T), system.luminosity_dT(T)[None, :]

    return jacobian


def march_cooling(system: RadiatingBody, T0: np.ndarray, t_end: float, dt: float,
                  integrator: str = "modified-euler", tol: float = 0.0,
                  stages: int | None = None, progress: bool = False):
    """March :math:`(T, E_{rad})` to ``t_end`` with steps of at most ``dt``; with ``tol > 0``
    (``tr-bdf2`` only) the steps are chosen by TR-BDF2's error estimate, each step's local
    error in T at most ``tol`` times max |T|, starting from ``dt``
    (:func:`~sphverify.sph.implicit.march_adaptive`; its rejected steps and smallest and
    largest step are the result's ``control``). ``progress`` shows a tqdm bar over the fixed
    steps (display only).

    Explicit integrators need ``dt`` below the stability limit (:meth:`RadiatingBody.stable_step`;
    ``stages`` for RKL2);
    implicit ones (:mod:`sphverify.sph.implicit`) take any ``dt`` and solve each stage by
    Newton's method on :meth:`RadiatingBody.jacobian`. Returns a :class:`~sphverify.march.March`
    with the luminosity history and the energy budget :math:`|E(t) - E(0) + E_{rad}(t)|`
    relative to :func:`energy_scale` (:math:`|E(0)|` unless the body gains more or is headed
    higher: a start at :math:`T_0 = 0` has a budget too).

    An explicit march estimated above :data:`~sphverify.sph.integrate.EXPLICIT_BUDGET_S` is
    refused before it starts (``ValueError`` naming its step count and the implicit
    integrators). Raises ``FloatingPointError`` if T leaves the range it must stay in by the maximum
    principle (a step above the stability limit), instead of returning NaN, and
    :class:`~sphverify.sph.implicit.ImplicitSolveError` (naming the step and the residual) if
    Newton's method fails.
    """
    n = system.n
    if not (dt > 0 and np.isfinite(dt)):
        raise ValueError(f"time step must be positive and finite, got {dt!r}")
    if integrator not in INTEGRATORS:
        raise ValueError(f"unknown integrator {integrator!r}; known: {', '.join(INTEGRATORS)}")
    n_steps = int(np.ceil(t_end / dt * (1.0 - 1e-12)))
    dt = t_end / n_steps

    spec = INTEGRATORS[integrator]
    bound = 2.0 * max(float(np.max(np.abs(T0))), system.surface.T_ext, 1e-300)

    def rate(state):
        T = state[:n]
        if spec.implicit and not np.min(T) >= 0.0:  # a stage or Newton iterate below 0 K
            raise InadmissibleStateError(f"T = {np.min(T):.3g} < 0 in an implicit stage")
        return np.concatenate([system.rate(T), [system.luminosity(T)]])

    def admissible(state):  # by the maximum principle T stays in [0, max(T0, T_ext)]
        T = state[:n]
        return bool(np.min(T) >= 0.0 and np.max(T) <= bound)

    rejected = 0
    if spec.implicit:
        jacobian = _state_jacobian(system)
        newton = Newton(rate, jacobian(np.concatenate([T0, [0.0]])) if system.linear
                        else jacobian, integrated=1, symmetric=system.symmetric)

        if integrator == "tr-bdf2":  # its trapezoidal stage is not L-stable (see implicit)
            def step(state, dt):
                nonlocal rejected
                new, used, more = admissible_step(spec.step, newton, state, dt, admissible)
                rejected += more
                return new, used
        else:
            def step(state, dt):
                return spec.step(newton, state, dt)
    else:
        explicit = explicit_step(integrator, stages)
        check_explicit_budget(t_end, dt, evaluations_per_step(integrator, stages),
                              system.neighbours.n_pairs,
                              what=f"explicit {integrator} on {n} particles",
                              remedy="an implicit integrator takes any step: sph option "
                                     "integrator=backward-euler or tr-bdf2 "
                                     "(--option integrator=tr-bdf2)")

        def step(state, dt):
            return explicit(rate, state, dt)

    state = np.concatenate([T0, [0.0]])
    if tol > 0.0:
        if integrator != "tr-bdf2":
            raise ValueError(f"time-step control by error estimate needs integrator "
                             f"'tr-bdf2', got {integrator!r}")
        adaptive = march_adaptive(newton, state, t_end, dt, tol, n=n,
                                  observe=lambda X: system.luminosity(X[:n]),
                                  admissible=admissible)
        steps, state = len(adaptive.times) - 1, adaptive.state
        times, lum, radiated = list(adaptive.times), adaptive.observed, [state[n]]
        control = {"rejected": adaptive.rejected, "dt_min": adaptive.dt_min,
                   "dt_max": adaptive.dt_max}
        if not np.all(np.abs(state[:n]) <= bound):
            raise FloatingPointError(f"temperature left [-{bound:g}, {bound:g}]")
    else:
        steps = n_steps
        evaluations = 0
        times, lum, radiated = [0.0], [system.luminosity(T0)], [0.0]
        for k in tqdm(range(1, n_steps + 1), desc="time steps", disable=not progress,
                      leave=False):
            state, used = step(state, dt)
            evaluations += used
            T = state[:n]
            if not np.all(np.abs(T) <= bound):  # also catches NaN
                raise FloatingPointError(f"temperature left [-{bound:g}, {bound:g}] at step "
                                         f"{k} (t = {k * dt:.4g}): time step {dt:.3g} is "
                                         f"unstable")
            times.append(k * dt)
            lum.append(system.luminosity(T))
            radiated.append(state[n])
        # TR-BDF2's steps retaken in halves (a stage below 0 K; implicit.admissible_step)
        control = {"rejected": rejected} if integrator == "tr-bdf2" else {}
    E0, E1 = system.energy(T0), system.energy(state[:n])
    return March(T=state[:n], t=t_end, steps=steps,
                 evaluations=newton.iterations if spec.implicit else evaluations,
                 control=control,
                 times=np.array(times), luminosity=np.array(lum),
                 energy_error=float(abs(E1 - E0 + radiated[-1])
                                    / energy_scale(system, T0, times, lum)),
                 radiated=float(radiated[-1]))


def energy_scale(system: RadiatingBody, T0: np.ndarray, times, luminosity) -> float:
    """The energy the budget's error is relative to: the largest of :math:`|E(0)|`, the
    energy :math:`|E(T_{ext})|` of the body at the external temperature (where it is heading)
    and the energy exchanged, :math:`\\int |L|\\,dt` (trapezoidal over the recorded
    luminosities). Not zero unless the body starts at :math:`T = T_{ext} = 0` and nothing moves,
    when the budget's residual is exactly zero too and the scale is 1 (an absolute error).
    A start at :math:`T_0 = 0` thus measures the budget against the energy the body gains."""
    exchanged = float(np.trapezoid(np.abs(luminosity), times)) if len(times) > 1 else 0.0
    at_ext = system.energy(np.full(system.n, float(system.surface.T_ext)))
    scale = max(abs(system.energy(T0)), abs(at_ext), exchanged)
    return scale if scale > 0.0 else 1.0
