"""The frozen thermal solve's neighbour list (`sphverify/sph/hydro/thermal.py`).

The thermal pauses of the SPH star build their pair list with the compiled cell-grid search
(`frozen_neighbours`), not the kd-tree pass of `find_neighbours` (whose radius is the largest
h, across most of a condensed star): the pair set, and with it the frozen operator, must be
the same.
"""

import numpy as np
import pytest

from sphverify.sph.hydro.thermal import FrozenThermal, ThermalLaws, frozen_neighbours
from sphverify.sph.neighbours import find_neighbours


def condensed_ball(n=600, seed=3):
    """A centrally condensed ball with h growing ten times from the centre to the edge, the
    star's shape (h/R 0.03 at the centre, 0.33 at the edge in the relaxed 3544 star)."""
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    r = rng.random(n) ** 1.5           # denser towards the centre
    x = direction * r[:, None]
    h = 0.03 + 0.3 * r**2
    return x, h


def pair_set(nl):
    i, j = nl.pairs()
    return set(zip(i.tolist(), j.tolist()))


@pytest.mark.parametrize("uniform", [False, True])
def test_frozen_neighbours_is_the_mean_support_pair_set(uniform):
    # every pair within q_s (h_i + h_j)/2, each in both rows, nothing else: the same set as
    # the kd-tree list (equal h exercises the tie between two rows of the same h)
    x, h = condensed_ball()
    if uniform:
        h = np.full(len(x), 0.15)
    fast, reference = frozen_neighbours(x, h), find_neighbours(x, h)
    assert fast.n_pairs == reference.n_pairs > 0
    assert pair_set(fast) == pair_set(reference)
    fast.check(x, h)   # built for these x and h: FrozenThermal and the surface term accept it


def test_frozen_operator_on_either_list_is_the_same():
    # the frozen residual F(T) on the cell-grid list against the kd-tree list: the pairs are
    # the same and FrozenThermal sorts them by (i, j), so only summation order can differ;
    # 1e-12 relative to the largest term is round-off
    x, h = condensed_ball()
    m = np.full(len(x), 1.0 / len(x))
    rho = 1.0 + 10.0 * np.exp(-np.sum(x**2, axis=1) / 0.1)
    laws = ThermalLaws(conductivity=lambda T, rho: T**3 / rho,
                       conductivity_dT=lambda T, rho: 3 * T**2 / rho,
                       generation=lambda rho, T: rho * T**4,
                       generation_dT=lambda rho, T: 4 * rho * T**3,
                       cooling=lambda T: np.zeros_like(T), cooling_dT=lambda T: np.zeros_like(T))
    T = 1.0 + np.cos(3.0 * x[:, 0]) * np.exp(-np.sum(x**2, axis=1))
    fast = FrozenThermal(x, m, rho, h, 1.5, laws).residual(T)
    reference = FrozenThermal(x, m, rho, h, 1.5, laws,
                              neighbours=find_neighbours(x, h)).residual(T)
    assert np.max(np.abs(fast - reference)) <= 1e-12 * np.max(np.abs(reference))


def test_frozen_neighbours_rejects_bad_smoothing_lengths():
    x, h = condensed_ball(50)
    h[7] = -1.0
    with pytest.raises(ValueError, match="smoothing"):
        frozen_neighbours(x, h)
