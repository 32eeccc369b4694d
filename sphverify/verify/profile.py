"""A radial profile against its reference: the radiating star's figures of merit, in one place.

For each field f (T, rho) and each particle the relative error
:math:`e_i = f_i/f_\\mathrm{ref}(r_i) - 1` (a particle where the reference vanishes, at or
beyond its radius R, counts as infinitely wrong, never NaN); per bin of width
:data:`PROFILE_BIN` R from the centre, the median of :math:`|e_i|`; *within 5 %*, the
fraction of R from the centre out to the inner edge of the first bin whose median exceeds
:data:`PROFILE_THRESHOLD` (an empty bin inside the outermost particle is passed over: it holds
no estimate; an empty bin beyond it ends the region, the star has ended there); the longest
run of bins within 5 % wherever it lies; the inner-half relative L2 error, volume-weighted;
the per-particle rms relative error :math:`\\sqrt{\\langle e_i^2\\rangle}` inside each of
:data:`RMS_RADII` (0.3 R and R/2, the regions of the balanced star's targets: 1.5 % and 2 %),
every particle counting once whatever its volume.

The SPH star method (:mod:`sphverify.methods.star`) and the report's star section
(:mod:`sphverify.report.star`) both call these.

>>> medians = [0.01, float("nan"), 0.02, 0.09]
>>> [round(v, 12) for v in within_fraction(medians, r_max=0.2, radius=1.0)]
[0.15, 0.09]
"""

from __future__ import annotations

import math

import numpy as np

from sphverify.verify.norms import relative_errors

__all__ = ["PROFILE_BIN", "PROFILE_THRESHOLD", "relative_profile_error", "bin_medians",
           "within_fraction", "best_band", "inner_l2", "RMS_RADII", "inner_rms",
           "profile_figures"]

#: width of the radial bins, in units of the reference radius
PROFILE_BIN = 0.05
#: a bin departs from the reference profile when its median relative error exceeds this
PROFILE_THRESHOLD = 0.05
#: the per-particle rms relative error is taken inside these fractions of the reference radius
#: (the balanced star's targets: <= 1.5 % inside 0.3 R, <= 2 % inside R/2)
RMS_RADII = (0.3, 0.5)


def relative_profile_error(values, reference) -> np.ndarray:
    """|f/f_ref - 1| per particle; infinite where the reference vanishes (see module)."""
    values, reference = np.asarray(values, dtype=float), np.asarray(reference, dtype=float)
    out = np.full(values.shape, np.inf)
    inside = reference > 0
    out[inside] = np.abs(values[inside] / reference[inside] - 1.0)
    return out


def bin_medians(r, values, reference, radius: float, width: float = PROFILE_BIN) -> np.ndarray:
    """Median |relative error| per bin [k, k+1) * width * radius, k = 0 .. 1/width - 1
    (NaN for a bin that holds no particle)."""
    if not radius > 0 or not 0 < width <= 1:
        raise ValueError(f"bins need radius > 0 and width in (0, 1], got radius={radius!r}, "
                         f"width={width!r}")
    r = np.asarray(r, dtype=float)
    error = relative_profile_error(values, reference)
    count = int(round(1.0 / width))
    index = np.floor(r / (width * radius)).astype(int)
    return np.array([float(np.median(error[index == k])) if np.any(index == k) else math.nan
                     for k in range(count)])


def within_fraction(medians, r_max: float, radius: float, width: float = PROFILE_BIN,
                    limit: float = PROFILE_THRESHOLD) -> tuple[float, float]:
    """The fraction of ``radius`` from the centre out to the inner edge of the first bin whose
    median exceeds ``limit``, and that bin's median (NaN if it is empty or no bin fails).

    An empty bin inside the outermost particle ``r_max`` is passed over; an empty bin beyond
    it ends the region (the star has ended)."""
    for k, median in enumerate(medians):
        edge = k * width
        if math.isnan(median):
            if edge * radius >= r_max:
                return edge, math.nan
            continue
        if median > limit:
            return edge, float(median)
    return len(medians) * width, math.nan


def best_band(medians, width: float = PROFILE_BIN,
              limit: float = PROFILE_THRESHOLD) -> tuple[float, float] | None:
    """The longest run of consecutive bins within ``limit`` (empty bins break it), as
    (inner, outer) fractions of the radius; the innermost of equal runs; None if none."""
    best, start = None, None
    for k, median in enumerate(list(medians) + [math.inf]):
        ok = not math.isnan(median) and median <= limit
        if ok and start is None:
            start = k
        elif not ok and start is not None:
            if best is None or k - start > best[1] - best[0]:
                best = (start, k)
            start = None
    return None if best is None else (best[0] * width, best[1] * width)


def inner_l2(r, values, reference, weights, radius: float) -> float:
    """Volume-weighted relative L2 error over r < radius/2
    (:func:`~sphverify.verify.norms.relative_errors` on those particles)."""
    r, w = np.asarray(r, dtype=float), np.asarray(weights, dtype=float)
    inner = r < 0.5 * radius
    if not np.any(inner):
        raise ValueError(f"no particle inside half the radius {radius!r}: cannot measure the "
                         "inner-half error")
    return relative_errors(np.asarray(values, dtype=float)[inner],
                           np.asarray(reference, dtype=float)[inner], w[inner])["l2"]


def inner_rms(r, values, reference, radius: float, fraction: float) -> float:
    r"""Per-particle rms relative error over the particles with r < ``fraction`` x ``radius``,
    :math:`\sqrt{\frac1{N_\mathrm{in}}\sum_{r_i < fR} (f_i/f_\mathrm{ref}(r_i) - 1)^2}`, each
    particle counting once (unweighted, unlike :func:`inner_l2`; infinite if a reference
    vanishes in the region, :func:`relative_profile_error`).

    >>> round(inner_rms([0.1, 0.2, 0.9], [1.02, 0.98, 5.0], [1.0, 1.0, 1.0], 1.0, 0.3), 12)
    0.02
    """
    if not 0 < fraction <= 1:
        raise ValueError(f"fraction must be in (0, 1], got {fraction!r}")
    r = np.asarray(r, dtype=float)
    inner = r < fraction * radius
    if not np.any(inner):
        raise ValueError(f"no particle inside {fraction:g} of the radius {radius!r}: cannot "
                         "measure the rms error there")
    error = relative_profile_error(np.asarray(values, dtype=float)[inner],
                                   np.asarray(reference, dtype=float)[inner])
    return float(np.sqrt(np.mean(error**2)))


def profile_figures(r, fields, references, weights, radius: float) -> dict:
    """Per field of ``fields`` (name -> values at radii ``r``, against ``references`` of the
    same names): the bin medians, the fraction within 5 % with the departing bin's median,
    the longest 5 % band, the inner-half L2 error and the per-particle rms relative errors
    inside :data:`RMS_RADII` (``rms_inner``, keyed by the region's edge over the radius as
    ``f"{edge:g}"``, "0.3" and "0.5": the keys a JSON record keeps; see module)."""
    r = np.asarray(r, dtype=float)
    r_max = float(r.max())
    out = {}
    for name, values in fields.items():
        medians = bin_medians(r, values, references[name], radius)
        fraction, at = within_fraction(medians, r_max, radius)
        out[name] = {"medians": medians.tolist(), "within": fraction, "depart_error": at,
                     "band": best_band(medians),
                     "l2_inner": inner_l2(r, values, references[name], weights, radius),
                     "rms_inner": {f"{edge:g}": inner_rms(r, values, references[name],
                                                          radius, edge)
                                   for edge in RMS_RADII}}
    return out
