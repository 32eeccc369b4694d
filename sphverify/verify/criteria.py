"""Pass criteria: a run set passes when its observed order, fitted and over its finest pair
of resolutions, lies in the scene's band and its error is below the scene's bound.

The verdicts (:data:`PASS`, :data:`STALLED`, :data:`FAIL`):

- ``PASS``: the fitted order and the finest pair's local order inside the band, the finest
  error under its bound (an error-only band: every resolution from the one it names, the
  finest alone when it names none).
- ``STALLED``: the error bound holds and the band's order was reached (by the fit or by a
  coarser pair), but the finest pair's local order falls below it: the sweep has left its
  asymptotic range (an error floor), so the fitted order no longer says what the finest
  runs do.
- ``FAIL``: anything else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sphverify.expected import Band
from sphverify.verify.convergence import fit_order

__all__ = ["BandResult", "check_band", "PASS", "STALLED", "FAIL"]

PASS, STALLED, FAIL = "PASS", "STALLED", "FAIL"


@dataclass(frozen=True)
class BandResult:
    """A sweep judged against its band: ``verdict`` (:data:`PASS`, :data:`STALLED` or
    :data:`FAIL`; ``passed`` is ``verdict == PASS``), the fitted order with its standard
    error, the finest pair's local order, the finest error and why."""

    passed: bool
    order: float
    order_stderr: float
    finest_error: float
    band: Band
    why: str
    verdict: str = PASS
    local_order: float = math.nan
    stalled_at: int | None = None

    @property
    def label(self) -> str:
        """The verdict in words: ``PASS``, ``FAIL`` or ``stalled at N = n``."""
        return f"stalled at N = {self.stalled_at}" if self.verdict == STALLED else self.verdict


def check_band(band: Band, resolutions, errors) -> BandResult:
    """Judge a sweep's errors (of the band's norm) against ``band``.

    >>> check_band(Band(2.0, 0.2, 1e-3), [10, 20, 40], [1e-2, 2.5e-3, 6.25e-4]).verdict
    'PASS'
    >>> n, e = [10, 20, 40, 80, 160], [1.6e-1, 4e-2, 1e-2, 2.5e-3, 1.5e-3]
    >>> check_band(Band(2.0, 0.3, 1e-2), n, e).label   # fitted 1.75, the last pair 0.74
    'stalled at N = 160'
    """
    pairs = sorted(zip(resolutions, errors))
    ns = [n for n, _ in pairs]
    es = [float(e) for _, e in pairs]
    finest = es[-1]
    usable = len(pairs) >= 2 and all(e > 0 and math.isfinite(e) for e in es)
    if usable:
        fit = fit_order(ns, es)
        order, stderr = fit.order, fit.stderr
        locals_ = [math.log(es[i] / es[i + 1]) / math.log(ns[i + 1] / ns[i])
                   for i in range(len(es) - 1)]
        local = locals_[-1]
    else:
        order = stderr = local = math.nan
        locals_ = []
    reasons = []
    if band.order is None:
        start = ns[-1] if band.from_resolution is None else band.from_resolution
        above = [(n, e) for n, e in pairs if n >= start and not e <= band.max_error]
        if above:
            reasons.append("error above " + f"{band.max_error:.1e} at N = "
                           + ", ".join(f"{n} ({e:.2e})" for n, e in above))
    elif not finest <= band.max_error:
        reasons.append(f"finest error {finest:.2e} above {band.max_error:.1e}")
    verdict, stalled_at = (FAIL if reasons else PASS), None
    if band.order is not None:
        low, high = band.order - band.tol, band.order + band.tol
        # the band's order reached (by the fit or a coarser pair) and lost at the finest
        # pair: a floor, not a wrong order
        reached = order >= low or any(p >= low for p in locals_[:-1])
        fitted_in, local_in = low <= order <= high, low <= local <= high
        if not fitted_in:
            reasons.append(f"order {order:.2f} outside {band.order:g} +- {band.tol:g}")
        if not local_in:
            reasons.append(f"local order {local:.2f} of the finest pair (N = {ns[-2]}, "
                           f"{ns[-1]}) outside {band.order:g} +- {band.tol:g}")
        if verdict == PASS and not local_in and local < low and reached \
                and order <= high:
            verdict, stalled_at = STALLED, ns[-1]
        elif not (fitted_in and local_in):
            verdict = FAIL
    return BandResult(passed=verdict == PASS, order=order, order_stderr=stderr,
                      finest_error=finest, band=band, why="; ".join(reasons) or "within band",
                      verdict=verdict, local_order=local, stalled_at=stalled_at)
