"""The compiled variable-h neighbour search against the scipy path it replaced (cKDTree
candidates, scipy.sparse force pairs, kept here as the reference), the neighbour list derived
from the force pairs against a fresh search, and the rates an evaluation gets from it."""

import numba
import numpy as np
import pytest
from scipy import sparse
from scipy.spatial import cKDTree

from sphverify.sph.conduction import conduction_rate
from sphverify.sph.glass import glass_ball
from sphverify.sph import cell_search as search
from sphverify.sph.hydro import Particles, Physics, adapt_smoothing, evaluate, smoothing
from sphverify.sph.hydro.forces import hydro_forces, pair_forces
from sphverify.sph.hydro.smoothing import SmoothingSolution
from sphverify.sph.kernels import get_kernel, shape_scalar
from sphverify.sph.neighbours import find_neighbours, neighbours_from_pairs
from sphverify.sph.surface import SurfaceTerm, detect_surface

KERNEL = get_kernel("cubic")


@numba.njit
def newton_over_csr(m, h0, reach, indptr, indices, r2, eta, kid, dim, sigma, support, tol,
                    max_iter):
    """The library's per-particle Newton step (``smoothing._solve_one``) over given CSR
    candidates, every particle at once: the reference path's iteration. Returns h, rho,
    omega, status (0 converged, 1 out of reach, 2 no convergence) and the most iterations."""
    n = m.shape[0]
    h = h0.copy()
    rho = np.empty(n)
    omega = np.empty(n)
    status = np.zeros(n, dtype=np.int64)
    worst = 0
    w0 = shape_scalar(0.0, kid, dim)
    for i in range(n):
        lo, hi_p = indptr[i], indptr[i + 1]
        mj = np.empty(hi_p - lo)
        for p in range(lo, hi_p):
            mj[p - lo] = m[indices[p]]
        h[i], rho[i], omega[i], status[i], its = smoothing._solve_one(
            m[i], h[i], reach[i], mj, np.sqrt(r2[lo:hi_p]), hi_p - lo, eta, kid, dim, sigma,
            support, tol, max_iter, w0)
        if status[i] == 0:
            worst = max(worst, its)
    return h, rho, omega, status, worst


def reference_smoothing(x, m, h_guess, eta=1.2):
    """The former path: candidates from cKDTree.sparse_distance_matrix (all particles at the
    largest radius: slower than the grouped search, the same pairs), CSR by scipy.sparse, the
    same Newton iteration, force pairs as gather + gather.T."""
    n, dim = x.shape
    h = np.broadcast_to(np.asarray(h_guess, dtype=float), (n,)).copy()
    tree = cKDTree(x)
    for _ in range(20):
        reach = smoothing.REACH * KERNEL.support * h
        found = tree.sparse_distance_matrix(tree, float(reach.max()), output_type="ndarray")
        i, j = found["i"].astype(np.int64), found["j"].astype(np.int64)
        keep = (found["v"] < reach[i]) & (i != j)
        cand = sparse.csr_matrix((np.ones(int(keep.sum())), (i[keep], j[keep])), shape=(n, n))
        cand.sort_indices()
        rows = np.repeat(np.arange(n), np.diff(cand.indptr))
        r2 = np.sum((x[rows] - x[cand.indices]) ** 2, axis=1)
        h, rho, omega, status, _ = newton_over_csr(
            m, h, reach, cand.indptr.astype(np.int64), cand.indices.astype(np.int64), r2, eta,
            KERNEL.kid, dim, KERNEL.sigma(dim), KERNEL.support, smoothing.H_TOLERANCE, 50)
        assert not (status == 2).any()
        if not (status == 1).any():
            break
    r = np.sqrt(r2)
    keep = r < KERNEL.support * h[rows]
    gather = sparse.csr_matrix((np.ones(int(keep.sum())), (rows[keep], cand.indices[keep])),
                               shape=(n, n))
    pairs = (gather + gather.T).tocsr()
    pairs.sort_indices()
    return h, rho, omega, pairs.indptr, pairs.indices


def star_like():
    """A glass ball condensed towards its centre (r -> r^2): h varies ~10x, centre to edge."""
    x, d = glass_ball(8)
    x = x * np.linalg.norm(x, axis=1, keepdims=True)
    m = np.random.default_rng(5).uniform(0.8, 1.2, len(x)) / len(x)
    return x, m, d


def jittered_lattice(side, dim, shuffle):
    dx = 1.0 / side
    axis = (np.arange(side) + 0.5) * dx
    x = np.stack(np.meshgrid(*[axis] * dim, indexing="ij"), axis=-1).reshape(-1, dim)
    rng = np.random.default_rng(11)
    x = x + rng.uniform(-0.1, 0.1, x.shape) * dx
    if shuffle:
        x = x[rng.permutation(len(x))]
    return x, np.full(len(x), dx**dim), 1.2 * dx


CASES = {
    "star-like": star_like,
    "lattice-ordered": lambda: jittered_lattice(14, 3, False),
    "lattice-shuffled": lambda: jittered_lattice(14, 3, True),
    "lattice-2d": lambda: jittered_lattice(40, 2, True),
}


@pytest.fixture(scope="module", params=list(CASES))
def solved(request):
    x, m, h0 = CASES[request.param]()
    return request.param, x, m, adapt_smoothing(x, m, h0), reference_smoothing(x, m, h0)


def test_search_matches_the_scipy_path(solved):
    name, x, m, sol, (h, rho, omega, indptr, indices) = solved
    if name == "star-like":
        assert sol.h.max() / sol.h.min() > 5.0  # the case does exercise strongly varying h
    # the pair set is decided by the same distance tests: identical, row by row, sorted
    np.testing.assert_array_equal(sol.indptr, indptr)
    np.testing.assert_array_equal(sol.indices, indices)
    # the same equations to the same tolerance, but not the same iterates: the reference
    # searches everyone again when one particle outgrows its reach (each restarting Newton
    # from its converged h), the new search only that particle, and the sums run in another
    # order. Each stops at a relative step below 1e-8 with quadratic convergence, so the two
    # h agree to 2e-8; rho and omega are the sums at the h before the last step, rho ~ h^-d,
    # so they may differ by d times the two last steps: 6e-8
    np.testing.assert_allclose(sol.h, h, rtol=2e-8, atol=0)
    np.testing.assert_allclose(sol.rho, rho, rtol=6e-8, atol=0)
    np.testing.assert_allclose(sol.omega, omega, rtol=6e-8, atol=0)


def test_force_pairs_in_space_order_are_the_caller_pairs(solved):
    _, x, _, sol, _ = solved
    n = len(x)
    rows = np.repeat(np.arange(n), np.diff(sol.space_indptr))
    space = sparse.csr_matrix((np.ones(rows.size), (sol.order[rows],
                                                    sol.order[sol.space_indices])), (n, n))
    caller = sparse.csr_matrix((np.ones(sol.indices.size), sol.indices, sol.indptr), (n, n))
    assert (space != caller).nnz == 0
    assert space.max() == 1.0  # no pair written twice in a row


def test_pairs_listed_once_are_half_the_force_pairs(solved):
    _, x, _, sol, _ = solved
    n = len(x)
    rows = np.repeat(np.arange(n), np.diff(sol.pair_indptr))
    half = sparse.csr_matrix((np.ones(rows.size), (rows, sol.pair_indices)), (n, n))
    full = sparse.csr_matrix((np.ones(sol.space_indices.size), sol.space_indices,
                              sol.space_indptr), (n, n))
    # each unordered pair of the force pairs in exactly one of its two rows
    assert half.max() == 1.0 and half.multiply(half.T).nnz == 0
    assert ((half + half.T) != full).nnz == 0
    # and its r^2 is the recomputed one, to the bit (the search's own)
    xs = x[sol.order]
    d = xs[rows] - xs[sol.pair_indices]
    np.testing.assert_array_equal(sol.pair_r2, np.sum(d * d, axis=1))


def test_pair_forces_are_the_row_by_row_forces(solved):
    """The pair-symmetric loop in space order against hydro_forces row by row in the caller's
    order, with viscosity on (random velocities: about half the pairs approach) and a
    softening term: the same equations, each particle's sums in another order."""
    _, x, m, sol, _ = solved
    n, dim = x.shape
    rng = np.random.default_rng(3)
    v = rng.normal(size=(n, dim))
    P = sol.rho ** (5 / 3) * rng.uniform(0.5, 1.5, n)
    c = np.sqrt(5 / 3 * P / sol.rho)
    zeta = rng.uniform(0.0, 0.1, n) * P / sol.rho**2
    want = hydro_forces(x, v, m, sol.h, sol.rho, sol.omega, P, c, sol.indptr, sol.indices,
                        zeta=zeta)
    got = pair_forces(x, v, m, P, c, sol, zeta=zeta)
    # sums of ~60 terms in another order: round-off ~1e-15 of the largest term
    for a, b in zip(got[:2], want[:2]):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())
    # mu_ij is the same bits from either side (v_ij . r_ij flips both signs) and a maximum
    # does not depend on the order: equal
    np.testing.assert_array_equal(got[2], want[2])
    assert (got[2] > 0).mean() > 0.5  # the viscosity is exercised
    # momentum: every pair adds opposite forces, conserved to round-off of the sum
    total = np.abs(m[:, None] * got[0]).sum(axis=0)
    assert np.all(np.abs((m[:, None] * got[0]).sum(axis=0)) < 1e-12 * total)


@pytest.mark.parametrize("kernel", ["wendland-c2", "gaussian"])
def test_pair_forces_with_other_kernels(kernel):
    # the general kernel path of both loops (the cubic spline has its own): the same forces
    x, m, d = jittered_lattice(8, 3, True)
    sol = adapt_smoothing(x, m, d, kernel=kernel)
    v = np.random.default_rng(4).normal(size=x.shape)
    P, c = sol.rho ** (5 / 3), np.ones(len(x))
    want = hydro_forces(x, v, m, sol.h, sol.rho, sol.omega, P, c, sol.indptr, sol.indices,
                        kernel=kernel)
    got = pair_forces(x, v, m, P, c, sol, kernel=kernel)
    # sums in another order: round-off ~1e-15 of the largest term
    for a, b in zip(got[:2], want[:2]):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())
    np.testing.assert_array_equal(got[2], want[2])


def test_pair_forces_refuse_other_particles():
    x, m, d = jittered_lattice(5, 3, False)
    sol = adapt_smoothing(x, m, d)
    v, P = np.zeros_like(x), np.ones(len(x))
    with pytest.raises(ValueError, match=r"positions must be \(125, d\).*got shape \(124, 3\)"):
        pair_forces(x[:-1], v, m, P, P, sol)
    with pytest.raises(ValueError, match=r"velocities .* got \(125, 2\)"):
        pair_forces(x, v[:, :2], m, P, P, sol)
    with pytest.raises(ValueError, match=r"P must be a scalar .* got shape \(3,\)"):
        pair_forces(x, v, m, np.ones(3), P, sol)


def test_derived_neighbour_list_is_the_fresh_search(solved):
    _, x, _, sol, _ = solved
    nl = sol.neighbour_list(x)
    nl.check(x, sol.h)  # built for these x and h: the operators accept it
    fresh = find_neighbours(x, sol.h)
    got = set(zip(*(a.tolist() for a in nl.pairs())))
    want = set(zip(*(a.tolist() for a in fresh.pairs())))
    # the same test |r_ij| < q_s (h_i + h_j)/2 on the same floats: the same set; pairs exactly
    # at the edge have zero weight and random reals never land there
    assert got == want
    assert nl.n_pairs == fresh.n_pairs


def test_carried_squared_distances_are_the_recomputed_ones(solved):
    _, x, _, sol, _ = solved
    xs = x[sol.order]
    rows = np.repeat(np.arange(len(x)), np.diff(sol.space_indptr))
    d = xs[rows] - xs[sol.space_indices]
    # the search's r^2, carried to both rows of a pair: (x_j - x_i)^2 = (x_i - x_j)^2 to the
    # bit (negation is exact) and the components summed in one order, so bit-identical
    np.testing.assert_array_equal(sol.space_r2, np.sum(d * d, axis=1))
    # the list derived from them is the list that recomputes them, index for index
    carried = sol.neighbour_list(x)
    computed = neighbours_from_pairs(x, sol.h, sol.order, sol.space_indptr, sol.space_indices)
    np.testing.assert_array_equal(carried.indptr, computed.indptr)
    np.testing.assert_array_equal(carried.indices, computed.indices)


def test_pairs_survive_the_buffers_growing(monkeypatch):
    x, m, d = star_like()
    sol = adapt_smoothing(x, m, d)
    # the per-particle candidate buffer (8 GATHER_PER_PARTICLE) and the pair buffers start
    # 1 a particle: both regrow several times, each short particle done again from its start
    monkeypatch.setattr(smoothing, "GATHER_PER_PARTICLE", 1)
    again = adapt_smoothing(x, m, d)
    np.testing.assert_array_equal(again.indices, sol.indices)
    # the same sums in the same order from the same start: bit-identical
    np.testing.assert_array_equal(again.h, sol.h)
    np.testing.assert_array_equal(again.rho, sol.rho)


@pytest.mark.parametrize("far", [[1e6, 0.0, 0.0], [1e6, 1e6, 1e6]])
def test_far_particle_bounds_the_grid_and_keeps_the_pairs(far):
    # one particle 1e6 away would ask for ~2.6e9 cells at the small radius on one axis, ~2e28
    # on the diagonal (beyond int64: the count is taken in floats): the grid is capped at
    # MAX_CELLS_PER_PARTICLE cells a particle, the pairs stay exact (brute force)
    rng = np.random.default_rng(2)
    x = np.vstack([rng.random((400, 3)), [far]])
    radius = np.full(len(x), 0.15)
    grid = search.cell_grid(x, radius)
    assert grid.shape.prod() <= search.MAX_CELLS_PER_PARTICLE * len(x) + 27
    indptr, indices, r2 = search.candidates(grid, radius[grid.order])
    xs = x[grid.order]
    d = np.linalg.norm(xs[:, None] - xs[None], axis=-1)
    want = (d < 0.15) & ~np.eye(len(x), dtype=bool)
    np.testing.assert_array_equal(np.diff(indptr), want.sum(axis=1))
    rows = np.repeat(np.arange(len(x)), np.diff(indptr))
    assert want[rows, indices].all()
    np.testing.assert_allclose(r2, d[rows, indices] ** 2, rtol=1e-14)


def test_search_rejects_four_dimensions():
    with pytest.raises(ValueError, match="got 4"):
        search.cell_grid(np.zeros((5, 4)), np.ones(5))


def test_evaluation_rates_with_the_derived_list_equal_a_fresh_search(monkeypatch):
    """Conduction, the surface vector and the detector on the list derived from the force
    pairs against the same terms on find_neighbours' list: the same pairs, summed in another
    order, so the rates agree to round-off."""
    x, m, d = star_like()
    u = 1.0 + np.linalg.norm(x, axis=1) ** 2

    def cooling(x, m, rho, h, T, neighbours):
        term = SurfaceTerm.build(x, m / rho, h, form="first-moment", law="radiative",
                                 q_floor=0.1, neighbours=neighbours)
        surface = detect_surface(x, h, method="eigenvalue", neighbours=neighbours)
        return np.where(surface, term.rate(T), 0.0)

    physics = Physics(viscosity=None, conductivity=lambda T, rho: T**3 / rho, cooling=cooling)
    shared = evaluate(Particles.create(x, m, u, h=d), physics)
    monkeypatch.setattr(SmoothingSolution, "neighbour_list",
                        lambda self, x: find_neighbours(x, self.h, kernel=self.kernel))
    fresh = evaluate(Particles.create(x, m, u, h=d), physics)
    np.testing.assert_array_equal(shared.rho, fresh.rho)
    scale = np.abs(fresh.dudt).max()
    # sums of ~60 terms in another order: relative round-off ~1e-15 of the largest term
    np.testing.assert_allclose(shared.dudt, fresh.dudt, rtol=0, atol=1e-12 * scale)
    # the conduction part alone, on each list, against each other
    sol = adapt_smoothing(x, m, d)
    T = u
    k = T**3 / sol.rho
    a = conduction_rate(x, m, sol.rho, sol.h, T, k, neighbours=sol.neighbour_list(x))
    b = conduction_rate(x, m, sol.rho, sol.h, T, k)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(b).max())
    assert np.abs(b).max() > 0  # the case does conduct


SOLUTION_FIELDS = ("h", "rho", "omega", "iterations", "order", "pair_indptr", "pair_indices",
                   "pair_r2", "indptr", "indices", "space_indices")


def assert_same_solution(a, b):
    for name in SOLUTION_FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("case", list(CASES))
def test_parallel_search_is_the_serial_one_for_any_thread_count(case):
    # the parallel path solves each particle and lists each row as the serial pass does,
    # operation for operation, only in two passes: the same bits serial, on one thread and on
    # every thread numba has
    import numba

    x, m, d = CASES[case]()
    serial = adapt_smoothing(x, m, d, parallel=False)
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = adapt_smoothing(x, m, d, parallel=True)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        every = adapt_smoothing(x, m, d, parallel=True)
    finally:
        numba.set_num_threads(old)
    assert_same_solution(one, serial)
    assert_same_solution(every, serial)


def test_parallel_search_survives_its_buffers_growing(monkeypatch):
    # candidates' buffers of 8 a particle and chunk regions of 16 pairs a particle: both
    # regrow (the region doubles until the ~58 gather pairs fit), the first pass run again
    x, m, d = star_like()
    serial = adapt_smoothing(x, m, d, parallel=False)
    monkeypatch.setattr(smoothing, "GATHER_PER_PARTICLE", 1)
    monkeypatch.setattr(smoothing, "REGION_MARGIN", 0.0)
    assert_same_solution(adapt_smoothing(x, m, d, parallel=True), serial)


@pytest.mark.parametrize("parallel", [False, True])
def test_outgrowing_the_search_raises_naming_the_particle(parallel):
    # a particle 100 spacings from the rest has no neighbour within reach: its h grows past
    # every search, widened 1.5 times each, until the budget of searches is spent
    x, m, d = jittered_lattice(6, 3, False)
    x = np.vstack([x, [[100.0, 0.5, 0.5]]])
    m = np.append(m, m[0])
    with pytest.raises(smoothing.SmoothingNotConverged,
                       match=r"particle 216 at \[100.0, 0.5, 0.5\].*after 2 searches"):
        adapt_smoothing(x, m, d, max_rebuilds=2, parallel=parallel)


@pytest.mark.parametrize("parallel", [False, True])
def test_newton_budget_raises_naming_the_particle(parallel):
    # from a guess 10 times too small the clamped steps (x1.2 each) need 13 iterations
    x, m, d = jittered_lattice(6, 3, False)
    with pytest.raises(smoothing.SmoothingNotConverged, match=r"did not converge in 3 Newton"):
        adapt_smoothing(x, m, 0.1 * d, max_iterations=3, parallel=parallel)


def test_pairs_of_other_particles_are_refused():
    x, m, d = jittered_lattice(5, 3, False)
    sol = adapt_smoothing(x, m, d)
    with pytest.raises(ValueError, match="indptr must rise"):
        neighbours_from_pairs(x, sol.h, sol.order, sol.space_indptr, sol.space_indices[:-1])
    bad = sol.space_indices.copy()
    bad[0] = len(x)
    with pytest.raises(ValueError, match=r"pair indices must lie in \[0, 125\)"):
        neighbours_from_pairs(x, sol.h, sol.order, sol.space_indptr, bad)
    with pytest.raises(ValueError, match=r"one squared distance a pair .* got shape \(3,\)"):
        neighbours_from_pairs(x, sol.h, sol.order, sol.space_indptr, sol.space_indices,
                              np.ones(3))
    r2 = sol.space_r2.copy()
    r2[4] = np.nan
    with pytest.raises(ValueError, match=r"finite and >= 0, got r2\[4\] = nan"):
        neighbours_from_pairs(x, sol.h, sol.order, sol.space_indptr, sol.space_indices, r2)


def test_candidate_csr_is_the_per_particle_gather():
    # the all-particles CSR (used to time the search alone) lists what gather lists, row by row
    x, m, d = star_like()
    sol = adapt_smoothing(x, m, d)
    reach = smoothing.REACH * KERNEL.support * sol.h
    grid = search.cell_grid(x, reach)
    radius = reach[grid.order]
    indptr, indices, r2 = search.candidates(grid, radius)
    buf_j, buf_r2 = np.empty(len(x), dtype=np.int64), np.empty(len(x))
    for a in (0, len(x) // 2, len(x) - 1):
        c = search.gather(grid.x, a, radius[a], grid.start, grid.lo, grid.side, grid.shape,
                          buf_j, buf_r2)
        np.testing.assert_array_equal(indices[indptr[a]:indptr[a + 1]], buf_j[:c])
        np.testing.assert_array_equal(r2[indptr[a]:indptr[a + 1]], buf_r2[:c])


@pytest.mark.parametrize("parallel", [False, True])
def test_coincident_particles_are_refused_by_name(parallel):
    # two particles at one point: r_ij = 0, where the force's x_ij/r_ij is undefined; the
    # smoothing names both instead of letting a division by zero surface later
    x = np.stack(np.meshgrid(*[np.arange(5.0)] * 3), -1).reshape(-1, 3)
    x = np.vstack([x, x[[17]]])
    with pytest.raises(ValueError, match=f"coincident particles 17 and {len(x) - 1}"):
        adapt_smoothing(x, 1.0, 1.0, parallel=parallel)


@pytest.mark.parametrize("budget", [dict(max_rebuilds=2), dict(max_iterations=3)])
def test_a_failure_reads_the_same_serial_and_parallel(budget):
    # the first failing particle in space order, with the h it failed at: the serial pass
    # stops there, the parallel one solves every particle and reports the first failure
    x, m, d = jittered_lattice(6, 3, False)
    x = np.vstack([x, [[100.0, 0.5, 0.5]]])
    m = np.append(m, m[0])
    guess = 0.1 * d if "max_iterations" in budget else d
    messages = []
    for parallel in (False, True):
        with pytest.raises(smoothing.SmoothingNotConverged) as failure:
            adapt_smoothing(x, m, guess, parallel=parallel, **budget)
        messages.append(str(failure.value))
    assert messages[0] == messages[1]


def test_parallel_search_with_a_far_particle_alone_in_its_chunk():
    # 16^3 + 1 particles: the far one, last in cell order, is a chunk of its own whose
    # candidates (every particle within its wide reach) exceed its share of the region; the
    # region's room for one particle's candidates holds them, and the result is the serial one
    x, m, d = jittered_lattice(16, 3, False)
    x = np.vstack([x, [[3.0, 0.5, 0.5]]])
    m = np.append(m, m[0])
    assert len(x) % smoothing.PARALLEL_CHUNK == 1
    assert_same_solution(adapt_smoothing(x, m, d, parallel=True),
                         adapt_smoothing(x, m, d, parallel=False))
