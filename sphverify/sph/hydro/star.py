"""The radiating star's laws and thermal paths, on arrays (the library half of ``sph-star``).

The adapter :mod:`sphverify.methods.star` places the particles, builds the
:class:`~sphverify.sph.hydro.Physics` and reads the result into a Solution (its module doc
describes the run); this module holds what it calls, and knows no Scene or Solution:

- :class:`StarLaws`: Kramers conductivity :math:`k = 16\\sigma T^3/(3\\kappa\\rho)`,
  :math:`\\kappa = \\kappa_0\\rho^aT^b`, generation :math:`\\varepsilon_0\\rho^\\lambda T^\\nu`
  and the free-surface loss :math:`q\\sigma T^4/h` on the detected surface (optionally scaled by
  :func:`photosphere_factor`, and optionally by the grey layer's :math:`4/(3(\\tau+c))`,
  :func:`grey_depth`), for the march and, frozen, for the thermal solves;
- the thermal paths (:data:`THERMAL_PATHS`): :func:`relax_star`, the damped relaxation that
  pauses every ``thermal_every`` steps for :func:`_thermal_solve` (the thermal equilibrium of
  the frozen particles, :mod:`sphverify.sph.hydro.thermal`), and :class:`ImplicitThermal`,
  the backward-Euler step per KDK step of ``thermal = implicit``;
- :class:`StarNotRelaxed`, the run's failure (budget, failed solve, thermal runaway past
  :data:`RUNAWAY` times the central temperature).

:func:`_thermal_solve` keeps its name: the benchmarks wrap ``_thermal_solve`` here
(which :func:`relax_star` calls).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sphverify.sph.hydro.model import phase
from sphverify.sph.hydro.relax import RelaxationNotConverged, relax
from sphverify.sph.hydro.thermal import (FrozenThermal, ThermalLaws, ThermalNotConverged,
                                         backward_euler, frozen_neighbours,
                                         thermal_equilibrium)
from sphverify.sph.kernels import DEFAULT_KERNEL
from sphverify.sph.surface import SurfaceTerm, detect_surface

__all__ = ["StarLaws", "StarNotRelaxed", "RelaxSettings", "relax_star", "ImplicitThermal",
           "photosphere_factor", "grey_depth", "grey_depth_factor",
           "THERMAL_PATHS", "RUNAWAY",
           "THERMAL_TOLERANCE", "WARM_START"]


class StarNotRelaxed(RelaxationNotConverged, ValueError):
    """The star met its criteria not within its budget: a bad input for the run (too large
    nu, too small a budget), so the CLI prints one line and exits 2; ``history`` says how
    far it got."""



#: what each ``thermal`` option integrates (``meta["thermal_path"]``)
THERMAL_PATHS = {
    "split": "time-scale split: the march between pauses carries the adiabatic and viscous "
             "work only; at each pause T is set to the thermal equilibrium of the frozen "
             "particles",
    "implicit": "conduction, generation and surface loss by one backward-Euler step per KDK "
                "step on the geometry at its start, the march's step free of the diffusion "
                "limit; at each pause T is set to the thermal equilibrium of the frozen "
                "particles",
    "solve": "explicit conduction, generation and surface loss in every step; at each pause "
             "T is set to the thermal equilibrium of the frozen particles",
    "explicit": "explicit conduction, generation and surface loss in every step, no "
                "thermal solve",
}

#: a particle hotter than this times the ODE's central temperature ends the run as a thermal
#: runaway (generation eps0 rho^lam T^nu outgrowing the losses; with nu = 20 a 1% excess in T
#: raises eps by 22%), before T^nu overflows
RUNAWAY = 1e3


def photosphere_factor(x, m, power) -> float:
    """:math:`4\\pi r_s^2/\\sum_i p_i`, :math:`r_s^2 = \\sum_i p_i r_i^2/\\sum_i p_i` the
    ``power``-weighted mean :math:`r^2` about the centre of mass: with :math:`p_i = V_i q_i/h_i`
    on the radiating particles (0 elsewhere) the factor that makes their loss
    :math:`q\\sigma T^4/h` sum to :math:`\\sigma T^4\\,4\\pi r_s^2` at a uniform T, a
    photosphere's through the layer (docs/notes/star-balance.md, "The surface mask against the
    layer's calibration"). 1 when no particle radiates."""
    power = np.asarray(power, dtype=float)
    total = float(power.sum())
    if not total > 0:
        return 1.0
    centre = np.asarray(m, dtype=float) @ x / float(np.sum(m))
    r2 = np.sum((x - centre) ** 2, axis=1)
    return 4.0 * np.pi * float(power @ r2) / total**2


def grey_depth_factor(a: float, b: float) -> float:
    """:math:`(4 + a - b)/(4(1 + a))`: in a grey radiative atmosphere with the zero surface
    (:math:`T^4 = \\tfrac34 T_\\mathrm{eff}^4\\tau`), hydrostatic (:math:`dP/d\\tau = g/\\kappa`)
    under an ideal gas with :math:`\\kappa = \\kappa_0\\rho^aT^b`, the optical depth is this
    factor times :math:`\\kappa P/g` (docs/notes/star-grey-layer.md; 1 for a constant
    opacity, 17/16 for Kramers' a = 1, b = -3.5)."""
    return (4.0 + a - b) / (4.0 * (1.0 + a))


def grey_depth(x, m, rho, T, params) -> np.ndarray:
    """The optical depth of the unresolved atmosphere above each particle,
    :math:`\\tau_i = c_{ab}\\,\\kappa_i P_i/g_i` (:func:`grey_depth_factor`), from its own
    opacity :math:`\\kappa_0\\rho_i^aT_i^b`, pressure :math:`\\rho_i\\mathcal R T_i/\\mu` and
    gravity :math:`g_i = G m(<r_i)/r_i^2` about the centre of mass (the mass inside r_i:
    the particles nearer the centre and half the particle's own)."""
    x, m = np.asarray(x, float), np.asarray(m, float)
    centre = m @ x / float(m.sum())
    r = np.linalg.norm(x - centre, axis=1)
    order = np.argsort(r, kind="stable")
    inside = np.empty(len(m))
    inside[order] = np.cumsum(m[order]) - 0.5 * m[order]
    g = params["G"] * inside / np.maximum(r, 1e-300) ** 2
    kappa = params["kappa0"] * rho ** params["a"] * T ** params["b"]
    pressure = rho * params["gas_constant"] * T / params["mu"]
    return grey_depth_factor(params["a"], params["b"]) * kappa * pressure / g


class StarLaws:
    """Kramers conductivity, power-law generation and the free-surface loss of one star.

    ``T_limit``: the temperature :meth:`check_temperature` allows (infinite unless set).
    ``photosphere``: the detected layer's loss times :func:`photosphere_factor`, computed at
    every evaluation (and once per frozen solve), so the layer radiates like a photosphere
    through it instead of by Brookshaw's local calibration (which a layer of a few
    condensed-star particles does not meet: docs/notes/star-balance.md).
    ``grey``: None, or the offset c of a grey surface layer: the photosphere's loss times
    :math:`4/(3(\\tau_i + c))`, :math:`\\tau_i` the optical depth of the atmosphere above
    the particle (:func:`grey_depth`), so that a layer carrying the flux
    :math:`\\sigma T_\\mathrm{eff}^4` sits at :math:`T^4 = \\tfrac34T_\\mathrm{eff}^4(\\tau + c)`:
    c = 0 the zero surface of the reference ODE, c = 2/3 Eddington's grey photosphere
    (docs/notes/star-grey-layer.md). It implies ``photosphere``."""

    T_limit = float("inf")

    def __init__(self, params, eps0: float, *, kernel=DEFAULT_KERNEL, q_floor=0.1,
                 photosphere=False, grey=None):
        self.params = dict(params)
        self.grey = None if grey is None else float(grey)
        if self.grey is not None and not (np.isfinite(self.grey) and self.grey >= 0):
            raise ValueError(f"grey layer offset must be finite and >= 0, got {grey!r}")
        photosphere = photosphere or self.grey is not None
        self.sigma, self.kappa0 = params["sigma"], params["kappa0"]
        self.a, self.b = params["a"], params["b"]
        self.eps0, self.lam, self.nu = eps0, params["lam"], params["nu"]
        self.kernel, self.q_floor = kernel, q_floor
        self.photosphere = bool(photosphere)
        self.luminosity = float("nan")   # of the last cooling evaluation
        self.surface_particles = 0
        self.surface_mask = None         # radiating particles of the last evaluation

    def check_temperature(self, T):
        """``T`` unchanged, or :class:`StarNotRelaxed` if a particle is not finite or hotter
        than ``T_limit`` (a thermal runaway: the relaxation cannot converge)."""
        T = np.asarray(T, dtype=float)
        bad = ~np.isfinite(T) | (T > self.T_limit)
        if bad.any():
            i = int(np.argmax(bad))
            raise StarNotRelaxed(
                f"thermal runaway: T = {T[i]:.3e} at particle {i}, not finite or above "
                f"{RUNAWAY:g} times the ODE's central temperature (limit {self.T_limit:.3e}; generation eps0 "
                f"rho^lam T^nu with nu = {self.nu:g}); the star cannot relax", {})
        return T

    def conductivity(self, T, rho):
        """:math:`k = 16\\sigma T^3/(3\\kappa\\rho)`, Kramers :math:`\\kappa_0\\rho^aT^b`."""
        kappa = self.kappa0 * rho**self.a * T**self.b
        return 16.0 * self.sigma * T**3 / (3.0 * kappa * rho)

    def conductivity_dT(self, T, rho):
        """:math:`\\partial k/\\partial T = (3 - b)\\,k/T` at fixed rho."""
        return (3.0 - self.b) * self.conductivity(T, rho) / T

    def generation(self, rho, T):
        """:math:`\\varepsilon = \\varepsilon_0\\rho^\\lambda T^\\nu` per unit mass."""
        return self.eps0 * rho**self.lam * T**self.nu

    def generation_dT(self, rho, T):
        """:math:`\\partial\\varepsilon/\\partial T = \\nu\\varepsilon/T`."""
        return self.nu * self.generation(rho, T) / T

    def cooling(self, x, m, rho, h, T, neighbours=None):
        """Free-surface loss per unit volume, :math:`q\\sigma T^4/h` (Brookshaw 1994,
        sec. 5), with q from the current particles, kept only on the particles the
        renormalisation-eigenvalue detector (Marrone et al. 2010) marks as surface (both on
        ``neighbours``, the list of (x, h) when given, else built here by
        :func:`~sphverify.sph.hydro.thermal.frozen_neighbours`, whose cost does not grow with
        the largest h, which in a star is ten times the smallest): in a
        centrally condensed star the density gradient makes the first moment non-zero
        throughout the interior, which would radiate seven times the star's luminosity at
        1000 particles (docs/notes/star-balance.md)."""
        if neighbours is None:
            neighbours = frozen_neighbours(x, h, kernel=self.kernel)
        with phase("surface vector"):
            term = SurfaceTerm.build(x, m / rho, h, kernel=self.kernel, form="first-moment",
                                     law="radiative", coefficient=self.sigma,
                                     q_floor=self.q_floor, neighbours=neighbours)
        with phase("surface detector"):
            surface = detect_surface(x, h, method="eigenvalue", kernel=self.kernel,
                                     neighbours=neighbours)
        loss = np.where(surface, term.rate(T), 0.0)
        if self.photosphere:
            loss = loss * self._factor(x, m, term, surface)
        if self.grey is not None:
            loss = loss * self._grey_weight(grey_depth(x, m, rho, T, self.params))
        self.luminosity = float(np.dot(term.volume, loss))
        self.surface_particles = int(np.count_nonzero(surface & (term.q > 0)))
        self.surface_mask = surface & (term.q > 0)
        return loss

    def frozen(self, x, m, rho, h, neighbours=None, speedup=1.0) -> ThermalLaws:
        """The thermal laws on frozen particles: the surface term and the detector's mask
        computed once, here (on ``neighbours``, the list of (x, h), when given), and kept
        for the whole steady solve (the list built by
        :func:`~sphverify.sph.hydro.thermal.frozen_neighbours` when not given); with
        ``speedup`` f every term times f."""
        if neighbours is None:
            neighbours = frozen_neighbours(x, h, kernel=self.kernel)
        term = SurfaceTerm.build(x, m / rho, h, kernel=self.kernel, form="first-moment",
                                 law="radiative", coefficient=self.sigma,
                                 q_floor=self.q_floor, neighbours=neighbours)
        surface = detect_surface(x, h, method="eigenvalue", kernel=self.kernel,
                                 neighbours=neighbours)
        if self.photosphere:   # the factor frozen with the mask, so k', the Jacobian, has it
            term.q[:] *= self._factor(x, m, term, surface)
        self.surface_mask = surface & (term.q > 0)
        self.frozen_surface = (term, surface)
        if self.grey is None:
            def cooling(T):
                return np.where(surface, term.rate(T), 0.0)

            def cooling_dT(T):
                return np.where(surface, term.rate_dT(T), 0.0)
        else:
            # tau = tau_1 T^(1 + b) at the frozen rho and g: the weight 4/(3(tau + c)) and
            # d/dT [T^4 w] = T^3 w (4 - (1 + b) tau/(tau + c))
            tau1 = grey_depth(x, m, rho, np.ones(len(m)), self.params)
            c, b = self.grey, self.b

            def cooling(T):
                tau = tau1 * T ** (1.0 + b)
                return np.where(surface, term.rate(T) * 4.0 / (3.0 * (tau + c)), 0.0)

            def cooling_dT(T):
                tau = tau1 * T ** (1.0 + b)
                w = 4.0 / (3.0 * (tau + c))
                return np.where(surface, term.rate_dT(T) * w
                                * (1.0 - 0.25 * (1.0 + b) * tau / (tau + c)), 0.0)
        self.frozen_cooling = cooling
        if speedup != 1.0:
            f = float(speedup)
            return ThermalLaws(
                conductivity=lambda T, rho: f * self.conductivity(T, rho),
                conductivity_dT=lambda T, rho: f * self.conductivity_dT(T, rho),
                generation=lambda rho, T: f * self.generation(rho, T),
                generation_dT=lambda rho, T: f * self.generation_dT(rho, T),
                cooling=lambda T: f * cooling(T), cooling_dT=lambda T: f * cooling_dT(T))
        return ThermalLaws(conductivity=self.conductivity,
                           conductivity_dT=self.conductivity_dT,
                           generation=self.generation, generation_dT=self.generation_dT,
                           cooling=cooling, cooling_dT=cooling_dT)

    def _grey_weight(self, tau):
        return 4.0 / (3.0 * (tau + self.grey))

    @staticmethod
    def _factor(x, m, term, surface) -> float:
        return photosphere_factor(x, m, np.where(surface, term.volume * term.q / term.h, 0.0))

    def balance(self, particles, rates, c_v):
        """:math:`L_\\mathrm{surface}/\\int\\varepsilon\\,dm - 1` at the current state."""
        T = self.check_temperature(particles.u / c_v)
        generated = float(np.sum(particles.m * self.generation(rates.rho, T)))
        return self.luminosity / generated - 1.0

    def measured_balance(self, particles, rates, c_v):
        """The balance of :meth:`balance` with the surface loss evaluated here, on the
        current particles (the march of ``thermal = split`` carries no loss term, so the
        luminosity of its last evaluation is not there to read)."""
        T = self.check_temperature(particles.u / c_v)
        self.cooling(particles.x, particles.m, rates.rho, rates.h, T)
        return self.balance(particles, rates, c_v)


class ImplicitThermal:
    """The thermal terms of ``thermal = implicit``: one backward-Euler step per KDK step.

    The march's physics carries no thermal term but a ``cooling`` callable, :meth:`geometry`,
    that adds no loss: each evaluation hands it the particles and its neighbour list, and it
    keeps them with the surface term and the detector's mask on them (the geometry of the
    next step's start). :meth:`step` (relax's ``before_step``) then advances T over the
    step, :math:`T - \\Delta t\\,F(T)/c_v = T^n` on that frozen geometry
    (:func:`~sphverify.sph.hydro.thermal.backward_euler`), so conduction, generation and the
    surface loss set no step limit. :meth:`balance` is the balance of the current state with
    the luminosity on that geometry at the current T."""

    def __init__(self, laws, c_v, kernel, speedup):
        self.laws, self.c_v, self.kernel, self.speedup = laws, c_v, kernel, float(speedup)
        self.state = None
        self.iterations = 0
        self.steps = 0

    def geometry(self, x, m, rho, h, T, neighbours):
        self.state = (x, m, rho, h, neighbours,
                      self.laws.frozen(x, m, rho, h, neighbours=neighbours,
                                       speedup=self.speedup))
        return np.zeros(len(m))

    def step(self, particles, rates, dt):
        x, m, rho, h, neighbours, frozen = self.state
        system = FrozenThermal(x, m, rho, h, self.c_v, frozen, kernel=self.kernel,
                               neighbours=neighbours)
        T0 = self.laws.check_temperature(particles.u / self.c_v)
        with phase("implicit thermal"):
            try:
                T, iterations = backward_euler(system, T0, dt)
            except ThermalNotConverged as err:   # not a steady solve: relax keeps the history
                raise RelaxationNotConverged(
                    f"implicit thermal step {self.steps + 1} (dt {dt:.3g}): {err}", {}) from None
        self.iterations += iterations
        self.steps += 1
        particles.u = self.c_v * self.laws.check_temperature(T)

    def balance(self, particles, rates, c_v):
        term, surface = self.laws.frozen_surface
        T = self.laws.check_temperature(particles.u / c_v)
        self.laws.luminosity = float(np.dot(term.volume, self.laws.frozen_cooling(T)))
        self.laws.surface_particles = int(np.count_nonzero(self.laws.surface_mask))
        return self.laws.balance(particles, rates, c_v)


#: relative residual sum m|F| / int eps dm at which a thermal solve stops (bounds the balance)
THERMAL_TOLERANCE = 1e-8


#: a warm-started solve begins at the last solve's final pseudo-step over this factor (two
#: growths of :data:`~sphverify.sph.hydro.thermal.GROWTH`: the march between pauses moves T
#: a little off the last equilibrium, which Newton's method at that step would not reach)
WARM_START = 16.0


def _thermal_solve(particles, rates, laws, physics, c_v, warm=None):
    """Replace u by c_v times the thermal equilibrium of the frozen particles; return the
    record of the solve (balance before and after, pseudo-steps, Newton iterations, wall,
    its final pseudo-step ``dt_last``). The solve starts from the current T (the last
    solution as the march left it), its first pseudo-step ten explicit diffusion limits or,
    with ``warm`` (the last solve's ``dt_last``), ``warm / WARM_START`` if that is longer."""
    T = particles.u / c_v
    before = laws.balance(particles, rates, c_v)
    # one neighbour list for the surface term, the detector and the solve's operator
    pairs = frozen_neighbours(particles.x, rates.h, kernel=physics.kernel)
    frozen = laws.frozen(particles.x, particles.m, rates.rho, rates.h, neighbours=pairs)
    k = laws.conductivity(T, rates.rho)
    # first pseudo-step: ten explicit diffusion limits (the solve grows it from there)
    dt0 = 10.0 * float(np.min(0.1 * rates.h**2 * rates.rho * c_v / k))
    if warm is not None:
        dt0 = max(dt0, warm / WARM_START)
    eq = thermal_equilibrium(particles.x, particles.m, rates.rho, rates.h, T, c_v, frozen,
                             dt0=dt0, kernel=physics.kernel, tol=THERMAL_TOLERANCE,
                             neighbours=pairs)
    particles.u = c_v * eq.T
    return {"balance_before": float(before), "balance_after": float(eq.balance),
            "luminosity_before": float(laws.luminosity),
            "generation_before": float(np.dot(particles.m, laws.generation(rates.rho, T))),
            "generation_after": float(eq.generation),
            "residual": float(eq.residual), "pseudo_steps": int(eq.steps),
            "newton_iterations": int(eq.iterations), "wall_s": float(eq.wall),
            "T_change_max": float(np.max(np.abs(eq.T / T - 1.0))),
            "dt_last": float(eq.history["dt"][np.asarray(eq.history["accepted"], bool)][-1])
            if eq.steps else float(dt0)}


@dataclass(frozen=True)
class RelaxSettings:
    """How the star relaxes and when it stops: the thermal path (:data:`THERMAL_PATHS`), the
    stopping criteria (K/|Omega|, the virial residual, the thermal balance
    :math:`|L_\\mathrm{surface}/\\int\\varepsilon\\,dm - 1|`), the pauses (every
    ``thermal_every`` steps; a thermal solve warm-started from the last one's final step with
    ``warm_start``; at most ``max_alternations`` solves) and the budget (``t_max`` in
    dynamical times, ``max_steps``). These defaults are the star's option defaults."""

    # the radiating equilibrium the paper's star is: the time-scale split (its march is
    # Courant-limited; the frozen solves carry the thermal time), warm-started, stopped at
    # K/|Omega| < 1e-6 (Phantom's relax-o-matic stops at 1e-7), a virial residual below 1e-3
    # and L_surface within 1 % of int eps dm
    thermal: str = "split"
    kinetic_fraction: float = 1e-6
    virial_tolerance: float = 1e-3
    balance_tolerance: float = 0.01
    thermal_every: int = 25
    warm_start: bool = True
    max_alternations: int = 400
    t_max: float = 40.0
    max_steps: int = 20_000
    progress: bool = False

    def __post_init__(self):
        if self.thermal not in THERMAL_PATHS:
            raise ValueError(f"thermal path must be one of {tuple(THERMAL_PATHS)}, got "
                             f"{self.thermal!r}")


def relax_star(particles, physics, laws, c_v, settings: RelaxSettings, t_dyn,
               implicit=None):
    """Damped relaxation to the hydro criteria and the thermal balance. With ``thermal`` =
    ``solve``, ``split`` or ``implicit``, every ``thermal_every`` steps the march pauses; if
    the balance does not hold at that state (the one the march reached: its T evolved since
    the last solve by the explicit terms, by adiabatic and viscous work alone, or by the
    backward-Euler thermal steps, :data:`THERMAL_PATHS`), u is reset to c_v times the thermal
    equilibrium of the frozen particles (:mod:`sphverify.sph.hydro.thermal`), so T follows
    the structure as it settles and the balance is tested on a state the dynamics produced,
    never on a state just solved for; ``explicit`` never pauses. ``laws`` None (a star without
    thermal terms): the hydro criteria alone, no pause (``settings.thermal`` is not read).
    Returns the relaxation and the thermal solves' records."""
    o = settings
    tol = o.balance_tolerance
    n = len(particles.m)
    solves = []

    def thermal(q, rates):
        if len(solves) >= o.max_alternations:
            raise _TooManySolves()
        warm = solves[-1]["dt_last"] if solves and o.warm_start else None
        solves.append(_thermal_solve(q, rates, laws, physics, c_v, warm=warm))
        return True

    def failed(message, history):
        history = {k: np.asarray(v).tolist() for k, v in history.items()}
        history["thermal_solves"] = solves
        return StarNotRelaxed(f"sph-star, {n} particles: {message}", history)

    # without laws (no thermal term) the stop is the hydro criteria alone
    alternate = laws is not None and o.thermal in ("solve", "split", "implicit")
    split = alternate and o.thermal == "split"
    measure = None if laws is None else laws.measured_balance if split else laws.balance
    if implicit is not None:
        measure = implicit.balance
    if alternate:
        # a path that solves stops only after a solve: a balance that held by chance on the
        # starting T (never set to an equilibrium) is not the radiating equilibrium
        solved = measure
        measure = lambda q, rates, c_v: solved(q, rates, c_v) if solves else float("nan")  # noqa: E731
    try:
        run = relax(particles, physics, kinetic_fraction=o.kinetic_fraction,
                    virial_tolerance=o.virial_tolerance, t_max=o.t_max * t_dyn,
                    max_steps=int(o.max_steps), progress=o.progress,
                    balance=None if measure is None else lambda q, rates: measure(q, rates, c_v),
                    balance_tolerance=tol, hook=thermal if alternate else None,
                    every=int(o.thermal_every), balance_at_pauses=split,
                    before_step=None if implicit is None else implicit.step)
    except ThermalNotConverged as err:
        history = {k: np.asarray(v).tolist() for k, v in err.history.items()}
        raise failed(f"thermal solve {len(solves) + 1}: {err}", history) from None
    except RelaxationNotConverged as err:
        raise failed(str(err), err.history) from None
    except _TooManySolves:
        raise failed(f"the criteria did not hold after {len(solves)} thermal solves "
                     f"(max_alternations); did not converge (last balance before a solve "
                     f"{solves[-1]['balance_before']:.3e}, tolerance {tol:.1e})", {}) from None
    return run, solves


class _TooManySolves(Exception):
    """Raised by the thermal hook past ``max_alternations`` solves."""
