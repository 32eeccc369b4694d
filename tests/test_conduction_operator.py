"""The fixed-particle Brookshaw operator (precomputed pair weights): agreement with
conduction_rate, the numpy twin, thread count, the premultiplied rate function, the sparse
matrix, conservation, the sign of the weights, bad input."""

import numba
import numpy as np
import pytest
import scipy.sparse

from sphverify.sph import (ConductionOperator, conduction_operator, conduction_rate,
                           find_neighbours, kernel_names)

EPS = np.finfo(float).eps
MEANS = ["arithmetic", "harmonic"]
K_FIELDS = ["per-particle", "constant"]


def random_particles(rng, n, dim):
    x = rng.random((n, dim))
    spacing = n ** (-1.0 / dim)
    h = 1.3 * spacing * (1.0 + 0.3 * rng.random(n))  # per-particle h: h_ij is the mean
    m = 0.5 + rng.random(n)
    rho = 0.5 + rng.random(n)
    T = rng.random(n)
    k = 0.1 + rng.random(n)
    return x, m, rho, h, T, k


def conductivity(k, field):
    return k if field == "per-particle" else 0.7


@pytest.mark.parametrize("k_field", K_FIELDS)
@pytest.mark.parametrize("mean", MEANS)
@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("kernel", kernel_names())
def test_rate_matches_conduction_rate(rng, kernel, dim, mean, k_field):
    x, m, rho, h, T, k = random_particles(rng, 400, dim)
    k = conductivity(k, k_field)
    nl = find_neighbours(x, h, kernel=kernel)
    op = conduction_operator(x, m, rho, h, kernel=kernel, mean=mean, neighbours=nl)
    reference = conduction_rate(x, m, rho, h, T, k, kernel=kernel, mean=mean, neighbours=nl)
    # The same pair terms with their factors multiplied in another order (a few ulp per term;
    # with constant k the conductivity multiplies the row sum, not each term): measured below
    # 1.1e-15 of the largest rate, and 1e-14 leaves a margin.
    assert np.abs(op.rate(T, k) - reference).max() <= 1e-14 * np.abs(reference).max()
    # Built without the caller's list, the operator finds the same one.
    fresh = conduction_operator(x, m, rho, h, kernel=kernel, mean=mean)
    np.testing.assert_array_equal(fresh.rate(T, k), op.rate(T, k))


@pytest.mark.parametrize("mean", MEANS)
@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("kernel", kernel_names())
def test_numpy_twin_matches_jitted(rng, kernel, dim, mean):
    x, m, rho, h, T, k = random_particles(rng, 400, dim)
    nl = find_neighbours(x, h, kernel=kernel)
    jit = conduction_operator(x, m, rho, h, kernel=kernel, mean=mean, neighbours=nl)
    twin = conduction_operator(x, m, rho, h, kernel=kernel, mean=mean, neighbours=nl,
                               backend="numpy")
    # The same formulas in the same order; the kernels' powers (s**3 ...) may round one ulp
    # apart between numpy and the jitted scalar code, and the rows are summed in the same
    # order, so the weights agree to a few ulp and the rates to 1e-14 of the largest.
    c_jit, c_twin = jit.pairs()[2], twin.pairs()[2]
    assert np.abs(c_jit - c_twin).max() <= 8 * EPS * c_jit.max()
    for kv in (k, 0.7):
        rate = jit.rate(T, kv)
        assert np.abs(twin.rate(T, kv) - rate).max() <= 1e-14 * np.abs(rate).max()


@pytest.mark.parametrize("k_field", K_FIELDS)
@pytest.mark.parametrize("mean", MEANS)
def test_results_do_not_depend_on_thread_count(rng, mean, k_field):
    x, m, rho, h, T, k = random_particles(rng, 3000, 3)
    k = conductivity(k, k_field)
    op = conduction_operator(x, m, rho, h, mean=mean)
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = op.rate(T, k, parallel=True)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = op.rate(T, k, parallel=True)
    finally:
        numba.set_num_threads(threads)
    # each row is summed by one thread, in CSR order, by the same row function: the same
    # bits for any thread count, and the same as the serial loop
    np.testing.assert_array_equal(one, two)
    np.testing.assert_array_equal(one, op.rate(T, k))


@pytest.mark.parametrize("parallel", [False, True], ids=["serial", "parallel"])
@pytest.mark.parametrize("k_field", K_FIELDS)
@pytest.mark.parametrize("mean", MEANS)
def test_rate_function_gives_the_bits_of_rate(rng, mean, k_field, parallel):
    x, m, rho, h, T, k = random_particles(rng, 1000, 3)
    k = conductivity(k, k_field)
    op = conduction_operator(x, m, rho, h, mean=mean)
    rate = op.rate_function(k, parallel=parallel)
    # the weights multiplied by kappa_ij with the row's own arithmetic, the products then
    # summed in the same order: the same bits
    np.testing.assert_array_equal(rate(T), op.rate(T, k))
    with pytest.raises(ValueError, match=r"temperature T .* particle 3 .* nan"):
        rate(np.where(np.arange(op.n) == 3, np.nan, T))


@pytest.mark.parametrize("k_field", K_FIELDS)
@pytest.mark.parametrize("mean", MEANS)
@pytest.mark.parametrize("dim", [1, 3])
def test_matrix_times_temperature_is_the_rate(rng, dim, mean, k_field):
    x, m, rho, h, T, k = random_particles(rng, 500, dim)
    k = conductivity(k, k_field)
    op = conduction_operator(x, m, rho, h, mean=mean)
    A = op.matrix(k)
    rate = op.rate(T, k)
    # A T sums A_ij T_j and adds A_ii T_i, the rate sums A_ij (T_j - T_i): both are sums of
    # at most L + 1 terms (L the longest row), each off by at most (L + 2) eps times the sum
    # of the absolute terms (the bound on recursive summation, Higham 2002, eq. 4.4)
    longest = int(np.diff(A.indptr).max())
    bound = 2 * (longest + 2) * EPS * (abs(A) @ np.abs(T))
    assert np.all(np.abs(A @ T - rate) <= bound)
    # off-diagonal entries are non-negative (heat flows downhill), rows sum to zero
    off = A - scipy.sparse.diags(A.diagonal())
    assert off.data.min() >= 0.0
    ones = np.ones(op.n)
    assert np.all(np.abs(A @ ones) <= 2 * (longest + 2) * EPS * (abs(A) @ ones))


@pytest.mark.parametrize("k_field", K_FIELDS)
@pytest.mark.parametrize("mean", MEANS)
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_total_energy_is_conserved(rng, dim, mean, k_field):
    x, m, rho, h, T, k = random_particles(rng, 600, dim)
    k = conductivity(k, k_field)
    rate = conduction_operator(x, m, rho, h, mean=mean).rate(T, k)
    # m_i c_ij kappa_ij = m_j c_ji kappa_ji up to a few ulp (the pair factor W'(r)/r is
    # symmetric to the last bit, the masses and densities are multiplied in another order), so
    # the pair terms cancel up to ~1e-16 of each, far below 1e-12 of their sum
    assert abs(np.sum(m * rate)) <= 1e-12 * np.sum(np.abs(m * rate))


@pytest.mark.parametrize("kernel", kernel_names())
def test_heat_flows_from_hot_to_cold(rng, kernel):
    x, m, rho, h, T, k = random_particles(rng, 500, 2)
    op = conduction_operator(x, m, rho, h, kernel=kernel)
    i, j, c = op.pairs()
    assert c.min() >= 0.0
    # the pairs are the neighbour list's, in the caller's order
    li, lj = find_neighbours(x, h, kernel=kernel).pairs()
    np.testing.assert_array_equal(i, li)
    np.testing.assert_array_equal(j, lj)
    # one hot particle: it cools, nobody else does
    hot = np.zeros(op.n)
    hot[7] = 1.0
    rate = op.rate(hot, k)
    assert rate[7] < 0.0
    assert np.delete(rate, 7).min() >= 0.0
    assert rate[j[i == 7]].min() > 0.0


def test_pairs_are_the_brookshaw_coefficients(rng):
    x, m, rho, h, T, k = random_particles(rng, 400, 3)
    op = conduction_operator(x, m, rho, h, mean="harmonic")
    i, j, c = op.pairs()
    ref_i, ref_j, ref_c = ConductionOperator(x, m, h, mean="harmonic").brookshaw_coefficients(
        k, rho)
    np.testing.assert_array_equal(i, ref_i)
    np.testing.assert_array_equal(j, ref_j)
    kappa = 4.0 * k[i] * k[j] / (k[i] + k[j])
    # the same factors multiplied in another order: a few ulp
    np.testing.assert_allclose(c * kappa, ref_c, rtol=8 * EPS, atol=0.0)


def test_uniform_temperature_gives_no_heating(rng):
    x, m, rho, h, T, k = random_particles(rng, 300, 3)
    op = conduction_operator(x, m, rho, h)
    # T_j - T_i = 0 exactly in every pair term
    assert not op.rate(1.5, k).any()
    assert op.bytes_per_pair == 12.0


def test_strided_and_integer_input_is_accepted(rng):
    x, m, rho, h, T, k = random_particles(rng, 300, 2)
    op = conduction_operator(x, m, rho, h)
    block = np.stack([T, k], axis=1)  # columns are strided views
    np.testing.assert_array_equal(op.rate(block[:, 0], block[:, 1]), op.rate(T, k))
    np.testing.assert_array_equal(op.rate(np.arange(300), 2), op.rate(np.arange(300.0), 2.0))


def bad_temperature(n):
    T = np.ones(n)
    T[7] = np.nan
    return T


def bad_conductivity(n, value):
    k = np.ones(n)
    k[7] = value
    return k


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("parallel", [False, True], ids=["serial", "parallel"])
@pytest.mark.parametrize("T,k,message", [
    pytest.param(bad_temperature(30), 1.0, r"temperature T .* particle 7 .* nan", id="nan-T"),
    pytest.param(bad_temperature(30), np.ones(30), r"temperature T .* particle 7 .* nan",
                 id="nan-T-k-array"),
    pytest.param(np.full(30, np.inf), 1.0, r"temperature T must be finite; particle 0",
                 id="inf-T"),
    pytest.param(np.ones(30), bad_conductivity(30, 0.0), r"conductivity k .* particle 7 .* 0\.0",
                 id="zero-k"),
    pytest.param(np.ones(30), bad_conductivity(30, -2.0), r"conductivity k .* particle 7 .* -2\.0",
                 id="negative-k"),
    pytest.param(np.ones(30), bad_conductivity(30, np.nan), r"conductivity k .* particle 7 .* nan",
                 id="nan-k"),
    pytest.param(np.ones(30), bad_conductivity(30, np.inf), r"conductivity k .* particle 7 .* inf",
                 id="inf-k"),
    pytest.param(np.ones(30), -1.0, r"conductivity k .* k = -1\.0", id="negative-scalar-k"),
    pytest.param(np.ones(29), 1.0, r"temperature T .* shape \(30,\), got shape \(29,\)",
                 id="short-T"),
    pytest.param(np.ones((30, 1)), 1.0, r"temperature T .* got shape \(30, 1\)", id="2d-T"),
    pytest.param(np.ones(30), np.ones(31), r"conductivity k .* got shape \(31,\)",
                 id="short-k"),
])
def test_bad_rate_input_is_named(T, k, message, backend, parallel):
    x = np.random.default_rng(1).random((30, 2))
    op = conduction_operator(x, 1.0, 1.0, 0.3, backend=backend)
    with pytest.raises(ValueError, match=message):
        op.rate(T, k, parallel=parallel)


def test_rate_function_refuses_bad_conductivity():
    x = np.random.default_rng(1).random((30, 2))
    op = conduction_operator(x, 1.0, 1.0, 0.3)
    with pytest.raises(ValueError, match=r"conductivity k .* particle 7 .* -2\.0"):
        op.rate_function(bad_conductivity(30, -2.0))
    with pytest.raises(ValueError, match=r"conductivity k .* got shape \(3,\)"):
        op.rate_function(np.ones(3))


@pytest.mark.parametrize("change,message", [
    pytest.param(dict(rho=-1.0), "density rho", id="negative-rho"),
    pytest.param(dict(m=np.full(30, np.nan)), "mass m", id="nan-mass"),
    pytest.param(dict(h=0.0), "smoothing length", id="zero-h"),
    pytest.param(dict(x=np.full((30, 2), np.inf)), "not finite", id="inf-position"),
    pytest.param(dict(x=np.ones((30, 4))), r"shape \(N, d\)", id="4d-positions"),
    pytest.param(dict(kernel="quartic"), "'quartic'", id="unknown-kernel"),
    pytest.param(dict(mean="geometric"), "'geometric'", id="unknown-mean"),
    pytest.param(dict(backend="cuda"), "'cuda'", id="unknown-backend"),
    pytest.param(dict(neighbours=find_neighbours(np.random.default_rng(2).random((20, 2)), 0.3)),
                 "built for 20 particles", id="list-for-other-particles"),
])
def test_bad_build_input_is_named(change, message):
    args = dict(x=np.random.default_rng(1).random((30, 2)), m=1.0, rho=1.0, h=0.3) | change
    x, m, rho, h = (args.pop(name) for name in ("x", "m", "rho", "h"))
    with pytest.raises(ValueError, match=message):
        conduction_operator(x, m, rho, h, **args)
