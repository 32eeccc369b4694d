"""Softened self-gravity: the cubic-spline softening against quadrature of the kernel, the
direct sum against Newton outside the softening and against the pair formula, its parallel
variant against the serial one, the softening factor's grad-h term against the potential's
h derivative, and the tree against the direct sum."""

import numpy as np
import pytest
from scipy import integrate

from sphverify.sph.hydro import SelfGravity, adapt_smoothing, direct_gravity, gravity, tree_gravity
from sphverify.sph.hydro.gravity import (softened_force, softened_potential,
                                         pair_softening_correction, softening_correction)
from sphverify.sph.kernels import get_kernel
from tests.test_hydro_helpers import Polytrope, polytrope_particles


@pytest.mark.parametrize("q", [0.1, 0.5, 0.99, 1.01, 1.5, 1.99, 2.5])
def test_softened_force_is_the_kernel_mass_enclosed(q):
    # phi'(r, h) = M_W(<r) / r^2 with M_W the cubic spline's mass within r (quadrature 1e-12)
    h = 0.7
    r = q * h
    kernel = get_kernel("cubic")
    enclosed, _ = integrate.quad(lambda s: 4 * np.pi * s**2 * kernel.w(s, h, 3), 0.0, r,
                                 points=[h] if r > h else None, epsabs=0, epsrel=1e-13)
    assert np.isclose(float(softened_force(r, h)), enclosed / r**2, rtol=1e-10)


@pytest.mark.parametrize("q", [0.3, 0.9, 1.2, 1.8])
def test_softened_potential_derivative_is_the_force(q):
    # central difference of phi, step 1e-6 h: truncation ~1e-12, round-off ~1e-10
    h, step = 0.7, 1e-6 * 0.7
    r = q * h
    slope = (softened_potential(r + step, h) - softened_potential(r - step, h)) / (2 * step)
    assert np.isclose(float(slope), float(softened_force(r, h)), rtol=1e-8)


def test_softened_potential_is_newtonian_beyond_the_support():
    r = np.array([2.0, 2.5, 4.0])
    assert np.allclose(softened_potential(r, 1.0), -1.0 / r, rtol=1e-14)
    # continuous at q = 1 and q = 2 (the two branches meet)
    for q in (1.0, 2.0):
        below, above = softened_potential([q - 1e-12, q + 1e-12], 1.0)
        assert abs(below - above) < 1e-10


@pytest.fixture(scope="module")
def polytrope_gravity():
    p = polytrope_particles(2000, Polytrope(1.5))
    sol = adapt_smoothing(p.x, p.m, p.h)
    return p, sol.h, direct_gravity(p.x, p.m, sol.h)


def test_direct_sum_attracts_like_the_enclosed_mass(polytrope_gravity):
    # a test point far outside the star (3 R from its centre of mass) feels G M / r^2 to the
    # quadrupole order of the particle noise, ~(R/r)^2 / sqrt(N) = 2.4e-3 at most (measured
    # 4.4e-4 at N = 2140)
    p, h, _ = polytrope_gravity
    centre = np.average(p.x, axis=0, weights=p.m)
    probe = np.vstack([p.x, [centre + [3.0, 0.0, 0.0]]])
    a, _ = direct_gravity(probe, np.append(p.m, 1e-12), np.append(h, h.min()))
    assert np.isclose(-a[-1, 0], p.m.sum() / 9.0, rtol=2.4e-3)


# pytreegrav's tree is a numba jitclass, which numba cannot cache: every fresh process spends
# 30-45 s compiling it here, so the tree's tests are slow ones
@pytest.mark.slow
def test_tree_agrees_with_direct_sum(polytrope_gravity):
    # theta = 0.5 (the default, chosen in benchmarks/bench_hydro.py): measured rms 1.1e-3 and
    # max 3.9e-3 of the rms acceleration at N = 2140; the bounds leave a factor 2 for other
    # particle sets at this resolution
    p, h, (a, phi) = polytrope_gravity
    at, pt = tree_gravity(p.x, p.m, h, theta=0.5)
    err = np.linalg.norm(at - a, axis=1) / np.sqrt(np.mean(np.sum(a * a, axis=1)))
    assert np.sqrt(np.mean(err**2)) < 2e-3
    assert err.max() < 1e-2
    assert np.abs(pt - phi).max() < 1e-3 * np.abs(phi).max()  # measured 4.8e-4


@pytest.mark.slow
def test_gravity_is_thread_count_independent(polytrope_gravity):
    # serial tree walks (parallel=False), and a direct sum whose threads share whole blocks
    # of pairs, summed in block order (parallel with more than one thread, the fixture's;
    # serial with one): the same bits
    import numba

    p, h, (a, _) = polytrope_gravity
    at, _ = tree_gravity(p.x, p.m, h)
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        a1, _ = direct_gravity(p.x, p.m, h)
        at1, _ = tree_gravity(p.x, p.m, h)
    finally:
        numba.set_num_threads(old)
    assert np.array_equal(a1, a) and np.array_equal(at1, at)


@pytest.fixture(scope="module")
def small_star():
    p = polytrope_particles(500, Polytrope(1.5))
    sol = adapt_smoothing(p.x, p.m, p.h)
    return p, sol


@pytest.mark.parametrize("softening", [1.0, 0.5])
def test_direct_sum_is_the_pair_formula(small_star, softening):
    # the sum's Newtonian shortcut beyond the pair's support (one division) and its kernel
    # branch inside it against the pair formula phi, phi' summed by numpy: the same terms,
    # so round-off only (a few ulp of the largest term per sum: 1e-13)
    p, sol = small_star
    eps = softening * sol.h
    d = p.x[:, None, :] - p.x[None, :, :]
    r = np.linalg.norm(d, axis=2)
    np.fill_diagonal(r, 1.0)
    e = np.maximum(eps[:, None], eps[None, :])
    force = p.m[None, :] * softened_force(r, e) / r
    pot = p.m[None, :] * softened_potential(r, e)
    np.fill_diagonal(force, 0.0)
    np.fill_diagonal(pot, 0.0)
    a, phi = gravity(p.x, p.m, sol.h, method="direct", softening=softening)
    expected = -np.einsum("ij,ijk->ik", force, d)
    assert np.abs(a - expected).max() < 1e-13 * np.abs(expected).max()
    assert np.abs(phi - pot.sum(axis=1)).max() < 1e-13 * np.abs(phi).max()
    assert (e < r / 2).mean() > 0.5  # both branches are exercised, most pairs Newtonian


def test_direct_sum_in_chunks_is_the_pair_formula():
    # rows longer than the sum's CHUNK partners run in several chunks, each with its
    # Newtonian pass and, where the chunk holds pairs inside their support, the kernel's
    # pass: the same terms as the pair formula, so round-off only (1e-13 as above)
    from sphverify.sph.hydro.gravity import CHUNK

    rng = np.random.default_rng(3)
    n = 2 * CHUNK + 77
    x = rng.normal(size=(n, 3))
    m = rng.uniform(0.5, 1.5, n) / n
    eps = rng.uniform(0.05, 0.3, n)
    d = x[:, None, :] - x[None, :, :]
    r = np.linalg.norm(d, axis=2)
    np.fill_diagonal(r, 1.0)
    e = np.maximum(eps[:, None], eps[None, :])
    force = m[None, :] * softened_force(r, e) / r
    pot = m[None, :] * softened_potential(r, e)
    np.fill_diagonal(force, 0.0)
    np.fill_diagonal(pot, 0.0)
    a, phi = direct_gravity(x, m, eps)
    expected = -np.einsum("ij,ijk->ik", force, d)
    assert np.abs(a - expected).max() < 1e-13 * np.abs(expected).max()
    assert np.abs(phi - pot.sum(axis=1)).max() < 1e-13 * np.abs(phi).max()
    inside = np.triu(r < 2 * e, 1)
    # pairs inside their support in a row's first, second and third chunk of partners
    chunk = [[inside[i, i + 1 + k * CHUNK:i + 1 + (k + 1) * CHUNK].any() for i in range(n)]
             for k in range(3)]
    assert all(any(rows) for rows in chunk)


def test_direct_sum_refuses_particles_at_one_place():
    # a zero distance has no direction: an error naming it, not a NaN acceleration
    x = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="two particles at one place"):
        direct_gravity(x, np.ones(3), np.full(3, 0.1))


@pytest.mark.parametrize("threads", [1, 2])
def test_parallel_direct_sum_is_the_serial_one_bit_for_bit(small_star, threads):
    # both variants add each block's pairs in the same order into the block's buffer and the
    # buffers in block order, so the threads share out whole blocks and no floating-point
    # sum is reordered: equal to the last bit
    import numba

    if threads > numba.config.NUMBA_NUM_THREADS:
        pytest.skip(f"numba has {numba.config.NUMBA_NUM_THREADS} thread(s) here")
    p, sol = small_star
    serial = direct_gravity(p.x, p.m, sol.h, parallel=False)
    old = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        par = direct_gravity(p.x, p.m, sol.h, parallel=True)
        auto = direct_gravity(p.x, p.m, sol.h)
    finally:
        numba.set_num_threads(old)
    for got in (par, auto):
        assert np.array_equal(got[0], serial[0]) and np.array_equal(got[1], serial[1])


@pytest.mark.parametrize("softening", [1.0, 0.5, 0.25])
def test_softening_term_is_the_potentials_h_derivative(small_star, softening):
    # zeta_k = G dh_k/drho_k sum_j m_j dphi(r_kj, f max(h_k, h_j))/dh_k (half at ties), and
    # only Phi_k's pairs hold h_k, so zeta_k = -h_k/(3 rho_k) dPhi_k/dh_k: the rederived
    # d phi(r, f h)/dh = -(phi + r phi')/h, whose f cancels (a missing or extra f would be off
    # by 1/f). Central difference of Phi_k, step 1e-6 h_k (no h_j within it): truncation
    # ~1e-12 relative, round-off ~1e-16 |Phi_k| / 1e-6, an absolute ~1e-10 of the largest
    # zeta (5e-12 measured on a zeta 1e-4 of the largest). Bound 1e-6 of the largest zeta,
    # 1e-6 of each relative where it is above 1e-3 of the largest, plus the difference's
    # round-off: an ulp of |Phi_k| in each potential over the step, times h_k/(3 rho_k), large
    # where rho is small (the outermost particle, rho 0.05: 1.5e-9 of an error 3.5e-10 at
    # f = 0.5, 2.5e-5 of its zeta; a missing or extra f is off by 1/f, 100 %)
    p, sol = small_star
    G = 1.0
    zeta = softening_correction(p.x, p.m, sol.h, sol.rho, sol.indptr, sol.indices, G,
                                softening=softening)
    # particles with a source inside their softening (at f = 0.25 a quarter of them: the
    # support 0.5 h is within the mean spacing h/1.2), spread over the star
    candidates = np.flatnonzero(zeta)
    checked = 0
    for k in candidates[np.linspace(0, len(candidates) - 1, 5).astype(int)]:
        step = 1e-6 * sol.h[k]
        if np.any(np.abs(np.delete(sol.h, k) - sol.h[k]) < 2 * step):
            continue
        potentials = []
        for sign in (1.0, -1.0):
            h = sol.h.copy()
            h[k] += sign * step
            potentials.append(direct_gravity(p.x, p.m, softening * h, G)[1][k])
        derivative = (potentials[0] - potentials[1]) / (2 * step)
        expected = -sol.h[k] / (3 * sol.rho[k]) * derivative
        roundoff = sol.h[k] / (3 * sol.rho[k]) * np.finfo(float).eps * abs(potentials[0]) / step
        assert abs(zeta[k] - expected) < (1e-6 * max(abs(expected), 1e-3 * np.abs(zeta).max())
                                          + roundoff)
        checked += 1
    assert checked >= 3


@pytest.mark.parametrize("softening", [1.0, 0.5, 0.25])
def test_pair_softening_term_is_the_row_by_row_term(small_star, softening):
    # the step's zeta over the space-ordered half pair list (each pair once, its term to the
    # particle whose softening the pair takes, half to each at a tie) against the row sums
    # over the caller-order list of both directions: the same terms, each particle's ~60
    # summed in another order, so round-off (8e-16 of each measured); bound 1e-14 of each
    # zeta. The terms are counted once: a pair added to both sides, or to neither, would be
    # off by a whole term
    p, sol = small_star
    rows = softening_correction(p.x, p.m, sol.h, sol.rho, sol.indptr, sol.indices, 2.0,
                                softening=softening)
    pairs = pair_softening_correction(p.x, p.m, sol, 2.0, softening=softening)
    # the term is exercised: at f = 0.25 (support 0.5 h, within the mean spacing h/1.2) a
    # quarter of the particles have a source inside their softening, most at f >= 0.5
    assert np.count_nonzero(rows) > 0.2 * len(rows)
    assert np.array_equal(rows == 0, pairs == 0)
    np.testing.assert_allclose(pairs, rows, rtol=1e-14, atol=0)


@pytest.mark.parametrize("softening", [1.0, 0.5])
def test_pair_softening_term_splits_a_tie(softening):
    # on a cubic lattice of equal masses the interior particles share one h, so their pairs
    # tie (eps_i = eps_j) and take the branch that gives half the term to each side; the
    # row sums over both directions are the reference (round-off bound as above); a wrong
    # tie weight would be off by half a term
    side = np.arange(8) / 8.0
    x = np.stack(np.meshgrid(side, side, side, indexing="ij"), -1).reshape(-1, 3)
    m = np.full(len(x), 1.0 / len(x))
    sol = adapt_smoothing(x, m, np.full(len(x), 1.3 / 8.0))
    i = np.repeat(np.arange(len(x)), np.diff(sol.indptr))
    ties = np.count_nonzero((sol.h[i] == sol.h[sol.indices]) & (i != sol.indices))
    # an 8^3 cube is mostly surface: 14% of the listed pairs tie (3628 of 26024)
    assert ties > 0.1 * len(sol.indices)
    rows = softening_correction(x, m, sol.h, sol.rho, sol.indptr, sol.indices, 2.0,
                                softening=softening)
    pairs = pair_softening_correction(x, m, sol, 2.0, softening=softening)
    assert np.count_nonzero(rows) > 0.2 * len(rows)
    np.testing.assert_allclose(pairs, rows, rtol=1e-14, atol=0)


def test_pair_softening_term_refuses_other_particles(small_star):
    p, sol = small_star
    with pytest.raises(ValueError, match=r"positions must be \(500, 3\)"):
        pair_softening_correction(p.x[:-1], p.m, sol)
    with pytest.raises(ValueError, match="masses must be"):
        pair_softening_correction(p.x, p.m[:-1], sol)
    with pytest.raises(ValueError, match="softening"):
        pair_softening_correction(p.x, p.m, sol, softening=1.5)


@pytest.mark.parametrize("bad", [0.0, -0.5, 1.5, float("nan"), float("inf"), "half", True])
def test_softening_factor_refused_by_name(bad):
    # f > 1 as well: the grad-h term sums over the smoothing's pairs, r < 2 max(h_i, h_j)
    with pytest.raises(ValueError, match="softening"):
        SelfGravity(softening=bad)
    with pytest.raises(ValueError, match="softening"):
        gravity(np.eye(3), np.ones(3), np.ones(3), method="direct", softening=bad)


@pytest.mark.slow
def test_tree_takes_the_softening_factor(polytrope_gravity):
    # pytreegrav's per-particle softening 2 f h: the tree with f = 0.5 against the direct sum
    # with f = 0.5, to the same multipole bounds as at f = 1 (above; measured rms 1.4e-3, max
    # 5.3e-3, potential 7.7e-4 at N = 2140); the direct sums with f = 1 and 0.5 differ by up
    # to 0.15 of the rms acceleration, so a tree left at f = 1 would fail
    p, h, (a1, _) = polytrope_gravity
    a, phi = gravity(p.x, p.m, h, method="direct", softening=0.5)
    at, pt = gravity(p.x, p.m, h, method="tree", softening=0.5)
    scale = np.sqrt(np.mean(np.sum(a * a, axis=1)))
    err = np.linalg.norm(at - a, axis=1) / scale
    assert np.sqrt(np.mean(err**2)) < 2e-3
    assert err.max() < 1e-2
    assert np.abs(pt - phi).max() < 1e-3 * np.abs(phi).max()
    assert np.linalg.norm(a1 - a, axis=1).max() / scale > 1e-2


def test_parallel_choice_refused_by_name():
    with pytest.raises(ValueError, match="parallel.*'yes'"):
        SelfGravity(parallel="yes")
