"""Neighbour lists against brute force and against the former cKDTree path
(benchmarks/reference_neighbours.py), CSR twins, summation density."""

import numpy as np
import pytest

from benchmarks.reference_neighbours import find_neighbours_kdtree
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

    from sphverify.sph.cell_search import squared_distance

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


# -- the compiled cell search against the former cKDTree path ----------------------------------

def _pair_set(nl):
    return set(zip(*(a.tolist() for a in nl.pairs())))


def _assert_same_list(x, h, kernel="cubic"):
    new = find_neighbours(x, h, kernel=kernel)
    old = find_neighbours_kdtree(x, h, kernel=kernel)
    assert _pair_set(new) == _pair_set(old)
    assert new.n_pairs == old.n_pairs
    n = len(x)
    # order a permutation, CSR over the ordered particles, rows sorted, no self pairs,
    # symmetric (row a holds b iff row b holds a)
    np.testing.assert_array_equal(np.sort(new.order), np.arange(n))
    assert new.indptr[0] == 0 and new.indptr[-1] == new.indices.size
    rows = np.repeat(np.arange(n), np.diff(new.indptr))
    assert (new.indices != rows).all()
    assert all((np.diff(new.indices[new.indptr[a]:new.indptr[a + 1]]) > 0).all()
               for a in range(n))
    fwd = set(zip(rows.tolist(), new.indices.tolist()))
    assert fwd == {(b, a) for a, b in fwd}
    assert new.indices.flags.owndata and new.indices.dtype == np.int64
    assert (new.n, new.dim, new.kernel) == (old.n, old.dim, old.kernel)
    np.testing.assert_array_equal(new.h, old.h)
    return new


def _lattice(rng, side, dim, jitter):
    axes = [np.arange(side, dtype=float)] * dim
    x = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)
    return x + rng.uniform(-jitter, jitter, x.shape)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("variable", [False, True])
@pytest.mark.parametrize("kernel", ["cubic", "gaussian"])
def test_cell_search_is_the_kdtree_list_random(rng, dim, variable, kernel):
    n = {1: 400, 2: 900, 3: 1500}[dim]
    x = rng.random((n, dim)) * [3.0, 1.0, 0.5][:dim] - 0.7  # an anisotropic box off the origin
    h = 0.6 * n ** (-1.0 / dim)
    if variable:
        h = h * (0.5 + rng.random(n))
    _assert_same_list(x, h, kernel)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("variable", [False, True])
def test_cell_search_is_the_kdtree_list_jittered_lattice(rng, dim, variable):
    side = {1: 300, 2: 30, 3: 11}[dim]
    x = _lattice(rng, side, dim, 0.1)
    x = x[rng.permutation(len(x))]  # the caller's order does not matter
    h = np.full(len(x), 1.2)
    if variable:
        h *= 1.0 + 0.3 * np.sin(x[:, 0])
    nl = _assert_same_list(x, h)
    assert nl.mean_neighbours > {1: 3, 2: 10, 3: 40}[dim]


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_cell_search_keeps_pairs_at_the_support_as_before(rng, dim):
    # integer lattices: many pairs at exactly representable r^2 = k, and the support put on
    # them and a few roundings to either side. One h: the former test r^2 <= (q_s h)^2 keeps a
    # pair at the support; variable h (alternating, mean the same): sqrt(r^2) < q_s (h_i+h_j)/2
    # does not. Both implementations apply the same floating-point test.
    side = {1: 40, 2: 12, 3: 6}[dim]
    x = _lattice(rng, side, dim, 0.0) * 0.5 + 3.0  # spacing 0.5: differences still exact
    r = {1: 1.5, 2: 2.5, 3: 1.5}[dim]  # lattice distances, r and r^2 exact: (1.5, 2), (1, 1, .5)
    for k in range(-3, 4):
        h = r / 2.0 * (1.0 + k * 2.0**-52)
        _assert_same_list(x, np.full(len(x), h))
        h_var = np.where(np.arange(len(x)) % 2 == 0, h * 0.75, h * 1.25)
        _assert_same_list(x, h_var)
    i, j = find_neighbours(x, r / 2.0).pairs()
    assert (np.sum((x[i] - x[j]) ** 2, axis=1) == r * r).any()  # pairs at the support kept
    h_var = np.where(np.arange(len(x)) % 2 == 0, r / 2.0 * 0.75, r / 2.0 * 1.25)
    i, j = find_neighbours(x, h_var).pairs()
    assert not ((np.sum((x[i] - x[j]) ** 2, axis=1) == r * r) & (i % 2 != j % 2)).any()


def test_cell_search_pairs_within_roundings_of_the_mean_support(rng):
    # isolated pairs in random directions, each pair's h set so that q_s (h_i + h_j)/2 is its
    # distance to within a few roundings (both h differ, the pairs' h differ from each other)
    m = 600
    centres = _lattice(rng, 10, 3, 0.0)[:m] * 10.0
    direction = rng.normal(size=(m, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    d = 1.0 + rng.random(m)
    x = np.concatenate([centres, centres + d[:, None] * direction])
    dist = np.linalg.norm(x[m:] - x[:m], axis=1)
    split = 0.5 + 0.3 * rng.random(m)
    nudge = 1.0 + rng.integers(-4, 5, m) * 2.0**-53
    h = np.concatenate([dist * split, dist * (1.0 - split)]) * np.tile(nudge, 2)
    nl = _assert_same_list(x, h)
    assert 0 < nl.n_pairs < 2 * m  # some pairs in, some out


def test_cell_search_far_particle_and_tiny_box(rng):
    # one particle far from the rest: the grid's cell count stays bounded, the pairs the same
    x = rng.random((500, 3))
    x[0] = [1e6, -3e5, 2e4]
    _assert_same_list(x, 0.08)
    _assert_same_list(x, 0.08 * (1.0 + rng.random(500)))
    # coordinates large against the spacing (rounding of x -+ reach)
    _assert_same_list(1e7 + rng.random((400, 2)), 0.05)


def test_cell_search_buffer_grows(rng):
    # a dense cluster: more pairs than the first buffer holds, rows carried on after growing
    x = rng.random((300, 2)) * 0.01
    nl = _assert_same_list(x, 0.01)
    assert nl.mean_neighbours > 64 * 1.5


def test_coincident_particles_named_as_before():
    x = np.stack(np.meshgrid(*[np.arange(5.0)] * 3), -1).reshape(-1, 3)
    x = np.vstack([x, x[[17]]])
    for h in (1.0, np.linspace(0.9, 1.1, len(x))):
        with pytest.raises(ValueError, match=f"coincident particles 17 and {len(x) - 1} at "
                                             rf"\[{x[17, 0]}, {x[17, 1]}, {x[17, 2]}\]"):
            find_neighbours(x, h)
        with pytest.raises(ValueError, match=f"coincident particles 17 and {len(x) - 1}"):
            find_neighbours_kdtree(x, h)


def test_a_list_too_large_for_the_machine_is_refused_before_it_is_built(monkeypatch):
    # the pair buffer grows by doubling; past its bound the search raises MemoryError (the
    # command line's one-line exit 2) instead of filling the memory until the system kills it
    import sphverify.sph.cell_search as search

    monkeypatch.setattr(search, "MAX_PAIR_BYTES", 8 * 100_000)
    rng = np.random.default_rng(0)
    x = rng.random((2000, 3))
    with pytest.raises(MemoryError, match="neighbour list of 2000 particles"):
        find_neighbours(x, 0.3)   # about 0.11 of the cube each: ~4e5 pairs
    assert find_neighbours(x, 0.02).n_pairs < 100_000


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("varying", [False, True])
def test_parallel_rows_are_the_serial_rows_for_any_thread_count(rng, dim, varying):
    # every row is scanned by one thread as the serial pass scans it, then the rows are
    # copied side by side: the same order, indptr and indices, bit for bit
    import numba

    n = 6000
    x = rng.random((n, dim)) * n ** (1.0 / dim)
    h = 1.3 * (1.0 + 0.4 * rng.random(n)) if varying else np.full(n, 1.3)
    serial = find_neighbours(x, h, parallel=False)
    old = numba.get_num_threads()
    try:
        for threads in (1, numba.config.NUMBA_NUM_THREADS):
            numba.set_num_threads(threads)
            got = find_neighbours(x, h, parallel=True)
            for name in ("order", "indptr", "indices"):
                np.testing.assert_array_equal(getattr(got, name), getattr(serial, name))
    finally:
        numba.set_num_threads(old)


def test_parallel_rows_survive_their_regions_filling(rng):
    # 64 pairs a row to start with: a dense list (~300 a row) doubles the regions twice
    x = rng.random((3000, 3))
    h = np.full(3000, 0.14)
    serial = find_neighbours(x, h, parallel=False)
    assert serial.mean_neighbours > 128
    got = find_neighbours(x, h, parallel=True)
    np.testing.assert_array_equal(got.indices, serial.indices)
    np.testing.assert_array_equal(got.indptr, serial.indptr)
