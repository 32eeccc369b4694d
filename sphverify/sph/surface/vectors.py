"""Brookshaw's (1994) surface vectors and the outward normals they estimate.

Brookshaw's two surface vectors (his eqs. 23 and 24) are

.. math::

    \\mathbf n_i^{(1)} = \\frac{1}{h_i}\\sum_j V_j (\\mathbf r_j - \\mathbf r_i) W_{ij}
    \\qquad\\text{(first moment of the neighbours)},

    \\mathbf n_i^{(2)} = h_i \\sum_j V_j \\nabla_i W_{ij}
    \\qquad\\text{(gradient of the colour function)},

with :math:`W_{ij} = W(|\\mathbf r_{ij}|, \\bar h_{ij})`, :math:`\\bar h_{ij} = (h_i + h_j)/2`
and :math:`V_j` the particle volume. Both vanish in a uniform interior (the summands are odd in
:math:`\\mathbf r_{ij}`), and :math:`-\\mathbf n_i/|\\mathbf n_i|` estimates the outward normal.

The pair loop exists jitted (serial and parallel, two separately decorated functions sharing one
row function) and as a numpy twin with the same numbers.
"""

from __future__ import annotations

import numba
import numpy as np

from sphverify.sph.kernels import DEFAULT_KERNEL, shape_derivative_scalar, shape_scalar
from sphverify.sph.neighbours import NeighbourList
from sphverify.sph.surface._pairs import check_backend, pair_distance, pairs, prepare, unsort
from sphverify.sph.threads import use_threads

__all__ = ["SURFACE_FORMS", "surface_vector", "outward_normals"]

#: Brookshaw's eq. 23 (first moment) and eq. 24 (colour gradient), with integer ids for numba
SURFACE_FORMS = {"first-moment": 0, "colour-gradient": 1}


def form_id(form: str) -> int:
    """The integer id of a surface vector form; ValueError for an unknown one."""
    if form not in SURFACE_FORMS:
        raise ValueError(f"unknown surface vector form {form!r}; known: {', '.join(SURFACE_FORMS)}")
    return SURFACE_FORMS[form]


# -- jitted core -----------------------------------------------------------------------------

@numba.njit(cache=True)
def _surface_row(i, out, x, volume, h, indptr, indices, kid, dim, sigma, form):
    for a in range(dim):
        out[i, a] = 0.0
    for p in range(indptr[i], indptr[i + 1]):
        j = indices[p]
        r, hij = pair_distance(x, h, i, j, dim)
        power = hij  # hij^d by products
        for _ in range(dim - 1):
            power *= hij
        if form == 0:
            # first moment: V_j (r_j - r_i) W_ij
            weight = volume[j] * shape_scalar(r / hij, kid, dim) / power
        else:
            # colour gradient: V_j grad_i W_ij = V_j W'(r)/r (r_i - r_j), written along r_j - r_i
            weight = -volume[j] * shape_derivative_scalar(r / hij, kid, dim) / (
                power * hij * r)
        for a in range(dim):
            out[i, a] += weight * (x[j, a] - x[i, a])
    scale = sigma / h[i] if form == 0 else sigma * h[i]
    for a in range(dim):
        out[i, a] *= scale


@numba.njit(cache=True)
def _surface_serial(x, volume, h, indptr, indices, kid, dim, sigma, form):
    out = np.empty((x.shape[0], dim))
    for i in range(x.shape[0]):
        _surface_row(i, out, x, volume, h, indptr, indices, kid, dim, sigma, form)
    return out


@numba.njit(cache=True, parallel=True)
def _surface_parallel(x, volume, h, indptr, indices, kid, dim, sigma, form):
    out = np.empty((x.shape[0], dim))
    for i in numba.prange(x.shape[0]):
        _surface_row(i, out, x, volume, h, indptr, indices, kid, dim, sigma, form)
    return out


# -- numpy twin ------------------------------------------------------------------------------

def _surface_numpy(x, volume, h, nl, kernel, dim, form):
    i, j, dx, r, hij = pairs(x, h, nl)
    if form == 0:
        weight = volume[j] * kernel.shape(r / hij, dim) / hij**dim
    else:
        weight = -volume[j] * kernel.shape_derivative(r / hij, dim) / (hij ** (dim + 1) * r)
    sums = np.stack([np.bincount(i, weights=weight * dx[:, a], minlength=len(x))
                     for a in range(dim)], axis=1)
    scale = kernel.sigma(dim) / h if form == 0 else kernel.sigma(dim) * h
    return sums * scale[:, None]


# -- front ends ------------------------------------------------------------------------------

def surface_vector(x, volume, h, *, form: str = "first-moment", kernel: str = DEFAULT_KERNEL,
                   neighbours: NeighbourList | None = None, backend: str = "numba",
                   parallel: bool | None = None) -> np.ndarray:
    """Brookshaw's surface vector :math:`\\mathbf n_i` (eq. 23 or 24) of every particle.

    Parameters
    ----------
    x : (N, d) positions. volume : particle volumes :math:`V_j` (scalar or per particle).
    h : smoothing lengths. form : ``"first-moment"`` (eq. 23) or ``"colour-gradient"``
        (eq. 24). kernel : kernel name. neighbours : a list for these x and h (built if None).
    backend : ``"numba"`` or ``"numpy"`` (same numbers). parallel : the rows over numba's
        threads (``None``: when numba has more than one), the same bits.

    Returns
    -------
    (N, d) array; :math:`-\\mathbf n_i/|\\mathbf n_i|` is the outward normal estimate.

    Examples
    --------
    >>> import numpy as np
    >>> x = (np.arange(40.0) + 0.5)[:, None]              # unit lattice on [0, 40]
    >>> n = surface_vector(x, 1.0, 1.2)
    >>> bool(abs(n[20, 0]) < 1e-15), bool(n[-1, 0] < 0 < n[0, 0])   # zero inside, -n outward
    (True, True)
    """
    fid = form_id(form)
    check_backend(backend)
    xs, vs, hs, kern, nl = prepare(x, volume, h, kernel, neighbours)
    dim = xs.shape[1]
    if backend == "numpy":
        vec = _surface_numpy(xs, vs, hs, nl, kern, dim, fid)
    else:
        loop = _surface_parallel if use_threads(parallel) else _surface_serial
        vec = loop(xs, vs, hs, nl.indptr, nl.indices, kern.kid, dim, kern.sigma(dim), fid)
    return unsort(vec, nl)


def outward_normals(n: np.ndarray) -> np.ndarray:
    """Unit outward normals :math:`-\\mathbf n/|\\mathbf n|`; zero where :math:`\\mathbf n = 0`."""
    n = np.asarray(n, dtype=float)
    size = np.linalg.norm(n, axis=-1, keepdims=True)
    return -n / np.where(size > 0, size, 1.0)
