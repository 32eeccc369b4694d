"""Brookshaw and double-summation operators: numba against numpy, conservation, thread count,
consistency on a lattice, bad input."""

import numba
import numpy as np
import pytest

from sphverify.sph import ConductionOperator, conduction_rate, find_neighbours
from sphverify.sph.kernels import KERNELS
from sphverify.sph.particles import lattice

VARIANTS = [("brookshaw", "arithmetic"), ("brookshaw", "harmonic"), ("double-sum", "arithmetic"),
            ("double-adjoint", "arithmetic")]


def random_particles(rng, n, dim):
    x = rng.random((n, dim))
    spacing = n ** (-1.0 / dim)
    h = 1.3 * spacing * (1.0 + 0.3 * rng.random(n))  # variable h exercises h_ij = mean
    m = 0.5 + rng.random(n)
    rho = 0.5 + rng.random(n)
    T = rng.random(n)
    k = 0.1 + rng.random(n)
    return x, m, rho, h, T, k


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("operator,mean", VARIANTS)
def test_numba_matches_numpy_twin(rng, dim, operator, mean):
    x, m, rho, h, T, k = random_particles(rng, 600, dim)
    jit = conduction_rate(x, m, rho, h, T, k, operator=operator, mean=mean)
    twin = conduction_rate(x, m, rho, h, T, k, operator=operator, mean=mean, backend="numpy")
    # the same arithmetic in the same order; only summation of rows may differ in rounding
    assert np.abs(jit - twin).max() <= 1e-12 * np.abs(jit).max()


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("operator,mean", VARIANTS)
def test_total_energy_is_conserved(rng, dim, operator, mean):
    x, m, rho, h, T, k = random_particles(rng, 600, dim)
    rate = conduction_rate(x, m, rho, h, T, k, operator=operator, mean=mean)
    # antisymmetric pair terms: the sum cancels up to rounding of ~1e-16 per term
    assert abs(np.sum(m * rate)) <= 1e-12 * np.sum(np.abs(m * rate))


@pytest.mark.parametrize("operator", ["brookshaw", "double-sum", "double-adjoint"])
def test_results_do_not_depend_on_thread_count(rng, operator):
    x, m, rho, h, T, k = random_particles(rng, 3000, 3)
    nl = find_neighbours(x, h)
    op = ConductionOperator(x, m, h, operator=operator, neighbours=nl, parallel=True)
    serial = ConductionOperator(x, m, h, operator=operator, neighbours=nl).rate(T, k, rho)
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = op.rate(T, k, rho)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = op.rate(T, k, rho)
    finally:
        numba.set_num_threads(threads)
    # each row is summed by one thread in CSR order: identical bits for any thread count
    np.testing.assert_array_equal(one, many)
    np.testing.assert_array_equal(one, serial)


def test_caller_order_does_not_change_results(rng):
    x, m, rho, h, T, k = random_particles(rng, 800, 3)
    rate = conduction_rate(x, m, rho, h, T, k)
    p = rng.permutation(len(x))
    shuffled = conduction_rate(x[p], m[p], rho[p], h[p], T[p], k[p])
    np.testing.assert_allclose(shuffled, rate[p], rtol=1e-13, atol=1e-13 * np.abs(rate).max())


def test_heat_flows_from_hot_to_cold():
    x = np.array([[0.0], [0.5]])
    rate = conduction_rate(x, 1.0, 1.0, 0.5, [2.0, 1.0], 1.0)
    assert rate[0] < 0 < rate[1]


@pytest.mark.parametrize("kernel", list(KERNELS))
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_lattice_second_derivative_of_quadratic(kernel, dim):
    # On a lattice the operator with k = 1 applied to T = |x|^2 gives 2 d times the discrete
    # second moment of the kernel, within its lattice quadrature error at h = 1.5 spacings
    # (measured below 2% for the cubic spline, the least smooth of them).
    side = {1: 40, 2: 24, 3: 14}[dim]
    x = lattice(side, dim)
    spacing = 1.0 / side
    centre = np.full(dim, 0.5)
    T = np.sum((x - centre) ** 2, axis=1)
    rate = conduction_rate(x, spacing**dim, 1.0, 1.5 * spacing, T, 1.0, kernel=kernel)
    middle = np.argmin(np.sum((x - centre) ** 2, axis=1))
    assert rate[middle] == pytest.approx(2.0 * dim, rel=0.02)


def test_bad_inputs_are_named():
    x = np.random.default_rng(1).random((20, 2))
    with pytest.raises(ValueError, match="density rho"):
        conduction_rate(x, 1.0, -1.0, 0.2, 1.0, 1.0)
    with pytest.raises(ValueError, match="smoothing length"):
        conduction_rate(x, 1.0, 1.0, 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="temperature T"):
        conduction_rate(x, 1.0, 1.0, 0.2, np.full(20, np.nan), 1.0)
    with pytest.raises(ValueError, match=r"shape \(20,\)"):
        conduction_rate(x, 1.0, 1.0, 0.2, np.ones(19), 1.0)
    with pytest.raises(ValueError, match="'quartic'"):
        conduction_rate(x, 1.0, 1.0, 0.2, 1.0, 1.0, kernel="quartic")
    with pytest.raises(ValueError, match="'geometric'"):
        conduction_rate(x, 1.0, 1.0, 0.2, 1.0, 1.0, mean="geometric")
    with pytest.raises(ValueError, match="not finite"):
        conduction_rate(np.full((3, 1), np.inf), 1.0, 1.0, 0.2, 1.0, 1.0)
    with pytest.raises(ValueError, match="shape"):
        conduction_rate(np.ones((5, 4)), 1.0, 1.0, 0.2, 1.0, 1.0)


def test_coincident_particles_are_named():
    x = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.0]])
    with pytest.raises(ValueError, match="coincident particles"):
        find_neighbours(x, 0.1)


def test_neighbour_list_for_other_particles_is_refused(rng):
    x = rng.random((50, 3))
    nl = find_neighbours(x, 0.2)
    with pytest.raises(ValueError, match="built for 50 particles"):
        conduction_rate(x[:40], 1.0, 1.0, 0.2, 1.0, 1.0, neighbours=nl)
    with pytest.raises(ValueError, match="other smoothing lengths"):
        conduction_rate(x, 1.0, 1.0, 0.3, 1.0, 1.0, neighbours=nl)
