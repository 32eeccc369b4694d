"""Explicit time-step limits: symbols against closed forms and against the assembled operators'
spectra, the stability regions against the registered integrators, eigen-limits against
limits measured by marching, and the paper's claims (Brookshaw 1994, linear stability)."""

import itertools
import math

import numpy as np
import pytest

from sphverify.sph import kernel_names
from sphverify.sph.integrate import INTEGRATORS
from sphverify.stability import (amplification, continuum_symbol, eigen_limit, gershgorin_limit,
                                 lattice_symbol, max_rate, measured_limit, operator_matrix,
                                 particle_set, ray_limit, spectrum, spectrum_limit,
                                 stability_limits, symbol_limit)
from sphverify.stability.regions import STABILITY_POLYNOMIALS, explicit_integrators, real_interval
from tests.test_stability_helpers import assert_matrix_is_the_library_rate

EXPLICIT = explicit_integrators()


@pytest.mark.parametrize("integrator", EXPLICIT)
@pytest.mark.parametrize("lam", [-1.3, -0.4 + 0.9j, 0.2 - 0.5j])
def test_stability_polynomial_is_the_registered_step(integrator, lam):
    # one step of dT/dt = lam T multiplies T by R(lam dt): the polynomial is the step's own
    dt = 0.7
    T, _ = INTEGRATORS[integrator].step(lambda v: lam * v, np.array([1.0 + 0j]), dt)
    R = np.polynomial.Polynomial(STABILITY_POLYNOMIALS[integrator])(lam * dt)
    assert T[0] == pytest.approx(R, rel=1e-14)


@pytest.mark.parametrize("integrator", ["euler", "modified-euler"])
def test_real_stability_interval_is_minus_two_to_zero(integrator):
    # Euler: |1 - s| <= 1; Heun: |1 - s + s^2/2| <= 1: both exactly s <= 2
    assert real_interval(integrator) == pytest.approx(2.0, rel=1e-12)


@pytest.mark.parametrize("lam", [-1.0 + 1.0j, -0.2 + 3.0j, -5.0 - 0.1j])
def test_euler_ray_limit_is_the_disc(lam):
    # |1 + t lam| = 1 at t = -2 Re(lam) / |lam|^2: the disc of radius 1 about -1
    assert ray_limit(lam, "euler") == pytest.approx(-2.0 * lam.real / abs(lam) ** 2, rel=1e-10)


@pytest.mark.parametrize("integrator", EXPLICIT)
def test_a_growing_eigenvalue_has_no_stable_step(integrator):
    assert ray_limit(1e-3 - 1.0j, integrator) == 0.0
    assert spectrum_limit([0.0, -2.0, 1e-3 + 0.5j], integrator) == 0.0
    # a zero eigenvalue (the conserved mode) does not limit the step
    assert spectrum_limit([1e-14, -4.0], integrator) == pytest.approx(real_interval(integrator) / 4)


@pytest.mark.parametrize("operator", ["brookshaw", "double-sum"])
@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("kernel", kernel_names())
def test_long_waves_diffuse_at_kappa_k_squared(kernel, dim, operator):
    # both symbols tend to the diffusion equation's -kappa k^2 (the kernel's moments); the
    # next term is O((k h)^2) = 2e-4 at k = 0.01 / spacing, h = 1.5 spacings
    k = 0.01
    value = continuum_symbol(k * 1.5, kernel=kernel, dim=dim, h_factor=1.5, operator=operator)
    assert value / -k**2 == pytest.approx(1.0, abs=1e-3)


def test_gaussian_symbols_have_their_closed_forms():
    # untruncated Gaussian in 1D: I(s) = 2 (1 - exp(-s^2/4)) and k^2 W^2 = k^2 exp(-k^2 h^2/2);
    # truncation at 3h changes them by about exp(-9) = 1e-4
    for s in (0.5, 2.0, 5.0):
        brookshaw = continuum_symbol(s, kernel="gaussian", dim=1, h_factor=1.0)
        assert brookshaw == pytest.approx(-2.0 * 2.0 * (1 - np.exp(-s * s / 4)), rel=2e-3)
        double = continuum_symbol(s, kernel="gaussian", dim=1, h_factor=1.0, operator="double-sum")
        assert double == pytest.approx(-s * s * np.exp(-s * s / 2), rel=2e-3)


def _zone_wave_vectors(n, dim):
    axis = 2.0 * np.pi * np.arange(n) / n
    return np.array(list(itertools.product(axis, repeat=dim)))


# the Gaussian's reach of 4.5 spacings needs more than the 7 per axis of the 3D case
LATTICE_CASES = [(kernel, dim, n) for kernel in ("cubic", "wendland-c4", "gaussian")
                 for dim, n in ((1, 32), (2, 12), (3, 7))
                 if not (kernel == "gaussian" and dim == 3)]


@pytest.mark.parametrize("operator", ["brookshaw", "renormalised", "double-sum"])
@pytest.mark.parametrize("kernel,dim,n", LATTICE_CASES)
def test_periodic_lattice_spectrum_is_the_lattice_symbol(kernel, dim, n, operator):
    # on a periodic lattice of uniform density every plane wave exp(2 pi i m.x / n) is an
    # eigenvector: the assembled matrix's eigenvalues are the symbol at those k (round-off).
    # There the double summation's matrix is symmetric too (spectrum() checks it and raises
    # if not), so both take the symmetric eigensolver
    A, m = operator_matrix(particle_set("lattice", n, dim), kernel=kernel, h_factor=1.5,
                           operator=operator, density="uniform")
    eig = np.sort(spectrum(A, m, symmetric=True, dense=True))
    symbol = np.sort(lattice_symbol(_zone_wave_vectors(n, dim), kernel=kernel, dim=dim,
                                    h_factor=1.5, operator=operator))
    np.testing.assert_allclose(eig, symbol, atol=1e-10 * abs(symbol).max())


@pytest.mark.parametrize("dim", [1, 2, pytest.param(3, marks=pytest.mark.slow)])
@pytest.mark.parametrize("kernel", kernel_names())
def test_continuum_approaches_the_lattice_as_h_grows(kernel, dim):
    # the lattice sum is a quadrature of the continuum integral whose error falls as more
    # lattice points resolve the kernel: at h = 3 spacings the two limits agree to 1.5 %
    # (worst: Wendland C2 in 1D, 1.1 %) and at least 5x better than at h = 1 spacing
    error = {hf: abs(symbol_limit(kernel=kernel, dim=dim, h_factor=hf, symbol="continuum")
                     / symbol_limit(kernel=kernel, dim=dim, h_factor=hf) - 1) for hf in (1.0, 3.0)}
    assert error[3.0] < 0.015
    assert error[3.0] < error[1.0] / 5


def test_double_summation_matrix_is_the_library_rate(rng):
    # the periodic double-sum matrix against conduction_rate on the set with images two
    # supports deep: the same numbers to round-off
    assert_matrix_is_the_library_rate(rng, "double-sum")


def test_arithmetic_and_harmonic_means_agree_on_constant_k():
    pset = particle_set("jitter", 10, 2, seed=1)
    A, _ = operator_matrix(pset, operator="brookshaw")
    B, _ = operator_matrix(pset, operator="brookshaw-harmonic")
    assert abs(A - B).max() <= 1e-14 * abs(A).max()  # 4k^2/2k = 2k, to round-off


PLACEMENT_CASES = [("lattice", 1, 48), ("jitter", 1, 48), ("frac", 1, 48), ("lattice", 2, 12),
                   ("jitter", 2, 12), ("jitter", 3, 6), ("glass", 3, 6)]


@pytest.mark.parametrize("integrator", EXPLICIT)
@pytest.mark.parametrize("placement,dim,n", PLACEMENT_CASES)
def test_eigen_limit_predicts_the_measured_limit(placement, dim, n, integrator):
    # the target, 2 %. Below: the measured step never lies under the sharp limit by
    # more than the bisection's 1e-3; above: it exceeds it by at most about ln(sqrt N)/(2 steps)
    # (the worst mode must outgrow the rest), 0.2 % here
    A, m = operator_matrix(particle_set(placement, n, dim), kernel="cubic", h_factor=1.5)
    eigen = eigen_limit(A, m, integrator, symmetric=True)
    measured = measured_limit(A, m, integrator, steps=1000, rtol=1e-3)
    assert 1 - 1e-3 <= measured / eigen <= 1.02


@pytest.mark.parametrize("placement,dim,n", PLACEMENT_CASES)
def test_gershgorin_is_safe_and_within_a_factor_two(placement, dim, n):
    # |lambda|max <= 2 max A_ii (discs about -A_ii of radius A_ii) and >= max A_ii (Rayleigh
    # quotient of a unit vector), so eigen / gershgorin lies in [1, 2]
    A, m = operator_matrix(particle_set(placement, n, dim), kernel="cubic", h_factor=1.5)
    ratio = eigen_limit(A, m, "euler", symmetric=True) / gershgorin_limit(A, "euler")
    assert 1.0 - 1e-12 <= ratio <= 2.0 + 1e-12


@pytest.mark.parametrize("integrator", EXPLICIT)
def test_a_step_just_above_the_limit_grows_and_just_below_decays(integrator):
    A, m = operator_matrix(particle_set("frac", 64, 1), kernel="cubic", h_factor=1.5)
    eigen = eigen_limit(A, m, integrator, symmetric=True)
    # 1 % above: the worst mode grows by about 1.02 per step, 1.02^1000 = 4e8
    assert amplification(A, m, integrator, 1.01 * eigen, steps=1000) > 1e3
    assert amplification(A, m, integrator, 0.99 * eigen, steps=1000) <= 1.0


def test_double_summation_grows_on_the_papers_chain_but_brookshaw_does_not():
    # the paper's claim: the double summation goes unstable on frac(i alpha) particles. Its
    # spectrum has an eigenvalue with a positive real part far above round-off (1e-10 of the
    # radius); Brookshaw's operator on the same chain is self-adjoint and non-positive
    pset = particle_set("frac", 64, 1)
    A, m = operator_matrix(pset, operator="double-sum")
    eig = spectrum(A, m, symmetric=False)
    assert eig.real.max() > 1e-6 * abs(eig).max()
    assert spectrum_limit(eig, "modified-euler") == 0.0
    B, m = operator_matrix(pset, operator="brookshaw")
    assert spectrum(B, m, symmetric=True).max() <= 1e-12 * abs(B).max()


def test_gaussian_continuum_limit_is_the_finite_difference_criterion():
    # the paper's claim: for the Gaussian the predictor-corrector limit is dt kappa / h^2 = 1/2,
    # the explicit finite-difference criterion with h in place of the spacing (I(s) rises to
    # its supremum 2 as s -> inf); truncation at 3h lowers it to 0.49978, 4.3e-4 relative
    rate, _ = max_rate(kernel="gaussian", dim=1, h_factor=1.0, symbol="continuum", zone=False)
    assert real_interval("modified-euler") / rate == pytest.approx(0.5, rel=1e-3)


def test_cubic_continuum_limit_is_its_kernel_moment():
    # in 1D the cubic's I(s) rises to its supremum at k -> inf,
    # I = 2 sigma int_0^2 (-f'/q) dq, sigma = 2/3, with int_0^1 (3 - 9q/4) dq = 15/8 and
    # int_1^2 (3/4)(2 - q)^2 / q dq = (3/4)(4 ln 2 - 5/2): |lambda| = 2 I kappa / h^2
    rate, k = max_rate(kernel="cubic", dim=1, h_factor=1.0, symbol="continuum", zone=False)
    moment = 2 * (2 / 3) * (15 / 8 + 0.75 * (4 * np.log(2) - 2.5))
    assert np.isinf(k[0])
    assert rate == pytest.approx(2.0 * moment, rel=1e-9)


@pytest.mark.parametrize("kwargs,word", [
    (dict(kernel="nope"), "nope"), (dict(integrator="rk4"), "rk4"),
    (dict(placement="poisson"), "poisson"), (dict(h_factor=0.4), "0.4"),
    (dict(h_factor=float("nan")), "nan"), (dict(dt=0.0), "0.0"), (dict(dt=float("nan")), "nan"),
    (dict(dt=-1.0), "-1.0"), (dict(operator="price"), "price"), (dict(steps=0), "steps"),
    (dict(placement="frac", dim=2), "frac"), (dict(n=3, dim=3), "box"),
    (dict(placement="glass", dim=3, n=5), "6 <= n <= 24 .*got 5"),
])
def test_bad_input_names_the_value(kwargs, word):
    with pytest.raises(ValueError, match=word):
        stability_limits(**kwargs)


@pytest.mark.parametrize("dt,steps", [(None, 0), (0.3, 50)])
def test_record_counts_the_steps_it_marched(dt, steps):
    # without the measured limit only a requested step's amplification marches, over `steps`
    limits = stability_limits(placement="frac", n=32, steps=50, measure=False, dt=dt)
    assert math.isnan(limits.measured) and limits.steps == steps


# -- extremes ---------------------------------------------------------------------------------

@pytest.mark.parametrize("h_factor", [1.0, 2.0, 3.0])
def test_eigen_limit_holds_from_narrow_to_wide_kernels(h_factor):
    # h/spacing from 1 (the cubic's nearest neighbours only) to 3: the same 2 % target
    A, m = operator_matrix(particle_set("jitter", 48, 1), kernel="cubic", h_factor=h_factor)
    eigen = eigen_limit(A, m, "modified-euler", symmetric=True)
    measured = measured_limit(A, m, "modified-euler", steps=1000, rtol=1e-3)
    assert 1 - 1e-3 <= measured / eigen <= 1.02


@pytest.mark.parametrize("jitter", [0.0, 0.25, 0.49])
def test_eigen_limit_holds_from_order_to_strong_disorder(jitter):
    # disorder up to 49 % of a spacing per axis (2D): the same 2 % target
    A, m = operator_matrix(particle_set("jitter", 12, 2, jitter=jitter, seed=5), kernel="cubic")
    eigen = eigen_limit(A, m, "modified-euler", symmetric=True)
    measured = measured_limit(A, m, "modified-euler", steps=1000, rtol=1e-3)
    assert 1 - 1e-3 <= measured / eigen <= 1.02


def test_one_percent_either_side_of_the_measured_limit():
    # the measured limit is sharp: 1 % below it a run decays, 1 % above it grows by about
    # (1.02)^1000 on the worst mode
    A, m = operator_matrix(particle_set("jitter", 10, 3, seed=2), kernel="wendland-c2")
    measured = measured_limit(A, m, "euler", steps=1000, rtol=1e-3)
    assert amplification(A, m, "euler", 0.99 * measured, steps=1000) <= 1.0
    assert amplification(A, m, "euler", 1.01 * measured, steps=1000) > 1e3


def test_cubic_at_h_equal_spacing_is_the_three_point_stencil():
    # at h = spacing the 1D cubic reaches only the nearest neighbours (W' vanishes at r = 2h):
    # W'(1) = -1/2 and rho = W(0) + 2 W(1) = 2/3 + 2/6 = 1, so Brookshaw's row is the
    # finite-difference stencil [1, -2, 1] and Euler's limit the explicit criterion
    # dt kappa/dx^2 = 2/4 = 1/2; both to round-off (1e-12). Every row, the wrapped ones too:
    # the lattice is periodic
    A, _ = operator_matrix(particle_set("lattice", 16, 1), kernel="cubic", h_factor=1.0)
    stencil = -2.0 * np.eye(16) + np.roll(np.eye(16), 1, axis=1) + np.roll(np.eye(16), -1, axis=1)
    np.testing.assert_allclose(A.toarray(), stencil, rtol=0, atol=1e-12)
    assert lattice_symbol(np.array([np.pi]), kernel="cubic", dim=1,
                          h_factor=1.0) == pytest.approx(-4.0, abs=1e-12)
    assert symbol_limit(kernel="cubic", dim=1, h_factor=1.0,
                        integrator="euler") == pytest.approx(0.5, abs=1e-12)


@pytest.mark.parametrize("integrator", EXPLICIT)
def test_smallest_set_has_finite_positive_limits(integrator):
    # N = 8 (a periodic 1D lattice of 8, the smallest of benchmarks/bench_particle_number.py):
    # its box of 8 spacings still holds the cubic's reach of 3 spacings, the zone's edge
    # k = pi/spacing is one of its 8 waves, and every limit is a finite positive number with
    # Gershgorin safe and the measured limit within the 2 % target of the eigen-limit
    limits = stability_limits(kernel="cubic", dim=1, h_factor=1.5, integrator=integrator,
                              placement="lattice", n=8, steps=1000)
    values = [limits.continuum, limits.lattice, limits.eigen, limits.measured, limits.gershgorin]
    assert all(np.isfinite(v) and v > 0 for v in values)
    assert limits.gershgorin <= limits.eigen
    assert 1 - 1e-3 <= limits.measured / limits.eigen <= 1.02
