"""Pinned reference solutions (references/pinned-*.json): provenance, use, orders against them,
and a regeneration check."""

import json

import pytest

from sphverify.pinned import load_pinned, pinned_path
from sphverify.catalogue import expectation, make_scene
from sphverify.sweep import reference_for
from sphverify.verify import errors_against
from tests.test_grid_helpers import observed_order, run

PINNED = ("slab-radiative", "sphere-radiative", "sphere-kramers")


@pytest.mark.parametrize("name", PINNED)
def test_pinned_reference_is_documented_and_used(name):
    data = json.loads(pinned_path(name).read_text())
    for key in ("params", "method", "resolution", "n_steps", "time_scheme", "code",
                "estimated_error", "profile", "luminosity"):
        assert key in data, key
    # the stated errors are checked against fresh runs in
    # test_regenerated_reference_agrees_with_pinned_within_its_error
    scene = make_scene(name)
    reference = reference_for(scene)
    assert reference.meta["pinned"] == pinned_path(name).name
    assert reference.resolution == data["resolution"]
    # another physics is not this reference
    assert load_pinned(make_scene(name, {"T_ext": 0.2})) is None


def _orders_against_pinned(name, method, resolutions, **steps):
    scene = make_scene(name)
    reference = load_pinned(scene)
    errors = [errors_against(run(name, method, n, **steps), reference=reference)["l2"]
              for n in resolutions]
    return observed_order(resolutions, errors), errors


@pytest.mark.parametrize("method,resolutions", [
    ("skfem", (32, 64, 128)),
    pytest.param("fipy", (8, 16, 32), marks=pytest.mark.slow),
    pytest.param("skfem-p2", (16, 32, 64), marks=pytest.mark.slow)])
def test_kramers_sphere_order_in_band(method, resolutions):
    """The Kramers sphere (k ~ T^6.5) from 16 or 32 cells, where its surface layer is
    resolved, against the pinned P2 run at 512 (whose error, 1e-9 or less, is under 1 % of
    the finest error tested): the scene's band (2 +- 0.2; P2 3 +- 0.3). Measured: skfem 1.97
    over 32..128, P2 2.77 over 16..64 (2.93 over 32..128); from 8 cells the P1 and P2 fits
    fall to 1.75 and 2.5 (the layer is unresolved there). FiPy from 8 cells: 1.87 with the
    Kirchhoff half cell (1.57 with the boundary cell's conductivity, which this fails)."""
    band = expectation(make_scene("sphere-kramers")).bands[method]
    # FiPy's cost is per sweep, whatever the cells: 16 steps for all three (time error 3e-6,
    # 4 % of the finest spatial error, which lowers the slope by about 0.02)
    steps = {"n_steps": 16} if method == "fipy" else {}
    order, errors = _orders_against_pinned("sphere-kramers", method, resolutions, **steps)
    assert abs(order - band.order) <= band.tol, (order, errors)
    assert errors[-1] < band.max_error


@pytest.mark.parametrize("name", [
    pytest.param("slab-radiative", marks=pytest.mark.slow),
    "sphere-radiative",
    pytest.param("sphere-kramers", marks=pytest.mark.slow)])
def test_regenerated_reference_agrees_with_pinned_within_its_error(name):
    """Fresh P2 runs at 32 elements (and 16 for its Richardson estimate, order 3) against the
    pinned reference, which was computed at 512 (~20 s for the radiative slab or sphere, 45 s
    for the Kramers sphere; the sphere runs by default):

    - the fresh run agrees with the pinned profile within the fresh run's estimated error plus
      the pinned file's stated error, a factor 2 allowed for the estimates themselves: a stale
      file, or a change of the solver's answer, fails; and the 16-element run is off by more
      than that (the check is not vacuous);
    - the file's stated spatial error is what P2's order 3 +- 0.5 predicts at 512 elements
      from the fresh estimate at 32: e_32 (32/512)^p. Measured (p = 3): 1.2e-11, 4.6e-11,
      7.0e-9 against the stated 1.6e-11, 6.0e-11, 1.3e-8."""
    pinned = load_pinned(make_scene(name))
    fine, coarse = run(name, "skfem-p2", 32), run(name, "skfem-p2", 16)
    estimate = errors_against(coarse, reference=fine)["l2"] / (2.0**3 - 1.0)
    stated = pinned.meta["estimated_error"]
    allowed = 2.0 * (estimate + stated["space_l2"] + stated["time_l2"])
    difference = errors_against(fine, reference=pinned)["l2"]
    assert difference < allowed, (difference, allowed)
    assert errors_against(coarse, reference=pinned)["l2"] > allowed
    ratio = fine.resolution / pinned.resolution
    assert estimate * ratio**3.5 < stated["space_l2"] < estimate * ratio**2.5, (estimate, stated)


def test_kirchhoff_half_cell_is_exact_for_a_steady_power_law_slab():
    """A planar half cell of width w carrying a steady flux q with k = T^a has
    (T^(a+1))' = -(a + 1) q across it, so T_N^(a+1) - T_b^(a+1) = (a + 1) w q exactly; the 4-point Gauss-Legendre mean of k integrates T^6.5 over [T_b, T_N] to 1e-10
    relative for these temperatures, and the derivative dT_b/dT_N matches a centred finite
    difference (step 1e-6, error O(1e-12))."""
    import numpy as np
    from sphverify.grid.fipy_solver import half_cell_face_value

    a, w = 6.5, 1.0 / 16

    def k(T):
        return np.asarray(T) ** a

    def q(T):
        return np.asarray(T) ** 4 - 0.5**4

    def dq(T):
        return 4.0 * np.asarray(T) ** 3

    TN = 0.8
    Tb, dTb = half_cell_face_value(TN, w, k, q, dq)
    residual = (TN ** (a + 1) - Tb ** (a + 1)) / (a + 1) - w * q(Tb)
    assert abs(residual) < 1e-10 * w * q(Tb), residual
    h = 1e-6
    numeric = (half_cell_face_value(TN + h, w, k, q, dq)[0]
               - half_cell_face_value(TN - h, w, k, q, dq)[0]) / (2 * h)
    assert abs(dTb - numeric) < 1e-7, (dTb, numeric)
    # the boundary cell's conductivity instead (the former rule) is off by far more
    Tb_cell = TN - w * q(Tb) / k(TN)
    assert abs(Tb_cell - Tb) > 1e3 * abs(residual)
