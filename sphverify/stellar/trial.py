"""Trial integrations of the structure equations, each with a bounded cost.

Both routes try many parameter values that have no physical solution (a wrong central
pressure, an eigenvalue far from the root). Such a trial must end quickly in
:class:`TrialFailed`, which the root finder or the continuation handles, rather than in an
overflow, a hang or a silent NaN.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from sphverify.stellar.structure import StarLaws, structure_rhs

__all__ = ["TrialFailed", "BudgetedRhs", "integrate", "MAX_RHS", "MAX_REJECTIONS"]

MAX_RHS = 200_000     # bound on right-hand-side calls in one trial integration
MAX_REJECTIONS = 100  # bound on steps rejected for leaving the representable range


class TrialFailed(Exception):
    """A trial integration left the physical range or exceeded its budget."""


class BudgetedRhs:
    """Right-hand side with a bound on its calls and on the range of its log variables.

    Parameters
    ----------
    laws : StarLaws
        The material laws of the trial.
    """

    def __init__(self, laws: StarLaws):
        self.laws = laws
        self.calls = 0
        self.rejections = 0

    def __call__(self, r, y):
        self.calls += 1
        if self.calls > MAX_RHS:
            raise TrialFailed("right-hand-side budget exhausted")
        # exp() of a log variable beyond +-700 would overflow. Such a value is usually an
        # intermediate stage of a step too long for the stiff inward leg (envelope
        # perturbations decay as depth^-(2 n_e + 2)): a huge finite rate makes DOP853's error
        # estimate reject the step and shorten it, where ending the trial would stall
        if not (abs(y[1]) < 700.0 and abs(y[3]) < 700.0):
            if self.rejections < MAX_REJECTIONS:
                self.rejections += 1
                return np.full(4, 1e100)
            raise TrialFailed("pressure or temperature left the representable range")
        return structure_rhs(r, y, self.laws)


def integrate(laws: StarLaws, y0, span, rtol: float, dense: bool):
    """Integrate :math:`y = (m, \\ln P, L, \\ln T)` over ``span`` with DOP853.

    Parameters
    ----------
    laws : StarLaws
    y0 : array_like
        State at ``span[0]``.
    span : tuple of float
        Start and end radius (either direction).
    rtol : float
        Relative tolerance; the absolute one is ``rtol * 1e-6``.
    dense : bool
        Whether to keep the dense output.

    Returns
    -------
    sol, calls
        The ``solve_ivp`` result and the number of right-hand-side calls.

    Raises
    ------
    TrialFailed
        On a floating-point error, an exhausted budget or a failed integration.
    """
    rhs = BudgetedRhs(laws)
    with np.errstate(all="raise"):
        try:
            sol = solve_ivp(rhs, span, y0, method="DOP853", rtol=rtol, atol=rtol * 1e-6,
                            dense_output=dense)
        except FloatingPointError as err:
            raise TrialFailed(str(err)) from None
    if sol.status != 0:
        raise TrialFailed(sol.message)
    return sol, rhs.calls
