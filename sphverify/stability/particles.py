"""Particle sets for the stability analysis and the conduction operators assembled on them.

Lengths are in units of the mean spacing :math:`\\Delta = (V/N)^{1/d}`, masses are 1 and the
conductivity and heat capacity are 1, so the mean density is 1, :math:`\\kappa = 1`, and a
rate is in units of :math:`\\kappa/\\Delta^2`.

Periodic sets (``lattice``, ``jitter``, ``frac``) live in the box :math:`[0, n)^d`; periodic
images within the reach of the operator are added, and the columns of image particles are
folded onto the particles they copy, so that nothing but the operator sets a time-step limit.
The ``glass`` is a periodic glass tile of :math:`n^3` particles relaxed to its density
tolerance (:func:`sphverify.sph.glass.relaxed_tile`), periodic like the lattice.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import scipy.sparse

from sphverify.sph.density import summation_density
from sphverify.sph.glass import relaxed_tile
from sphverify.sph.kernels import DEFAULT_KERNEL, H_FACTOR, get_kernel
from sphverify.sph.neighbours import find_neighbours
from sphverify.sph.operator import conduction_operator
from sphverify.sph.particles import GOLDEN_CONJUGATE, lattice

__all__ = ["PLACEMENTS", "OPERATORS", "SELF_ADJOINT", "ParticleSet", "particle_set",
           "operator_matrix"]

PLACEMENTS = ("lattice", "jitter", "frac", "glass")
#: Brookshaw's operator with either mean of k, Brookshaw's renormalised by each particle's
#: second moment (:meth:`~sphverify.sph.operator.BrookshawOperator.renormalise`), and the two
#: double summations (the second the differenced gradient that is the symmetric divergence's
#: adjoint, Biriukov & Price 2019)
OPERATORS = ("brookshaw", "brookshaw-harmonic", "renormalised", "double-sum", "double-adjoint")
#: the operators that are self-adjoint in the mass inner product (a real spectrum)
SELF_ADJOINT = ("brookshaw", "brookshaw-harmonic", "renormalised", "double-adjoint")
#: particles per axis of the glass tile: n = 4 or 5 does not relax to its tolerance, and the
#: cap keeps the tile at 24^3 = 13,824 particles (the CLI's default n = 64 would be 262,144)
GLASS_N = (6, 24)


@dataclass(frozen=True)
class ParticleSet:
    """Positions ``x`` (N, d), in spacings; ``box`` the periodic box side (None: no images)."""

    x: np.ndarray
    box: float | None
    placement: str

    @property
    def n(self) -> int:
        return len(self.x)


def particle_set(placement: str, n: int, dim: int, *, jitter: float = 0.3,
                 seed: int = 0) -> ParticleSet:
    """``n`` particles per axis placed by name.

    ``lattice``: the cubic lattice; ``jitter``: the lattice moved by a seeded uniform jitter of
    ``jitter`` spacings per axis; ``frac``: the paper's chain :math:`x_i = n\\,\\mathrm{frac}(i
    \\alpha)`, :math:`i = 1..n` (1D only), periodic on :math:`[0, n)`; ``glass``: a periodic
    glass tile of :math:`n^3` particles (3D only, :data:`GLASS_N` bounds ``n``).
    """
    if placement not in PLACEMENTS:
        raise ValueError(f"unknown placement {placement!r}; known: {', '.join(PLACEMENTS)}")
    if dim not in (1, 2, 3):
        raise ValueError(f"dimension must be 1, 2 or 3, got {dim!r}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 3:
        raise ValueError(f"particles per axis must be an integer >= 3, got {n!r}")
    if placement == "frac":
        if dim != 1:
            raise ValueError(f"placement 'frac' is a 1D chain; got dimension {dim}")
        x = np.sort(np.mod(np.arange(1, n + 1) * GOLDEN_CONJUGATE, 1.0)) * n
        return ParticleSet(x[:, None], float(n), placement)
    if placement == "glass":
        if dim != 3:
            raise ValueError(f"placement 'glass' is a 3D glass; got dimension {dim}")
        if not GLASS_N[0] <= n <= GLASS_N[1]:
            raise ValueError(f"placement 'glass' needs {GLASS_N[0]} <= n <= {GLASS_N[1]} "
                             f"particles per axis, got {n!r}")
        return ParticleSet(relaxed_tile(n, seed=seed).x * n, float(n), placement)
    amplitude = jitter if placement == "jitter" else 0.0
    if not 0.0 <= amplitude < 0.5:
        raise ValueError(f"jitter must be in [0, 0.5) spacings, got {jitter!r}")
    return ParticleSet(lattice(n, dim, float(n), jitter=amplitude, seed=seed), float(n), placement)


def _images(pset: ParticleSet, reach: float):
    """Positions with periodic images within ``reach`` of the box, and each one's source."""
    x, box = pset.x, pset.box
    source = np.arange(pset.n)
    if box is None:
        return x, source
    if reach >= box:
        raise ValueError(f"the box of {box:g} spacings is smaller than the operator's reach "
                         f"{reach:g}: use more particles per axis")
    parts, sources = [x], [source]
    for shift in itertools.product((-1.0, 0.0, 1.0), repeat=x.shape[1]):
        if any(shift):
            y = x + box * np.array(shift)
            keep = np.all((y > -reach) & (y < box + reach), axis=1)
            parts.append(y[keep])
            sources.append(source[keep])
    return np.concatenate(parts), np.concatenate(sources)


def _fold(n_all, source):
    """(N_all, N) matrix taking a real particle's value to it and to its images."""
    return scipy.sparse.csr_matrix((np.ones(n_all), (np.arange(n_all), source)),
                                   shape=(n_all, len(np.unique(source))))


def operator_matrix(pset: ParticleSet, *, kernel=DEFAULT_KERNEL, h_factor=H_FACTOR,
                    operator="brookshaw", density="summation"):
    """The assembled operator A (:math:`\\dot T = A T`, N x N sparse) and the masses.

    ``density``: ``"summation"`` (SPH's summation density) or ``"uniform"`` (:math:`\\rho = 1`,
    the symbols' assumption). Brookshaw's matrix (and the renormalised one, with
    :math:`s_i = d/M_i` at every particle of the periodic set) is
    :meth:`sphverify.sph.operator.BrookshawOperator.matrix` on the set with its images; the
    double summation is assembled from the same pairs:

    .. math::

        A = \\sum_a \\left(\\mathrm{diag}(s_a/\\rho^2)
            + B_a\\,\\mathrm{diag}(1/\\rho^2)\\right) D_a,

    :math:`(D_a)_{ij} = V_j \\partial_a W_{ij}`, :math:`(D_a)_{ii} = -\\sum_j V_j\\partial_a W_{ij}`
    (the SPH gradient, times k = 1), :math:`(B_a)_{ij} = m_j \\partial_a W_{ij}`,
    :math:`s_a = \\sum_j m_j \\partial_a W_{ij}`: the rate of
    :func:`sphverify.sph.conduction_rate` with ``operator="double-sum"``; with
    ``"double-adjoint"`` the gradient's :math:`V_j = m_j/\\rho_j` becomes :math:`m_j/\\rho_i`.
    """
    if operator not in OPERATORS:
        raise ValueError(f"unknown operator {operator!r}; known: {', '.join(OPERATORS)}")
    if density not in ("summation", "uniform"):
        raise ValueError(f"density must be 'summation' or 'uniform', got {density!r}")
    kern = get_kernel(kernel)
    if not h_factor * kern.support > 1.0:
        raise ValueError(f"h/spacing = {h_factor!r} is below kernel {kern.name!r}'s minimum "
                         f"{1.0 / kern.support:g}: no neighbours")
    n = pset.n
    x_all, source = _images(pset, kern.support * h_factor * 1.01)
    m_all = np.ones(len(x_all))
    nl = find_neighbours(x_all, h_factor, kernel=kern.name)
    rho = np.ones(n)
    if density == "summation":
        rho = summation_density(x_all, m_all, h_factor, kernel=kern.name, neighbours=nl)[:n]
    rho_all = rho[source]
    fold = _fold(len(x_all), source)
    if operator not in ("double-sum", "double-adjoint"):
        mean = "harmonic" if operator == "brookshaw-harmonic" else "arithmetic"
        op = conduction_operator(x_all, m_all, rho_all, h_factor, kernel=kern.name, mean=mean,
                                 neighbours=nl)
        if operator == "renormalised":  # periodic: every neighbourhood is full; images as sources
            op = op.renormalise((pset.x.shape[1] / op.second_moments()[:n])[source])
        # k = 1: the pair's k_i + k_j = 2k (or its harmonic twin) is the symbol's factor 2
        return (op.matrix(1.0)[:n] @ fold).tocsr(), np.ones(n)
    i, j = nl.pairs()
    real = i < n
    i, j = i[real], j[real]
    grad = kern.gradient(x_all[i] - x_all[j], h_factor)
    A = scipy.sparse.csr_matrix((n, n))
    for a in range(pset.x.shape[1]):
        weight = grad[:, a] / (rho[i] if operator == "double-adjoint" else rho_all[j])
        D = scipy.sparse.csr_matrix((weight, (i, source[j])), shape=(n, n))
        D = D - scipy.sparse.diags(np.asarray(D.sum(axis=1)).ravel())
        B = scipy.sparse.csr_matrix((grad[:, a], (i, source[j])), shape=(n, n))
        s = np.asarray(B.sum(axis=1)).ravel()
        A = A + (scipy.sparse.diags(s / rho**2) + B @ scipy.sparse.diags(1.0 / rho**2)) @ D
    return A.tocsr(), np.ones(n)
