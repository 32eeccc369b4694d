"""The Robin eigen-series at the ends of the Biot number's range (roots robust for huge and
tiny Bi, tending to the Dirichlet and lumped limits) and its cost guarded before any root is
sought."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphverify.exact import eigen
from sphverify.exact.eigen import (MAX_TERMS, check_terms, slab_eigenvalues, slab_robin,
                                   sphere_eigenvalues, sphere_robin, terms_needed)

SLAB_D = (np.arange(4) + 0.5) * math.pi    # Dirichlet roots: cos = 0
SPHERE_D = (np.arange(4) + 1.0) * math.pi  # sin = 0


@pytest.mark.parametrize("Bi", [1.5, 10.0, 1e3])
def test_large_biot_roots_solve_their_equations(Bi):
    lam = slab_eigenvalues(Bi, 4)
    # lam tan lam = Bi through the root's distance eps below the Dirichlet root: (lam_D - eps)
    # cos eps = Bi sin eps, to the round-off of eps = lam_D - lam (eps >= 1e-3 here)
    eps = SLAB_D - lam
    np.testing.assert_allclose((SLAB_D - eps) * np.cos(eps), Bi * np.sin(eps), rtol=1e-10)
    mu = sphere_eigenvalues(Bi, 4)
    d = SPHERE_D - mu
    np.testing.assert_allclose((Bi - 1.0) * np.sin(d), (SPHERE_D - d) * np.cos(d), rtol=1e-10)
    assert np.all(np.diff(lam) > 0) and np.all(np.diff(mu) > 0)


def test_roots_are_continuous_across_the_branch_at_bi_1():
    # Bi <= 1 uses the roots' own equations, Bi > 1 their distance below the Dirichlet roots
    np.testing.assert_allclose(slab_eigenvalues(1.0, 4), slab_eigenvalues(1.0 + 1e-13, 4),
                               rtol=1e-12)
    np.testing.assert_allclose(sphere_eigenvalues(1.0, 4), sphere_eigenvalues(1.0 + 1e-13, 4),
                               rtol=1e-12)


@pytest.mark.parametrize("Bi", [1e6, 1e12, 1e300])
def test_huge_biot_roots_tend_to_the_dirichlet_ones(Bi):
    # slab: (lam_D - eps) cos eps = Bi sin eps gives eps = lam_D/(Bi + 1) (1 + O(1/Bi^2));
    # sphere: (1 - Bi) sin eps + (lam_D - eps) cos eps = 0 gives eps = lam_D/Bi; both are
    # lam_D itself in floating point once 1/Bi is below round-off
    np.testing.assert_allclose(slab_eigenvalues(Bi, 4), SLAB_D * (1 - 1 / (Bi + 1)),
                               rtol=1e-15, atol=0)
    np.testing.assert_allclose(sphere_eigenvalues(Bi, 4), SPHERE_D * (1 - 1 / Bi), rtol=1e-15,
                               atol=0)


def test_the_sphere_at_huge_biot_is_the_dirichlet_sphere():
    r = np.linspace(0.05, 0.95, 7)
    n = np.arange(1, 400)[:, None]
    fo = 0.1
    # Carslaw & Jaeger 9.3: theta = sum 2 (-1)^(n+1) sin(n pi r)/(n pi r) e^{-n^2 pi^2 Fo}
    dirichlet = (2 * (-1.0) ** (n + 1) * np.sin(n * np.pi * r) / (n * np.pi * r)
                 * np.exp(-(n * np.pi) ** 2 * fo)).sum(axis=0)
    T = sphere_robin(r, fo, 1.0, 1.0, 1.0, 1.0, 1e300, 1.0, 0.0)
    np.testing.assert_allclose(T, dirichlet, rtol=0, atol=1e-14)  # round-off of the sums
    slab = slab_robin(r, fo, 1.0, 1.0, 1.0, 1.0, 1e300, 1.0, 0.0)
    slab_d = (4 * (-1.0) ** (n - 1) / ((2 * n - 1) * np.pi) * np.cos((n - 0.5) * np.pi * r)
              * np.exp(-((n - 0.5) * np.pi) ** 2 * fo)).sum(axis=0)
    np.testing.assert_allclose(slab, slab_d, rtol=0, atol=1e-14)


@pytest.mark.parametrize("Bi", [1e-300, 1e-12, 0.99e-8, 1.01e-8, 1e-4])
def test_tiny_biot_first_roots_are_the_lumped_ones(Bi):
    # lam tan lam = Bi: lam^2 (1 + lam^2/3) = Bi; 1 - lam cot lam = lam^2/3 + lam^4/45 = Bi;
    # the series below 1e-8 and brentq above agree to round-off either side of it
    lam, mu = slab_eigenvalues(Bi, 1)[0], sphere_eigenvalues(Bi, 1)[0]
    assert lam**2 * (1 + lam**2 / 3) == pytest.approx(Bi, rel=1e-12)
    assert mu**2 / 3 * (1 + mu**2 / 15) == pytest.approx(Bi, rel=1e-12)


@pytest.mark.parametrize("solution", [slab_robin, sphere_robin])
@pytest.mark.parametrize("H", [1e-300, 1e-9])
def test_tiny_biot_solutions_are_finite_and_lumped(solution, H):
    x = np.linspace(0.05, 0.95, 5)
    T = solution(x, 0.2, 1.0, 1.0, 1.0, 1.0, H, 1.0, 0.0)
    # lumped: theta = exp(-d Bi Fo), d = 1 (slab) or 3 (sphere), uniform to O(Bi)
    d = 1.0 if solution is slab_robin else 3.0
    np.testing.assert_allclose(T, math.exp(-d * H * 0.2), rtol=1e-9)


def test_the_cost_is_refused_before_any_root(monkeypatch):
    def no_roots(*args):
        raise AssertionError("roots were sought")

    monkeypatch.setattr(eigen, "slab_eigenvalues", no_roots)
    # k = 1e-12: Fourier number 2e-13 needs ~3.9e6 terms (a million roots by brentq)
    with pytest.raises(ValueError, match=r"3.94e\+06 terms.*k = 1e-12") as refused:
        slab_robin(np.linspace(0, 1, 5), 0.2, 1.0, 1e-12, 1.0, 1.0, 2.0, 1.0, 0.1)
    assert "\n" not in str(refused.value)


def test_the_budget_edge():
    # terms_needed falls as Fo^(-1/2): the smallest Fourier number the message names passes
    fo = 1e-12
    with pytest.raises(ValueError, match="at least about") as refused:
        check_terms(fo, 1.0, 1.0, 1.0, 1.0, 1.0)
    smallest = float(str(refused.value).split("at least about ")[1].split()[0])
    assert terms_needed(smallest * 1.1) <= MAX_TERMS < terms_needed(smallest * 0.9)


def test_many_points_are_summed_in_blocks(monkeypatch):
    # Fo = 1e-3 takes 58 terms; blocks of 1000 modes (17 points each) give the values of one
    # product over all the points, to the products' summation order
    x = np.linspace(0.0, 1.0, 2001)
    whole = slab_robin(x, 1e-3, 1.0, 1.0, 1.0, 1.0, 2.0, 1.0, 0.1)
    monkeypatch.setattr(eigen, "_BLOCK", 1000)
    blocks = slab_robin(x, 1e-3, 1.0, 1.0, 1.0, 1.0, 2.0, 1.0, 0.1)
    np.testing.assert_allclose(blocks, whole, rtol=1e-14)
