"""The double summation whose differenced gradient is the symmetric divergence's adjoint
(Biriukov & Price 2019, ``operator="double-adjoint"``) against the first double summation and
Brookshaw's operator: self-adjointness on any particles, no growing mode where the first one
grows, its explicit step, and its accuracy on the bar."""

import numpy as np
import pytest

from sphverify.methods import solve
from sphverify.catalogue import make_scene
from sphverify.sph import conduction_rate
from sphverify.stability import (eigen_limit, operator_matrix, particle_set, spectrum,
                                 spectrum_limit)
from sphverify.verify import errors_against
from tests.test_conduction import random_particles
from tests.test_stability_helpers import assert_matrix_is_the_library_rate

BAR = make_scene("bar-steady")


def mass_form(x, m, rho, h, k, operator, U, T, backend="numba"):
    """<U, A T> in the mass inner product."""
    return float(np.sum(m * U * conduction_rate(x, m, rho, h, T, k, operator=operator,
                                                  backend=backend)))


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("dim", [1, 3])
def test_adjoint_pair_is_self_adjoint_and_dissipative_on_random_particles(rng, dim, backend):
    # -D* K D: <U, A T>_m = <T, A U>_m and <T, A T>_m = -sum m k/rho |D T|^2 <= 0 for any
    # masses, densities, h and k; only the rounding of the sums (~1e-16 per term) is left
    x, m, rho, h, T, k = random_particles(rng, 500, dim)
    U = rng.random(len(T))
    scale = abs(mass_form(x, m, rho, h, k, "double-adjoint", T, T, backend))
    asym = mass_form(x, m, rho, h, k, "double-adjoint", U, T, backend) - mass_form(
        x, m, rho, h, k, "double-adjoint", T, U, backend)
    assert abs(asym) <= 1e-11 * scale
    assert mass_form(x, m, rho, h, k, "double-adjoint", T, T, backend) < 0.0
    # the first double summation (gradient weighted by V_j) is not self-adjoint off uniform
    # density: its asymmetry is of the size of the form itself, so the check above can fail
    first = mass_form(x, m, rho, h, k, "double-sum", U, T) - mass_form(
        x, m, rho, h, k, "double-sum", T, U)
    assert abs(first) > 1e-3 * scale


def test_adjoint_matrix_is_the_library_rate(rng):
    # as for the first double summation (tests/test_stability.py): the same numbers
    assert_matrix_is_the_library_rate(rng, "double-adjoint")


@pytest.mark.parametrize("kernel,placement", [("cubic", "frac"), ("gaussian", "jitter")])
def test_no_growing_mode_where_the_first_double_summation_grows(kernel, placement):
    # the sets on which the first double summation has Re(lambda) > 0 (docs/notes/stability-claims.md):
    # the adjoint pair's matrix passes the mass-symmetry check (spectrum(symmetric=True)
    # raises otherwise) and its spectrum is real and non-positive to round-off
    pset = particle_set(placement, 64, 1)
    first, m = operator_matrix(pset, kernel=kernel, operator="double-sum")
    eig = spectrum(first, m, symmetric=False)
    assert spectrum_limit(eig, "modified-euler") == 0.0
    A, m = operator_matrix(pset, kernel=kernel, operator="double-adjoint")
    lam = spectrum(A, m, symmetric=True)
    assert lam.max() <= 1e-12 * abs(lam).max()
    assert spectrum_limit(lam, "modified-euler") > 0.0


@pytest.mark.parametrize("placement,dim,n", [("lattice", 1, 64), ("frac", 1, 64),
                                             ("jitter", 2, 12), ("glass", 3, 6)])
def test_explicit_step_is_three_to_eight_times_brookshaws(placement, dim, n):
    # Biriukov & Price's claim. Its symbol -kappa k^2 What(k)^2 vanishes at the zone edge and
    # peaks at a few kappa/spacing^2, where Brookshaw's peaks at the edge (4 kappa/spacing^2 in
    # 1D at h = spacing): on the lattice the ratio is 5.0 (cubic, h = 1.5 spacings), and
    # disorder moves both limits by less than 15 %
    pset = particle_set(placement, n, dim)
    limits = {}
    for operator in ("brookshaw", "double-adjoint"):
        A, m = operator_matrix(pset, operator=operator)
        limits[operator] = eigen_limit(A, m, "modified-euler", symmetric=True)
    assert 3.0 <= limits["double-adjoint"] / limits["brookshaw"] <= 8.0


def test_stable_is_not_accurate_on_the_disordered_bar():
    # on the frac chain the first double summation grows (Re lambda > 0); the adjoint pair
    # does not (all Re lambda < 0), but its slowest modes are nearly undamped
    # (|lambda| ~ 1e-3 against Brookshaw's pi^2): the source drives them to amplitudes
    # S/|lambda|, so the marched state misses the steady one by more than 100 %, where
    # Brookshaw's steady solve errs by 2 %
    adjoint = solve(BAR, "sph", 25, {"operator": "double-adjoint", "placement": "frac"})
    first = solve(BAR, "sph", 25, {"operator": "double-sum", "placement": "frac",
                                   "t_march": 0.01})
    brookshaw = solve(BAR, "sph", 25, {"placement": "frac"})
    assert first.meta["max_real_eigenvalue"] > 0.0 > adjoint.meta["max_real_eigenvalue"]
    assert abs(adjoint.meta["max_real_eigenvalue"]) < 1e-2 * np.pi**2
    assert errors_against(adjoint, exact=BAR.exact)["l2"] > 1.0
    assert errors_against(brookshaw, exact=BAR.exact)["l2"] < 0.05


def test_uniform_bar_error_is_first_order_at_best():
    # on uniform particles both double summations are nearly the same operator (the walls'
    # summation densities are the only difference) with the odd-even zero mode; measured
    # (docs/notes/stability-claims.md) 7.4 % at N = 50 and 2.5 % at N = 200, order 0.9, against
    # Brookshaw's 3.8e-3 and 2.4e-4, order 2: the bound below is the order, not the value
    errors = [errors_against(solve(BAR, "sph", n, {"operator": "double-adjoint"}),
                             exact=BAR.exact)["l2"] for n in (25, 50)]
    assert errors[1] > 0.03
    assert errors[0] / errors[1] < 2.5  # second order would give 4
