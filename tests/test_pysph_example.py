"""The second worked example, ``examples/pysph_heat`` (Brookshaw's operator as a PySPH
Equation), registered through its entry point as the method ``pysph``, found and verified by
the bands it declares.

PySPH is not a dependency of sphverify: ``pip install pysph`` compiles it from source (about
9 minutes on a shared 2-core machine), so CI does not build it and these tests are skipped
there. PySPH also compiles each new set of equations on first use (about 25 s, cached under
``~/.pysph``); the example's equations are one named group, so that happens once per machine.
"""

import pytest

pytest.importorskip(
    "pysph", reason="PySPH is not installed: it is not a dependency of sphverify and CI does "
                    "not build it (pip install pysph compiles it from source, about 9 minutes)")

from sphverify.methods import get_method, method_names, solve  # noqa: E402
from sphverify.methods.plugins import reload_plugins  # noqa: E402
from sphverify.catalogue import expectation, make_scene  # noqa: E402
from sphverify.testing import assert_converges, assert_in_band  # noqa: E402
from tests.entry_points import ROOT, Installed, forget  # noqa: E402

PYSPH_EXAMPLE = ROOT / "examples" / "pysph_heat"


@pytest.fixture
def pysph_method(tmp_path, monkeypatch):
    site = Installed(tmp_path / "site", monkeypatch)
    site.add("pysph-heat", {"pysph": "pysph_heat.sphverify_method:METHOD"}, PYSPH_EXAMPLE)
    yield site
    monkeypatch.undo()  # sys.path as before, then the registry without the package
    forget({"pysph_heat"})
    reload_plugins()


def test_the_example_is_found_through_its_entry_point(pysph_method):
    assert "pysph" in method_names()
    assert get_method("pysph").package == "pysph-heat"
    for name in ("bar-steady", "slab-robin", "sphere-robin"):
        assert "pysph" in make_scene(name).methods
    assert "pysph" not in make_scene("slab-radiative").methods  # it did not name that one


@pytest.mark.parametrize("scene", [
    "bar-steady",
    "slab-robin",
    # 4 to 12 shells per radius, up to 7225 particles marched explicitly: about 7 s
    pytest.param("sphere-robin", marks=pytest.mark.slow),
])
def test_the_example_is_verified_by_its_band(pysph_method, scene):
    # second order (the mirrors' linear extrapolation), the band and the sweep the package
    # declares; the finest errors measured are 1.6-1.9 times below the bands' bounds
    assert expectation(make_scene(scene)).band("pysph").order == 2.0
    assert_in_band(scene, "pysph")


def test_the_equation_is_brookshaws_operator(pysph_method):
    # on a 1D lattice the cubic spline's lattice sum of the second moment, (1/d) sum_j V r^2
    # w(r), is exactly one at h = 2 spacings, so the operator is exact on quadratics at the
    # particles whose support holds no mirror (> 2h = 4 spacings from a wall): T = x^2 gives
    # dT/dt = 2 kappa, T linear gives 0. Only round-off remains: 1e-9 relative
    import numpy as np

    from pysph_heat.bodies import line, wall_mirror
    from pysph_heat.solver import Conduction, Mirror

    x, V, dx = line(40, 1.0)
    h = 2.0 * dx
    mirror = Mirror.join(wall_mirror(x, V, 2 * h, 0.0, -1, a=-1.0),
                         wall_mirror(x, V, 2 * h, 1.0, +1, a=-1.0))
    op = Conduction(x, V, h, mirror, diffusivity=0.7, kernel="cubic")
    inner = (x[:, 0] > 2 * h) & (x[:, 0] < 1 - 2 * h)
    assert inner.sum() == 32
    assert np.allclose(op.rate(x[:, 0] ** 2)[inner], 2 * 0.7, rtol=1e-9, atol=0)
    assert np.allclose(op.rate(3.0 * x[:, 0] - 1.0)[inner], 0.0, rtol=0, atol=1e-9)


def test_the_bar_is_the_built_in_sph_bar(pysph_method):
    # the same operator (Brookshaw's, the cubic spline at h = 2 spacings, antisymmetric
    # mirrors, the source taken directly) on the same particles: PySPH's evaluation with
    # conjugate gradients to 1e-12 and sphverify's assembled matrix with a direct solve agree
    # to round-off and the solver's tolerance (measured 3.9e-15 relative at 40 particles)
    import numpy as np

    scene = make_scene("bar-steady")
    ours = solve(scene, "pysph", 40)
    builtin = solve(scene, "sph", 40, {"h_factor": 2.0, "source": "direct"})
    assert np.array_equal(ours.x, builtin.x)
    T = builtin.fields["T"]
    assert np.abs(ours.fields["T"] - T).max() < 1e-10 * np.abs(T).max()


def test_a_bad_option_is_named(pysph_method):
    with pytest.raises(ValueError, match="pysph: option 'kernel' must be one of .*'nope'"):
        solve(make_scene("bar-steady"), "pysph", 10, {"kernel": "nope"})
    with pytest.raises(ValueError, match="option 'cfl' must lie in \\(0, 1\\], got 2.0"):
        solve(make_scene("slab-robin"), "pysph", 10, {"cfl": 2.0})
