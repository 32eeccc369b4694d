"""Explicit steps of the cooling scenes at the T^4 stiffness extreme (T0/T_ext = 100,
sigma = 100): the step honours the surface term's own stiffness 4 q sigma T^3/(rho c_v h),
a cfl above the sharp limit is refused unless asked for, and what the implicit integrators do
with steps far beyond it."""

import numpy as np
import pytest
from scipy import sparse

from sphverify.methods import resolve_options, solve
from sphverify.methods.sph import cooling_body
from sphverify.catalogue import make_scene

EXTREME = {"T0": 10.0, "T_ext": 0.1, "sigma": 100.0}
#: a short run at the extreme: the surface's radiative time 4/s ~ 4e-7 is resolved by ~200
#: explicit steps, and the surface cools to T ~ 1.5 (max |T| stays T0 inside)
SHORT = {**EXTREME, "t_end": 4e-5}


def test_sharp_limit_is_set_by_the_surface_stiffness():
    # sphere (symmetric Jacobian J = C - diag(s)): Weyl and a Rayleigh quotient on the
    # stiffest surface particle bound |lambda|max between max(|lambda_C|, s_max) and their
    # sum, so the limit lies between 2/(|lambda_C| + s_max) and 2/max(...); at sigma = 100,
    # T = 10 the surface term 4 q sigma T^3/(rho c_v h) is 1e4 times the conduction's rate
    scene = make_scene("sphere-radiative", EXTREME)
    body = cooling_body(scene, 6, resolve_options(scene, "sph", {}))
    T = np.full(body.n, 10.0)
    s = body.cooling_dT(T) / (body.rho * body.c_v)
    C = body.jacobian(T) + sparse.diags(s)
    lam_c = float(np.abs(np.linalg.eigvalsh(C.toarray())).max())
    assert s.max() > 1e3 * lam_c
    sharp = body.sharp_step(10.0)
    assert 2.0 / (lam_c + s.max()) * (1 - 1e-9) <= sharp <= 2.0 / s.max() * (1 + 1e-9)
    # the step the scene takes (Gershgorin, cfl = 1) honours it
    assert body.stable_step(10.0, 1.0) <= sharp


def test_cfl_above_the_sharp_limit_is_refused_unless_asked_for():
    scene = make_scene("slab-radiative", SHORT)
    with pytest.raises(ValueError, match=r"time step .* \(cfl = 1.5\) exceeds the sharp limit "
                                         r".* allow_unstable"):
        solve(scene, "sph", 32, {"integrator": "euler", "cfl": 1.5})
    # beyond the limit on purpose: the T^4 term's overshoot limits itself (the surface cools
    # within a few steps and its stiffness falls as T^3), so 1.5 times the initial limit
    # still ends within the maximum principle's [T_ext, T0]
    run = solve(scene, "sph", 32, {"integrator": "euler", "cfl": 1.5, "allow_unstable": True})
    assert 0.1 < run.fields["T"].min() and run.fields["T"].max() <= 10.0 + 1e-9
    # but 3 times it overshoots through zero on the first step (1 - dt s/4 < 0 for
    # dt > 4/s = 2 limits): the run stops with an error naming the negative temperature
    with pytest.raises(ValueError, match="non-negative"):
        solve(scene, "sph", 32, {"integrator": "euler", "cfl": 3.0, "allow_unstable": True})


def test_a_cfl_above_one_below_the_sharp_limit_is_allowed():
    # at T0/T_ext = 10 Gershgorin's step is 1.17 times below the sharp one (slab, 32
    # particles): cfl 1.1 is still stable and marches; cfl 1.2 is beyond and refused
    scene = make_scene("slab-radiative")
    run = solve(scene, "sph", 32, {"integrator": "modified-euler", "cfl": 1.1})
    assert np.isfinite(run.fields["T"]).all()
    with pytest.raises(ValueError, match="exceeds the sharp limit"):
        solve(scene, "sph", 32, {"integrator": "modified-euler", "cfl": 1.2})


@pytest.mark.parametrize("steps", [1, 16])
def test_backward_euler_stays_bounded_and_positive_far_beyond_the_limit(steps):
    # one step is 200 explicit limits: L-stable and, for this monotone system, positive
    scene = make_scene("slab-radiative", SHORT)
    T = solve(scene, "sph", 32, {"integrator": "backward-euler", "n_steps": steps}).fields["T"]
    assert 0.1 < T.min() and T.max() <= 10.0 + 1e-9


def test_tr_bdf2_stays_positive_beyond_its_trapezoidal_positivity_limit():
    # TR-BDF2's first stage is the trapezoidal rule over gamma dt (gamma = 2 - sqrt 2): on the
    # surface's own decay dT/dt = -(s/4) T its factor (1 - gamma dt s/8)/(1 + gamma dt s/8)
    # is negative for dt > 8/(gamma s), 6.8 explicit limits. 16 steps (13 limits each) cross
    # it: those steps are retaken in halves (sphverify.sph.implicit.admissible_step) and the
    # temperature stays within the maximum principle's [T_ext, T0]; 64 steps (3.3) need none
    scene = make_scene("slab-radiative", SHORT)
    run = solve(scene, "sph", 32, {"integrator": "tr-bdf2", "n_steps": 16})
    assert 0.1 < run.fields["T"].min() and run.fields["T"].max() <= 10.0 + 1e-9
    assert run.meta["rejected"] >= 1
    fine = solve(scene, "sph", 32, {"integrator": "tr-bdf2", "n_steps": 64})
    assert fine.meta["rejected"] == 0
    T = fine.fields["T"]
    assert 0.1 < T.min() and T.max() <= 10.0 + 1e-9
    # and the 16 steps are as accurate as the 64: against 1024 steps (no step retaken),
    # measured 3.9e-4 and 3.4e-4 (relative L2); 1e-3 allows for the platform
    reference = solve(scene, "sph", 32, {"integrator": "tr-bdf2", "n_steps": 1024}).fields["T"]
    gap = np.linalg.norm(run.fields["T"] - reference) / np.linalg.norm(reference)
    assert gap < 1e-3, gap
