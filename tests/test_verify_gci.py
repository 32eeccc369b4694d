"""Richardson extrapolation and Roache's GCI (sphverify.verify.richardson) against an
independent implementation, pyGCS (Roache 1998; Celik et al. 2008, J. Fluids Eng. 130,
078001), on synthetic sequences and on a real grid sweep."""

import numpy as np
import pytest

from sphverify.verify import richardson

pyGCS = pytest.importorskip("pyGCS", reason="pyGCS (the independent GCI) is not installed")


def _theirs(fine, medium, coarse, ratio, cells=100):
    # pyGCS takes cell counts and grid sizes; its ratio is h_coarse / h_fine
    gci = pyGCS.GCI(dimension=1, simulation_order=2, cells=[cells, cells / ratio,
                                                            cells / ratio**2],
                    grid_size=[1.0, ratio, ratio**2], solution=[fine, medium, coarse])
    return (gci.get("apparent_order"), gci.get("extrapolated_value"), gci.get("gci"),
            gci.get("asymptotic_gci"))


@pytest.mark.parametrize("exact, c, p, ratio", [
    (1.0, 0.3, 2.0, 2.0), (0.97, -0.05, 1.0, 2.0), (2.5, 1.7, 3.0, 1.5), (-4.0, 0.2, 1.3, 3.0)])
def test_richardson_agrees_with_pygcs(exact, c, p, ratio):
    # f(h) = exact + c h^p, h = 0.1, 0.1 r, 0.1 r^2: both must find p and exact; pyGCS finds
    # the order by fixed-point iteration to 1e-6, so agreement is to that, not round-off
    h = 0.1 * ratio ** np.arange(3)
    fine, medium, coarse = exact + c * h**p
    ours = richardson(fine, medium, coarse, ratio)
    order, extrapolated, (gci_fine, gci_coarse), asymptotic = _theirs(fine, medium, coarse,
                                                                      ratio)
    assert ours.order == pytest.approx(order, rel=1e-6) == pytest.approx(p, rel=1e-6)
    assert ours.extrapolated == pytest.approx(extrapolated, rel=1e-6, abs=1e-9)
    assert ours.gci_fine == pytest.approx(gci_fine, rel=1e-5)
    assert ours.gci_coarse == pytest.approx(gci_coarse, rel=1e-5)
    assert ours.asymptotic == pytest.approx(asymptotic, rel=1e-5)


def test_richardson_agrees_with_pygcs_on_a_grid_sweep():
    # the centre temperature of sphere-robin by scikit-fem P1 at 16, 32, 64 elements
    from sphverify.methods import solve
    from sphverify.catalogue import make_scene

    scene = make_scene("sphere-robin")
    centre = [float(solve(scene, "skfem", n).fields["T"][0]) for n in (64, 32, 16)]
    ours = richardson(*centre, 2.0)
    order, extrapolated, (gci_fine, _), _ = _theirs(*centre, 2.0)
    assert ours.order == pytest.approx(order, rel=1e-6)
    assert ours.extrapolated == pytest.approx(extrapolated, rel=1e-9)
    assert ours.gci_fine == pytest.approx(gci_fine, rel=1e-5)
