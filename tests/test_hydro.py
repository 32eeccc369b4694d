"""Moving-particle SPH: variable smoothing length, pressure/viscosity forces, initial
conditions and bad input."""

import numpy as np
import pytest

from sphverify.sph.glass import glass_ball
from sphverify.sph.hydro import (Particles, Physics, SelfGravity, adapt_smoothing, evaluate,
                                 stretched_ball)
from sphverify.sph.kernels import get_kernel


@pytest.fixture(scope="module")
def clumped():
    """A glass ball squeezed towards its centre (r -> r^1.5): h varies 4x across it."""
    x, d = glass_ball(7)
    x = x * np.linalg.norm(x, axis=1, keepdims=True) ** 0.5
    m = np.random.default_rng(3).uniform(0.5, 1.5, len(x)) / len(x)  # per-particle masses
    return x, m, d


def test_smoothing_solves_density_and_h_together(clumped):
    x, m, d = clumped
    sol = adapt_smoothing(x, m, d)
    # the converged pair h = eta (m/rho)^(1/3): Newton stops at a relative step of 1e-8
    assert np.allclose(sol.h, 1.2 * (m / sol.rho) ** (1 / 3), rtol=1e-7, atol=0)
    # rho against an independent all-pairs gather sum with each particle's own h: rho is the
    # sum at the last Newton iterate, whose h differs from the final by < 1e-8, so rho by < 3e-8
    r = np.linalg.norm(x[:, None] - x[None], axis=-1)
    rho = np.sum(m[None] * get_kernel("cubic").w(r, sol.h[:, None], 3), axis=1)
    assert np.allclose(sol.rho, rho, rtol=1e-7, atol=0)
    assert sol.h.max() / sol.h.min() > 3.0  # the case does exercise variable h


def test_force_pairs_are_all_pairs_within_either_support(clumped):
    x, m, d = clumped
    sol = adapt_smoothing(x, m, d)
    r = np.linalg.norm(x[:, None] - x[None], axis=-1)
    expected = (r < 2.0 * np.maximum(sol.h[:, None], sol.h[None])) & (r > 0)
    assert np.array_equal(np.diff(sol.indptr), expected.sum(axis=1))


def test_grad_h_factor_matches_a_finite_difference(clumped):
    # Omega = 1 + h/(3 rho) d rho/dh, with d rho/dh from central differences of the all-pairs
    # gather sum: step 1e-5 h, truncation error ~1e-10, round-off ~1e-16/1e-5
    x, m, d = clumped
    sol = adapt_smoothing(x, m, d)
    r = np.linalg.norm(x[:, None] - x[None], axis=-1)
    w = get_kernel("cubic").w
    step = 1e-5 * sol.h
    up = np.sum(m[None] * w(r, (sol.h + step)[:, None], 3), axis=1)
    down = np.sum(m[None] * w(r, (sol.h - step)[:, None], 3), axis=1)
    omega = 1.0 + sol.h / (3.0 * sol.rho) * (up - down) / (2.0 * step)
    assert np.allclose(sol.omega, omega, rtol=1e-7, atol=0)


@pytest.mark.parametrize("viscosity", [True, False], ids=["viscous", "inviscid"])
def test_momentum_and_energy_rates_conserve(clumped, rng, viscosity):
    x, m, _ = clumped
    v = rng.standard_normal(x.shape)
    u = rng.uniform(0.5, 1.5, len(x))
    physics = Physics(gravity=SelfGravity(method="direct"),
                      viscosity=Physics().viscosity if viscosity else None)
    p = Particles.create(x, m, u, v=v)
    rates = evaluate(p, physics)
    force = m[:, None] * rates.a
    scale = np.abs(force).sum()
    # every pair term is antisymmetric: the sums cancel to round-off (1e-13 of the total)
    assert np.abs(force.sum(axis=0)).max() < 1e-13 * scale
    assert np.abs(np.cross(p.x, force).sum(axis=0)).max() < 1e-13 * scale
    # hydro power balance: sum m (v.a_hydro + du/dt) = 0 (gravity's work is -dOmega/dt)
    hydro = evaluate(p, Physics(viscosity=physics.viscosity))
    power = np.sum(m * (np.sum(v * hydro.a, axis=1) + hydro.dudt))
    assert abs(power) < 1e-12 * np.sum(m * np.abs(hydro.dudt))


def test_stretched_ball_follows_the_mass_profile():
    profile = lambda r: r**2  # noqa: E731  (rho ~ 1/r: strongly centrally condensed)
    x, m = stretched_ball(3000, profile, 1.0)
    r = np.sort(np.linalg.norm(x, axis=1))
    enclosed = np.arange(1, len(r) + 1) / len(r)
    # the glass ball's own count within s follows s^3 to its shot noise, ~1/sqrt(N s^3)
    inner = r > 0.2
    assert np.abs(enclosed[inner] - profile(r[inner])).max() < 0.02
    assert np.allclose(m, 1.0 / len(x))


@pytest.mark.parametrize("n", [500, 909, 1000, 3544])
def test_stretched_ball_holds_the_requested_count(n):
    # the paper's 3544 particles are 3544, not the 3053 of a whole 9 glass particles per radius
    x, m = stretched_ball(n, lambda r: r**3, 1.0)
    assert len(x) == len(m) == n
    r = np.linalg.norm(x, axis=1)
    # the cut lies halfway to the next glass particle: the outermost within a spacing of R
    assert r.max() < 1.0 and r.max() > 1.0 - 1.0 / (3.0 * n / (4.0 * np.pi)) ** (1.0 / 3.0)


def test_variable_masses_follow_density_to_the_floor():
    density = lambda r: (1.0 - r**2)  # noqa: E731
    mass = lambda r: 4 * np.pi * (r**3 / 3 - r**5 / 5)  # noqa: E731
    x, m = stretched_ball(3000, mass, 1.0, density=density, floor=0.1)
    r = np.linalg.norm(x, axis=1)
    assert np.isclose(m.sum(), mass(1.0), rtol=1e-12)
    mu = np.maximum(density(r), 0.1)
    assert np.allclose(m / m.max(), mu / mu.max(), rtol=2e-3)  # interpolation on 4000 samples


def test_scale_length_masses_hold_h_over_the_scale_length():
    # rho = (1 - r^2)^2: L_rho = rho/|rho'| = (1 - r^2)/(4 r). Beyond the knee radius the law
    # makes m ~ rho L_rho^3, so (m/rho)^(1/3), h/eta, is a fixed multiple of L_rho there (to
    # the samples' interpolation and gradient: 1 %), and masses are equal inside it
    density = lambda r: (1.0 - r**2) ** 2  # noqa: E731
    mass = lambda r: 4 * np.pi * (r**3 / 3 - 2 * r**5 / 5 + r**7 / 7)  # noqa: E731
    knee, floor = 0.5, 1e-3
    x, m = stretched_ball(4000, mass, 1.0, density=density, floor=floor, knee=knee,
                          law="scale")
    r = np.linalg.norm(x, axis=1)
    assert np.isclose(m.sum(), mass(1.0), rtol=1e-12)
    r_knee = np.sqrt(1.0 - np.sqrt(knee))
    core = r < 0.95 * r_knee
    assert np.ptp(m[core]) == 0.0
    ratio = (m / density(r)) ** (1.0 / 3.0) / ((1.0 - r**2) / (4.0 * r))
    law = (r > 1.05 * r_knee) & (m > 1.5 * floor * m.max())
    assert law.sum() > 500
    assert np.ptp(ratio[law]) / ratio[law].mean() < 0.01
    # and the mass law names itself when unknown
    with pytest.raises(ValueError, match="mass law must be one of"):
        stretched_ball(500, mass, 1.0, density=density, floor=floor, law="steep")


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan], ids=["zero", "negative", "nan"])
def test_non_positive_mass_raises_naming_it(bad):
    x, _ = glass_ball(4)
    m = np.full(len(x), 1.0)
    m[5] = bad
    with pytest.raises(ValueError, match=r"particle 5 has mass m = "):
        adapt_smoothing(x, m, 0.3)
    with pytest.raises(ValueError, match="mass m"):
        Particles.create(x, m, 1.0)


@pytest.mark.parametrize("M", [0.0, -2.0], ids=["zero", "negative"])
def test_non_positive_total_mass_raises_naming_it(M):
    with pytest.raises(ValueError, match=rf"M = m\(R\) must be positive, got {M}"):
        stretched_ball(500, lambda r: M * r**3, 1.0)


def test_bad_physics_raises():
    with pytest.raises(ValueError, match="gamma"):
        Physics(gamma=1.0)
    with pytest.raises(ValueError, match="t_damp"):
        Physics(damping=0.0)
    with pytest.raises(ValueError, match="unknown gravity method 'fmm'"):
        SelfGravity(method="fmm")


def test_conduction_and_generation_terms_on_moving_particles(clumped):
    x, m, _ = clumped
    u = 1.0 + x[:, 0]  # a temperature gradient (c_v = 1)
    p = Particles.create(x, m, u)
    base = evaluate(p, Physics(viscosity=None))
    k = lambda T, rho: 0.01 * T**2.5  # noqa: E731  (a generic k(T, rho) callable)
    eps = lambda rho, T: 0.3 * rho * T**4  # noqa: E731
    with_terms = evaluate(p, Physics(viscosity=None, conductivity=k))
    conduction = with_terms.dudt - base.dudt  # at rest the PdV work is exactly 0
    generated = evaluate(p, Physics(viscosity=None, generation=eps))
    # each evaluate restarts Newton from the last h: densities agree to its 1e-8 tolerance
    assert np.allclose(generated.dudt, base.dudt + eps(base.rho, u), rtol=1e-7, atol=0)
    # Brookshaw's pair terms are antisymmetric: conduction moves heat, creates none (round-off)
    assert abs(np.sum(m * conduction)) < 1e-12 * np.sum(m * np.abs(conduction))
    # heat flows down the gradient: the hot side (x > 0.3) loses on average
    assert np.mean(conduction[x[:, 0] > 0.3]) < 0
    from sphverify.sph.hydro import time_step_limits

    limits = time_step_limits(with_terms, Physics(viscosity=None, conductivity=k))
    assert set(limits) == {"courant", "force", "diffusion"}
    D = k(u, with_terms.rho) / with_terms.rho
    assert np.isclose(limits["diffusion"], np.min(0.1 * with_terms.h**2 / D), rtol=1e-14)
