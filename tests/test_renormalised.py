"""Brookshaw's operator renormalised by each particle's second moment (SPH option
``operator = "renormalised"``): the lattice sum removed exactly, conservation kept, the surface
layer left as Brookshaw's, and the slab's convergence past the lattice floor."""

import numpy as np
import pytest

from sphverify.catalogue import make_scene
from sphverify.methods import solve
from sphverify.sph import conduction_operator
from sphverify.sph.particles import lattice
from sphverify.sph.operator_choice import renormalisation_scale
from sphverify.verify.convergence import observed_orders
from sphverify.verify.norms import errors_against

H_FACTOR = 1.5          # h / spacing, the SPH default
LATTICE_SUM_3D = 0.0101  # Brookshaw's operator on a cubic lattice at h = 1.5 spacings: k (1 + 1.01 %)


def cube(n, dim=3):
    """An n^dim lattice of unit spacing, unit masses and density, h = 1.5 spacings."""
    x = lattice(n, dim, box=float(n))
    return x, np.ones(len(x)), np.ones(len(x)), H_FACTOR


def full(x, n, h):
    """Particles whose neighbours all have full neighbourhoods (two supports from the faces)."""
    return np.all((x > 4 * h) & (x < n - 4 * h), axis=1)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_second_moment_is_the_lattice_sum(backend):
    # the quadratic's Laplacian 2d, seen as 2 M_i / rho_i: M = d (1 + lattice sum) inside
    x, m, rho, h = cube(14)
    op = conduction_operator(x, m, rho, h, backend=backend)
    inside = full(x, 14, h)
    M = op.second_moments()[inside]
    np.testing.assert_allclose(M, 3.0 * (1.0 + LATTICE_SUM_3D), rtol=2e-4)  # 1.01 % to 3 digits
    np.testing.assert_allclose(M, M[0], rtol=1e-12)  # one lattice sum: the same at every site


def test_renormalised_operator_is_exact_for_quadratics_on_a_lattice():
    # Brookshaw's operator is off by the lattice sum; renormalised, a quadratic's Laplacian is
    # exact to round-off wherever the particle and its neighbours have full neighbourhoods
    x, m, rho, h = cube(14)
    op = conduction_operator(x, m, rho, h)
    s = 3.0 / op.second_moments()
    renormalised = op.renormalise(s)
    c = np.array([0.3, -0.2, 0.1])
    T = x[:, 0] ** 2 + 2.0 * x[:, 1] ** 2 - 0.5 * x[:, 2] ** 2 + x @ c + x[:, 0] * x[:, 1]
    laplacian = 2.0 * (1.0 + 2.0 - 0.5)
    inside = full(x, 14, h)
    brookshaw = op.rate(T, 0.5)[inside]          # k = 0.5, rho = 1
    exact = 0.5 * laplacian
    assert np.abs(brookshaw / exact - 1.0 - LATTICE_SUM_3D).max() < 2e-4
    np.testing.assert_allclose(renormalised.rate(T, 0.5)[inside], exact, rtol=1e-11)


def test_renormalised_operator_conserves_energy_and_stays_symmetric(rng):
    # the pair mean keeps c'_ij m_i = c'_ji m_j: sum_i m_i du_i/dt = 0 to round-off, on any
    # particles, and the matrix symmetric for equal masses and densities
    x = rng.random((600, 3))
    op = conduction_operator(x, 1.0, 1.0, 0.15)
    renormalised = op.renormalise(3.0 / op.second_moments())
    T = rng.random(600)
    k = 0.5 + rng.random(600)
    rate = renormalised.rate(T, k)
    assert abs(rate.sum()) < 1e-12 * np.abs(rate).sum()
    A = renormalised.matrix(1.0)
    assert abs(A - A.T).max() < 1e-14 * abs(A).max()
    assert np.all(renormalised.pairs()[2] >= 0)  # heat still flows from hot to cold
    assert not np.array_equal(renormalised.pairs()[2], op.pairs()[2])


def test_renormalise_refuses_a_bad_scale():
    x, m, rho, h = cube(6)
    op = conduction_operator(x, m, rho, h)
    with pytest.raises(ValueError, match="renormalisation scale"):
        op.renormalise(np.zeros(op.n))
    with pytest.raises(ValueError, match="renormalisation scale"):
        op.renormalise(np.full(op.n, np.nan))


def test_scale_keeps_the_surface_layer_and_mirrors():
    # the layer (q above round-off) keeps Brookshaw's weights, a ghost takes its source's scale
    moments = np.array([2.5, 2.9, 3.03, 1.6, 1.4])
    q = np.array([1.4, 1e-17, 0.0])
    s = renormalisation_scale(moments, q, 3, ghost_source=np.array([2, 1]))
    np.testing.assert_allclose(s, [1.0, 3.0 / 2.9, 3.0 / 3.03, 3.0 / 3.03, 3.0 / 2.9])


def slab_errors(operator, resolutions):
    scene = make_scene("slab-robin")
    options = {"integrator": "tr-bdf2", "n_steps": 256, "flux_at": "surface",
               "operator": operator}
    errors = []
    for n in resolutions:
        run = solve(scene, "sph", n, options)
        assert abs(run.meta["energy_change"] + run.meta["radiated"]) < 1e-12 * run.meta["radiated"]
        errors.append(errors_against(run, exact=scene.exact)["l2"])
    return np.array(errors)


def test_renormalised_slab_converges_past_the_lattice_floor():
    # slab-robin, flux at T_s, h = 1.5 spacings: Brookshaw's operator stalls at its 1D lattice
    # sum, k (1 - 1.23 %), about 1.27e-3 in the eigen-series; renormalised, what is left is the
    # surface layer's O(h) error: first order over every doubling (the issue's >= 0.9), below
    # 3e-4 at 400 particles. TR-BDF2's 256 steps put the time error near 1e-7, a hundred
    # times below the finest error (16 steps leave about 2e-5, which bends the last doubling).
    resolutions = [25, 50, 100, 200, 400]
    brookshaw = slab_errors("brookshaw", resolutions)
    assert np.all(brookshaw > 1.2e-3)
    renormalised = slab_errors("renormalised", resolutions)
    assert np.all(observed_orders(resolutions, renormalised) >= 0.9)
    assert renormalised[-1] < 3e-4



def test_renormalised_symbol_is_exact_at_long_wavelengths():
    # the lattice symbol of the renormalised operator is -|k|^2 as k -> 0; Brookshaw's is off
    # by the lattice sum (the assembled matrix against the symbol: tests/test_stability.py)
    from sphverify.stability.symbols import lattice_symbol
    k = np.array([[1e-3, 0.0, 0.0], [0.0, 1e-3, 1e-3]])
    exact = -np.sum(k * k, axis=1)
    brookshaw = lattice_symbol(k, dim=3, h_factor=H_FACTOR)
    renormalised = lattice_symbol(k, dim=3, h_factor=H_FACTOR, operator="renormalised")
    np.testing.assert_allclose(brookshaw / exact, 1.0 + LATTICE_SUM_3D, rtol=2e-4)
    np.testing.assert_allclose(renormalised / exact, 1.0, rtol=1e-6)  # O(k^2 h^2) from k = 1e-3


def test_renormalised_glass_without_a_floor_is_refused():
    # a glass's interior q is noise (about 0.02): without a floor every particle is "layer"
    # and the option would silently be Brookshaw's
    with pytest.raises(ValueError, match="no particle with a full neighbourhood"):
        renormalisation_scale(np.full(3, 3.0), np.array([0.02, 0.03, 1.4]), 3)
    x, m, rho, h = cube(6)
    op = conduction_operator(x, m, rho, h).renormalise(np.ones(216))
    with pytest.raises(ValueError, match="renormalised already"):
        op.renormalise(np.ones(216))


def test_the_slab_variant_is_judged_first_order_and_reported():
    # the renormalised slab's band is the surface layer's O(h), first order; the report runs
    # it beside each slab's default case
    from sphverify.catalogue import expectation
    from sphverify.report.cases import report_cases
    options = {"flux_at": "surface", "operator": "renormalised"}
    band = expectation(make_scene("slab-robin")).band("sph", options)
    assert (band.order, band.tol, band.max_error) == (1.0, 0.2, 3e-4)
    sphere = expectation(make_scene("sphere-robin")).band("sph", options)
    assert sphere == expectation(make_scene("sphere-robin")).band("sph", {"flux_at": "surface"})
    keys = [case.key for case in report_cases()]
    assert keys.index("slab-robin-renormalised") == keys.index("slab-robin") + 1
