"""Time integrators for :math:`dT/dt = f(T)`, registered by name.

Explicit, ``step(rate, T, dt)``:

- ``euler``: forward Euler.
- ``modified-euler``: Brookshaw's predictor-corrector (Heun),
  :math:`T^* = T^n + \\Delta t f(T^n)`, :math:`T^{n+1} = T^n + \\tfrac{\\Delta t}{2}(f(T^n) + f(T^*))`.

Both are stable for linear diffusion when :math:`\\Delta t\\,|\\lambda|_{max} \\le 2`.

- ``rkl2``: the second-order Runge–Kutta–Legendre super-time-step (Meyer, Balsara & Aslam
  2014, "A stabilized Runge–Kutta–Legendre method for explicit super-time-stepping of
  parabolic and mixed equations", J. Comput. Phys. 257, 594), ``stages`` = s >= 2 rate
  evaluations per step. With :math:`b_0 = b_1 = b_2 = 1/3`, :math:`b_j = (j^2 + j - 2)/(2j(j +
  1))`, :math:`a_j = 1 - b_j`, :math:`w_1 = 4/(s^2 + s - 2)`:

  .. math::

      Y_0 = T^n, \\quad Y_1 = Y_0 + \\tilde\\mu_1 \\Delta t\\, f(Y_0), \\quad
      Y_j = \\mu_j Y_{j-1} + \\nu_j Y_{j-2} + (1 - \\mu_j - \\nu_j) Y_0
          + \\tilde\\mu_j \\Delta t\\, f(Y_{j-1}) + \\tilde\\gamma_j \\Delta t\\, f(Y_0),

  :math:`\\mu_j = \\frac{2j-1}{j}\\frac{b_j}{b_{j-1}}`, :math:`\\nu_j = -\\frac{j-1}{j}
  \\frac{b_j}{b_{j-2}}`, :math:`\\tilde\\mu_1 = b_1 w_1`, :math:`\\tilde\\mu_j = \\mu_j w_1`,
  :math:`\\tilde\\gamma_j = -a_{j-1}\\tilde\\mu_j`, :math:`T^{n+1} = Y_s`. Its stability
  polynomial is :math:`a_s + b_s P_s(1 + w_1 z)` (:math:`P_s` Legendre), bounded by 1 on
  :math:`-2/w_1 \\le z \\le 0`: stable for a real spectrum up to
  :math:`\\Delta t\\,|\\lambda|_{max} \\le (s^2 + s - 2)/2`, i.e. :math:`(s^2 + s - 2)/4`
  forward-Euler steps, for s rate evaluations (a gain of about s/4 per evaluation).

Implicit, ``step(newton, T, dt)`` with a :class:`~sphverify.sph.implicit.Newton` solver of the
stage equations :math:`X - a\\Delta t\\, f(X) = b` (:mod:`sphverify.sph.implicit`):
``backward-euler`` and ``tr-bdf2``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from sphverify.march import March
from sphverify.sph.implicit import backward_euler_step, tr_bdf2_step

__all__ = ["Integrator", "INTEGRATORS", "register_integrator", "march", "rkl2_step",
           "RKL2_STAGES", "explicit_step", "real_stability_interval", "STEP_SECONDS",
           "PAIR_SECONDS", "EXPLICIT_BUDGET_S", "explicit_cost", "check_explicit_budget",
           "evaluations_per_step"]

#: RKL2's default number of stages (a stable step 27 times forward Euler's)
RKL2_STAGES = 10

Rate = Callable[[np.ndarray], np.ndarray]

#: the cost model of an explicit SPH march, from timings of
#: :func:`sphverify.sph.radiating.march_cooling` with Heun on 2 shared cores: a fixed cost per
#: step (the interpreter: 0.31 ms on 16 slab particles, 0.35 ms on 200) ...
STEP_SECONDS = 3e-4
#: ... plus this per directed neighbour pair and rate evaluation (2.2e8 pair updates per
#: second on 2176 sphere particles, 3.2e8 on 7208, 7e7 on 17256 with the cores contended);
#: the estimate is within a factor of about 3 of the measured wall either way
PAIR_SECONDS = 5e-9
#: explicit marches estimated above this wall time are refused before they start, naming the
#: implicit integrators (any step): the explicit step limit shrinks as 1/H or 1/(sigma T^3)
#: with no bound (sphere-robin at H = 1e6, 2176 particles: 1.1e6 steps, estimated 40
#: minutes), and a run gives no progress; two minutes is twice the largest explicit run of
#: the report (slab-robin, 128 particles at cfl 0.025: 1.8e5 steps, estimated 56 s)
EXPLICIT_BUDGET_S = 120.0


def explicit_cost(steps: int, evaluations: int, pairs: int) -> float:
    """Estimated wall time (s) of ``steps`` explicit steps of ``evaluations`` rate evaluations
    each over ``pairs`` directed neighbour pairs (:data:`STEP_SECONDS`, :data:`PAIR_SECONDS`)."""
    return float(steps) * (STEP_SECONDS + evaluations * pairs * PAIR_SECONDS)


def check_explicit_budget(t_end: float, dt: float, evaluations: int, pairs: int, *,
                          what: str, remedy: str, budget: float | None = None) -> int:
    """Refuse, before the march, an explicit run of ``ceil(t_end/dt)`` steps estimated
    (:func:`explicit_cost`) above ``budget`` seconds (:data:`EXPLICIT_BUDGET_S` if None); one
    line naming the step count, the step limit behind it, the estimate and ``remedy``.
    Returns the step count."""
    budget = EXPLICIT_BUDGET_S if budget is None else budget
    steps = float(np.ceil(t_end / dt * (1.0 - 1e-12)))
    if not np.isfinite(steps):
        raise ValueError(f"{what}: time step {dt:.3g} to t_end = {t_end:.3g} gives no finite "
                         f"number of steps; {remedy}")
    cost = explicit_cost(steps, evaluations, pairs)
    if cost > budget:
        raise ValueError(f"{what} needs {steps:.3g} steps (t_end {t_end:.3g} / stable step "
                         f"{dt:.3g}), estimated {cost:.3g} s, above the budget of "
                         f"{budget:g} s; {remedy}")
    return int(steps)


@dataclass(frozen=True)
class Integrator:
    """A registered time integrator: its step, whether it is implicit, its order in time."""

    name: str
    step: Callable
    implicit: bool
    order: int


INTEGRATORS: dict[str, Integrator] = {}


def register_integrator(name: str, *, implicit: bool = False, order: int = 1):
    def decorate(step):
        if name in INTEGRATORS:
            raise ValueError(f"integrator {name!r} is registered twice")
        INTEGRATORS[name] = Integrator(name, step, implicit, order)
        return step
    return decorate


@register_integrator("euler")
def euler_step(rate: Rate, T: np.ndarray, dt: float) -> tuple[np.ndarray, int]:
    """One forward-Euler step; returns the new state and the number of rate evaluations."""
    return T + dt * rate(T), 1


@register_integrator("modified-euler", order=2)
def modified_euler_step(rate: Rate, T: np.ndarray, dt: float) -> tuple[np.ndarray, int]:
    """One predictor-corrector step (Brookshaw 1994's modified Euler)."""
    f0 = rate(T)
    f1 = rate(T + dt * f0)
    return T + 0.5 * dt * (f0 + f1), 2


def _rkl2_b(j):
    return 1.0 / 3.0 if j <= 2 else (j * j + j - 2.0) / (2.0 * j * (j + 1.0))


def _check_stages(stages):
    if isinstance(stages, bool) or not isinstance(stages, (int, np.integer)) or stages < 2:
        raise ValueError(f"RKL2 needs an integer number of stages >= 2, got {stages!r}")


@register_integrator("rkl2", order=2)
def rkl2_step(rate: Rate, T: np.ndarray, dt: float, stages: int = RKL2_STAGES
              ) -> tuple[np.ndarray, int]:
    """One RKL2 super-step of ``stages`` stages (Meyer, Balsara & Aslam 2014, eqs. in the
    module docstring); returns the new state and the number of rate evaluations."""
    _check_stages(stages)
    w1 = 4.0 / (stages * stages + stages - 2.0)
    f0 = rate(T)
    y_prev2, y_prev = T, T + _rkl2_b(1) * w1 * dt * f0
    for j in range(2, stages + 1):
        b_j, b_1, b_2 = _rkl2_b(j), _rkl2_b(j - 1), _rkl2_b(j - 2)
        mu = (2.0 * j - 1.0) / j * b_j / b_1
        nu = -(j - 1.0) / j * b_j / b_2
        mu_t = mu * w1
        gamma_t = -(1.0 - b_1) * mu_t
        y = (mu * y_prev + nu * y_prev2 + (1.0 - mu - nu) * T
             + mu_t * dt * rate(y_prev) + gamma_t * dt * f0)
        y_prev2, y_prev = y_prev, y
    return y_prev, stages


def explicit_step(integrator: str, stages: int | None = None) -> Callable:
    """``step(rate, T, dt)`` of a registered explicit integrator; ``stages`` (RKL2 only, its
    default :data:`RKL2_STAGES`) is bound into the step."""
    if integrator not in INTEGRATORS or INTEGRATORS[integrator].implicit:
        explicit = [name for name, spec in INTEGRATORS.items() if not spec.implicit]
        raise ValueError(f"unknown explicit integrator {integrator!r}; known: "
                         f"{', '.join(explicit)}")
    if integrator != "rkl2":
        if stages is not None:
            raise ValueError(f"stages apply to integrator 'rkl2' only, not {integrator!r}")
        return INTEGRATORS[integrator].step
    stages = RKL2_STAGES if stages is None else stages
    _check_stages(stages)

    def step(rate, T, dt):
        return rkl2_step(rate, T, dt, stages)
    return step


def real_stability_interval(integrator: str, stages: int | None = None) -> float:
    """The guaranteed real stability interval :math:`[-\\beta, 0]` of an explicit integrator,
    :math:`\\beta`: 2 for ``euler`` and ``modified-euler``, :math:`(s^2 + s - 2)/2` for
    ``rkl2`` (exact for even s; for odd s the interval reaches a little further, found by
    :func:`sphverify.stability.regions.real_interval`; the step choice keeps the bound)."""
    explicit_step(integrator, stages)  # checks the name and the stages
    if integrator != "rkl2":
        return 2.0
    s = RKL2_STAGES if stages is None else int(stages)
    return (s * s + s - 2.0) / 2.0


def evaluations_per_step(integrator: str, stages: int | None = None) -> int:
    """Rate evaluations of one step of an explicit integrator (RKL2: its stages)."""
    explicit_step(integrator, stages)  # checks the name and the stages
    if integrator == "rkl2":
        return RKL2_STAGES if stages is None else int(stages)
    return 2 if integrator == "modified-euler" else 1


def march(rate: Rate, T0: np.ndarray, t_end: float, dt: float, *, integrator: str = "euler",
          bound: float = 1.0, blowup: float = 1e6, samples: int = 50,
          stages: int | None = None) -> March:
    """Advance ``T0`` to ``t_end`` with steps of at most ``dt``.

    A run whose max |T| exceeds ``blowup * bound`` is stopped and marked diverged (before the
    numbers overflow); ``growth_history`` samples (t, max|T|) about ``samples`` times;
    ``stages`` for RKL2.
    """
    step = explicit_step(integrator, stages)
    if not (dt > 0 and np.isfinite(dt)):
        raise ValueError(f"time step must be positive and finite, got {dt!r}")
    if not (t_end > 0 and np.isfinite(t_end)):
        raise ValueError(f"end time must be positive and finite, got {t_end!r}")
    n_steps = int(np.ceil(t_end / dt * (1.0 - 1e-12)))
    dt = t_end / n_steps
    every = max(1, n_steps // samples)
    T, evaluations, history = np.array(T0, dtype=float), 0, []
    limit = blowup * bound
    for n in range(1, n_steps + 1):
        T, used = step(rate, T, dt)
        evaluations += used
        size = float(np.max(np.abs(T)))
        if n % every == 0 or n == n_steps:
            history.append((n * dt, size))
        if not size <= limit:  # also catches NaN
            history.append((n * dt, size))
            return March(T, n * dt, n, evaluations, diverged=True,
                         growth_history=tuple(history))
    return March(T, t_end, n_steps, evaluations, growth_history=tuple(history))


register_integrator("backward-euler", implicit=True, order=1)(backward_euler_step)
register_integrator("tr-bdf2", implicit=True, order=2)(tr_bdf2_step)
