"""Roache's grid convergence index of a solution functional, row by row (ASME V&V 20-2009;
Roache 1998; Celik et al. 2008).

The GCI is an error band on a *functional* of the solution, not on an error norm: here the
volume-weighted mean of the measured field at the end time,

.. math::

    \\langle T \\rangle = \\frac{\\int T\\, dV}{\\int dV} = \\frac{E(t)}{\\rho c_v V}
    \\quad (\\rho c_v \\text{ constant}),

the thermal energy left in the body per unit heat capacity. Every grid run has it (each
method integrates with its own sample points and the volumes they stand for, the weights of
its L1 and L2 norms), and so has an exact solution (:func:`exact_volume_mean`). A study takes
the three finest resolutions of a sweep when they are refined by one constant ratio
(:func:`gci_row`); where no order can be observed (oscillatory, stalled, diverging) the row
says so in words.

With the order observed on the same three resolutions, Roache's asymptotic-range ratio
:math:`GCI_{23}/(r^p\\, GCI_{12})` is :math:`f_1/f_2` identically (:math:`r^p` is
:math:`(f_3 - f_2)/(f_2 - f_1)`): near 1 whenever the functional changes little, whatever
the order does. A sweep of four or more resolutions says more: the order observed on the
next coarser three (:attr:`GCIRow.coarser_order`) beside the finest three's is the
asymptotic-range check that can fail.

>>> row = gci_row([10, 20, 40], [1.0 + 0.3 / 10**2, 1.0 + 0.3 / 20**2, 1.0 + 0.3 / 40**2],
...               exact=1.0)
>>> round(row.ratio, 12), round(row.study.order, 9), round(row.study.extrapolated, 12)
(2.0, 2.0, 1.0)
>>> round(row.study.asymptotic, 4), round(row.values[0] / row.values[1], 4), row.bounded
(0.9994, 0.9994, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from sphverify.verify.convergence import Richardson, richardson

__all__ = ["FUNCTIONAL", "volume_mean", "exact_volume_mean", "scene_exact_mean", "GCIRow",
           "gci_row", "ROUND_OFF"]

#: the functional's name, as tables print it
FUNCTIONAL = "volume-weighted mean temperature <T> = int T dV / int dV at t_end"

#: differences between resolutions below this fraction of the fine value are round-off (and
#: solver tolerance): no order can be observed from them
ROUND_OFF = 1e-12


def volume_mean(values, weights) -> float:
    """:math:`\\sum_i V_i u_i / \\sum_i V_i`, the volume-weighted mean of ``values`` on points
    standing for the volumes ``weights``.

    >>> volume_mean([1.0, 3.0], [3.0, 1.0])
    1.5
    """
    u = np.asarray(values, dtype=float)
    w = np.asarray(weights, dtype=float)
    if u.shape != w.shape or u.ndim != 1 or u.size == 0:
        raise ValueError(f"values and weights must be 1D of one non-empty shape, got "
                         f"{u.shape}, {w.shape}")
    if not np.all(w > 0):
        raise ValueError("weights must be positive")
    with np.errstate(over="ignore", invalid="ignore"):
        # the weights normalised first: an overflow is then the mean's own, not the sum's
        return float(np.sum((w / np.sum(w)) * u))


def exact_volume_mean(exact, t: float, extent: float, radial: bool) -> float:
    """The volume-weighted mean of ``exact(x, t)`` over ``[0, extent]`` (a slab, or a ball of
    radius ``extent`` when ``radial``), by adaptive Gauss-Kronrod quadrature to 1e-12.

    Adaptive, so that a profile with a kink (the Zel'dovich wave's front, where the
    temperature falls to zero as a fractional power) is integrated to that tolerance too; a
    fixed composite rule converges there only as a fractional power of its interval.
    """
    from scipy.integrate import quad

    if not (extent > 0 and math.isfinite(extent)):
        raise ValueError(f"extent must be positive and finite, got {extent!r}")

    def integrand(x):
        value = float(np.asarray(exact(np.array([x]), t), dtype=float)[0])
        return value * x * x if radial else value

    integral, _ = quad(integrand, 0.0, extent, limit=2000, epsabs=0.0, epsrel=ROUND_OFF)
    volume = extent**3 / 3.0 if radial else extent
    return integral / volume


def scene_exact_mean(scene, t: float | None = None) -> float | None:
    """The exact volume-weighted mean of ``scene``'s measured field at ``t`` (its end time by
    default) over its domain (:attr:`sphverify.scene.Scene.domain`), or None when the scene
    has no closed form."""
    if scene.exact is None:
        return None
    extent, radial = scene.domain
    return exact_volume_mean(scene.exact, scene.t_end if t is None else t, extent, radial)


@dataclass(frozen=True)
class GCIRow:
    """One method's GCI study: the three resolutions used (fine first) and the functional
    on each, their refinement ratio, the Richardson study (None where no order can be
    observed, and then ``status`` says why in words), and the exact (or reference) value of
    the functional when there is one."""

    resolutions: tuple[int, ...]
    values: tuple[float, ...]
    ratio: float | None
    study: Richardson | None
    status: str
    exact: float | None = None
    #: the order observed on the next coarser three resolutions (the 2nd to 4th finest), when
    #: the sweep has them in the same ratio and they show one
    coarser_order: float | None = None

    @property
    def true_error(self) -> float | None:
        """:math:`|f_1 - f^*| / |f^*|`, the fine value's relative error against the exact
        (or reference) value, or None without one."""
        if self.exact is None or not self.values or self.exact == 0:
            return None
        return abs(self.values[0] - self.exact) / abs(self.exact)

    @property
    def bounded(self) -> bool | None:
        """Whether :math:`GCI_{fine}` bounds the fine value's true error (None when either is
        missing)."""
        error = self.true_error
        if error is None or self.study is None:
            return None
        return error <= self.study.gci_fine

    def as_dict(self) -> dict:
        """The row as plain data (the report writes it beside its table)."""
        study = self.study
        padded = list(self.resolutions) + [None] * (3 - len(self.resolutions))
        values = list(self.values) + [None] * (3 - len(self.values))
        return {
            "n_fine": padded[0], "n_medium": padded[1], "n_coarse": padded[2],
            "f_fine": values[0], "f_medium": values[1], "f_coarse": values[2],
            "ratio": self.ratio,
            "order": None if study is None else study.order,
            "extrapolated": None if study is None else study.extrapolated,
            "gci_fine": None if study is None else study.gci_fine,
            "gci_coarse": None if study is None else study.gci_coarse,
            "asymptotic_ratio": None if study is None else study.asymptotic,
            "coarser_order": self.coarser_order,
            "safety": None if study is None else study.safety,
            "exact": self.exact, "true_error": self.true_error, "bounded": self.bounded,
            "status": self.status,
        }


def _constant_ratio(resolutions: Sequence[int]) -> float | None:
    """``N_1/N_2`` when it equals ``N_2/N_3`` (to 1e-9), else None."""
    fine, medium, coarse = (float(n) for n in resolutions)
    r12, r23 = fine / medium, medium / coarse
    return r12 if math.isclose(r12, r23, rel_tol=1e-9) else None


def gci_row(resolutions: Sequence[int], values: Sequence[float | None],
            exact: float | None = None, safety: float = 1.25) -> GCIRow:
    """The GCI study of a functional from a sweep's ``resolutions`` (any order) and its
    ``values`` there, on the three finest; ``exact`` the exact (or reference) value, if any.

    The row carries the numbers when an order can be observed, else ``status`` says in words
    why not: fewer than three resolutions, a ratio that is not constant over the three
    finest, a missing or non-finite value, oscillatory convergence (the differences change
    sign), stalled (no change beyond round-off, :data:`ROUND_OFF`), or diverging (the
    differences grow on refinement: an observed order below zero).
    """
    if len(resolutions) != len(values):
        raise ValueError(f"{len(resolutions)} resolutions for {len(values)} values")
    pairs = sorted(zip(resolutions, values), key=lambda pair: -pair[0])
    if len({n for n, _ in pairs}) != len(pairs):
        raise ValueError(f"resolutions must be distinct, got {list(resolutions)}")
    finest = pairs[:3]
    used = tuple(int(n) for n, _ in finest)
    kept = tuple(v for _, v in finest)
    if len(finest) < 3:
        return GCIRow(used, kept, None, None, f"fewer than three resolutions ({len(pairs)})",
                      exact)
    ratio = _constant_ratio(used)
    if ratio is None:
        return GCIRow(used, kept, None, None,
                      f"ratio not constant ({used[0]}/{used[1]} = {used[0] / used[1]:.3g}, "
                      f"{used[1]}/{used[2]} = {used[1] / used[2]:.3g})", exact)
    if any(v is None or not math.isfinite(v) for v in kept):
        return GCIRow(used, kept, ratio, None, "no finite functional on every run", exact)
    f1, f2, f3 = (float(v) for v in kept)
    scale = max(abs(f1), abs(f2), abs(f3))
    d21, d32 = f2 - f1, f3 - f2
    if scale == 0 or min(abs(d21), abs(d32)) <= ROUND_OFF * scale:
        return GCIRow(used, kept, ratio, None,
                      "stalled: no change between resolutions beyond round-off", exact)
    try:
        study = richardson(f1, f2, f3, ratio, safety)
    except ValueError as err:
        words = ("oscillatory: the differences change sign, no order"
                 if "oscillatory" in str(err) else f"no order: {err}")
        return GCIRow(used, kept, ratio, None, words, exact)
    if study.order <= 0:
        return GCIRow(used, kept, ratio, None,
                      f"diverging: the differences grow on refinement (p = {study.order:.2f})",
                      exact)
    return GCIRow(used, kept, ratio, study, "", exact, _coarser_order(pairs, ratio))


def _coarser_order(pairs, ratio: float) -> float | None:
    """The order observed on the 2nd to 4th finest of ``pairs`` (finest first) when they are
    refined by ``ratio`` too and show one, else None."""
    if len(pairs) < 4:
        return None
    coarser = pairs[1:4]
    if _constant_ratio([n for n, _ in coarser]) is None or not math.isclose(
            coarser[0][0] / coarser[1][0], ratio, rel_tol=1e-9):
        return None
    values = [v for _, v in coarser]
    if any(v is None or not math.isfinite(v) for v in values):
        return None
    f1, f2, f3 = (float(v) for v in values)
    scale = max(abs(f1), abs(f2), abs(f3))
    if scale == 0 or min(abs(f2 - f1), abs(f3 - f2)) <= ROUND_OFF * scale:
        return None
    try:
        return richardson(f1, f2, f3, ratio).order
    except ValueError:
        return None
