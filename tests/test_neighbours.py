"""Neighbour lists against brute force, CSR twins, summation density."""

import numpy as np
import pytest

from sphverify.sph.density import summation_density
from sphverify.sph.neighbours import find_neighbours, pairs_to_csr


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_pairs_match_brute_force(rng, dim):
    x = rng.random((300, dim))
    h = 0.05 * (1.0 + rng.random(300)) * (300 ** (1 - 1 / dim) if dim == 1 else 1.0)
    nl = find_neighbours(x, h)
    i, j = nl.pairs()
    found = set(zip(i.tolist(), j.tolist()))
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
    support = 2.0 * 0.5 * (h[:, None] + h[None, :])
    expected = {(a, b) for a, b in zip(*np.nonzero((d < support) & (d > 0)))}
    # pairs exactly at the support edge carry zero weight; random reals never land there
    assert found == expected


def test_csr_numba_matches_numpy(rng):
    first = rng.integers(0, 100, 500)
    second = (first + 1 + rng.integers(0, 98, 500)) % 100
    a = pairs_to_csr(100, first, second)
    b = pairs_to_csr(100, first, second, jit=False)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


@pytest.mark.parametrize("kernel", ["cubic", "wendland-c2", "wendland-c4", "gaussian"])
def test_density_of_a_lattice_is_its_mass_per_volume(kernel):
    x = np.arange(-30.0, 31.0)[:, None] * 0.1
    rho = summation_density(x, 0.1, 0.2, kernel=kernel)
    # the lattice sum of a normalised kernel at h = 2 spacings: within 1e-3 of 1 in the
    # middle (the cubic spline's lattice error at this h is about 2e-4)
    assert rho[30] == pytest.approx(1.0, abs=1e-3)


def test_density_numba_matches_numpy(rng):
    x = rng.random((400, 3))
    h = 0.1 * (1 + 0.3 * rng.random(400))
    m = 0.5 + rng.random(400)
    a = summation_density(x, m, h)
    b = summation_density(x, m, h, backend="numpy")
    assert np.abs(a - b).max() <= 1e-12 * a.max()


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_squared_distance_is_the_axis_ordered_sum(rng, dim):
    # the one r^2 every compiled pair loop inlines: the components' squares summed in axis
    # order, the 3D written-out form included, so the same bits as numpy's left-to-right sum
    import numba

    from sphverify.sph.neighbours import squared_distance

    @numba.njit
    def all_pairs(x):
        out = np.empty((x.shape[0], x.shape[0]))
        for i in range(x.shape[0]):
            for j in range(x.shape[0]):
                out[i, j] = squared_distance(x, i, j)
        return out

    x = rng.random((40, dim))
    d = x[:, None, :] - x[None, :, :]
    want = d[..., 0] * d[..., 0]
    for a in range(1, dim):
        want = want + d[..., a] * d[..., a]
    np.testing.assert_array_equal(all_pairs(x), want)
