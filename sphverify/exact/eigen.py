"""Eigen-series solutions of linear heat conduction with a Robin (Newton-cooling) boundary.

A slab :math:`0 \\le x \\le L` insulated at :math:`x = 0`, or a sphere :math:`0 \\le r \\le R`,
initially at :math:`T_0`, loses heat through :math:`-k\\,\\partial T/\\partial n = H (T - T_{ext})`.
With :math:`\\theta = (T - T_{ext})/(T_0 - T_{ext})`, Biot number :math:`Bi = H \\ell / k`
(:math:`\\ell = L` or :math:`R`) and Fourier number :math:`Fo = \\alpha t/\\ell^2`,
:math:`\\alpha = k/(\\rho c_v)` (Carslaw & Jaeger, *Conduction of Heat in Solids*, 2nd ed.,
sections 3.11 and 9.4; Incropera & DeWitt, *Fundamentals of Heat and Mass Transfer*, 5.5-5.6):

.. math::

    \\text{slab:}\\quad \\theta = \\sum_n \\frac{4 \\sin\\lambda_n}{2\\lambda_n + \\sin 2\\lambda_n}
        \\cos(\\lambda_n x/L)\\, e^{-\\lambda_n^2 Fo}, \\qquad \\lambda_n \\tan\\lambda_n = Bi,

    \\text{sphere:}\\quad \\theta = \\sum_n
        \\frac{4 (\\sin\\lambda_n - \\lambda_n\\cos\\lambda_n)}{2\\lambda_n - \\sin 2\\lambda_n}
        \\frac{\\sin(\\lambda_n r/R)}{\\lambda_n r/R}\\, e^{-\\lambda_n^2 Fo},
        \\qquad 1 - \\lambda_n \\cot\\lambda_n = Bi.

Each root is bracketed in its own interval, where the characteristic function is monotone, and
found by :func:`scipy.optimize.brentq`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

__all__ = ["slab_eigenvalues", "sphere_eigenvalues", "slab_robin", "sphere_robin",
           "terms_needed", "check_terms", "MAX_TERMS"]

_XTOL = 1e-15
#: below this Biot number the first root is its two-term series (relative error O(Bi^2), below
#: round-off), where bisection from the bracket would need ~log2(1/sqrt(Bi)) steps and the
#: characteristic function underflows
_SMALL_BI = 1e-8


def _root(f, lo, hi, xtol=_XTOL):
    return brentq(f, lo, hi, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=200)


def slab_eigenvalues(Bi: float, n_terms: int) -> np.ndarray:
    """The first ``n_terms`` positive roots of :math:`\\lambda \\tan\\lambda = Bi`.

    Root :math:`n` (from 1) lies in :math:`((n-1)\\pi, (n-1)\\pi + \\pi/2)` where
    :math:`\\lambda\\tan\\lambda` rises monotonically from 0 to :math:`+\\infty`; the function
    :math:`\\lambda \\sin\\lambda - Bi \\cos\\lambda` has the same roots and no poles. For
    :math:`Bi > 1` the root is found as its distance :math:`\\epsilon` below the Dirichlet
    root :math:`\\lambda_D = (n - 1/2)\\pi`, a root of :math:`(\\lambda_D - \\epsilon)\\cos\\epsilon
    - Bi \\sin\\epsilon` on :math:`(0, \\pi/2)`, which keeps its signs for any Bi (at
    :math:`Bi = 10^{300}` the first form's ends share a sign: :math:`\\cos` of the float
    nearest :math:`\\pi/2` is 6e-17); as :math:`Bi \\to \\infty`,
    :math:`\\epsilon \\to \\lambda_D/Bi`. The first root, :math:`\\sqrt{Bi}` for small Bi,
    is found to a relative tolerance (below :data:`_SMALL_BI` it is
    :math:`\\sqrt{Bi}(1 - Bi/6)`).
    """
    if not (Bi > 0) or not math.isfinite(Bi):
        raise ValueError(f"Biot number must be positive and finite, got {Bi!r}")
    roots = np.empty(n_terms)
    for n in range(n_terms):
        if Bi > 1.0:
            top = (n + 0.5) * math.pi

            def below(eps, top=top):
                return (top - eps) * math.cos(eps) - Bi * math.sin(eps)

            roots[n] = top - _root(below, 0.0, 0.5 * math.pi, xtol=1e-300)
        else:
            def f(lam):
                return lam * math.sin(lam) - Bi * math.cos(lam)

            if n == 0 and Bi < _SMALL_BI:  # lam^2 + lam^4/3 = Bi: O(Bi^2) relative
                roots[n] = math.sqrt(Bi) * (1.0 - Bi / 6.0)
                continue
            xtol = _XTOL * min(1.0, math.sqrt(Bi)) if n == 0 else _XTOL
            roots[n] = _root(f, n * math.pi, n * math.pi + 0.5 * math.pi, xtol)
    return roots


def sphere_eigenvalues(Bi: float, n_terms: int) -> np.ndarray:
    """The first ``n_terms`` positive roots of :math:`1 - \\lambda\\cot\\lambda = Bi`.

    :math:`\\lambda\\cot\\lambda` decreases monotonically on each :math:`((n-1)\\pi, n\\pi)`,
    so there is one root per interval; :math:`(1 - Bi)\\sin\\lambda - \\lambda\\cos\\lambda`
    has the same roots without poles. The trivial root 0 is excluded by starting the first
    bracket just above it (the function behaves as :math:`-Bi\\,\\lambda` there). For
    :math:`Bi > 1` the root is found as its distance :math:`\\epsilon` below the Dirichlet
    root :math:`\\lambda_D = n\\pi`, a root of :math:`(1 - Bi)\\sin\\epsilon + (\\lambda_D -
    \\epsilon)\\cos\\epsilon` (positive at 0, negative at the bracket's lower end), robust for
    any Bi; :math:`\\epsilon \\to \\lambda_D/Bi` as :math:`Bi \\to \\infty`. Below
    :data:`_SMALL_BI` the first root is :math:`\\sqrt{3 Bi}(1 - Bi/10)`.
    """
    if not (Bi > 0) or not math.isfinite(Bi):
        raise ValueError(f"Biot number must be positive and finite, got {Bi!r}")

    def g(lam):
        return (1.0 - Bi) * math.sin(lam) - lam * math.cos(lam)

    roots = np.empty(n_terms)
    for n in range(n_terms):
        lo = n * math.pi if n else 1e-8 * min(1.0, math.sqrt(Bi))
        hi = (n + 1) * math.pi
        if Bi > 1.0:
            def below(eps, top=hi):
                return (1.0 - Bi) * math.sin(eps) + (top - eps) * math.cos(eps)

            roots[n] = hi - _root(below, 0.0, hi - lo, xtol=1e-300)
        else:
            if n == 0 and Bi < _SMALL_BI:  # lam^2/3 + lam^4/45 = Bi: O(Bi^2) relative
                roots[n] = math.sqrt(3.0 * Bi) * (1.0 - Bi / 10.0)
                continue
            xtol = _XTOL * min(1.0, math.sqrt(Bi)) if n == 0 else _XTOL
            roots[n] = _root(g, lo, hi, xtol)
    return roots


def _x_minus_sin(x: np.ndarray) -> np.ndarray:
    """:math:`x - \\sin x` without cancellation: its Taylor series below 0.1 (to
    :math:`x^{13}`, the next term below 1e-24 of the first)."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 0.1
    xs = x[small]
    series = np.zeros_like(xs)
    term = xs**3 / 6.0
    for j in range(6):
        series += term
        term = -term * xs * xs / ((2 * j + 4) * (2 * j + 5))
    out = x - np.sin(x)
    out[small] = series
    return out


def terms_needed(fourier: float, tol: float = 1e-13) -> int:
    """Number of terms so that the first neglected mode, with :math:`\\lambda_n > (n-1)\\pi`
    and coefficient below 2 in magnitude, is below ``tol``: :math:`(N\\pi)^2 Fo > \\ln(2/tol)`."""
    if not (fourier > 0):
        raise ValueError(f"the series needs a positive Fourier number, got {fourier!r}")
    n = math.ceil(math.sqrt(math.log(2.0 / tol) / fourier) / math.pi) + 2
    return max(n, 8)


#: the most terms the series is summed to (its roots found one by one by brentq: 1e5 take
#: 2.2 s for the slab and 3.6 s for the sphere, measured); the series needs more below a
#: Fourier number of about 3e-10 (k = 1e-12 asks 3.9e6 terms, k = 1e-20 asks 4e10 with a
#: 293 GiB table of modes), refused before any root is sought
MAX_TERMS = 100_000
#: modes evaluated at once (points x terms), so that many points cost time, not memory
_BLOCK = 1 << 22


def check_terms(fourier: float, k: float, t: float, rho: float, c_v: float, length: float,
                name: str = "L") -> int:
    """:func:`terms_needed` at this Fourier number :math:`k t/(\\rho c_v \\ell^2)`, or one
    line refusing more than :data:`MAX_TERMS`, naming the parameters and the smallest k
    that the budget allows."""
    if not (fourier > 0 and math.isfinite(fourier)):
        raise ValueError(f"the exact series needs a positive finite Fourier number "
                         f"k t/(rho c_v {name}^2), got {fourier!r} (k = {k!r}, t = {t!r})")
    n_terms = terms_needed(fourier)
    if n_terms > MAX_TERMS:
        smallest = fourier * (n_terms / MAX_TERMS) ** 2
        raise ValueError(f"the exact series needs {n_terms:.3g} terms at Fourier number "
                         f"k t/(rho c_v {name}^2) = {fourier:.3g} (k = {k:g}, t = {t:g}, rho = "
                         f"{rho:g}, c_v = {c_v:g}, {name} = {length:g}), above its budget of "
                         f"{MAX_TERMS:g}: the Fourier number must be at least about {smallest:.2g} (k >= "
                         f"{k * smallest / fourier:.2g} here)")
    return n_terms


def _theta(kind: str, s: np.ndarray, Bi: float, fourier: float) -> np.ndarray:
    n_terms = terms_needed(fourier)
    if kind == "slab":
        lam = slab_eigenvalues(Bi, n_terms)
        coef = 4.0 * np.sin(lam) / (2.0 * lam + np.sin(2.0 * lam))
    else:
        lam = sphere_eigenvalues(Bi, n_terms)
        if Bi <= 1.0:  # sin - lam cos = Bi sin at a root: no cancellation for small lam
            with np.errstate(invalid="ignore", divide="ignore"):
                coef = 4.0 * Bi * np.sin(lam) / _x_minus_sin(2.0 * lam)
            tiny = lam < 1e-5  # its limit 1 + lam^2/10 + O(lam^4), where x - sin x underflows
            coef[tiny] = 1.0 + lam[tiny] ** 2 / 10.0
        else:  # lam > pi/2: no cancellation; Bi sin would lose sin's digits near the n pi
            coef = 4.0 * (np.sin(lam) - lam * np.cos(lam)) / (2.0 * lam - np.sin(2.0 * lam))
    # exp underflows harmlessly to zero far down the series; clip the exponent to avoid it
    weights = coef * np.exp(-np.minimum(lam**2 * fourier, 700.0))
    s = np.asarray(s, dtype=float)
    out = np.empty(s.shape)
    flat, result = s.ravel(), out.ravel()
    rows = max(1, _BLOCK // n_terms)
    for start in range(0, len(flat), rows):
        arg = np.outer(flat[start:start + rows], lam)
        # the slab's cos, the sphere's sin(z)/z with its limit 1 at the centre
        modes = np.cos(arg) if kind == "slab" else np.sinc(arg / np.pi)
        result[start:start + rows] = modes @ weights
    return out


def slab_robin(x, t: float, L: float, k: float, rho: float, c_v: float, H: float,
               T0: float, T_ext: float) -> np.ndarray:
    """Temperature of the Robin-cooled slab at positions ``x`` and time ``t`` (see module)."""
    x = np.asarray(x, dtype=float)
    if t == 0 or H == 0:
        return np.full_like(x, T0)
    fourier = k * t / (rho * c_v * L**2)
    check_terms(fourier, k, t, rho, c_v, L, "L")
    return T_ext + (T0 - T_ext) * _theta("slab", x / L, H * L / k, fourier)


def sphere_robin(r, t: float, R: float, k: float, rho: float, c_v: float, H: float,
                 T0: float, T_ext: float) -> np.ndarray:
    """Temperature of the Robin-cooled sphere at radii ``r`` and time ``t`` (see module)."""
    r = np.asarray(r, dtype=float)
    if t == 0 or H == 0:
        return np.full_like(r, T0)
    fourier = k * t / (rho * c_v * R**2)
    check_terms(fourier, k, t, rho, c_v, R, "R")
    return T_ext + (T0 - T_ext) * _theta("sphere", r / R, H * R / k, fourier)
