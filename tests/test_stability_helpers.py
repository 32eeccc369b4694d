"""Shared helpers of the stability tests: an assembled periodic matrix against the library's
rate on the same particles with their images."""

import numpy as np

from sphverify.sph import conduction_rate
from sphverify.sph.density import summation_density
from sphverify.stability import operator_matrix, particle_set
from sphverify.stability.particles import _images


def assert_matrix_is_the_library_rate(rng, operator):
    """The periodic matrix of ``operator`` (cubic, h = 1.3 spacings, jittered 12 x 12 set)
    applied to a random T equals :func:`sphverify.sph.conduction_rate` on the set with its
    images two supports deep (so each image's own flux, a double summation's inner gradient
    included, is complete): the same numbers to round-off (1e-12 of the largest rate)."""
    pset = particle_set("jitter", 12, 2, seed=3)
    A, _ = operator_matrix(pset, kernel="cubic", h_factor=1.3, operator=operator)
    x_all, source = _images(pset, 2.02 * 2 * 1.3)
    T = rng.standard_normal(pset.n)
    rho = summation_density(x_all, 1.0, 1.3, kernel="cubic")[: pset.n][source]
    rate = conduction_rate(x_all, 1.0, rho, 1.3, T[source], 1.0, operator=operator)
    np.testing.assert_allclose(A @ T, rate[: pset.n], atol=1e-12 * abs(rate).max())
