"""The compiled summation density against its numpy twin, with one h and with many, and the
same bits whatever the thread count."""

import numba
import numpy as np
import pytest

from sphverify.sph.density import summation_density
from sphverify.sph.neighbours import find_neighbours


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("kernel", ["cubic", "wendland-c2", "wendland-c4", "gaussian"])
@pytest.mark.parametrize("uniform", [True, False])
def test_compiled_density_matches_numpy(rng, dim, kernel, uniform):
    # the compiled rows take 1/h^d out of a uniform row's sum and form 1/hbar by 2/(h_i + h_j):
    # the same sum as the numpy twin's in another rounding, so equal to ~1e-15 relative (a sum
    # of ~60 positive terms), 1e-13 leaving a margin
    n = 400
    x = rng.random((n, dim)) * n ** (1.0 / dim) * 0.1
    h = np.full(n, 0.15) if uniform else 0.15 * (1.0 + 0.3 * rng.random(n))
    m = 0.5 + rng.random(n)
    a = summation_density(x, m, h, kernel=kernel)
    b = summation_density(x, m, h, kernel=kernel, backend="numpy")
    np.testing.assert_allclose(a, b, rtol=1e-13)


@pytest.mark.parametrize("uniform", [True, False])
def test_density_bits_do_not_depend_on_thread_count(rng, uniform):
    # each row is summed by one thread in its CSR order: identical bits serial, on one thread
    # and on every thread numba has
    x = rng.random((3000, 3))
    h = np.full(3000, 0.06) if uniform else 0.06 * (1.0 + 0.3 * rng.random(3000))
    nl = find_neighbours(x, h)
    serial = summation_density(x, 1.0, h, neighbours=nl, parallel=False)
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = summation_density(x, 1.0, h, neighbours=nl, parallel=True)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = summation_density(x, 1.0, h, neighbours=nl, parallel=True)
    finally:
        numba.set_num_threads(threads)
    np.testing.assert_array_equal(one, serial)
    np.testing.assert_array_equal(many, serial)


def test_a_list_of_a_wider_kernel_gives_the_same_density(rng):
    # pairs beyond the kernel's own support weigh exactly zero
    x = rng.random((500, 2))
    h = np.full(500, 0.04)
    wide = find_neighbours(x, h, kernel="gaussian")
    assert wide.n_pairs > find_neighbours(x, h, kernel="cubic").n_pairs
    np.testing.assert_allclose(summation_density(x, 1.0, h, kernel="cubic", neighbours=wide),
                               summation_density(x, 1.0, h, kernel="cubic"), rtol=1e-14)
