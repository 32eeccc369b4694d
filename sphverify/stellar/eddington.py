"""Eddington's standard model: the exact radiative star both routes start from.

For constant opacity and energy generation the n = 3 polytrope solves the four structure
equations exactly (Eddington 1926, "The Internal Constitution of the Stars", chapter VI), with
or without radiation pressure. Its unknowns :math:`\\ln(P_c, T_c, L_s, \\varepsilon_0)` are the
starting point of the continuation to the requested exponents
(:mod:`sphverify.stellar.continuation`).
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from sphverify.stellar.lane_emden import lane_emden
from sphverify.stellar.star import StructureError

__all__ = ["EDDINGTON_EXPONENTS", "eddington_model", "eddington_beta"]

#: exponents (a, b, lam, nu) for which the n = 3 polytrope is an exact radiative model
EDDINGTON_EXPONENTS = {"a": 0.0, "b": 0.0, "lam": 0.0, "nu": 0.0}


def eddington_model(params: Mapping[str, float]) -> np.ndarray:
    """Exact solution ln(P_c, T_c, L_s, eps0) for constant opacity and energy generation.

    With :math:`\\kappa = \\kappa_0` and :math:`\\varepsilon = \\varepsilon_0`,
    :math:`L = \\varepsilon_0 m` and :math:`\\nabla_{rad} = 3\\kappa_0\\varepsilon_0 P/(64\\pi
    \\sigma G T^4)`; the n = 3 polytrope has :math:`P/T^4` constant, so it solves the radiative
    equations exactly when :math:`\\varepsilon_0 = 16\\pi\\sigma G T_c^4/(3\\kappa_0 P_c)`
    (:math:`\\nabla_{rad} = 1/4 = 1/(n+1)`; Eddington's standard model, Eddington 1926,
    "The Internal Constitution of the Stars", chapter VI). With radiation pressure the
    pressure is unchanged, the gas carries the fraction :math:`\\beta` of it everywhere
    (:func:`eddington_beta`) and :math:`T = \\beta T_{gas}`; then
    :math:`\\varepsilon_0 = 16\\pi\\sigma G(1 - \\beta)/(a_{rad}\\kappa_0)`, the same formula.
    The continuation of both routes starts here.

    Parameters
    ----------
    params : mapping
        The star's parameters (``M, R, mu, G, gas_constant, sigma, kappa0, a_rad``; the
        exponents are ignored).

    Returns
    -------
    ndarray
        :math:`\\ln(P_c, T_c, L_s, \\varepsilon_0)`.

    Examples
    --------
    The n = 3 polytrope's central pressure is
    :math:`GM^2/(4\\pi(n+1)\\theta'(\\xi_1)^2R^4) = 11.05\\,GM^2/R^4` (Chandrasekhar 1939,
    chapter IV), and :math:`L_s = \\varepsilon_0 M`:

    >>> z = eddington_model({"M": 1.0, "R": 1.0, "mu": 1.0, "G": 1.0, "gas_constant": 1.0,
    ...                      "sigma": 1.0, "kappa0": 1.0, "a_rad": 0.0})
    >>> round(float(np.exp(z[0])), 2), bool(z[2] == z[3])
    (11.05, True)
    """
    star = lane_emden(3.0).star(params["M"], params["R"], params["mu"], params["G"],
                                params["gas_constant"])
    c = params["a_rad"] * star.T_c**4 / (3.0 * star.P_c)
    T_c = eddington_beta(c) * star.T_c
    eps0 = 16.0 * math.pi * params["sigma"] * params["G"] * T_c**4 / (
        3.0 * params["kappa0"] * star.P_c)
    return np.log([star.P_c, T_c, eps0 * params["M"], eps0])


def eddington_beta(c: float) -> float:
    """Gas-pressure fraction :math:`\\beta` of Eddington's standard model (n = 3 polytrope).

    Eddington's quartic (Eddington 1926, section 84; Kippenhahn et al. 2012, chapter 19;
    Hansen & Kawaler 1994, chapter 7), :math:`1 - \\beta = c\\beta^4`: the n = 3 polytrope
    has :math:`P_{rad}/P = a_{rad}T^4/(3P) = c\\beta^4` with
    :math:`c = a_{rad}T_{c,gas}^4/(3P_c)` from its pure-gas central temperature, i.e.

    .. math:: c = \\frac{\\pi a_{rad} G^3 M^2 \\mu^4}{48\\,\\omega_3^2\\mathcal{R}^4},
              \\qquad \\omega_3 = -\\xi_1^2\\theta'(\\xi_1) = 2.01824,

    (in solar units :math:`c = 0.003 (M/M_\\odot)^2\\mu^4`). Newton's method from
    :math:`\\beta = 1` decreases monotonically to the unique root in (0, 1] (the quartic is
    concave there).

    Parameters
    ----------
    c : float
        :math:`a_{rad}T_{c,gas}^4/(3P_c)`, at least 0.

    Returns
    -------
    float
        :math:`\\beta` in (0, 1].

    Raises
    ------
    StructureError
        If Newton's method has not converged after 100 steps.

    Examples
    --------
    >>> eddington_beta(0.0)
    1.0
    >>> round(eddington_beta(1.0), 6)
    0.724492
    """
    beta = 1.0
    for _ in range(100):
        step = (1.0 - beta - c * beta**4) / (1.0 + 4.0 * c * beta**3)
        beta += step
        if abs(step) <= 1e-16:
            return beta
    raise StructureError(f"radiative star: Eddington's quartic did not converge (c={c!r})")
