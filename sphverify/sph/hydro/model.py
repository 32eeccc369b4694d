"""The physics of a moving-particle run, composed of named terms, and its right-hand side.

A :class:`Physics` names the terms a scene pays for; a term left ``None`` is not computed:

- ``viscosity``: Monaghan's artificial viscosity (:class:`Viscosity`), in the pressure loop;
- ``gravity``: softened self-gravity (:class:`SelfGravity`, tree or direct, softening
  length f h);
- ``damping``: the relaxation term :math:`-\\mathbf v/t_\\mathrm{damp}` (applied by the
  integrator as the exact factor :math:`e^{-\\Delta t/t_\\mathrm{damp}}`);
- ``conductivity``: a callable ``k(T, rho)``, conduction by Brookshaw's operator
  (:func:`sphverify.sph.conduction_rate`, rebuilt on the moving particles);
- ``generation``: a callable ``eps(rho, T)``, energy generation per unit mass;
- ``cooling``: a callable ``Lambda(x, m, rho, h, T, neighbours)``, a loss per unit volume (the
  free-surface term of :class:`sphverify.sph.surface.SurfaceTerm`, rebuilt on the moving
  particles), so :math:`\\dot u \\mathrel{-}= \\Lambda/\\rho`; ``neighbours`` is the
  :class:`~sphverify.sph.neighbours.NeighbourList` of (x, h) the evaluation built for
  conduction, to be passed on to the surface vector and detector. It is not searched for:
  its pairs, :math:`|r_{ij}| < q_s (h_i + h_j)/2`, are filtered out of the smoothing's force
  pairs :math:`q_s \\max(h_i, h_j)`
  (:meth:`~sphverify.sph.hydro.smoothing.SmoothingSolution.neighbour_list`), so one
  evaluation makes one neighbour search, the smoothing's (a search costs more than these
  sums, docs/notes/hydro-performance.md).

The gas is ideal: :math:`P = (\\gamma - 1)\\rho u`, :math:`c = \\sqrt{\\gamma P/\\rho}`,
:math:`T = u/c_v`. Pressure is always on: it is what makes the particles a gas.
"""

from __future__ import annotations

import time
from collections import defaultdict
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable

import numpy as np

from sphverify.sph.conduction import conduction_rate
from sphverify.sph.hydro.forces import pair_forces
from sphverify.sph.hydro.gravity import (GRAVITY_METHODS, check_softening, gravity,
                                         pair_softening_correction)
from sphverify.sph.hydro.smoothing import DEFAULT_ETA, adapt_smoothing
from sphverify.sph.kernels import DEFAULT_KERNEL
from sphverify.sph.validate import as_particle_field, as_positions

__all__ = ["Viscosity", "SelfGravity", "Physics", "Particles", "Rates", "evaluate", "energies",
           "PHASE_SECONDS", "phase"]

#: wall seconds spent in each phase of :func:`evaluate` (and in the phases callers name with
#: :func:`phase`) since the last ``PHASE_SECONDS.clear()``: the cost profile of a run
PHASE_SECONDS: dict[str, float] = defaultdict(float)


@contextmanager
def phase(name: str):
    """Add the wall time of the ``with`` block to ``PHASE_SECONDS[name]``."""
    start = time.perf_counter()
    try:
        yield
    finally:
        PHASE_SECONDS[name] += time.perf_counter() - start


@dataclass(frozen=True)
class Viscosity:
    """Monaghan (1992) artificial viscosity coefficients."""

    alpha: float = 1.0
    beta: float = 2.0


@dataclass(frozen=True)
class SelfGravity:
    """Softened self-gravity; ``theta`` the tree's opening angle (docs/notes/hydro-performance.md: measured).

    ``softening`` f: the softening length is f h (0 < f <= 1; 1, the gas's own kernel, by
    default), in the sum, the tree and the softening's grad-h term alike
    (:mod:`sphverify.sph.hydro.gravity`). ``parallel``: the direct sum's blocks of pairs
    spread over numba's threads (``None``: when numba has more than one); the result is the
    same bits with any thread count, so this is a cost choice only.
    """

    G: float = 1.0
    method: str = "tree"
    theta: float = 0.5
    softening: float = 1.0
    parallel: bool | None = None

    def __post_init__(self):
        if self.method not in GRAVITY_METHODS:
            raise ValueError(f"unknown gravity method {self.method!r}; known: {GRAVITY_METHODS}")
        if not self.G > 0:
            raise ValueError(f"gravitational constant G must be positive, got {self.G!r}")
        object.__setattr__(self, "softening", check_softening(self.softening))
        if self.parallel not in (None, True, False):
            raise ValueError(f"gravity's parallel must be None, True or False, got "
                             f"{self.parallel!r}")


@dataclass(frozen=True)
class Physics:
    """The terms of a run (``None``: not computed) and the gas and kernel parameters."""

    gamma: float = 5.0 / 3.0
    c_v: float = 1.0
    viscosity: Viscosity | None = Viscosity()
    gravity: SelfGravity | None = None
    damping: float | None = None
    conductivity: Callable | None = None
    generation: Callable | None = None
    cooling: Callable | None = None
    eta: float = DEFAULT_ETA
    kernel: str = DEFAULT_KERNEL

    def __post_init__(self):
        if not self.gamma > 1:
            raise ValueError(f"adiabatic index gamma must exceed 1, got {self.gamma!r}")
        if not self.c_v > 0:
            raise ValueError(f"heat capacity c_v must be positive, got {self.c_v!r}")
        if self.damping is not None and not self.damping > 0:
            raise ValueError(f"damping time t_damp must be positive, got {self.damping!r}")


@dataclass
class Particles:
    """Positions (N, 3), velocities, masses, specific internal energies and the current h."""

    x: np.ndarray
    v: np.ndarray
    m: np.ndarray
    u: np.ndarray
    h: np.ndarray

    @classmethod
    def create(cls, x, m, u, v=None, h=None, eta=DEFAULT_ETA) -> "Particles":
        """Checked particles; ``h`` defaults to :math:`\\eta` times the mean spacing."""
        x = as_positions(x)
        n = len(x)
        m = as_particle_field("mass m", m, n, positive=True)
        u = as_particle_field("internal energy u", u, n, positive=True)
        v = np.zeros_like(x) if v is None else np.array(v, dtype=float).reshape(x.shape)
        if h is None:
            extent = np.ptp(x, axis=0).prod() ** (1.0 / x.shape[1])
            h = eta * extent / n ** (1.0 / x.shape[1])
        h = as_particle_field("smoothing length h", h, n, positive=True)
        return cls(x=x.copy(), v=v, m=m.copy(), u=u.copy(), h=h.copy())


@dataclass(frozen=True, eq=False)
class Rates:
    """Accelerations, :math:`du/dt` and what the time step and diagnostics need."""

    a: np.ndarray
    dudt: np.ndarray
    rho: np.ndarray
    h: np.ndarray
    P: np.ndarray
    c: np.ndarray
    mu_max: np.ndarray
    potential: np.ndarray | None
    diffusivity: np.ndarray | None


def evaluate(p: Particles, physics: Physics) -> Rates:
    """The right-hand side of the named terms at the particles' current state.

    Updates ``p.h`` to the converged smoothing lengths (the next call's starting guess).
    """
    with phase("smoothing"):
        sol = adapt_smoothing(p.x, p.m, p.h, eta=physics.eta, kernel=physics.kernel)
    p.h = sol.h
    rho = sol.rho
    P = (physics.gamma - 1.0) * rho * p.u
    c = np.sqrt(physics.gamma * P / rho)
    visc = physics.viscosity or Viscosity(0.0, 0.0)
    zeta = None
    with phase("forces"):
        if physics.gravity is not None:
            zeta = pair_softening_correction(p.x, p.m, sol, physics.gravity.G,
                                             physics.gravity.softening)
        a, dudt, mu_max = pair_forces(p.x, p.v, p.m, P, c, sol, alpha=visc.alpha,
                                      beta=visc.beta, kernel=physics.kernel, zeta=zeta)
    potential = None
    if physics.gravity is not None:
        g = physics.gravity
        with phase("gravity"):
            ag, potential = gravity(p.x, p.m, sol.h, G=g.G, method=g.method, theta=g.theta,
                                    softening=g.softening, parallel=g.parallel)
        a = a + ag
    diffusivity = None
    if (physics.conductivity is not None or physics.generation is not None
            or physics.cooling is not None):
        T = p.u / physics.c_v
    neighbours = None
    if physics.conductivity is not None or physics.cooling is not None:
        with phase("neighbours"):
            neighbours = sol.neighbour_list(p.x)
    if physics.conductivity is not None:
        with phase("conduction"):
            k = np.asarray(physics.conductivity(T, rho), dtype=float)
            dudt = dudt + conduction_rate(p.x, p.m, rho, sol.h, T, k, kernel=physics.kernel,
                                          neighbours=neighbours)
        diffusivity = np.broadcast_to(k, rho.shape) / (rho * physics.c_v)
    if physics.generation is not None:
        dudt = dudt + np.asarray(physics.generation(rho, T), dtype=float)
    if physics.cooling is not None:
        with phase("cooling"):
            loss = np.asarray(physics.cooling(p.x, p.m, rho, sol.h, T, neighbours),
                              dtype=float)
        dudt = dudt - loss / rho
    return Rates(a=a, dudt=dudt, rho=rho, h=sol.h, P=P, c=c, mu_max=mu_max,
                 potential=potential, diffusivity=diffusivity)


def energies(p: Particles, rates: Rates, physics: Physics) -> dict[str, float]:
    """Kinetic K, thermal U, potential :math:`\\Omega`, total E and the virial residual.

    The virial residual is :math:`(2K + 3\\int P\\,dV + \\Omega)/|\\Omega|`, with
    :math:`\\int P\\,dV = \\sum_i m_i P_i/\\rho_i`; it is NaN without gravity.
    """
    K = 0.5 * float(np.sum(p.m * np.sum(p.v * p.v, axis=1)))
    U = float(np.sum(p.m * p.u))
    pdv = float(np.sum(p.m * rates.P / rates.rho))
    if rates.potential is None:
        return {"K": K, "U": U, "Omega": 0.0, "E": K + U, "virial": float("nan")}
    Omega = 0.5 * float(np.sum(p.m * rates.potential))
    return {"K": K, "U": U, "Omega": Omega, "E": K + U + Omega,
            "virial": (2.0 * K + 3.0 * pdv + Omega) / abs(Omega)}
