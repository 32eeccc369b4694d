"""Brookshaw's operator on fixed particles with mirror boundaries, evaluated by PySPH.

The real particles and their mirror images are two PySPH particle arrays (``real`` and
``mirror``); :class:`~pysph_heat.equations.BrookshawConduction`, with the real particles as
its destination and both arrays as sources, is compiled once by PySPH's ``SPHEvaluator``
(``AccelerationEval`` + ``SPHCompiler``, Cython, serial). The particles never move, so the
neighbour cache is filled on the first evaluation and reused.

Each mirror particle's temperature is an affine function of its parent's, T_image = a T + b
(a = -1, b = 0 for T = 0; a = 1, b = 0 for an insulated wall; the Robin map of
:func:`pysph_heat.bodies.robin_image`), set before every evaluation; the right-hand side is
then affine in T, F(T) = A T + f, and the evaluator applies it without assembling A.

- :func:`march` steps dT/dt = F(T) to an end time with Heun's method (explicit, second
  order), at a step below the Gershgorin bound of A's spectral radius.
- :func:`steady` solves F(T) + source = 0 by conjugate gradients (A is symmetric and
  negative definite for the bar's equal volumes and plane mirrors), one evaluation a
  product. Explicit pseudo-time stepping to the same state would take about
  (N / pi)^2 ln(1/tol) steps; the Krylov solve takes O(N) evaluations.
"""

from __future__ import annotations

import math

import numpy as np
from pysph.base.kernels import CubicSpline, Gaussian, QuinticSpline, WendlandQuintic
from pysph.base.utils import get_particle_array
from pysph.sph.equation import Group
from pysph.tools.sph_evaluator import SPHEvaluator
from scipy.sparse.linalg import LinearOperator, cg

from pysph_heat.equations import BrookshawConduction

__all__ = ["KERNELS", "Mirror", "Conduction", "march", "steady"]

#: kernel option -> PySPH kernel class (support 2h, 3h, 2h, 3h)
KERNELS = {"cubic": CubicSpline, "quintic": QuinticSpline, "wendland": WendlandQuintic,
           "gaussian": Gaussian}


class Mirror:
    """Mirror particles: positions (G, d), volumes (G,), the real particle each images
    (``parent``) and the affine map T_image = a T_parent + b."""

    def __init__(self, x, volume, parent, a, b):
        self.parent = np.asarray(parent, dtype=np.int64)
        self.x = np.asarray(x, dtype=float).reshape(len(self.parent), -1)
        self.volume = np.asarray(volume, dtype=float)
        self.a = np.broadcast_to(np.asarray(a, dtype=float), self.parent.shape).copy()
        self.b = np.broadcast_to(np.asarray(b, dtype=float), self.parent.shape).copy()

    @staticmethod
    def join(*mirrors: "Mirror") -> "Mirror":
        return Mirror(np.concatenate([m.x for m in mirrors]),
                      np.concatenate([m.volume for m in mirrors]),
                      np.concatenate([m.parent for m in mirrors]),
                      np.concatenate([m.a for m in mirrors]),
                      np.concatenate([m.b for m in mirrors]))


def _array(name: str, x: np.ndarray, volume: np.ndarray, h: float):
    """A PySPH particle array at ``x`` (N, d <= 3) with m = V and rho = 1, so that
    m_j / rho_j is the volume, and the fields T, dTdt, diag."""
    n, dim = x.shape
    coords = {axis: x[:, k] if k < dim else np.zeros(n) for k, axis in enumerate("xyz")}
    return get_particle_array(name=name, m=volume, rho=np.ones(n), h=np.full(n, h),
                              T=np.zeros(n), dTdt=np.zeros(n), diag=np.zeros(n), **coords)


class Conduction:
    """F(T) = A T + f, Brookshaw's operator times ``diffusivity`` on the particles ``x``
    (N, d) with ``volume`` and one smoothing length ``h``, the mirror particles folded in
    through their affine maps; evaluated by PySPH."""

    def __init__(self, x, volume, h: float, mirror: Mirror, diffusivity: float,
                 kernel: str = "cubic"):
        if kernel not in KERNELS:
            raise ValueError(f"unknown kernel {kernel!r}; known: {', '.join(KERNELS)}")
        x = np.asarray(x, dtype=float)
        self.n, self.dim = x.shape
        self.mirror = mirror
        self.real = _array("real", x, np.asarray(volume, dtype=float), h)
        self.ghost = _array("mirror", mirror.x, mirror.volume, h)
        # a named group: PySPH's generated source (and so its cache key) then does not
        # depend on how many groups were made before, and one compiled module serves all
        equations = [Group(equations=[
            BrookshawConduction("real", ["real", "mirror"], diffusivity=diffusivity)],
            name="brookshaw")]
        self.evaluator = SPHEvaluator([self.real, self.ghost], equations, dim=self.dim,
                                      kernel=KERNELS[kernel](dim=self.dim))
        self.evaluations = 0
        self.rate(np.zeros(self.n))
        #: Gershgorin bound of A's spectral radius: |A_ii| + sum_j |A_ij| <= 2 sum_j c_ij
        self.spectral_bound = 2.0 * float(self.real.diag.max())

    def rate(self, T: np.ndarray) -> np.ndarray:
        """F(T): the mirrors' temperatures set from ``T``, then one PySPH evaluation."""
        self.real.T[:] = T
        self.ghost.T[:] = self.mirror.a * T[self.mirror.parent] + self.mirror.b
        self.evaluator.evaluate()
        self.evaluations += 1
        return self.real.dTdt.copy()


def _finite(T: np.ndarray, what: str) -> np.ndarray:
    if not np.all(np.isfinite(T)):
        raise FloatingPointError(f"pysph_heat: {what} produced non-finite temperatures")
    return T


def march(op: Conduction, T0, t_end: float, cfl: float = 0.5):
    """T(t_end) of dT/dt = F(T) from ``T0`` by Heun's method, with the largest step below
    ``cfl`` times the stability limit 2 / spectral_bound that divides ``t_end`` into equal
    steps. Returns (T, steps)."""
    if not 0.0 < cfl <= 1.0:
        raise ValueError(f"pysph_heat: cfl must lie in (0, 1], got {cfl!r}")
    steps = max(1, math.ceil(t_end * op.spectral_bound / (2.0 * cfl)))
    dt = t_end / steps
    T = np.array(T0, dtype=float)
    for _ in range(steps):
        k1 = op.rate(T)
        k2 = op.rate(T + dt * k1)
        T = T + 0.5 * dt * (k1 + k2)
    return _finite(T, "the time march"), steps


def steady(op: Conduction, source, rtol: float = 1e-12):
    """T with F(T) + source = 0, by conjugate gradients on -A (symmetric positive definite
    for equal volumes and plane mirrors), each product one evaluation. Returns
    (T, iterations)."""
    f = op.rate(np.zeros(op.n))
    rhs = f + np.broadcast_to(source, (op.n,))
    iterations = [0]

    def minus_a(T):
        iterations[0] += 1
        return f - op.rate(T)

    A = LinearOperator((op.n, op.n), matvec=minus_a, dtype=float)
    T, info = cg(A, rhs, rtol=rtol, atol=0.0, maxiter=20 * op.n)
    if info != 0:
        raise RuntimeError(f"pysph_heat: conjugate gradients did not reach rtol = {rtol:g} "
                           f"in {info} iterations")
    return _finite(T, "the steady solve"), iterations[0]
