"""One stability case: the five time-step limits of an operator, kernel, dimension, h/spacing,
integrator and particle placement, each as :math:`\\Delta t_{max}\\,\\kappa/\\Delta^2`."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np

from sphverify.sph.kernels import DEFAULT_KERNEL, H_FACTOR, get_kernel
from sphverify.stability.limits import amplification, eigen_limit, gershgorin_limit, measured_limit
from sphverify.stability.particles import OPERATORS, SELF_ADJOINT, operator_matrix, particle_set
from sphverify.stability.regions import explicit_integrators, real_interval, stability_polynomial
from sphverify.stability.symbols import max_rate

__all__ = ["StabilityLimits", "stability_limits", "symbol_limit"]


@dataclass(frozen=True)
class StabilityLimits:
    """Limits :math:`\\Delta t_{max}\\,\\kappa/\\Delta^2`: ``continuum`` (the paper's integral
    over the first Brillouin zone), ``lattice`` (the exact lattice sum), ``eigen`` (the
    assembled operator's spectrum), ``measured`` (bisection on marched runs) and
    ``gershgorin``; with the case's parameters, the particle count ``n``, the number of
    marched ``steps`` per run behind ``measured`` and ``amplification`` (0 when neither was
    marched), and the ``amplification`` of a requested step."""

    kernel: str
    dim: int
    h_factor: float
    integrator: str
    placement: str
    operator: str
    n: int
    steps: int
    continuum: float
    lattice: float
    eigen: float
    measured: float
    gershgorin: float
    amplification: float = float("nan")
    stages: int | None = None

    def as_dict(self) -> dict:
        return asdict(self)


def _symbol_operator(operator: str) -> str:
    # at uniform density the two double summations are the same operator: one symbol
    if operator.startswith("double"):
        return "double-sum"
    return "renormalised" if operator == "renormalised" else "brookshaw"


@lru_cache(maxsize=256)
def symbol_limit(*, kernel=DEFAULT_KERNEL, dim=1, h_factor=H_FACTOR, integrator="modified-euler",
                 operator="brookshaw", symbol="lattice", stages=None) -> float:
    """:math:`\\beta/\\max|\\lambda|` from a symbol (real, non-positive: both symbols are);
    cached, being a pure function of its arguments."""
    rate, _ = max_rate(kernel=kernel, dim=dim, h_factor=h_factor,
                       operator=_symbol_operator(operator), symbol=symbol)
    return float(real_interval(integrator, stages) / rate)


def _check(kernel, dim, h_factor, integrator, operator, stages):
    kern = get_kernel(kernel)
    if dim not in (1, 2, 3):
        raise ValueError(f"dimension must be 1, 2 or 3, got {dim!r}")
    if not (np.isfinite(h_factor) and h_factor * kern.support > 1.0):
        raise ValueError(f"h/spacing = {h_factor!r}: kernel {kern.name!r} needs a finite value "
                         f"above {1.0 / kern.support:g} (else no neighbours)")
    if integrator not in explicit_integrators():
        raise ValueError(f"unknown explicit integrator {integrator!r}; known: "
                         f"{', '.join(explicit_integrators())}")
    if operator not in OPERATORS:
        raise ValueError(f"unknown operator {operator!r}; known: {', '.join(OPERATORS)}")
    stability_polynomial(integrator, stages)  # names a bad number of stages


def stability_limits(*, kernel=DEFAULT_KERNEL, dim=1, h_factor=H_FACTOR,
                     integrator="modified-euler", placement="lattice", n=64, operator="brookshaw",
                     jitter=0.3, seed=0, steps=1000, measure=True, dt=None,
                     stages=None) -> StabilityLimits:
    """All five limits of one case.

    Parameters
    ----------
    kernel, dim, h_factor : the kernel, the dimension, :math:`h/\\Delta`.
    integrator : an explicit integrator (``euler``, ``modified-euler`` or ``rkl2``).
    placement : ``lattice``, ``jitter``, ``frac`` (1D) or ``glass`` (3D),
        :func:`sphverify.stability.particles.particle_set`; ``n`` per axis; ``jitter`` in spacings; ``seed`` for the jitter, glass and perturbation.
    operator : ``brookshaw``, ``brookshaw-harmonic``, ``renormalised``, ``double-sum`` or
        ``double-adjoint``.
    steps : steps per marched run of the measured limit and of the amplification;
        ``measure=False`` skips the measured limit (NaN).
    stages : RKL2's number of stages (None: its default; other integrators take none).
    dt : optionally, a step (in :math:`\\Delta^2/\\kappa`) whose ``amplification`` over
        ``steps`` steps is returned too (NaN when not given).
    """
    _check(kernel, dim, h_factor, integrator, operator, stages)
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    if dt is not None and not (dt > 0 and np.isfinite(dt)):
        raise ValueError(f"time step must be positive and finite, got {dt!r}")
    pset = particle_set(placement, n, dim, jitter=jitter, seed=seed)
    A, m = operator_matrix(pset, kernel=kernel, h_factor=h_factor, operator=operator)
    common = dict(kernel=kernel, dim=dim, h_factor=h_factor, integrator=integrator,
                  operator=operator)
    measured = (measured_limit(A, m, integrator, steps=steps, seed=seed, rtol=1e-3,
                               stages=stages) if measure else float("nan"))
    return StabilityLimits(
        **common, placement=placement, n=pset.n,
        steps=steps if measure or dt is not None else 0,
        stages=stages,
        continuum=symbol_limit(**common, symbol="continuum", stages=stages),
        lattice=symbol_limit(**common, symbol="lattice", stages=stages),
        eigen=eigen_limit(A, m, integrator, symmetric=operator in SELF_ADJOINT, stages=stages),
        measured=measured, gershgorin=gershgorin_limit(A, integrator, stages),
        amplification=(float("nan") if dt is None else
                       amplification(A, m, integrator, dt, steps=steps, seed=seed,
                                     stages=stages)))
