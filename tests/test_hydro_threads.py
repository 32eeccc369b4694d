"""The moving step's pair loops on numba's threads: the same bits serial, on one thread and
on every thread numba has (sphverify/sph/hydro/blocks.py: blocks fixed by the particle
count, each summed in its rows' order, the blocks' totals in block order)."""

import numba
import numpy as np
import pytest

from sphverify.sph.hydro import blocks
from sphverify.sph.hydro.forces import pair_forces
from sphverify.sph.hydro.gravity import pair_softening_correction
from sphverify.sph.hydro.smoothing import adapt_smoothing
from tests.test_hydro_search import jittered_lattice, star_like
from tests.threads import on_threads

CASES = {"star-like": star_like, "lattice-3d": lambda: jittered_lattice(14, 3, True),
         "lattice-2d": lambda: jittered_lattice(40, 2, True),
         "few": lambda: jittered_lattice(2, 3, False)}  # 8 particles, fewer than BLOCKS


@pytest.mark.parametrize("case", list(CASES))
def test_pair_forces_do_not_depend_on_the_thread_count(case):
    x, m, d = CASES[case]()
    sol = adapt_smoothing(x, m, d)
    rng = np.random.default_rng(3)
    v = rng.normal(size=x.shape)
    P = sol.rho ** (5 / 3)
    c = np.sqrt(5 / 3 * P / sol.rho)
    serial, one, every = on_threads(lambda p: pair_forces(x, v, m, P, c, sol, zeta=0.1 * P,
                                                          parallel=p))
    for a, b, e in zip(serial, one, every):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, e)


@pytest.mark.parametrize("case", ["star-like", "few"])
def test_pair_softening_term_does_not_depend_on_the_thread_count(case):
    x, m, d = CASES[case]()
    sol = adapt_smoothing(x, m, d)
    serial, one, every = on_threads(lambda p: pair_softening_correction(x, m, sol, 1.0,
                                                                        parallel=p))
    assert np.abs(serial).max() > 0  # the term is exercised
    np.testing.assert_array_equal(serial, one)
    np.testing.assert_array_equal(serial, every)


def test_blocks_cover_every_pair_and_reduce_to_the_plain_sums(rng):
    # any CSR list, partners anywhere: each block's buffer spans its rows and partners, and
    # the reduction is each particle's entries added in block order (a plain sum to
    # round-off) and their maximum (exact)
    n = 1000
    indptr = np.concatenate([[0], np.cumsum(rng.integers(0, 6, n))])
    indices = rng.integers(0, n, indptr[-1])
    b = blocks.blocks_of(indptr, indices, parallel=False)
    assert b.lo.size == blocks.BLOCKS
    rows = np.repeat(np.arange(n), np.diff(indptr))
    owner = np.searchsorted(b.first, rows, side="right") - 1
    for k in (rows, indices):  # every particle a pair adds to has a row in its block
        assert (k >= b.lo[owner]).all()
        assert (k - b.lo[owner] < (b.base[owner + 1] - b.base[owner])).all()
    buf = np.zeros((b.size, 2))
    values = rng.random(indices.size)
    np.add.at(buf, (b.base[owner] + indices - b.lo[owner], 0), values)
    np.maximum.at(buf, (b.base[owner] + indices - b.lo[owner], 1), values)
    total, top = np.empty((n, 2)), np.empty((n, 2))
    blocks.reduce_serial(b, buf, total)
    blocks.reduce_parallel(b, buf, top, is_max=True)
    want = np.bincount(indices, weights=values, minlength=n)
    # ~5 terms a particle regrouped: round-off of a few ulps
    np.testing.assert_allclose(total[:, 0], want, rtol=1e-14)
    most = np.zeros(n)
    np.maximum.at(most, indices, values)
    np.testing.assert_array_equal(top[:, 1], most)


def test_the_moving_step_does_not_depend_on_the_thread_count():
    # one right-hand side with every term the star has (the search, h and rho, forces with
    # viscosity, direct self-gravity and its softening term, conduction, a surface loss on
    # the detector's mask, generation): every loop on it gives the same bits on any thread
    # count, so the whole step does
    from sphverify.sph.hydro import Particles, Physics, SelfGravity, evaluate
    from sphverify.sph.surface import SurfaceTerm, detect_surface

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has one thread here: nothing to compare")

    x, m, d = star_like()
    u = 1.0 + np.linalg.norm(x, axis=1) ** 2
    v = np.random.default_rng(4).normal(scale=0.1, size=x.shape)

    def cooling(x, m, rho, h, T, neighbours):
        term = SurfaceTerm.build(x, m / rho, h, form="first-moment", law="radiative",
                                 q_floor=0.1, neighbours=neighbours)
        surface = detect_surface(x, h, method="eigenvalue", neighbours=neighbours)
        return np.where(surface, term.rate(T), 0.0)

    physics = Physics(gravity=SelfGravity(method="direct", softening=0.5),
                      conductivity=lambda T, rho: T**3 / rho, cooling=cooling,
                      generation=lambda T, rho: rho * T**4)

    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)  # every loop's serial variant
        one = evaluate(Particles.create(x, m, u, v=v, h=d), physics)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)  # the parallel ones
        every = evaluate(Particles.create(x, m, u, v=v, h=d), physics)
    finally:
        numba.set_num_threads(old)
    for name in ("a", "dudt", "rho", "h", "mu_max", "potential", "diffusivity"):
        np.testing.assert_array_equal(getattr(one, name), getattr(every, name), name)
