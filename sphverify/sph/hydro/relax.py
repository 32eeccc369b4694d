"""Relaxation to hydrostatic equilibrium under damped hydrodynamics, stopped by physics.

The run marches the damped equations (the :class:`~sphverify.sph.hydro.model.Physics` given,
with its ``damping`` set) and stops at the first step, after ``t_min``, where both

- the kinetic energy is below ``kinetic_fraction`` of :math:`|\\Omega|`, and
- the virial balance :math:`|2K + 3\\int P\\,dV + \\Omega| / |\\Omega|` is below
  ``virial_tolerance``

hold, and, when a ``balance`` callable is given (``balance(particles, rates) -> float``, e.g.
the thermal balance :math:`L_\\mathrm{surface}/\\int\\varepsilon\\,dm - 1`), also
:math:`|\\mathrm{balance}| <` ``balance_tolerance``. ``t_min`` (default five damping times) keeps the run from stopping at its start, where a
state set up at rest has K = 0 whatever its forces. A run that reaches ``max_steps`` or
``t_max`` first raises :class:`RelaxationNotConverged` carrying the history, never hangs.

With a ``hook`` (``hook(particles, rates) -> bool``, e.g. a thermal equilibrium solve on the
frozen particles that resets u), the run pauses every ``every`` steps: the stopping criteria
are tested there only, on the state the march reached (before the hook touches it), and if
the balance fails there the hook is called and the rates re-evaluated when it reports a
change (a pause where only K or the virial residual fails marches on: the hook restores the
balance, and a solve there would kick the structure the damping is settling). With
``balance_at_pauses`` the ``balance`` callable is called at the pauses only (the history holds
NaN, not measured, at the other steps): for a balance that costs an evaluation of its own,
e.g. a luminosity the march does not compute.

``before_step(particles, rates, dt)``, when given, is called before every KDK step with the
step chosen from ``rates``, and may change ``particles.u`` (an implicit update of terms the
physics does not carry, e.g. the thermal terms over the step on the geometry at its start):
the step's first half kick then uses the forces of the u before that change, its final
evaluation the u after it (a first-order split, whose stationary state is that of the
unsplit equations).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from dataclasses import replace as dataclass_replace

import numpy as np
from tqdm import tqdm

from sphverify.sph.hydro.integrate import kdk_step, time_step_limits
from sphverify.sph.hydro.model import Particles, Physics, energies, evaluate

__all__ = ["relax", "free_evolution", "Relaxation", "RelaxationNotConverged"]


@dataclass(frozen=True)
class Relaxation:
    """A finished relaxation: the final particles, rates and the per-step history."""

    particles: Particles
    rates: object
    time: float
    steps: int
    history: dict = field(repr=False)


class RelaxationNotConverged(RuntimeError):
    """The relaxation did not meet its criteria within its budget; ``history`` says how far."""

    def __init__(self, message, history):
        super().__init__(message)
        self.history = history


def relax(particles: Particles, physics: Physics, *, kinetic_fraction: float = 1e-4,
          virial_tolerance: float = 0.01, t_min: float | None = None, t_max: float = 50.0,
          max_steps: int = 20_000, progress: bool = False, balance=None,
          balance_tolerance: float = 0.01, hook=None, every: int = 1,
          balance_at_pauses: bool = False, before_step=None) -> Relaxation:
    """Relax ``particles`` (changed in place) under ``physics``, which must name damping and
    gravity (the criteria are measured against :math:`|\\Omega|`)."""
    if physics.damping is None or physics.gravity is None:
        raise ValueError("relaxation needs a damping time and self-gravity in its physics")
    if not 0 < kinetic_fraction < 1 or not 0 < virial_tolerance < 1:
        raise ValueError(f"criteria must lie in (0, 1): kinetic_fraction={kinetic_fraction!r}, "
                         f"virial_tolerance={virial_tolerance!r}")
    if not (isinstance(every, int) and every >= 1):
        raise ValueError(f"hook interval 'every' must be a positive integer, got {every!r}")
    t_min = 5.0 * physics.damping if t_min is None else t_min
    history = {key: [] for key in ("t", "dt", "K", "U", "Omega", "E", "virial", "balance")}
    rates = evaluate(particles, physics)
    t = 0.0
    bar = tqdm(total=max_steps, desc="relaxation", disable=not progress, leave=False)
    try:
        for step in range(max_steps + 1):
            e = energies(particles, rates, physics)
            for key in ("K", "U", "Omega", "E", "virial"):
                history[key].append(e[key])
            history["t"].append(t)
            pause = hook is None or (step > 0 and step % every == 0)
            if balance is None:
                off = float("nan")              # no balance: not measured, not a criterion
            elif balance_at_pauses and not pause:
                off = float("nan")              # not measured here; never a stop (NaN < tol)
            else:
                off = float(balance(particles, rates))
            history["balance"].append(off)
            kinetic = e["K"] / abs(e["Omega"])
            bar.set_postfix(t=f"{t:.3g}", K=f"{kinetic:.1e}", virial=f"{e['virial']:.1e}",
                            balance=f"{off:.1e}")
            if (pause and t >= t_min and kinetic < kinetic_fraction
                    and abs(e["virial"]) < virial_tolerance
                    and (balance is None or abs(off) < balance_tolerance)):
                return Relaxation(particles, rates, t, step,
                                  {k: np.asarray(v) for k, v in history.items()})
            if t >= t_max or step == max_steps:
                break
            # the hook restores the balance: not called at a pause where the balance holds
            # (only the mechanical criteria failed there; a solve would kick the structure)
            held = balance is not None and abs(off) < balance_tolerance
            if hook is not None and pause and not held and hook(particles, rates):
                rates = evaluate(particles, physics)
            dt = min(time_step_limits(rates, physics).values())
            history["dt"].append(dt)
            if before_step is not None:
                try:
                    before_step(particles, rates, dt)
                except RelaxationNotConverged as err:   # the march so far goes with it
                    raise RelaxationNotConverged(
                        str(err), {k: np.asarray(v) for k, v in history.items()}) from None
            rates = kdk_step(particles, rates, physics, dt)
            t += dt
            bar.update(1)
    finally:
        bar.close()
    hist = {k: np.asarray(v) for k, v in history.items()}
    measured = hist["balance"][np.isfinite(hist["balance"])]   # the last pause's, if at pauses
    last = f"{measured[-1]:.2e}" if measured.size else "not measured"
    raise RelaxationNotConverged(
        f"relaxation did not converge by t = {t:.4g} ({len(hist['t'])} states): K/|Omega| = "
        f"{hist['K'][-1] / abs(hist['Omega'][-1]):.2e} (criterion {kinetic_fraction:.1e}), "
        f"virial residual {hist['virial'][-1]:.2e} (tolerance {virial_tolerance:.1e}), balance "
        f"{last} (tolerance {balance_tolerance:.1e})", hist)


def _structure(particles: Particles, rho) -> tuple[float, float]:
    """R_90 (the 90 %-mass radius about the centre of mass) and the central density: the
    median SPH density of the particles inside the 10 %-mass radius."""
    x, m = particles.x, particles.m
    centre = np.sum(m[:, None] * x, axis=0) / m.sum()
    r = np.linalg.norm(x - centre, axis=1)
    order = np.argsort(r)
    inside = np.cumsum(m[order]) / m.sum()
    r10, r90 = r[order][np.searchsorted(inside, [0.1, 0.9])]
    return float(r90), float(np.median(rho[r <= r10]))


def free_evolution(particles: Particles, physics: Physics, duration: float, *,
                   max_steps: int = 200_000) -> dict:
    """March a copy of ``particles`` for ``duration`` under ``physics`` without its damping:
    a relaxed equilibrium must stay put. Returns R_90 (the 90 %-mass radius about the centre
    of mass) and the central density (the median SPH density inside the 10 %-mass radius)
    at the start and the end, their largest relative drift over the march, and the steps."""
    if not duration > 0:
        raise ValueError(f"free evolution needs a positive duration, got {duration!r}")
    free = dataclass_replace(physics, damping=None)
    p = Particles(particles.x.copy(), particles.v.copy(), particles.m.copy(),
                  particles.u.copy(), particles.h.copy())
    rates = evaluate(p, free)
    R0, rho0 = _structure(p, rates.rho)
    drift_R = drift_rho = 0.0
    t, steps = 0.0, 0
    while t < duration:
        if steps == max_steps:
            raise RelaxationNotConverged(f"free evolution: {max_steps} steps before t = "
                                         f"{duration:.4g} (reached {t:.4g})", {})
        dt = min(min(time_step_limits(rates, free).values()), duration - t)
        rates = kdk_step(p, rates, free, dt)
        t += dt
        steps += 1
        R, rho = _structure(p, rates.rho)
        drift_R = max(drift_R, abs(R / R0 - 1.0))
        drift_rho = max(drift_rho, abs(rho / rho0 - 1.0))
    return {"duration": float(duration), "steps": steps, "R90_start": R0, "R90_end": R,
            "rho_c_start": rho0, "rho_c_end": rho, "R90_drift_max": drift_R,
            "rho_c_drift_max": drift_rho}
