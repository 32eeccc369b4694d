"""Relative error norms on a method's own points, and the energy budget of a run."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from sphverify.solution import Solution

__all__ = ["relative_errors", "errors_against", "energy_budget_error"]


def relative_errors(values, reference, weights) -> dict[str, float]:
    """Relative L1, L2 (volume-weighted) and Linf errors of ``values`` against ``reference``.

    .. math::

        e_1 = \\frac{\\sum_i V_i |u_i - u^*_i|}{\\sum_i V_i |u^*_i|},\\quad
        e_2 = \\sqrt{\\frac{\\sum_i V_i (u_i - u^*_i)^2}{\\sum_i V_i (u^*_i)^2}},\\quad
        e_\\infty = \\frac{\\max_i |u_i - u^*_i|}{\\max_i |u^*_i|}

    >>> round(relative_errors([1.1, 2.0], [1.0, 2.0], [1.0, 1.0])["linf"], 12)
    0.05
    """
    u = np.asarray(values, dtype=float)
    ref = np.asarray(reference, dtype=float)
    w = np.asarray(weights, dtype=float)
    if not (u.shape == ref.shape == w.shape) or u.ndim != 1:
        raise ValueError(f"values, reference and weights must be 1D of one shape, got "
                         f"{u.shape}, {ref.shape}, {w.shape}")
    for name, arr in (("values", u), ("reference", ref), ("weights", w)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} contain non-finite entries")
    if np.any(w <= 0):
        raise ValueError("weights must be positive")
    scale = np.max(np.abs(ref))
    if scale == 0:
        raise ValueError("the reference is identically zero: relative errors are undefined")
    # Scaled before any square or sum, so that no intermediate overflows where the norm itself
    # does not (T ~ 1e300 squared is inf, and inf/inf NaN): the reference in units of its
    # largest magnitude, the difference in units of the reference's scale and then of its own
    # largest magnitude, the weights in units of the largest. Each norm is homogeneous of
    # degree zero in these scales, so for ordinary inputs the result is the unscaled formula's
    # to rounding.
    with np.errstate(over="ignore", under="ignore", divide="ignore"):
        r = ref / scale
        d = u / scale - r  # inf only when the error itself exceeds the float range
        w = w / np.max(w)
        dmax = float(np.max(np.abs(d)))
        if dmax == 0.0:
            return {"l1": 0.0, "l2": 0.0, "linf": 0.0}
        if not np.isfinite(dmax):  # beyond the float range at some point: all three inf
            return {"l1": np.inf, "l2": np.inf, "linf": np.inf}
        d = d / dmax
        return {
            "l1": float(dmax * (np.sum(w * np.abs(d)) / np.sum(w * np.abs(r)))),
            "l2": float(dmax * np.sqrt(np.sum(w * d * d) / np.sum(w * r * r))),
            "linf": dmax,
        }


def errors_against(solution: Solution, exact=None, reference: Solution | None = None,
                   field: str = "T", inner: float | None = None) -> dict[str, float]:
    """Errors of ``solution`` on its own points against ``exact(x, t)`` or a reference run;
    with ``inner``, also over the points with ``|x| < inner`` alone (keys ``l1_inner``,
    ``l2_inner``, ``linf_inner``, each relative to the reference in that region).

    The reference is interpolated onto the solution's points (never the other way round), so
    the error is measured where the method puts its unknowns. The interpolant is a cubic
    spline (not-a-knot) through the reference's samples, whose error O(h_ref^4) stays far
    below a P2 run's O(h^3) error at a quarter of the reference's resolution; a linear
    interpolant's O(h_ref^2) error would exceed it (and clamping at the ends, O(h_ref)).
    """
    values = solution.fields[field]
    if exact is not None:
        target = np.asarray(exact(solution.x, solution.t), dtype=float)
    elif reference is not None:
        x_ref, index = np.unique(np.asarray(reference.x, dtype=float), return_index=True)
        values_ref = np.asarray(reference.fields[field], dtype=float)[index]
        if x_ref.size >= 4:
            target = CubicSpline(x_ref, values_ref)(solution.x)
        else:
            target = np.interp(solution.x, x_ref, values_ref)
    else:
        raise ValueError("need an exact solution or a reference run")
    errors = relative_errors(values, target, solution.weights)
    if inner is not None:
        within = np.abs(np.asarray(solution.x, dtype=float)) < inner
        if not within.any():
            raise ValueError(f"no point lies within the inner radius {inner!r}")
        region = relative_errors(np.asarray(values)[within], np.asarray(target)[within],
                                 np.asarray(solution.weights)[within])
        errors.update({f"{key}_inner": value for key, value in region.items()})
    return errors


def energy_budget_error(t, energy, luminosity) -> float:
    """:math:`|E(t) - E(0) + \\int_0^t L\\, dt'| / |E(0)|`, the integral by the trapezoidal rule.

    Methods that integrate L with their own stages report their budget themselves; this is the
    generic check for sampled histories.
    """
    t, energy, luminosity = (np.asarray(a, dtype=float) for a in (t, energy, luminosity))
    if not (t.shape == energy.shape == luminosity.shape) or t.ndim != 1 or t.size < 2:
        raise ValueError("t, energy and luminosity must be 1D histories of one length >= 2")
    if energy[0] == 0:
        raise ValueError("E(0) = 0: the relative energy budget is undefined")
    radiated = np.sum(0.5 * (luminosity[1:] + luminosity[:-1]) * np.diff(t))
    return float(abs(energy[-1] - energy[0] + radiated) / abs(energy[0]))
