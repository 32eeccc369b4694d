"""The star's per-particle rms relative error inside 0.3 R_ode and R_ode/2
(:func:`sphverify.verify.profile.inner_rms`, the ``rms_inner`` of the star's meta), on
synthetic particles placed on the ODE star's profile: each case's value follows from its
perturbation alone."""

from types import SimpleNamespace

import numpy as np
import pytest

from sphverify.catalogue import make_scene
from sphverify.methods.star import profile_errors
from sphverify.verify.profile import RMS_RADII, inner_rms

REFERENCE = make_scene("sph-star").exact
R = REFERENCE.radius
#: particles evenly spaced in r out to 0.9 R: 120 inside 0.3 R, 200 inside R/2
RADII = (np.arange(360) + 0.5) / 400 * R


def _star(r, T_factor, rho_factor):
    """A Solution-like star: the ODE's T and rho at ``r`` times the factors."""
    ode = REFERENCE.profile(r)
    return SimpleNamespace(x=r, fields={"T": ode["T"] * T_factor, "rho": ode["rho"] * rho_factor},
                           weights=np.full(len(r), 1.0 / len(r)))


def test_the_regions_are_the_targets():
    assert RMS_RADII == (0.3, 0.5)


def test_particles_on_the_ode_profile_have_no_rms_error(rng):
    # any placement: the error is per particle, against the ODE at its own radius
    r = np.sort(rng.uniform(0.0, 0.9 * R, 500))
    errors = profile_errors(_star(r, 1.0, 1.0), REFERENCE)
    for name in ("T", "rho"):
        assert set(errors["rms_inner"][name]) == {"0.3", "0.5"}
        for value in errors["rms_inner"][name].values():
            assert value < 1e-14  # the ratio f/f_ode of a value with itself, to rounding


@pytest.mark.parametrize("edge", ["0.3", "0.5"])
def test_a_two_percent_perturbation_is_two_percent(edge):
    # T alternately 2 % high and 2 % low, rho 2 % low throughout: |e_i| = 0.02 for every
    # particle, so the rms is 0.02 to rounding whatever the signs
    sign = np.where(np.arange(len(RADII)) % 2 == 0, 1.0, -1.0)
    errors = profile_errors(_star(RADII, 1.0 + 0.02 * sign, 0.98), REFERENCE)
    assert errors["rms_inner"]["T"][edge] == pytest.approx(0.02, rel=1e-12)
    assert errors["rms_inner"]["rho"][edge] == pytest.approx(0.02, rel=1e-12)


def test_the_rms_counts_particles_and_stops_at_its_edge():
    # T 2 % high inside 0.3 R and 10 % high from 0.3 R out: the 0.3 R figure sees the 2 %
    # alone; the R/2 figure is the count-weighted rms of 120 particles at 2 % and 80 at 10 %
    # (unweighted by volume: each particle once)
    T_factor = np.where(RADII < 0.3 * R, 1.02, 1.10)
    errors = profile_errors(_star(RADII, T_factor, 1.0), REFERENCE)
    assert errors["rms_inner"]["T"]["0.3"] == pytest.approx(0.02, rel=1e-12)
    expected = np.sqrt((120 * 0.02**2 + 80 * 0.10**2) / 200)
    assert errors["rms_inner"]["T"]["0.5"] == pytest.approx(expected, rel=1e-12)
    assert errors["rms_inner"]["rho"] == {"0.3": pytest.approx(0.0, abs=1e-14),
                                          "0.5": pytest.approx(0.0, abs=1e-14)}


def test_a_region_without_particles_is_refused():
    r = np.linspace(0.35, 0.9, 50) * R
    ode = REFERENCE.profile(r)
    with pytest.raises(ValueError, match="no particle inside 0.3 of the radius"):
        inner_rms(r, ode["T"], ode["T"], R, 0.3)
    with pytest.raises(ValueError, match="fraction must be in"):
        inner_rms(r, ode["T"], ode["T"], R, 0.0)
