"""RKL2 super-time-stepping (Meyer, Balsara & Aslam 2014): the step against its Legendre
stability polynomial, second order, the real stability interval (s^2 + s - 2)/2, the
eigen-limit against the limit measured by bisection, and the SPH cooling runs."""

import numpy as np
import pytest

from sphverify.methods import resolve_options, solve
from sphverify.catalogue import make_scene
from sphverify.sph.integrate import explicit_step, march, real_stability_interval, rkl2_step
from sphverify.stability import (eigen_limit, measured_limit, operator_matrix, particle_set,
                                 stability_limits)
from sphverify.stability.regions import real_interval, rkl2_polynomial
from sphverify.verify import errors_against


@pytest.mark.parametrize("stages", [2, 3, 7, 16])
def test_step_is_the_legendre_polynomial(stages):
    # one step of dT/dt = lam T multiplies T by a_s + b_s P_s(1 + w1 lam dt): the recursion
    # and the closed form agree to rounding (the closed form in powers of z cancels terms up
    # to 1e4 times its value at s = 16: 5e-12 measured)
    lam = np.array([-0.3, -2.0 + 0.4j, -7.5, 0.1 + 1.0j])
    T, used = rkl2_step(lambda v: lam * v, np.ones(4, dtype=complex), 0.9, stages)
    assert used == stages
    np.testing.assert_allclose(T, rkl2_polynomial(stages)(lam * 0.9), rtol=2e-11)


@pytest.mark.parametrize("stages", [2, 5, 12])
def test_second_order(stages):
    # R(z) = 1 + z + z^2/2 + O(z^3): exp(z) to second order, for every s
    np.testing.assert_allclose(rkl2_polynomial(stages).coef[:3], [1.0, 1.0, 0.5], rtol=1e-12)
    # and on a decay: halving the step divides the error at t = 1 by 2^2 (measured 4.08 to
    # 4.12 at these steps, the next term's share; 4.3 to 4.6 at ten times larger steps)
    errors = []
    for dt in (0.025, 0.0125):
        run = march(lambda v: -3.0 * v, np.ones(1), 1.0, dt, integrator="rkl2", stages=stages)
        errors.append(abs(run.T[0] - np.exp(-3.0)))
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)


@pytest.mark.parametrize("stages", [2, 4, 10, 20, 40])
def test_even_stages_are_stable_to_the_papers_interval(stages):
    # |P_s| <= 1 on [-1, 1] and P_s(-1) = 1 for even s: exactly (s^2 + s - 2)/2, i.e.
    # (s^2 + s - 2)/4 forward-Euler steps (the roots of |R|^2 - 1 would miss it from s ~ 10)
    assert real_interval("rkl2", stages) == pytest.approx((stages**2 + stages - 2) / 2, rel=1e-9)


@pytest.mark.parametrize("stages", [3, 5, 11])
def test_odd_stages_reach_a_little_beyond(stages):
    # P_s(-1) = -1 for odd s, R = 1 - 2 b_s > -1 there, so the interval ends where R = -1,
    # beyond (s^2 + s - 2)/2 by about 4/s^2 of it (16 % at s = 3, 1.1 % at s = 11)
    beta = (stages**2 + stages - 2) / 2
    assert beta < real_interval("rkl2", stages) < beta * (1 + 5.0 / stages**2)
    assert abs(rkl2_polynomial(stages)(-real_interval("rkl2", stages))) == pytest.approx(1.0)


@pytest.mark.parametrize("stages", [4, 10, 20])
@pytest.mark.parametrize("placement,dim,n", [("frac", 1, 48), ("jitter", 2, 12)])
def test_eigen_limit_predicts_the_measured_limit(placement, dim, n, stages):
    # the 2 % target; above a limit the worst mode grows by about 1 + s^2 e/2 per step (P_s's
    # slope at -1), far faster than Heun's 1 + 2e, so 300 steps resolve it
    A, m = operator_matrix(particle_set(placement, n, dim))
    eigen = eigen_limit(A, m, "rkl2", symmetric=True, stages=stages)
    measured = measured_limit(A, m, "rkl2", steps=300, rtol=1e-3, stages=stages)
    assert 1 - 1e-3 <= measured / eigen <= 1.02
    # and the eigen-limit is the paper's (s^2 + s - 2)/4 Euler limits (even s: exactly)
    euler = eigen_limit(A, m, "euler", symmetric=True)
    assert eigen / euler == pytest.approx((stages**2 + stages - 2) / 4, rel=1e-9)


def test_stability_limits_record_the_stages():
    limits = stability_limits(integrator="rkl2", stages=6, placement="frac", n=32,
                              measure=False)
    assert limits.stages == 6
    assert limits.eigen == pytest.approx(10.0 * stability_limits(
        integrator="euler", placement="frac", n=32, measure=False).eigen, rel=1e-9)


@pytest.mark.parametrize("bad", [1, 0, 2.5, True])
def test_bad_stages_are_refused(bad):
    with pytest.raises(ValueError, match="stages"):
        explicit_step("rkl2", bad)
    with pytest.raises(ValueError, match="stages"):
        resolve_options(make_scene("slab-robin"), "sph", {"integrator": "rkl2", "stages": bad})


def test_stages_apply_to_rkl2_only():
    with pytest.raises(ValueError, match="'rkl2' only"):
        explicit_step("euler", 4)


def test_sph_cooling_slab_takes_fewer_steps_at_the_same_error():
    # slab-robin (linear: constant k, Newton cooling) on 32 particles: the step is
    # (s^2 + s - 2)/4 = 27 times Heun's at s = 10, and the spatial error (0.7 %) dominates
    # both runs' time errors, so the two errors against the eigen-series agree within 1 %
    scene = make_scene("slab-robin")
    heun = solve(scene, "sph", 32, {"integrator": "modified-euler"})
    rkl2 = solve(scene, "sph", 32, {"integrator": "rkl2", "stages": 10})
    assert rkl2.cost.steps == pytest.approx(heun.cost.steps / 27, abs=1)
    e_heun = errors_against(heun, exact=scene.exact)["l2"]
    e_rkl2 = errors_against(rkl2, exact=scene.exact)["l2"]
    assert e_rkl2 == pytest.approx(e_heun, rel=0.01)


def test_report_rows_are_data_and_render_as_tables():
    # the report section's RKL2 limits: plain numbers first (the eigen-limit is the formula's
    # 4.5 Euler limits at s = 4), then a markdown table with one cell per header column
    from sphverify.report.stability import render_rkl2_limits, rkl2_limit_rows
    rows = rkl2_limit_rows([("frac", 1, 32)], (4,), 300)
    assert rows[0]["eigen"] / rows[0]["euler"] == pytest.approx(4.5, rel=1e-9)
    lines = render_rkl2_limits(rows).splitlines()
    assert len({line.count("|") for line in lines}) == 1 and "4.500" in lines[2]


@pytest.mark.parametrize("integrator, stages", [("euler", None), ("modified-euler", None),
                                                ("rkl2", 4), ("rkl2", 10), ("rkl2", 11)])
def test_the_sph_step_keeps_within_the_exact_real_interval(integrator, stages):
    # the SPH step choice uses the guaranteed interval (no import of the stability analysis):
    # equal to the exact one for Euler, Heun and even s, below it (by < 5/s^2) for odd s
    guaranteed = real_stability_interval(integrator, stages)
    exact = real_interval(integrator, stages)
    assert guaranteed <= exact * (1 + 1e-9)
    if integrator != "rkl2" or stages % 2 == 0:
        assert guaranteed == pytest.approx(exact, rel=1e-9)
