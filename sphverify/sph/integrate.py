"""Time integrators for :math:`dT/dt = f(T)`, registered by name.

Explicit, ``step(rate, T, dt)``:

- ``euler``: forward Euler.
- ``modified-euler``: Brookshaw's predictor-corrector (Heun),
  :math:`T^* = T^n + \\Delta t f(T^n)`, :math:`T^{n+1} = T^n + \\tfrac{\\Delta t}{2}(f(T^n) + f(T^*))`.

Both are stable for linear diffusion when :math:`\\Delta t\\,|\\lambda|_{max} \\le 2`.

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

__all__ = ["Integrator", "INTEGRATORS", "register_integrator", "march"]

Rate = Callable[[np.ndarray], np.ndarray]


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


def march(rate: Rate, T0: np.ndarray, t_end: float, dt: float, *, integrator: str = "euler",
          bound: float = 1.0, blowup: float = 1e6, samples: int = 50) -> March:
    """Advance ``T0`` to ``t_end`` with steps of at most ``dt``.

    A run whose max |T| exceeds ``blowup * bound`` is stopped and marked diverged (before the
    numbers overflow); ``growth_history`` samples (t, max|T|) about ``samples`` times.
    """
    if integrator not in INTEGRATORS or INTEGRATORS[integrator].implicit:
        explicit = [name for name, spec in INTEGRATORS.items() if not spec.implicit]
        raise ValueError(f"unknown explicit integrator {integrator!r}; known: "
                         f"{', '.join(explicit)}")
    if not (dt > 0 and np.isfinite(dt)):
        raise ValueError(f"time step must be positive and finite, got {dt!r}")
    if not (t_end > 0 and np.isfinite(t_end)):
        raise ValueError(f"end time must be positive and finite, got {t_end!r}")
    step = INTEGRATORS[integrator].step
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
