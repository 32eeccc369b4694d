"""Norms that do not overflow: the relative errors are scaled before any square or sum, and
agree with the formulas as written to rounding for ordinary inputs."""

import math

import numpy as np
import pytest

from sphverify.verify.norms import relative_errors


def _unscaled(u, ref, w):
    """The formulas as written (squares of unscaled differences)."""
    diff = u - ref
    return {"l1": np.sum(w * np.abs(diff)) / np.sum(w * np.abs(ref)),
            "l2": np.sqrt(np.sum(w * diff**2) / np.sum(w * ref**2)),
            "linf": np.max(np.abs(diff)) / np.max(np.abs(ref))}


@pytest.mark.parametrize("seed", range(5))
def test_norms_match_the_unscaled_formulas_to_rounding(seed):
    rng = np.random.default_rng(seed)
    ref = rng.uniform(-2.0, 3.0, 200)
    u = ref + rng.normal(0.0, 1e-3, 200)
    w = rng.uniform(0.1, 1.0, 200)
    got, want = relative_errors(u, ref, w), _unscaled(u, ref, w)
    for norm in ("l1", "l2", "linf"):
        # the scaled sums differ from the unscaled ones by a few roundings each (200 terms)
        assert got[norm] == pytest.approx(want[norm], rel=1e-12, abs=0)


@pytest.mark.parametrize("scale", [1e300, 1e-300])
def test_norms_do_not_overflow_or_underflow_at_extreme_scales(scale):
    # relative errors are invariant under a common scale of values and reference; at 1e300 the
    # unscaled squares overflow (inf / inf = NaN), at 1e-300 they underflow (0 / 0)
    ref = np.linspace(1.0, 2.0, 50)
    u = ref * (1.0 + 1e-3 * np.sin(np.arange(50)))
    w = np.full(50, 0.02)
    plain = relative_errors(u, ref, w)
    extreme = relative_errors(u * scale, ref * scale, w)
    for norm in ("l1", "l2", "linf"):
        assert math.isfinite(extreme[norm])
        # the scaling by a power of ten rounds each entry once: a few ulps on the result
        assert extreme[norm] == pytest.approx(plain[norm], rel=1e-12)


def test_norms_beyond_the_float_range_are_inf_not_nan():
    # an error above 1e308 times the reference's scale is inf in every norm, never NaN
    got = relative_errors([1e300, 1e-10], [1e-10, 1e-10], [1.0, 1.0])
    assert got == {"l1": math.inf, "l2": math.inf, "linf": math.inf}
