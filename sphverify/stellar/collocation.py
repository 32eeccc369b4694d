"""The collocation route: ``scipy.integrate.solve_bvp`` on the whole interior at once.

Fourth-order collocation with mesh refinement on :math:`[r_0, (1 - 3\\times 10^{-3})R]`, with
the unknowns :math:`\\ln(P_c, T_c, L_s, \\varepsilon_0)` as parameters and the central series
and the envelope solution as boundary conditions, continued from Eddington's standard model
(:mod:`sphverify.stellar.continuation`). The envelope depth differs from the shooting route's
on purpose, so the two routes share only the boundary expansions.

The photospheric surface is not offered: on :math:`[r_0, R]` the mesh refinement exhausted
``max_nodes`` along the continuation from the zero-surface model.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from scipy.integrate import solve_bvp

from sphverify.stellar.boundary import R_CENTRE, envelope_state
from sphverify.stellar.continuation import continue_from_eddington
from sphverify.stellar.eddington import eddington_model
from sphverify.stellar.lane_emden import lane_emden
from sphverify.stellar.star import star_laws
from sphverify.stellar.structure import central_expansion, structure_rhs
from sphverify.stellar.trial import TrialFailed

__all__ = ["DEPTH_BVP", "solve_collocation"]

DEPTH_BVP = 3.0e-3    # envelope depth of the collocation route (a different one on purpose)


def solve_collocation(params: Mapping[str, float], rtol: float, surface: str = "zero"):
    """Solve the radiative star by collocation.

    Parameters
    ----------
    params : mapping
        Validated parameters (:data:`~sphverify.stellar.DEFAULT_STAR`'s keys).
    rtol : float
        Tolerance of the collocation residual and of the boundary conditions.
    surface : {"zero"}
        Accepted for a signature shared with the shooting route; always ``"zero"``
        (:func:`~sphverify.stellar.radiative.solve_radiative_star` refuses the photosphere
        here).

    Returns
    -------
    z, laws, pieces, nfev
        ln(P_c, T_c, L_s, eps0), the laws with the eigenvalue, the one
        ``(r_0, r_s, dense)`` piece of the solution and the nodes times iterations.
    """
    R, M = params["R"], params["M"]
    r0, r_s = R_CENTRE * R, (1.0 - DEPTH_BVP) * R
    z0 = eddington_model(params)
    # initial mesh and profile: the Eddington model, exact at the start of the continuation,
    # denser towards the surface where ln P and ln T steepen as ln(R - r)
    s = np.linspace(0.0, 1.0, 300)
    r = r0 + (r_s - r0) * (1.0 - (1.0 - s) ** 2)
    star = lane_emden(3.0).star(M, R, params["mu"], params["G"], params["gas_constant"])
    m_r = star.m(r)
    beta = math.exp(z0[1]) / star.T_c
    y = np.vstack([m_r, np.log(star.P(r)), math.exp(z0[3]) * m_r, np.log(beta * star.T(r))])
    nodes = [0]

    def step(step_params, state, previous, dt, final):
        x, yv, p = state[:3]

        def fun(xx, yy, pp):
            return structure_rhs(xx, yy, star_laws(step_params, math.exp(pp[3])))

        def bc(ya, yb, pp):
            laws = star_laws(step_params, math.exp(pp[3]))
            centre = central_expansion(r0, math.exp(pp[0]), math.exp(pp[1]), laws)
            outer = envelope_state(r_s, pp, step_params, laws)
            # m and L scaled by their surface values so that all four conditions weigh alike
            scale = np.array([M, 1.0, math.exp(pp[2]), 1.0])
            return np.concatenate([(ya - centre) / scale, (yb - outer) / scale])

        # the path needs only loose solves; solve_bvp's mesh grows with the tolerance
        tol = rtol if final else max(rtol, 1e-6)
        with np.errstate(all="raise"):
            try:
                sol = solve_bvp(fun, bc, x, yv, p=p, tol=tol, bc_tol=tol, max_nodes=50_000)
            except (FloatingPointError, OverflowError, ZeroDivisionError, ValueError) as err:
                raise TrialFailed(str(err)) from None
        if sol.status != 0:
            raise TrialFailed(sol.message)
        nodes[0] += sol.x.size * sol.niter
        return sol.x, sol.y, sol.p, sol

    state = continue_from_eddington(params, step, (r, y, z0), "bvp")
    sol = state[3]
    laws = star_laws(params, math.exp(sol.p[3]))
    return sol.p, laws, ((r0, r_s, sol.sol),), nodes[0]
