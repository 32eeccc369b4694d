"""Brookshaw's (1994) free-surface term: surface vectors, calibration, detector, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from sphverify.methods import solve
from sphverify.catalogue import make_scene
from sphverify.sph.bodies import ball_lattice
from sphverify.sph.kernels import kernel_names
from sphverify.sph.surface import (DEFAULT_H_FACTOR, SURFACE_FORMS, SurfaceTerm,
                                   ball_luminosity_factor, calibration_constant,
                                   flat_lattice_column, half_space_profile, lattice_flux,
                                   outward_normals, projected_kernel, renormalisation_matrix,
                                   second_moment, surface_vector)
from sphverify.verify import fit_order
from tests.threads import on_threads

KERNELS = kernel_names()
FORMS = list(SURFACE_FORMS)
DIMS = [1, 2, 3]


@pytest.fixture(autouse=True)
def _raise_on_float_warnings():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


@pytest.fixture
def rng():
    return np.random.default_rng(20260613)


# -- calibration -----------------------------------------------------------------------------

@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("kernel", KERNELS)
def test_projected_kernel_has_unit_mass(kernel, dim):
    from scipy import integrate
    # w1 is W integrated over the plane: it must carry the whole kernel mass (quadrature 1e-8)
    mass, _ = integrate.quad(lambda s: projected_kernel(kernel, dim, s), 0.0, 3.0,
                             points=[1.0, 2.0], epsrel=1e-11)
    assert 2.0 * mass == pytest.approx(1.0, abs=1e-8)


@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("kernel", KERNELS)
def test_first_moment_calibration_is_two_over_second_moment(kernel, dim):
    # Fubini: the depth integral of the first-moment profile is mu2/2, so C = 2/mu2; the two
    # routes are independent quadratures (nested profile vs the radial moment), agreeing to 1e-8
    assert calibration_constant(kernel, dim) == pytest.approx(2.0 / second_moment(kernel, dim),
                                                              rel=1e-8)


@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("kernel", KERNELS)
def test_colour_gradient_calibration_is_two(kernel, dim):
    # divergence theorem: |n|(z) = h w1(z), whose depth integral is h/2, for any kernel
    assert calibration_constant(kernel, dim, "colour-gradient") == pytest.approx(2.0, rel=1e-8)


def _lattice_profile_error(kernel, form, h_factor):
    # |n| of the particle sums down a flat lattice column against the continuum profile at the
    # same depths: the largest difference within one kernel radius, in units of the profile at
    # the surface, and the largest |n| deeper than that
    from sphverify.sph.kernels import get_kernel
    x, column = flat_lattice_column(3, h_factor, kernel)
    n = np.linalg.norm(surface_vector(x, 1.0, h_factor, form=form, kernel=kernel), axis=1)[column]
    depth = -x[column, 0] / h_factor
    profile = np.array([half_space_profile(kernel, 3, form, z) for z in depth])
    inside = depth < get_kernel(kernel).support
    return np.max(np.abs(n - profile)[inside]) / profile[0], np.max(n[~inside])


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("kernel", KERNELS)
def test_half_space_profile_is_the_lattice_limit(kernel, form):
    # the quadrature profile against independent particle sums: q vanishes more than one kernel
    # radius inside the surface (Brookshaw 1994, eq. 18), round-off only (measured <= 3.3e-16);
    # above that the lattice differs by a quadrature error (measured 3.9-5.0% of the surface
    # value at the default h/spacing, bound 10%) that shrinks as h/spacing grows (measured
    # 2.7-4.1 times smaller at twice the default, bound 2)
    error, deeper = _lattice_profile_error(kernel, form, DEFAULT_H_FACTOR[kernel])
    finer, _ = _lattice_profile_error(kernel, form, 2.0 * DEFAULT_H_FACTOR[kernel])
    assert deeper < 2e-15
    assert error < 0.10
    assert finer < error / 2.0


@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("kernel", KERNELS)
def test_flat_lattice_flux_within_two_percent(kernel, form, dim):
    # the continuum calibration is exact; the lattice sums carry a quadrature error fixed by
    # h/spacing (measured 0.01%-1.2% at the defaults), the bound is 2%
    flux = lattice_flux(kernel, dim, DEFAULT_H_FACTOR[kernel], form)
    assert abs(flux - 1.0) < 0.02


@pytest.mark.parametrize("form", FORMS)
def test_lattice_flux_matches_an_independent_column(form):
    # the same sum on a plain 40-layer column, its free bottom far below the top layers: the
    # mirrored ghosts of flat_lattice_column must leave the top surface unchanged
    h = 1.5
    x = -(np.arange(40) + 0.5)[:, None]
    q = SurfaceTerm.build(x, 1.0, h, form=form, coefficient=1.0).q
    assert q[:20].sum() / h == pytest.approx(lattice_flux("cubic", 1, h, form), rel=1e-12)


@pytest.mark.parametrize("form", FORMS)
def test_ball_factor_tends_to_one_at_first_order(form):
    # the flat calibration on a curved layer: 1 - a h/R; halving h/R halves the defect
    eps = np.array([0.1, 0.05, 0.025])
    defect = np.array([1.0 - ball_luminosity_factor("cubic", form, e) for e in eps])
    slope = np.polyfit(np.log(eps), np.log(defect), 1)[0]
    assert abs(slope - 1.0) < 0.05 and defect[-1] < 0.012


# -- vectors and normals ---------------------------------------------------------------------

@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("dim", DIMS)
def test_numba_and_numpy_surface_vectors_agree(dim, form, rng):
    x = rng.uniform(0.0, 1.0, size=(300, dim))
    h = 0.12 if dim > 1 else 0.01
    volume = rng.uniform(0.5, 1.5, 300) / 300
    a = surface_vector(x, volume, h, form=form, backend="numba")
    b = surface_vector(x, volume, h, form=form, backend="numpy")
    # same sums in another order: round-off of a few ulps on O(1) values
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("form", FORMS)
def test_parallel_surface_vectors_match_serial(form, rng):
    x = rng.uniform(0.0, 1.0, size=(500, 3))
    # one row function for both loops: identical bits whatever the thread count
    serial, one, every = on_threads(
        lambda parallel: surface_vector(x, 1.0 / 500, 0.15, form=form, parallel=parallel))
    np.testing.assert_array_equal(serial, one)
    np.testing.assert_array_equal(serial, every)


def test_parallel_renormalisation_matrix_matches_serial(rng):
    x = rng.uniform(0.0, 1.0, size=(500, 3))
    serial, one, every = on_threads(
        lambda parallel: renormalisation_matrix(x, 1.0 / 500, 0.15, parallel=parallel))
    np.testing.assert_array_equal(serial, one)
    np.testing.assert_array_equal(serial, every)
    # and the numpy twin's sums, in another order: round-off on O(1) entries
    np.testing.assert_allclose(serial, renormalisation_matrix(x, 1.0 / 500, 0.15,
                                                              backend="numpy"), atol=1e-13)


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("kernel", KERNELS)
def test_surface_vector_zero_in_lattice_interior(kernel, form):
    x, column = flat_lattice_column(3, DEFAULT_H_FACTOR[kernel], kernel)
    n = surface_vector(x, 1.0, DEFAULT_H_FACTOR[kernel], form=form, kernel=kernel)
    deep = column & (x[:, 0] < -4.0 * DEFAULT_H_FACTOR[kernel])
    # odd summands cancel pairwise on a lattice: round-off only
    assert np.max(np.abs(n[deep])) < 1e-12


def _ball_normal_errors(kernel, form, n):
    x, d = ball_lattice(n)
    h = DEFAULT_H_FACTOR[kernel] * d
    normals = outward_normals(surface_vector(x, d**3, h, form=form, kernel=kernel))
    outer = np.linalg.norm(x, axis=1) > 1.0 - d
    radial = x[outer] / np.linalg.norm(x[outer], axis=1, keepdims=True)
    cosine = np.clip(np.sum(normals[outer] * radial, axis=1), -1.0, 1.0)
    return np.degrees(np.arccos(cosine))


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("kernel", KERNELS)
def test_ball_normals_median_angle_error(kernel, form):
    # the staircase of a cut lattice tilts the outer particles' neighbourhoods by up to half a
    # facet; measured medians 4-6 degrees at n = 10: 10 degrees bounds them for every kernel
    assert np.median(_ball_normal_errors(kernel, form, 10)) < 10.0


# -- luminosity of a uniform ball ------------------------------------------------------------

RES_BALL = (6, 8, 12, 16)


@pytest.mark.parametrize("form", FORMS)
def test_paper_ball_luminosity_converges_at_first_order(form):
    scene = make_scene("surface-luminosity-ball")
    defects = [1.0 - solve(scene, "sph", n, {"form": form}).meta["ratio_paper"]
               for n in RES_BALL]
    slope = fit_order(RES_BALL, defects).order
    # the flat calibration's curvature bias is first order in h/R (continuum -0.43 h/R, cubic);
    # the cut lattice's roughness adds about +-1% that does not shrink smoothly (measured
    # slopes 1.36 first moment, 1.42 colour gradient over n = 6..16; the band of 0.5 is only 1.2
    # times the larger deviation, so this noise allows no tighter one; defects 2.6% at n = 16)
    assert abs(slope - 1.0) < 0.5
    assert defects[-1] < 0.04


@pytest.mark.parametrize("placement", ["lattice", "glass"])
def test_ball_luminosity_at_the_papers_particle_number(placement):
    # n = 9.46 per radius is 3544 particles; the lattice at n = 9.5 has 3544 +- a few: the
    # curvature-corrected, lattice-calibrated term is within 5% (the bound)
    n = 10 if placement == "glass" else 9
    sol = solve(make_scene("surface-luminosity-ball"), "sph", n, {"placement": placement})
    assert abs(sol.fields["luminosity_ratio"][0] - 1.0) < 0.05


# -- detection -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def contact():
    return solve(make_scene("surface-contact"), "sph", 12).meta


def test_papers_vectors_mistake_the_contact_for_a_surface(contact):
    # both layers on each side of the two contact planes (periodic box): 4 * 12^2 = 576 of
    # 1728; at least the two layers of one plane must be flagged (the seed's stated weakness)
    assert contact["false_positives_first_moment"] >= 2 * 12**2


def test_eigenvalue_detector_has_no_false_positive_at_the_contact(contact):
    assert contact["false_positives"] == 0


def test_eigenvalue_detector_finds_the_true_ball_surface(contact):
    assert contact["ball_recall_eigenvalue"] >= 0.99


def test_renormalisation_matrix_is_identity_inside():
    x, column = flat_lattice_column(3, 1.5)
    B = renormalisation_matrix(x, 1.0, 1.5)
    deep = column & (x[:, 0] < -6.0)
    # lattice sum of -x x W'/r: the continuum identity up to the lattice-quadrature error,
    # measured 1.0% at h/spacing 1.5 (far below the 0.25 gap to the detection threshold)
    np.testing.assert_allclose(B[deep], np.broadcast_to(np.eye(3), B[deep].shape), atol=0.02)


# -- energy budget and bad input -------------------------------------------------------------

@pytest.mark.parametrize("law", ["slab-radiative", "slab-robin"])
def test_slab_energy_budget_closes(law):
    sol = solve(make_scene(law, {"t_end": 0.05}), "sph", 30)
    # the pair term is antisymmetric and the radiated energy is marched with the same stage
    # weights: the budget closes to round-off (the bound is 1e-10). Measured here
    # 4.9e-17 (radiative) and 0 (Robin), at most 4.4e-16 = 2 ulp over n = 20..60 and
    # t_end = 0.05..0.2: the bound of 10 ulp is 5 times the largest
    assert sol.energy_error < 10 * np.finfo(float).eps


def test_negative_ambient_temperature_is_rejected():
    x = (np.arange(20) + 0.5)[:, None]
    with pytest.raises(ValueError, match="T_ext = -0.5"):
        SurfaceTerm.build(x, 1.0, 1.5, T_ext=-0.5)


def test_negative_robin_coefficient_is_rejected():
    x = (np.arange(20) + 0.5)[:, None]
    with pytest.raises(ValueError, match="H = -1.0"):
        SurfaceTerm.build(x, 1.0, 1.5, law="robin", coefficient=-1.0)


@pytest.mark.parametrize("name,key,value", [("slab-radiative", "T_ext", -0.5),
                                            ("slab-robin", "H", -1.0)])
def test_bad_scene_values_are_rejected_before_any_run(name, key, value):
    with pytest.raises(ValueError, match=f"'{key}' must be non-negative"):
        make_scene(name, {key: value})


def test_negative_sigma_is_rejected():
    x = (np.arange(20) + 0.5)[:, None]
    with pytest.raises(ValueError, match="sigma = -2.0"):
        SurfaceTerm.build(x, 1.0, 1.5, coefficient=-2.0)


def test_body_without_surface_is_rejected():
    # a periodic ring of particles has no free surface: the term would silently do nothing
    x = (np.arange(40) + 0.5)[:, None]
    ring = np.concatenate([x, x - 40.0, x + 40.0])
    with pytest.raises(ValueError, match="no surface particles"):
        SurfaceTerm.build(ring, 1.0, 1.5, n_real=40)


def test_unknown_surface_form_is_rejected():
    with pytest.raises(ValueError, match="'normal-ish'"):
        surface_vector(np.arange(5.0), 1.0, 1.5, form="normal-ish")
