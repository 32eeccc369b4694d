"""Implicit time stepping: Newton's method on the stage equations, backward Euler and TR-BDF2.

Every implicit stage solves

.. math::

    X - a\\,\\Delta t\\, f(X) = b

for :math:`X`, by Newton's method with the sparse Jacobian :math:`J = \\partial f/\\partial X`:
:math:`(I - a\\Delta t J)\\,\\delta = -(X - a\\Delta t f(X) - b)`.

- ``backward-euler``: :math:`a = 1`, :math:`b = T^n`. First order and L-stable; where the
  operator's weights are positive (Brookshaw's pair weights :math:`c_{ij} \\ge 0`, a cooling
  term increasing in T), :math:`I - \\Delta t J` is an M-matrix, so the step keeps T positive
  and within the bounds of the initial and ambient temperatures (the discrete maximum
  principle) for any :math:`\\Delta t`.
- ``tr-bdf2``: a trapezoidal stage to :math:`t_n + \\gamma\\Delta t`, then BDF2 over the whole
  step, :math:`\\gamma = 2 - \\sqrt 2` (Bank et al. 1985, *IEEE Trans. CAD* 4, 436; Hosea &
  Shampine 1996, *Appl. Numer. Math.* 20, 21). Second order, L-stable, one step (no start-up
  history), and both stages have the same :math:`a = \\gamma/2`, so a linear problem is
  factorised once for the whole march. Chosen over BDF2 (needs a start-up step and a history)
  and over SDIRK2 (two different stage matrices for the same order).

  Its trapezoidal stage is A-stable but not L-stable: a stiff component of the step,
  :math:`\\gamma\\Delta t|\\lambda|/2 > 1`, changes sign in it, so a surface that cools fast
  (a large H or :math:`\\sigma T^3`) swings below zero and the T^4 law is met with T < 0. No
  linear method of second order keeps T positive for every step (Bolley & Crouzeix 1978), so
  :func:`admissible_step` rejects such a step and takes it as two halves, each again
  rejected and halved up to :data:`HALVINGS` times, the last by backward Euler (positive at
  any step). A smooth problem never meets it and keeps the scheme's second order.

Linear systems: a sparse LU (SuperLU) for narrow-banded (1D) systems up to :data:`DIRECT_MAX`
unknowns; otherwise conjugate gradients (symmetric Jacobians) or GMRES with a Jacobi
preconditioner, whose cost grows linearly with the number of pairs (a 3D LU fills in almost
densely: 50 ms for 900 particles, measured). A Krylov solve of up to :data:`LU_FALLBACK_MAX`
unknowns that has not converged within :data:`JACOBI_BUDGET` is solved again by a sparse LU,
and the same solver's later systems by GMRES preconditioned with that factorisation (a
neighbouring stage matrix's inverse), refactorised only when it does not converge within
:data:`LAGGED_BUDGET` (a 3D factorisation of 1e4 particles takes seconds, one solve with it
milliseconds); beyond, one that fails its full budget is solved
again by GMRES with an incomplete LU preconditioner: a variable-mass star's thermal solve, its
light envelope's diffusivity decades above the core's, took Jacobi-preconditioned GMRES 14 000
iterations for one system of 1000 particles and the incomplete LU did no better
(docs/notes/star-masses.md), while the equal-mass stars' systems converge within 3 restarts and
keep their bits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy import sparse
from scipy.sparse import linalg as splinalg

__all__ = ["Newton", "SplitJacobian", "ImplicitSolveError", "backward_euler_step",
           "tr_bdf2_step", "tr_bdf2_error_step", "march_adaptive", "Adaptive", "DIRECT_MAX",
           "GAMMA", "ERROR_CONSTANT", "HALVINGS", "InadmissibleStateError",
           "admissible_step"]

#: unknowns up to which stage matrices are factorised by a sparse LU
DIRECT_MAX = 40_000
#: relative tolerance of the Krylov solves: tight for a linear stage (one solve is the stage,
#: and the energy budget is kept to round-off), looser inside Newton's iterations, whose final
#: update is then accurate to this fraction of itself (below ``Newton.tol``)
KRYLOV_RTOL = {"linear": 1e-13, "newton": 1e-8}
#: the Krylov solve's budget: GMRES restart cycles (of scipy's 20 iterations) or
#: conjugate-gradient iterations
KRYLOV_MAXITER = 5000
#: the Jacobi-preconditioned solve's budget, up to LU_FALLBACK_MAX unknowns, before the sparse
#: LU takes over (beyond, Jacobi keeps the full KRYLOV_MAXITER, and the incomplete LU is a
#: rescue from a solve that would have failed)
JACOBI_BUDGET = {"gmres": 50, "cg": 1000}
#: past the Jacobi budget, unknowns up to which the stage matrix is factorised exactly (a 3D
#: pair matrix of 2e4 particles fills in 60 times: 5 s), beyond which an incomplete LU
#: preconditions GMRES
LU_FALLBACK_MAX = 20_000
#: GMRES iterations (one restart cycle) a stage matrix is given with an earlier stage
#: matrix's LU as preconditioner before it is factorised itself (module doc)
LAGGED_BUDGET = 40
#: the incomplete LU's drop tolerance and fill factor (SuperLU's ILUTP, scipy's spilu)
ILU_DROP, ILU_FILL = 1e-5, 10.0
#: TR-BDF2's stage fraction, 2 - sqrt(2): both stages then share a = gamma / 2
GAMMA = 2.0 - math.sqrt(2.0)
#: TR-BDF2's local error is C dt^3 y^(3) (Bank et al. 1985): C = -0.0404 at this gamma
ERROR_CONSTANT = (-3.0 * GAMMA**2 + 4.0 * GAMMA - 2.0) / (12.0 * (2.0 - GAMMA))


class ImplicitSolveError(FloatingPointError):
    """Newton's method (or its linear solver) did not converge in an implicit step."""


class InadmissibleStateError(ImplicitSolveError):
    """A stage or a Newton iterate left the range the state must stay in (T < 0): the step
    is retried shorter (:func:`admissible_step`, :func:`march_adaptive`)."""


#: times a step of TR-BDF2 that leaves the admissible range is halved (at most 2^HALVINGS
#: sub-steps in its place) before its last sub-steps are taken by backward Euler
HALVINGS = 4


@dataclass(frozen=True)
class SplitJacobian:
    """:math:`J = A + \\mathrm{diag}(d)`, kept apart so that a stage matrix is never assembled
    for a Krylov solve (its product is :math:`v - a\\Delta t(Av + dv)`) and a constant pair
    part ``A`` is reused while only the diagonal ``d`` (the surface term's stiffness) changes.
    """

    matrix: sparse.csr_matrix
    diagonal: np.ndarray

    def tocsr(self) -> sparse.csr_matrix:
        return (self.matrix + sparse.diags(self.diagonal)).tocsr()


def _stage_matrix(split: SplitJacobian, a_dt: float) -> sparse.csc_matrix:
    """:math:`I - a\\Delta t\\,J` in CSC form, for SuperLU's LU or incomplete LU."""
    M = sparse.identity(split.matrix.shape[0], format="csr") - a_dt * split.tocsr()
    M.sum_duplicates()
    return M.tocsc()


class Newton:
    """Solver of the stage equations :math:`X - a\\Delta t f(X) = b`.

    The state is :math:`X = (T, Q)`: ``n`` unknowns T and trailing ``integrated`` quantities Q
    (the radiated energy, say) whose rates depend on T but feed nothing back, so that
    :math:`J = [[J_T, 0], [G, 0]]` and each Newton step solves only
    :math:`(I - a\\Delta t J_T)\\,\\delta T = r_T`, then :math:`\\delta Q = r_Q + a\\Delta t\\, G\\,\\delta T`.

    Parameters
    ----------
    rate : :math:`f(X)`.
    jacobian : ``X -> (J_T, G)`` (sparse or a :class:`SplitJacobian`, and an array of shape
        (integrated, n)), or that pair
        itself when :math:`f` is linear (then each stage takes one solve, and the stage
        matrix's factorisation is kept for equal :math:`a\\Delta t`).
    integrated : number of trailing integrated quantities.
    symmetric : whether :math:`J_T` is symmetric (conjugate gradients for large systems).
    tol : Newton stops when :math:`\\max|\\delta T| \\le` ``tol`` times :math:`\\max(1, \\max|T|)`.
    max_iter : iterations before :class:`ImplicitSolveError`.
    diverging : raise :class:`ImplicitSolveError` as soon as an update is larger than the one
        before it (a contraction rate :math:`\\theta = |\\delta_k|/|\\delta_{k-1}| > 1`,
        Hairer & Wanner 1996, sec. IV.8), instead of spending ``max_iter``: for a caller that
        retries a failed stage at a shorter step (pseudo-time continuation), whose failed
        stages would otherwise cost ``max_iter`` linear solves each.
    """

    def __init__(self, rate: Callable[[np.ndarray], np.ndarray], jacobian, *,
                 integrated: int = 0, symmetric: bool = False, tol: float = 1e-10,
                 max_iter: int = 25, diverging: bool = False):
        self.rate = rate
        self.linear = not callable(jacobian)
        self.jacobian = jacobian
        self.integrated = integrated
        self.symmetric = symmetric
        self.tol, self.max_iter = tol, max_iter
        self.diverging = diverging
        self.iterations = 0
        self.step_index = 0
        self._cached = None  # (a_dt, solve) of the linear case
        self.past_jacobi = False  # a Jacobi-preconditioned solve ran out of its budget
        self.lagged = None        # past it: the last factorised stage matrix's LU
        self.factorisations = 0   # of the fallback's stage matrices

    def _solver(self, J, a_dt: float):
        """``r -> (I - a_dt J)^{-1} r``: a sparse LU for narrow-banded (1D) or small systems,
        preconditioned Krylov otherwise (a 3D LU fills in almost densely). ``J`` is a sparse
        matrix or a :class:`SplitJacobian`."""
        if not isinstance(J, SplitJacobian):
            J = SplitJacobian(J.tocsr(), np.zeros(J.shape[0]))
        split = J
        A, d = split.matrix, split.diagonal
        n = A.shape[0]
        if not (np.all(np.isfinite(A.data)) and np.all(np.isfinite(d))):
            raise ImplicitSolveError(f"implicit step {self.step_index}: the Jacobian has "
                                     f"non-finite entries")
        if n <= DIRECT_MAX and (A.nnz <= 16 * n or n <= 300):
            return self._factorised(_stage_matrix(split, a_dt)).solve
        diagonal = 1.0 - a_dt * (A.diagonal() + d)
        M = splinalg.LinearOperator((n, n), matvec=lambda v: v - a_dt * (A @ v + d * v),
                                    dtype=float)
        preconditioner = splinalg.LinearOperator((n, n), matvec=lambda v: v / diagonal,
                                                 dtype=float)
        name = "cg" if self.symmetric else "gmres"
        method = getattr(splinalg, name)
        rtol = KRYLOV_RTOL["linear" if self.linear else "newton"]
        budget = JACOBI_BUDGET[name] if n <= LU_FALLBACK_MAX else KRYLOV_MAXITER

        def rescue():
            # past the Jacobi budget: b -> (x, info) by the stage matrix's sparse LU, or by
            # GMRES preconditioned with its incomplete LU (which breaks the symmetry cg needs)
            S = _stage_matrix(split, a_dt)
            if n > LU_FALLBACK_MAX:
                ilu = splinalg.spilu(S, drop_tol=ILU_DROP, fill_factor=ILU_FILL)
                P = splinalg.LinearOperator((n, n), matvec=ilu.solve, dtype=float)
                return lambda b: splinalg.gmres(M, b, rtol=rtol, atol=0.0, M=P,
                                                maxiter=KRYLOV_MAXITER)

            def factorised(b):
                self.lagged = self._factorised(S)
                self.factorisations += 1
                x = self.lagged.solve(b)
                if not np.all(np.isfinite(x)):
                    raise ImplicitSolveError(f"implicit step {self.step_index}: the sparse LU "
                                             f"gave non-finite values (a singular stage "
                                             f"matrix)")
                return x, 0

            def lagged(b):
                # an earlier stage matrix's LU preconditions this one's GMRES for one restart
                # cycle; the answer stands if the residual is below rtol of b (the Jacobi
                # solve's test) or the correction that LU gives the residual is below rtol of
                # the answer (the LU is near the inverse, so that correction is near the
                # error, while the residual may not reach rtol of b: the exact LU's does not
                # on a matrix of condition 1e8); else the matrix is factorised afresh
                if self.lagged is not None:
                    P = splinalg.LinearOperator((n, n), matvec=self.lagged.solve, dtype=float)
                    x, info = splinalg.gmres(M, b, rtol=rtol, atol=0.0, M=P,
                                             restart=LAGGED_BUDGET, maxiter=1)
                    if np.all(np.isfinite(x)):
                        if info == 0:
                            return x, 0
                        correction = self.lagged.solve(b - M @ x)
                        if np.linalg.norm(correction) <= rtol * np.linalg.norm(x):
                            return x, 0
                return factorised(b)
            return lagged

        fallback = []   # rescue(), built at the first solve that needs it

        def solve(b):
            info = 1
            if not self.past_jacobi:
                x, info = method(M, b, rtol=rtol, atol=0.0, M=preconditioner,
                                 maxiter=budget)
            if info != 0:
                self.past_jacobi = True   # and for the next stage matrices: they are alike
                if not fallback:
                    fallback.append(rescue())
                x, info = fallback[0](b)
            if info != 0:
                raise ImplicitSolveError(
                    f"implicit step {self.step_index}: the linear solver did not converge "
                    f"(info {info}, residual {np.linalg.norm(M @ x - b):.3e})")
            return x

        return solve

    def _factorised(self, S):
        """SuperLU's factorisation of the stage matrix ``S``; an exactly singular one (a
        Newton iterate that ran away, say) is an :class:`ImplicitSolveError`."""
        try:
            return splinalg.splu(S)
        except RuntimeError as err:
            raise ImplicitSolveError(f"implicit step {self.step_index}: {err}") from None

    def _delta(self, solve, G, residual, a_dt):
        m = self.integrated
        if m == 0:
            return solve(-residual)
        dT = solve(-residual[:-m])
        return np.concatenate([dT, -residual[-m:] + a_dt * (G @ dT)])

    def filter(self, r: np.ndarray, a_dt: float, X: np.ndarray) -> np.ndarray:
        """:math:`(I - a\\Delta t J_T(X))^{-1} r` on the T part of ``r``."""
        if self.linear:
            if self._cached is None or self._cached[0] != a_dt:
                self._cached = (a_dt, self._solver(self.jacobian[0], a_dt))
            solve = self._cached[1]
        else:
            solve = self._solver(self.jacobian(X)[0], a_dt)
        return solve(r[:len(r) - self.integrated])

    def solve(self, b: np.ndarray, a_dt: float, guess: np.ndarray) -> np.ndarray:
        """:math:`X` with :math:`X - a\\Delta t f(X) = b`, from ``guess``."""
        if self.linear:
            J, G = self.jacobian
            if self._cached is None or self._cached[0] != a_dt:
                self._cached = (a_dt, self._solver(J, a_dt))
            residual = guess - a_dt * self.rate(guess) - b
            self.iterations += 1
            return guess + self._delta(self._cached[1], G, residual, a_dt)
        X = np.array(guess, dtype=float)
        n = len(X) - self.integrated
        change = math.inf
        for k in range(self.max_iter):
            residual = X - a_dt * self.rate(X) - b
            J, G = self.jacobian(X)
            delta = self._delta(self._solver(J, a_dt), G, residual, a_dt)
            X = X + delta
            self.iterations += 1
            last, change = change, float(np.max(np.abs(delta[:n])))
            if not math.isfinite(change):
                break
            if change <= self.tol * max(1.0, float(np.max(np.abs(X[:n])))):
                return X
            if self.diverging and change > last:
                raise ImplicitSolveError(
                    f"implicit step {self.step_index}: Newton diverging at iteration {k + 1} "
                    f"(update {change:.3e} after {last:.3e})")
        raise ImplicitSolveError(
            f"implicit step {self.step_index}: Newton did not converge in {self.max_iter} "
            f"iterations (last update {change:.3e}, residual "
            f"{float(np.max(np.abs(residual))):.3e})")


def backward_euler_step(newton: Newton, T: np.ndarray, dt: float) -> tuple[np.ndarray, int]:
    """One backward-Euler step, :math:`T^{n+1} - \\Delta t f(T^{n+1}) = T^n`."""
    newton.step_index += 1
    return newton.solve(T, dt, T), 1


def tr_bdf2_step(newton: Newton, T: np.ndarray, dt: float) -> tuple[np.ndarray, int]:
    """One TR-BDF2 step (see module): trapezoid to :math:`\\gamma\\Delta t`, then BDF2."""
    newton.step_index += 1
    a_dt = 0.5 * GAMMA * dt
    stage = newton.solve(T + a_dt * newton.rate(T), a_dt, T)
    b = (stage - (1.0 - GAMMA) ** 2 * T) / (GAMMA * (2.0 - GAMMA))
    guess = T + (stage - T) / GAMMA   # the stage extrapolated to the end of the step
    return newton.solve(b, a_dt, guess), 3


def tr_bdf2_error_step(newton: Newton, T: np.ndarray, dt: float):
    """One TR-BDF2 step and the estimate of its local error in T: (new state, error).

    The estimate is the scheme's error term :math:`C\\Delta t^3 y^{(3)}`, with
    :math:`y^{(3)}` from the quadratic through f at :math:`t_n`, :math:`t_n + \\gamma\\Delta t`
    and :math:`t_{n+1}`, filtered by the stage matrix, :math:`(I - \\tfrac{\\gamma}{2}\\Delta t
    J)\\,e = \\mathrm{est}`, so that stiff, damped components do not inflate it (Hosea &
    Shampine 1996, *Appl. Numer. Math.* 20, 21).
    """
    newton.step_index += 1
    a_dt = 0.5 * GAMMA * dt
    f0 = newton.rate(T)
    stage = newton.solve(T + a_dt * f0, a_dt, T)
    b = (stage - (1.0 - GAMMA) ** 2 * T) / (GAMMA * (2.0 - GAMMA))
    new = newton.solve(b, a_dt, T + (stage - T) / GAMMA)
    f_stage, f1 = newton.rate(stage), newton.rate(new)
    raw = 2.0 * ERROR_CONSTANT * dt * ((f1 - f_stage) / (1.0 - GAMMA) - (f_stage - f0) / GAMMA)
    return new, newton.filter(raw, a_dt, new)


def admissible_step(step, newton: Newton, X: np.ndarray, dt: float, admissible,
                    halvings: int = HALVINGS) -> tuple[np.ndarray, int, int]:
    """``step(newton, X, dt)``, or, if it raises :class:`InadmissibleStateError` (or Newton
    fails) or ends outside ``admissible(X) -> bool``, two steps of ``dt/2``, each treated
    alike, ``halvings`` times; below that, backward Euler (see module). Returns the new
    state, the stage solves and the steps rejected."""
    try:
        new, used = step(newton, X, dt)
        if admissible(new):
            return new, used, 0
    except ImplicitSolveError:
        used = 0
    if halvings <= 0:
        new, last = backward_euler_step(newton, X, dt)
        if not admissible(new):
            raise InadmissibleStateError(f"implicit step {newton.step_index}: backward Euler "
                                         f"left the admissible range (step {dt:.3g})")
        return new, used + last, 1
    middle, first, r1 = admissible_step(step, newton, X, 0.5 * dt, admissible, halvings - 1)
    new, second, r2 = admissible_step(step, newton, middle, 0.5 * dt, admissible, halvings - 1)
    return new, used + first + second, 1 + r1 + r2


@dataclass(frozen=True)
class Adaptive:
    """An adaptive march: the final state, the accepted times with ``observe`` of the state at
    each, and the rejected steps."""

    state: np.ndarray
    times: np.ndarray
    observed: list
    rejected: int
    dt_min: float
    dt_max: float


def march_adaptive(newton: Newton, X0: np.ndarray, t_end: float, dt0: float, tol: float,
                   *, n: int, observe=None, max_steps: int = 100_000,
                   admissible=None) -> Adaptive:
    """TR-BDF2 to ``t_end``, each step's estimated local error of the first ``n`` unknowns
    (T; :func:`tr_bdf2_error_step`) at most ``tol`` times :math:`\\max|T|`.

    A step is accepted when :math:`\\rho = \\max|e| / (\\mathrm{tol}\\max|T|) \\le 1`; the next
    step is :math:`\\Delta t\\min(4, \\max(0.2, 0.9\\rho^{-1/3}))` (the error is
    :math:`O(\\Delta t^3)` per step), starting from ``dt0``. A step whose Newton iteration
    fails, or whose state fails ``admissible(X) -> bool`` (if given), is retried at a quarter
    of its length. ``observe(X)``, if given, is recorded at the
    start and after every accepted step. Raises :class:`ImplicitSolveError` if the
    step falls below :math:`10^{-12} t_{end}` or ``max_steps`` steps are tried.
    """
    if not (0.0 < tol < 1.0):
        raise ValueError(f"time tolerance must lie in (0, 1), got {tol!r}")
    t, dt, X = 0.0, min(dt0, t_end), np.array(X0, dtype=float)
    observe = observe or (lambda X: None)
    times, observed, rejected, taken = [0.0], [observe(X)], 0, []
    while t_end - t > 1e-12 * t_end:
        if dt < 1e-12 * t_end or len(taken) + rejected >= max_steps:
            raise ImplicitSolveError(f"adaptive TR-BDF2 stalled at t = {t:.6g} (step {dt:.3g}, "
                                     f"{len(taken)} accepted, {rejected} rejected)")
        dt = min(dt, t_end - t)
        try:
            new, error = tr_bdf2_error_step(newton, X, dt)
            if admissible is not None and not admissible(new):
                raise InadmissibleStateError(f"step {dt:.3g} left the admissible range")
        except ImplicitSolveError:
            rejected, dt = rejected + 1, 0.25 * dt
            continue
        size = max(float(np.max(np.abs(new[:n]))), 1e-300)
        ratio = max(float(np.max(np.abs(error))) / (tol * size), 1e-300)
        if ratio <= 1.0:
            t, X = t + dt, new
            taken.append(dt)
            times.append(t)
            observed.append(observe(X))
        else:
            rejected += 1
        dt *= min(4.0, max(0.2, 0.9 * ratio ** (-1.0 / 3.0)))
    return Adaptive(X, np.array(times), observed, rejected, min(taken), max(taken))
