"""The pair operator of a body on fixed particles: Brookshaw's weights or their renormalisation
by the second moment (:data:`OPERATORS`, :func:`renormalisation_scale`), and the pair entries of
its Jacobian when k depends on T (:func:`jacobian_entries`). Used by the cooling bodies
(:mod:`sphverify.sph.radiating`) and the frozen star's thermal solve
(:mod:`sphverify.sph.hydro.thermal`).
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["OPERATORS", "LAYER_Q", "renormalisation_scale", "jacobian_entries"]


#: the pair operators of the cooling bodies: Brookshaw's (the paper's) and Brookshaw's
#: renormalised by the second moment where the neighbourhood is full (:func:`renormalisation_scale`)
OPERATORS = ("brookshaw", "renormalised")


#: q below this fraction of the body's largest q is round-off (a lattice's interior has
#: q ~ 1e-17 against about 1.5 at the surface)
LAYER_Q = 1e-8


def renormalisation_scale(moments, q, dim: int, ghost_source=None) -> np.ndarray:
    """The scale :math:`s_i` of :meth:`~sphverify.sph.operator.BrookshawOperator.renormalise`
    for a body with a free surface: :math:`d/M_i` where the surface term is zero (a full
    neighbourhood), 1 in the surface layer (q > 0 after the surface function's floor, above
    round-off: :data:`LAYER_Q` of the largest q), and a ghost's its source's. Raises
    ``ValueError`` when no particle is outside the layer (a glass without a floor, whose
    interior q is noise of about 0.02), where the option would silently be Brookshaw's.

    The layer keeps Brookshaw's weights because their truncation there is the free surface's
    boundary condition: the truncated pair sum collects the interior's flux in the layer,
    where the surface term radiates it (Brookshaw 1994, section 5); a scale of
    :math:`d/M_i` there (1.5 in the outermost row of a flat 3D lattice, 2 in 1D) would conduct
    too much across the layer. (A pair between the layer and the interior takes
    :math:`(1 + s_j)/2`.) A mirror's
    ghost has a truncated neighbourhood of its own but stands for its source, so it takes the
    source's scale and the mirror stays exact.

    Parameters
    ----------
    moments : second moments of all particles, real then ghosts (N,).
    q : surface function of the real particles (n_real,).
    dim : dimension d.
    ghost_source : ghost -> real index, or None.
    """
    q = np.asarray(q, dtype=float)
    n_real = q.size
    layer = q > LAYER_Q * q.max()
    if layer.all():
        raise ValueError("operator 'renormalised' found no particle with a full neighbourhood "
                         "(q = 0): on a disordered set give the surface function a floor "
                         "(q_floor > 0)")
    s = np.where(layer, 1.0, dim / np.asarray(moments, dtype=float)[:n_real])
    if ghost_source is not None:
        s = np.concatenate([s, s[ghost_source]])
    return s


@numba.njit(cache=True)
def jacobian_entries(i, j, g, T, k, dk, harmonic, n):
    """Pair entries and diagonal of :math:`\\partial \\dot u_i/\\partial T_j` for
    :math:`\\dot u_i = \\sum_j g_{ij}\\kappa(k_i, k_j)(T_j - T_i)` with :math:`k = k(T)`:
    :math:`J_{ij} = g_{ij}[\\kappa + \\partial_{k_j}\\kappa\\, k'_j (T_j - T_i)]`,
    :math:`J_{ii} = \\sum_j g_{ij}[-\\kappa + \\partial_{k_i}\\kappa\\, k'_i (T_j - T_i)]`
    (one pass; the arithmetic mean is :math:`k_i + k_j`, the harmonic :math:`4k_ik_j/(k_i+k_j)`)."""
    off = np.empty(len(i))
    diag = np.zeros(n)
    for p in range(len(i)):
        a, b = i[p], j[p]
        ka, kb = k[a], k[b]
        if harmonic:
            s = ka + kb
            kappa = 4.0 * ka * kb / s
            dka, dkb = 4.0 * kb * kb / (s * s), 4.0 * ka * ka / (s * s)
        else:
            kappa, dka, dkb = ka + kb, 1.0, 1.0
        dT = T[b] - T[a]
        off[p] = g[p] * (kappa + dkb * dk[b] * dT)
        diag[a] += g[p] * (dka * dk[a] * dT - kappa)
    return off, diag
