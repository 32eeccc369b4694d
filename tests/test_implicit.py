"""Implicit SPH time stepping: orders in time, agreement with the explicit march, the energy
budget, positivity and the discrete maximum principle far beyond the explicit limit, and
Newton failures that say where."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import sparse

from sphverify.methods import solve
from sphverify.catalogue import make_scene
from sphverify.sph.bodies import ball_lattice
from sphverify.sph.glass import glass_ball
from sphverify.sph.implicit import ImplicitSolveError, Newton, backward_euler_step
from sphverify.sph.radiating import ball_body, march_cooling
from sphverify.verify import fit_order, relative_errors
from sphverify.sph.surface import SurfaceSettings


def _difference(run, reference):
    return relative_errors(run.T, reference.T, run.weights)["l2"]


@pytest.mark.parametrize("integrator,order", [("backward-euler", 1), ("tr-bdf2", 2)])
def test_order_in_time(integrator, order):
    # slab-radiative (T^4 surface: Newton at every stage), 50 particles; the reference is the
    # same scheme at 1024 steps, whose own time error is 64^p times below the coarsest run's
    scene = make_scene("slab-radiative")
    reference = solve(scene, "sph", 50, {"integrator": integrator, "n_steps": 1024})
    steps = [4, 8, 16]
    errors = [_difference(solve(scene, "sph", 50, {"integrator": integrator, "n_steps": s}),
                          reference) for s in steps]
    # the start is not smooth (a uniform T0 against a cooling surface), so the coarsest
    # step is not yet asymptotic: 0.15 of slack on the fitted order
    assert abs(fit_order(steps, errors).order - order) < 0.15, errors


@pytest.mark.parametrize("name", ["sphere-robin", "sphere-radiative", "sphere-kramers"])
def test_tr_bdf2_agrees_with_the_explicit_march(name):
    scene = make_scene(name)
    explicit = solve(scene, "sph", 6, {"cfl": 0.05})
    implicit = solve(scene, "sph", 6, {"integrator": "tr-bdf2", "n_steps": 128})
    # two time errors: TR-BDF2's at 128 steps (6.4e-7 against 512 steps on sphere-radiative)
    # and Heun's at 1/8 of the default step (178 steps); their difference measures 8.5e-7
    # (Heun at the default cfl 0.4, 23 steps, is 5e-5 off: its own time error, still far
    # below the spatial error of 1e-2)
    assert _difference(implicit, explicit) < 1e-5


@pytest.mark.parametrize("integrator", ["backward-euler", "tr-bdf2"])
@pytest.mark.parametrize("name", ["slab-robin", "sphere-radiative", "sphere-kramers"])
def test_energy_budget_closes(name, integrator):
    scene = make_scene(name, {"t_end": 0.02})
    sol = solve(scene, "sph", 20 if scene.kind == "slab" else 5,
                {"integrator": integrator, "n_steps": 8})
    # conduction conserves energy exactly and the radiated energy is integrated with the
    # scheme's own stages; what is left is Newton's tolerance (1e-10 on the update) times the
    # few steps, measured below 1e-14
    assert sol.energy_error < 1e-12


def _ball(placement, law, n=6, T_ext=0.1):
    x, d = ball_lattice(n) if placement == "lattice" else glass_ball(n, seed=3)
    coefficient = 1.0 if law == "radiative" else 2.0
    return ball_body(x, d, h_factor=1.5, rho=1.0, c_v=1.0, kernel="cubic", mean="arithmetic",
                     surface=SurfaceSettings(law=law, coefficient=coefficient,
                                          T_ext=T_ext, lattice_h_factor=1.5),
                     conductivity=lambda T: np.ones_like(T))


@pytest.mark.parametrize("law", ["robin", "radiative"])
@pytest.mark.parametrize("placement", ["lattice", "glass"])
def test_backward_euler_keeps_the_maximum_principle_at_1000x_the_explicit_limit(
        placement, law, rng):
    body = _ball(placement, law)
    T0 = rng.uniform(0.5, 1.0, body.n)
    dt = 1000.0 * body.stable_step(1.0, 1.0)
    run = march_cooling(body, T0, 5 * dt, dt, "backward-euler")
    # positive pair weights and a cooling law increasing in T make I - dt J an M-matrix:
    # every step stays between the coldest of (T, T_ext) and the hottest, for any dt
    assert np.all(run.T >= 0.1 - 1e-12) and np.all(run.T <= T0.max() + 1e-12)
    assert run.steps == 5


def test_newton_failure_names_the_step_and_the_residual():
    # X + 10 X^3 = 1 from X = 1: one Newton iteration is not enough
    def rate(X):
        return -10.0 * X**3

    def jacobian(X):
        return sparse.diags(-30.0 * X**2).tocsr(), np.zeros((0, len(X)))

    newton = Newton(rate, jacobian, max_iter=1)
    with pytest.raises(ImplicitSolveError, match=r"step 1: Newton did not converge.*residual"):
        backward_euler_step(newton, np.ones(3), 1.0)


def test_newton_converges_on_the_same_problem():
    newton = Newton(lambda X: -10.0 * X**3,
                    lambda X: (sparse.diags(-30.0 * X**2).tocsr(), np.zeros((0, len(X)))))
    X, _ = backward_euler_step(newton, np.ones(3), 1.0)
    # the real root of 10 X^3 + X - 1 = 0, to Newton's tolerance 1e-10
    np.testing.assert_allclose(10.0 * X**3 + X, 1.0, atol=1e-9)


@pytest.mark.parametrize("operator", ["brookshaw", "renormalised"])
@pytest.mark.parametrize("placement", ["lattice", "glass"])
@pytest.mark.parametrize("flux_at", ["particle", "surface"])
@pytest.mark.parametrize("law", ["robin", "radiative"])
def test_jacobian_matches_finite_differences_with_kramers_conductivity(law, flux_at, placement,
                                                                      operator, rng):
    from sphverify import physics

    kramers = physics.conductivity_law("kramers", {"rho": 1.0, "sigma": 1.0,
                                                   "kappa0": 16.0 / 3.0})
    x, d = ball_lattice(5) if placement == "lattice" else glass_ball(5)
    body = ball_body(x, d, h_factor=1.5, rho=1.0, c_v=1.0, kernel="cubic", mean="harmonic",
                     surface=SurfaceSettings(law=law, coefficient=1.0,
                                          T_ext=0.5, lattice_h_factor=1.5,
                                          q_floor=0.1 if placement == "glass" else 0.0),
                     conductivity=kramers.k, conductivity_dT=kramers.k_dT, flux_at=flux_at,
                     operator=operator)
    if placement == "glass" and flux_at == "surface":
        assert np.any(body.depth == 0.0)  # particles outside the volume's sphere: T_s = T
    T = rng.uniform(0.6, 1.0, body.n)
    J = body.jacobian(T).toarray()
    eps = 1e-6
    for column in rng.choice(body.n, 6, replace=False):
        step = np.zeros(body.n)
        step[column] = eps
        fd = (body.rate(T + step) - body.rate(T - step)) / (2 * eps)
        # central differences: O(eps^2) truncation and eps^-1 round-off, 1e-7 of the column
        np.testing.assert_allclose(J[:, column], fd, rtol=0, atol=1e-6 * np.abs(fd).max())


def _slab_march(tol, steps):
    from sphverify.methods import resolve_options
    from sphverify.methods.sph import cooling_body

    scene = make_scene("slab-radiative")
    options = resolve_options(scene, "sph", {"flux_at": "surface", "integrator": "tr-bdf2"})
    body = cooling_body(scene, 100, options)
    T0 = np.full(body.n, float(scene.params["T0"]))
    return march_cooling(body, T0, scene.t_end, scene.t_end / steps, "tr-bdf2", tol=tol)


def test_error_controlled_steps_follow_their_tolerance():
    # TR-BDF2 with steps chosen by its (filtered) error estimate, against 512 fixed steps
    # (time error ~3e-8 at 2048, so ~5e-7 at 512 for order 2: 3 % of the smaller error
    # below): the final error follows the per-step tolerance (measured 6.9e-5 and 1.7e-5 at
    # 1e-4 and 1e-5, with 25 and 48 steps, against 2048 steps) and shrinks with it
    reference = _slab_march(0.0, 512)
    errors, steps = [], []
    for tol in (1e-4, 1e-5):
        run = _slab_march(tol, 64)
        errors.append(np.linalg.norm(run.T - reference.T) / np.linalg.norm(reference.T))
        steps.append(run.steps)
        assert errors[-1] < 3.0 * tol
        assert run.energy_error < 1e-13  # each accepted step closes the budget to round-off
        assert run.control["dt_min"] < run.control["dt_max"]  # small steps first, then larger
    assert errors[1] < errors[0] / 2.0 and steps[1] > steps[0]


def test_error_control_is_refused_for_other_integrators_and_bad_tolerances():
    scene = make_scene("sphere-robin")
    with pytest.raises(ValueError, match="needs integrator 'tr-bdf2'"):
        solve(scene, "sph", 6, {"time_tol": 1e-4, "integrator": "backward-euler"})
    with pytest.raises(ValueError, match="'time_tol' must lie in"):
        solve(scene, "sph", 6, {"time_tol": 2.0, "integrator": "tr-bdf2"})



def _lattice_laplacian(side, decades):
    # a conduction matrix on a cubic lattice of side^3 particles, each paired with its 26
    # nearest (past the sparse LU's rule of at most 16 entries a row, so Krylov), the
    # conductivity rising by `decades` across the lattice (a light envelope's diffusivity
    # decades above the core's), rows summing to zero
    g = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), -1).reshape(-1, 3)
    k = 10.0 ** (decades * g[:, 0] / (side - 1))
    rows, cols, c = [], [], []
    for d in [(a, b, e) for a in (-1, 0, 1) for b in (-1, 0, 1) for e in (-1, 0, 1)]:
        if d == (0, 0, 0):
            continue
        q = g + np.asarray(d)
        inside = np.all((q >= 0) & (q < side), axis=1)
        i = (g[inside] @ [side * side, side, 1])
        j = (q[inside] @ [side * side, side, 1])
        rows.append(i)
        cols.append(j)
        c.append(np.sqrt(k[i] * k[j]) / np.dot(d, d))
    n = side**3
    A = sparse.csr_matrix((np.concatenate(c), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(n, n))
    return A - sparse.diags(np.asarray(A.sum(axis=1)).ravel())


@pytest.mark.parametrize("decades,steps,past_jacobi", [(0.0, 1e2, False), (4.0, 1e4, True)])
def test_a_krylov_solve_past_jacobis_reach_falls_back_to_a_sparse_lu(decades, steps,
                                                                     past_jacobi):
    # 13^3 unknowns. A uniform conductivity at 100 explicit limits: Jacobi-preconditioned
    # GMRES converges and nothing else is built (the equal-mass stars' case, whose bits must
    # not change); four decades at 1e4 limits of the least diffusive particle: Jacobi runs
    # out of its budget and the sparse LU solves. Either way the answer is the exact solve's
    # to the Krylov tolerance inside Newton (1e-8 on the residual; the error may be the
    # matrix's condition times that, so 1e-6)
    J = _lattice_laplacian(13, decades)
    n = J.shape[0]
    a_dt = steps / abs(J.diagonal()).min()
    newton = Newton(lambda X: J @ X, lambda X: (J, np.zeros((0, n))))
    b = np.random.default_rng(4).uniform(1.0, 2.0, n)
    x = newton.filter(b, a_dt, b)
    exact = sparse.linalg.spsolve((sparse.identity(n) - a_dt * J).tocsc(), b)
    assert newton.past_jacobi is past_jacobi
    assert np.linalg.norm(x - exact) <= 1e-6 * np.linalg.norm(exact)


def test_past_jacobi_the_next_stage_matrices_reuse_one_lu_as_preconditioner():
    # the four-decade lattice past Jacobi's reach: its first system is factorised; the next,
    # at pseudo-steps 1.5 and 3 times longer (a thermal solve's growing step), converge by
    # GMRES preconditioned with that LU within one restart cycle, so none is factorised
    # again, and each is the exact solve's to the Krylov tolerance (1e-8 on the residual,
    # so 1e-6 on the solution as above)
    J = _lattice_laplacian(13, 4.0)
    n = J.shape[0]
    a_dt = 1e4 / abs(J.diagonal()).min()
    newton = Newton(lambda X: J @ X, lambda X: (J, np.zeros((0, n))))
    b = np.random.default_rng(5).uniform(1.0, 2.0, n)
    for growth in (1.0, 1.5, 3.0):
        x = newton.filter(b, growth * a_dt, b)
        exact = sparse.linalg.spsolve((sparse.identity(n) - growth * a_dt * J).tocsc(), b)
        assert np.linalg.norm(x - exact) <= 1e-6 * np.linalg.norm(exact)
    assert newton.past_jacobi
    assert newton.factorisations == 1


def test_a_diverging_newton_stops_at_its_first_growing_update():
    # X - a f(X) = 0 with the residual arctan(X): Newton's iteration on arctan diverges from
    # |X0| > 1.39 (each update larger than the last, until the stage matrix 1/(1 + X^2) is
    # 0 in floating point, an ImplicitSolveError too) and converges from 0.5. With
    # ``diverging`` the failure is raised at the second update instead; the convergent case
    # is the same either way
    a_dt = 0.5
    rate = lambda X: (X - np.arctan(X)) / a_dt                              # noqa: E731
    jac = lambda X: (sparse.csr_matrix(np.diag((1.0 - 1.0 / (1.0 + X**2)) / a_dt)),  # noqa: E731
                     np.zeros((0, 1)))
    spent = {}
    for diverging in (True, False):
        newton = Newton(rate, jac, max_iter=25, diverging=diverging)
        with pytest.raises(ImplicitSolveError):
            newton.solve(np.zeros(1), a_dt, np.array([2.0]))
        spent[diverging] = newton.iterations
        root = Newton(rate, jac, diverging=diverging).solve(np.zeros(1), a_dt, np.array([0.5]))
        assert abs(root[0]) < 1e-10
    assert spent[True] == 2 < spent[False]
