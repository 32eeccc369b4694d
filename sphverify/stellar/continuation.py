"""Continuations that carry a solved model to the requested one in bounded steps.

Neither route converges from a cold start for Kramers opacity and steep energy generation, so
each solves a sequence of neighbouring problems, every solve starting from the last:

* :func:`continue_from_eddington` moves the exponents :math:`(a, b, \\lambda, \\nu)` from
  Eddington's standard model (:mod:`sphverify.stellar.eddington`), where the solution is
  exact, to the requested ones;
* :func:`continue_to_photosphere` (shooting route only) moves a zero-surface model to the
  photospheric one of the same star.

A failed step is retried with half the step, and the number of solves is bounded, so a model
with no solution ends in a :class:`~sphverify.stellar.StructureError`, not a hang.
"""

from __future__ import annotations

import math
from typing import Mapping

from sphverify.stellar.eddington import EDDINGTON_EXPONENTS
from sphverify.stellar.star import StructureError
from sphverify.stellar.trial import TrialFailed

__all__ = ["MIN_STEP", "MAX_SOLVES", "PHOTO_START_FACTOR", "along",
           "continue_from_eddington", "continue_to_photosphere"]

MIN_STEP = 1.0 / 256.0  # smallest continuation step before giving up
MAX_SOLVES = 60         # bound on the continuation's solves
PHOTO_START_FACTOR = 1e8  # opacity and sigma factor where the photospheric continuation starts


def along(params: Mapping[str, float], fraction: float) -> dict[str, float]:
    """Parameters a fraction of the way from the Eddington exponents to the target ones."""
    step = dict(params)
    for key, start in EDDINGTON_EXPONENTS.items():
        step[key] = start + fraction * (params[key] - start)
    return step


def continue_from_eddington(params, solve_step, state0, what):
    """Natural-parameter continuation from the Eddington model to ``params``.

    Parameters
    ----------
    params : mapping
        The requested parameters.
    solve_step : callable
        ``solve_step(step_params, state, previous, dt, final) -> state``; ``previous`` is
        ``(state, fraction)`` of the solve before ``state`` (None at first), ``dt`` the step
        in the fraction, ``final`` True only for the last solve at ``params``. It raises
        :class:`~sphverify.stellar.trial.TrialFailed` when it does not converge; the step is
        then halved, down to :data:`MIN_STEP`.
    state0 : object
        The solved Eddington model in ``solve_step``'s form.
    what : str
        The route's name, for the error message.

    Returns
    -------
    object
        The state ``solve_step`` returned at ``params``.

    Raises
    ------
    StructureError
        When the step falls below :data:`MIN_STEP`, the solves exceed :data:`MAX_SOLVES`, or
        the final solve does not converge.
    """
    fraction, step, state, previous, solves = 0.0, 0.25, state0, None, 0
    while fraction < 1.0:
        target = min(1.0, fraction + step)
        solves += 1
        if solves > MAX_SOLVES:
            break
        try:
            new = solve_step(along(params, target), state, previous, target - fraction, False)
        except TrialFailed:
            step *= 0.5
            if step < MIN_STEP:
                break
            continue
        previous, state, fraction = (state, fraction), new, target
        step = min(2.0 * step, 0.5)
    if fraction < 1.0:
        raise StructureError(
            f"radiative star: the {what} route found no solution for "
            f"{ {k: params[k] for k in sorted(params)} } (continuation from the Eddington "
            f"model stalled at {fraction:.3f} of the way to the requested exponents)")
    try:
        return solve_step(params, state, None, 0.0, True)
    except TrialFailed as err:
        raise StructureError(
            f"radiative star: the {what} route reached the requested exponents but did not "
            f"converge at the requested tolerance ({err})") from None


def continue_to_photosphere(params, solve_step, state, what):
    """Continuation from the zero-surface model to the photospheric one.

    Multiplying :math:`\\kappa_0` and :math:`\\sigma` by one factor :math:`f` leaves the
    zero-surface model unchanged (it depends on :math:`\\varepsilon_0\\kappa_0/\\sigma` only)
    while the photosphere moves towards it (:math:`T_{eff} \\propto f^{-1/4}`,
    :math:`P_{ph} \\propto 1/\\kappa`): a very opaque star has a near-zero surface. So the
    photospheric model is solved directly when that converges, else first at
    :data:`PHOTO_START_FACTOR`, then :math:`f` is lowered geometrically to 1, each solve
    starting from the last; a failed step is retried with half the logarithmic step, and the
    number of solves is bounded.

    Parameters
    ----------
    params : mapping
        The requested parameters.
    solve_step : callable
        ``solve_step(step_params, state, final) -> state`` for the photospheric surface,
        raising :class:`~sphverify.stellar.trial.TrialFailed` when it does not converge.
    state : object
        The solved zero-surface model of ``params``.
    what : str
        The route's name, for the error message.

    Raises
    ------
    StructureError
        When the continuation stalls or the final solve does not converge.
    """
    try:
        # an already opaque star is close enough to its zero-surface model for one solve
        return solve_step(params, solve_step(params, state, False), True)
    except TrialFailed:
        pass
    log_f, log_step, solves = math.log(PHOTO_START_FACTOR), math.log(10.0), 0
    first = True
    while True:
        # the first solve is at the start factor itself, the later ones step down towards 1
        target = log_f if first else max(0.0, log_f - log_step)
        scaled = dict(params, kappa0=params["kappa0"] * math.exp(target),
                      sigma=params["sigma"] * math.exp(target))
        solves += 1
        if solves > MAX_SOLVES:
            break
        try:
            state = solve_step(scaled, state, False)
        except TrialFailed:
            if first:
                break
            log_step *= 0.5
            if log_step < math.log(10.0) / 64.0:
                break
            continue
        if target == 0.0:
            try:
                return solve_step(params, state, True)
            except TrialFailed as err:
                raise StructureError(
                    f"radiative star: the {what} route reached the photospheric model but did "
                    f"not converge at the requested tolerance ({err})") from None
        first, log_f, log_step = False, target, min(2.0 * log_step, math.log(100.0))
    raise StructureError(
        f"radiative star: the {what} route found no photospheric model (continuation from "
        f"the zero-surface model stalled at kappa0 and sigma times {math.exp(log_f):.3g}; "
        f"a photosphere needs an optically thick star: raise kappa0 and sigma together)")
