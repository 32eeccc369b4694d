"""Error norms, order fits, Richardson extrapolation and GCI, pass criteria."""

import math

import numpy as np
import pytest

from sphverify.expected import Band
from sphverify.verify import (check_band, energy_budget_error, fit_order, observed_orders,
                              relative_errors, richardson)


def test_relative_norms_of_a_known_difference():
    ref = np.array([1.0, 2.0, 2.0])
    values = ref + np.array([0.1, 0.0, -0.2])
    w = np.array([1.0, 2.0, 1.0])
    e = relative_errors(values, ref, w)
    assert e["l1"] == pytest.approx((0.1 + 0.2) / (1 + 4 + 2))
    assert e["l2"] == pytest.approx(math.sqrt((0.01 + 0.04) / (1 + 8 + 4)))
    assert e["linf"] == pytest.approx(0.2 / 2.0)


@pytest.mark.parametrize("p", [1.0, 2.0, 3.0])
def test_fit_recovers_the_order_of_a_power_law(p):
    n = np.array([10, 20, 40, 80])
    fit = fit_order(n, 3.0 * n ** (-p))
    assert fit.order == pytest.approx(p, abs=1e-12)
    assert fit.stderr < 1e-10  # exact power law: no scatter


def test_fit_stderr_reflects_scatter(rng):
    n = np.array([10, 20, 40, 80, 160])
    noisy = n ** -2.0 * np.exp(0.1 * rng.standard_normal(n.size))
    fit = fit_order(n, noisy)
    assert 0.0 < fit.stderr < 0.5
    assert abs(fit.order - 2.0) < 4 * fit.stderr + 0.1


def test_successive_orders():
    np.testing.assert_allclose(observed_orders([10, 20, 40], [1e-2, 2.5e-3, 6.25e-4]), 2.0)


@pytest.mark.parametrize("p", [1.0, 2.0, 4.0])
def test_richardson_recovers_order_and_limit(p):
    exact, r = 3.0, 2.0
    f = [exact + 0.1 * (1 / r**k) ** p for k in (2, 1, 0)]  # fine, medium, coarse
    result = richardson(*f, ratio=r)
    assert result.order == pytest.approx(p, rel=1e-9)
    assert result.extrapolated == pytest.approx(exact, rel=1e-12)
    # GCI_fine bounds the fine value's true relative error (safety factor 1.25 > 1)
    assert result.gci_fine >= abs(f[0] - exact) / abs(f[0])
    # in the asymptotic range GCI_23 = r^p GCI_12 up to the ratio f_fine / f_medium of the
    # values the relative differences are taken of (within 3% here)
    assert result.asymptotic == pytest.approx(f[0] / f[1], rel=1e-12)
    assert result.asymptotic == pytest.approx(1.0, rel=0.03)


def test_richardson_refuses_oscillation_and_bad_input():
    with pytest.raises(ValueError, match="oscillatory"):
        richardson(1.0, 1.1, 0.95, 2.0)
    with pytest.raises(ValueError, match="ratio"):
        richardson(1.0, 1.1, 1.3, 1.0)
    with pytest.raises(ValueError, match="finite"):
        richardson(1.0, math.nan, 1.3, 2.0)


def test_energy_budget_of_exponential_cooling():
    t = np.linspace(0.0, 1.0, 2001)
    E = np.exp(-t)
    L = np.exp(-t)  # dE/dt = -L exactly
    # trapezoidal error (dt^2/12) * int |L''| ~ 2e-8 with dt = 5e-4
    assert energy_budget_error(t, E, L) < 5e-8


def test_band_pass_and_fail():
    n, e = [10, 20, 40], [1e-2, 2.5e-3, 6.25e-4]
    assert check_band(Band(2.0, 0.2, 1e-3), n, e).passed
    assert not check_band(Band(1.0, 0.2, 1e-3), n, e).passed
    assert not check_band(Band(2.0, 0.2, 1e-4), n, e).passed
    assert check_band(Band(None, 0.0, 1e-3), n, e).passed


def test_a_floor_at_the_finest_pair_is_stalled_not_pass():
    # second order down to N = 80, then a floor: the fit over all five still says 1.75, in
    # 2 +- 0.3, but the finest pair's 0.74 shows the sweep has left its asymptotic range
    n, e = [10, 20, 40, 80, 160], [1.6e-1, 4e-2, 1e-2, 2.5e-3, 1.5e-3]
    result = check_band(Band(2.0, 0.3, 1e-2), n, e)
    assert (result.verdict, result.stalled_at, result.passed) == ("STALLED", 160, False)
    assert abs(result.local_order - math.log(2.5 / 1.5) / math.log(2)) < 1e-12
    # the same with the floor at N = 80 and the finest error above its bound: FAIL
    assert check_band(Band(2.0, 0.3, 1e-3), n, e).verdict == "FAIL"


def test_an_error_only_band_holds_from_the_resolution_it_names():
    # the bound 5e-2 from N = 50 on: 0.168 at N = 50 fails it although N = 400 meets it
    n, e = [25, 50, 200, 400], [0.3, 0.168, 0.107, 0.04]
    assert not check_band(Band(None, 0.0, 5e-2, from_resolution=50), n, e).passed
    assert check_band(Band(None, 0.0, 5e-2, from_resolution=400), n, e).passed
    assert check_band(Band(None, 0.0, 5e-2), n, e).passed      # the finest alone


def test_norms_refuse_bad_input():
    with pytest.raises(ValueError, match="non-finite"):
        relative_errors([np.nan], [1.0], [1.0])
    with pytest.raises(ValueError, match="identically zero"):
        relative_errors([1.0], [0.0], [1.0])
    with pytest.raises(ValueError, match="positive and finite"):
        fit_order([10, 20], [1e-2, 0.0])
