"""The radiative free surface of Brookshaw (1994): surface vectors, normals, the calibrated
surface function and the cooling term; and a free-surface detector that is not fooled by
density contacts (Marrone et al. 2010).

Surface vectors
---------------
Brookshaw's two surface vectors (his eqs. 23 and 24; DESIGN.md section 2.3) are

.. math::

    \\mathbf n_i^{(1)} = \\frac{1}{h_i}\\sum_j V_j (\\mathbf r_j - \\mathbf r_i) W_{ij}
    \\qquad\\text{(first moment of the neighbours)},

    \\mathbf n_i^{(2)} = h_i \\sum_j V_j \\nabla_i W_{ij}
    \\qquad\\text{(gradient of the colour function)},

with :math:`W_{ij} = W(|\\mathbf r_{ij}|, \\bar h_{ij})`, :math:`\\bar h_{ij} = (h_i + h_j)/2`
and :math:`V_j` the particle volume. Both vanish in a uniform interior (the summands are odd in
:math:`\\mathbf r_{ij}`), and :math:`-\\mathbf n_i/|\\mathbf n_i|` estimates the outward normal.

Calibration
-----------
The cooling term :math:`\\rho\\,\\dot u = -q\\,\\sigma (T^4 - T_{ext}^4)/h` reproduces the
radiative boundary condition when :math:`\\int q\\, dz = h` across the surface layer
(Brookshaw 1994, eq. 22). With :math:`q_i = C |\\mathbf n_i|` this fixes
:math:`C = h / \\int_0^\\infty |\\mathbf n|(z)\\, dz`, the integral taken over the depth
:math:`z` below a flat surface of a uniform half-space. Let
:math:`w_1(s) = \\int W(\\mathbf s)\\, ds_\\perp` be the kernel projected on the normal axis
(:math:`\\int w_1 = 1`). For a particle at depth :math:`z`, the material occupies
:math:`s < z` along the normal (:math:`s` the neighbour's height above the particle), so

- first moment: :math:`|\\mathbf n^{(1)}|(z) = h^{-1}\\int_z^\\infty s\\, w_1(s)\\, ds` (the
  integral over all s vanishes, leaving minus the part above the surface), and by Fubini
  :math:`\\int_0^\\infty |\\mathbf n^{(1)}| dz = h^{-1}\\int_0^\\infty s^2 w_1(s)\\, ds =
  \\langle s^2\\rangle/(2h)`, so :math:`C^{(1)} = 2h^2/\\langle s^2\\rangle = 2/\\mu_2`, with
  :math:`\\mu_2 = \\int x^2 W\\, dV` for :math:`h = 1` the kernel's second moment along one axis;
- colour gradient: by the divergence theorem :math:`\\int_{V} \\nabla W\\, dV` is a surface
  integral, :math:`|\\mathbf n^{(2)}|(z) = h\\, w_1(z)`, and
  :math:`\\int_0^\\infty |\\mathbf n^{(2)}| dz = h/2`, so :math:`C^{(2)} = 2` for every kernel
  and dimension.

:func:`calibration_constant` computes :math:`C` by quadrature of the depth profile
:func:`half_space_profile` (not from these closed forms, which the tests check it against).

Detector
--------
Both vectors are non-zero at an internal density contact whenever the volumes
:math:`V_j = m_j/\\rho_j` come from a smoothed summation density (Brookshaw 1994, end of the
free-surface section). :func:`renormalisation_eigenvalue` gives the smallest eigenvalue
:math:`\\lambda_i` of :math:`B_i = \\sum_j V_j (\\mathbf r_j - \\mathbf r_i)\\otimes\\nabla_i
W_{ij}` (Marrone et al. 2010), which is 1 wherever the neighbourhood is full, whatever the
particle masses, and about 1/2 at a free surface; with the number-density volumes
:math:`V_j = 1/\\sum_k W_{jk}` it does not see a contact of particle masses at all.

The pair loops exist jitted (serial and parallel, two separately decorated functions sharing one
row function) and as numpy twins with the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numba
import numpy as np
from scipy import integrate

from sphverify import physics
from sphverify.sph.kernels import CUBIC, get_kernel, shape_derivative_scalar, shape_scalar
from sphverify.sph.neighbours import NeighbourList, neighbours_for
from sphverify.sph.validate import as_particle_field, as_positions

__all__ = [
    "SURFACE_FORMS", "SURFACE_LAWS", "DEFAULT_H_FACTOR", "surface_vector", "outward_normals",
    "projected_kernel", "half_space_profile", "ball_luminosity_factor",
    "flat_lattice_column", "lattice_flux", "second_moment", "calibration_constant",
    "surface_function", "radiative_cooling", "robin_cooling", "paper_cooling",
    "number_density_volume", "renormalisation_matrix", "renormalisation_eigenvalue",
    "detect_surface", "detection_threshold", "SurfaceTerm",
]

#: Brookshaw's eq. 23 (first moment) and eq. 24 (colour gradient), with integer ids for numba
SURFACE_FORMS = {"first-moment": 0, "colour-gradient": 1}
#: cooling laws of the surface term: black body (default), Robin (linear), the paper's q k T/h^2
SURFACE_LAWS = ("radiative", "robin", "paper")
#: h / particle spacing at which each kernel is used by default (the flat-surface flux table in
#: the report shows the calibration's lattice error against this ratio)
DEFAULT_H_FACTOR = {"cubic": 1.5, "wendland-c2": 1.5, "wendland-c4": 1.8, "gaussian": 1.2}
#: Marrone et al. (2010) call a particle a surface particle below this eigenvalue; the half-space
#: profile of lambda (report, tests) puts it at about one particle spacing of depth
DETECTION_EIGENVALUE = 0.75


# -- jitted core -----------------------------------------------------------------------------

@numba.njit(cache=True)
def _surface_row(i, out, x, volume, h, indptr, indices, kid, dim, sigma, form):
    for a in range(dim):
        out[i, a] = 0.0
    for p in range(indptr[i], indptr[i + 1]):
        j = indices[p]
        r2 = 0.0
        for a in range(dim):
            d = x[j, a] - x[i, a]
            r2 += d * d
        r = np.sqrt(r2)
        hij = 0.5 * (h[i] + h[j])
        if form == 0:
            # first moment: V_j (r_j - r_i) W_ij
            weight = volume[j] * shape_scalar(r / hij, kid, dim) / hij**dim
        else:
            # colour gradient: V_j grad_i W_ij = V_j W'(r)/r (r_i - r_j), written along r_j - r_i
            weight = -volume[j] * shape_derivative_scalar(r / hij, kid, dim) / (hij ** (dim + 1) * r)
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


@numba.njit(cache=True)
def _renormalisation_serial(x, volume, h, indptr, indices, kid, dim, sigma):
    n = x.shape[0]
    out = np.zeros((n, dim, dim))
    for i in range(n):
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            r2 = 0.0
            for a in range(dim):
                d = x[j, a] - x[i, a]
                r2 += d * d
            r = np.sqrt(r2)
            hij = 0.5 * (h[i] + h[j])
            # (r_j - r_i) (x) grad_i W_ij = -(r_j - r_i) (x) (r_j - r_i) W'/r
            weight = -volume[j] * sigma * shape_derivative_scalar(r / hij, kid, dim) / (
                hij ** (dim + 1) * r)
            for a in range(dim):
                for b in range(dim):
                    out[i, a, b] += weight * (x[j, a] - x[i, a]) * (x[j, b] - x[i, b])
    return out


# -- numpy twins -----------------------------------------------------------------------------

def _pairs(x, h, nl):
    i = np.repeat(np.arange(x.shape[0]), np.diff(nl.indptr))
    j = nl.indices
    dx = x[j] - x[i]                       # r_j - r_i
    r = np.sqrt(np.sum(dx * dx, axis=1))
    hij = 0.5 * (h[i] + h[j])
    return i, j, dx, r, hij


def _surface_numpy(x, volume, h, nl, kernel, dim, form):
    i, j, dx, r, hij = _pairs(x, h, nl)
    if form == 0:
        weight = volume[j] * kernel.shape(r / hij, dim) / hij**dim
    else:
        weight = -volume[j] * kernel.shape_derivative(r / hij, dim) / (hij ** (dim + 1) * r)
    sums = np.stack([np.bincount(i, weights=weight * dx[:, a], minlength=len(x))
                     for a in range(dim)], axis=1)
    scale = kernel.sigma(dim) / h if form == 0 else kernel.sigma(dim) * h
    return sums * scale[:, None]


def _renormalisation_numpy(x, volume, h, nl, kernel, dim):
    i, j, dx, r, hij = _pairs(x, h, nl)
    weight = -volume[j] * kernel.sigma(dim) * kernel.shape_derivative(r / hij, dim) / (
        hij ** (dim + 1) * r)
    out = np.zeros((len(x), dim, dim))
    for a in range(dim):
        for b in range(dim):
            out[:, a, b] = np.bincount(i, weights=weight * dx[:, a] * dx[:, b], minlength=len(x))
    return out


# -- front ends ------------------------------------------------------------------------------

def _prepare(x, volume, h, kernel, neighbours):
    x, h, kern, neighbours = neighbours_for(x, h, kernel, neighbours)
    volume = as_particle_field("volume V", volume, len(x), positive=True)
    order = neighbours.order
    return (np.ascontiguousarray(x[order]), np.ascontiguousarray(volume[order]),
            np.ascontiguousarray(h[order]), kern, neighbours)


def _check_backend(backend):
    if backend not in ("numba", "numpy"):
        raise ValueError(f"unknown backend {backend!r}; use 'numba' or 'numpy'")


def _form_id(form: str) -> int:
    if form not in SURFACE_FORMS:
        raise ValueError(f"unknown surface vector form {form!r}; known: {', '.join(SURFACE_FORMS)}")
    return SURFACE_FORMS[form]


def surface_vector(x, volume, h, *, form: str = "first-moment", kernel: str = "cubic",
                   neighbours: NeighbourList | None = None, backend: str = "numba",
                   parallel: bool = False) -> np.ndarray:
    """Brookshaw's surface vector :math:`\\mathbf n_i` (eq. 23 or 24) of every particle.

    Parameters
    ----------
    x : (N, d) positions. volume : particle volumes :math:`V_j` (scalar or per particle).
    h : smoothing lengths. form : ``"first-moment"`` (eq. 23) or ``"colour-gradient"``
        (eq. 24). kernel : kernel name. neighbours : a list for these x and h (built if None).
    backend : ``"numba"`` or ``"numpy"`` (same numbers). parallel : the parallel jitted loop.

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
    fid = _form_id(form)
    _check_backend(backend)
    xs, vs, hs, kern, nl = _prepare(x, volume, h, kernel, neighbours)
    dim = xs.shape[1]
    if backend == "numpy":
        vec = _surface_numpy(xs, vs, hs, nl, kern, dim, fid)
    else:
        loop = _surface_parallel if parallel else _surface_serial
        vec = loop(xs, vs, hs, nl.indptr, nl.indices, kern.kid, dim, kern.sigma(dim), fid)
    out = np.empty_like(vec)
    out[nl.order] = vec
    return out


def outward_normals(n: np.ndarray) -> np.ndarray:
    """Unit outward normals :math:`-\\mathbf n/|\\mathbf n|`; zero where :math:`\\mathbf n = 0`."""
    n = np.asarray(n, dtype=float)
    size = np.linalg.norm(n, axis=-1, keepdims=True)
    return -n / np.where(size > 0, size, 1.0)


def number_density_volume(x, h, *, kernel: str = "cubic",
                          neighbours: NeighbourList | None = None) -> np.ndarray:
    """Volumes from the particle number density, :math:`V_i = 1/\\sum_j W_{ij}` (self included).

    Independent of the particle masses, so a contact of masses on a uniform lattice is invisible
    to sums weighted with these volumes.
    """
    from sphverify.sph.density import summation_density
    return 1.0 / summation_density(x, 1.0, h, kernel=kernel, neighbours=neighbours)


def renormalisation_matrix(x, volume, h, *, kernel: str = "cubic",
                           neighbours: NeighbourList | None = None,
                           backend: str = "numba") -> np.ndarray:
    """:math:`B_i = \\sum_j V_j (\\mathbf r_j - \\mathbf r_i)\\otimes\\nabla_i W_{ij}`, shape (N, d, d).

    The SPH renormalisation matrix of Marrone et al. (2010); it is the identity for a full
    neighbourhood (:math:`\\int -x\\, \\partial_x W\\, dV = 1`) and symmetric for radial kernels.
    """
    _check_backend(backend)
    xs, vs, hs, kern, nl = _prepare(x, volume, h, kernel, neighbours)
    dim = xs.shape[1]
    if backend == "numpy":
        B = _renormalisation_numpy(xs, vs, hs, nl, kern, dim)
    else:
        B = _renormalisation_serial(xs, vs, hs, nl.indptr, nl.indices, kern.kid, dim,
                                    kern.sigma(dim))
    out = np.empty_like(B)
    out[nl.order] = B
    return out


def renormalisation_eigenvalue(x, volume, h, **options) -> np.ndarray:
    """Smallest eigenvalue :math:`\\lambda_i` of :func:`renormalisation_matrix` (Marrone et al.
    2010): about 1 inside, about 1/2 on a flat free surface, lower at edges and corners."""
    return np.linalg.eigvalsh(renormalisation_matrix(x, volume, h, **options))[:, 0]


# -- continuum calibration -------------------------------------------------------------------

_QUAD = dict(epsabs=0.0, epsrel=1e-11, limit=200)


def _breaks(kern, upper):
    points = [1.0] if kern.kid == CUBIC else []
    return [p for p in points if p < upper] or None


@lru_cache(maxsize=None)
def _projected(kid_name: str, dim: int, s: float) -> float:
    kern = get_kernel(kid_name)
    s = abs(s)
    qs = kern.support
    if s >= qs:
        return 0.0
    sigma = kern.sigma(dim)
    if dim == 1:
        return sigma * float(kern.shape(s, 1))
    if dim == 3:
        # 2 pi int_s^qs f(r) r dr: rings of radius rho = sqrt(r^2 - s^2) in the plane
        pts = [p for p in (_breaks(kern, qs) or []) if p > s] or None
        val, _ = integrate.quad(lambda r: float(kern.shape(r, 3)) * r, s, qs, points=pts, **_QUAD)
        return 2.0 * np.pi * sigma * val
    top = np.sqrt(qs * qs - s * s)
    pts = [np.sqrt(1.0 - s * s)] if (kern.kid == CUBIC and s < 1.0) else None
    val, _ = integrate.quad(lambda y: float(kern.shape(np.hypot(s, y), 2)), 0.0, top,
                            points=pts, **_QUAD)
    return 2.0 * sigma * val


def projected_kernel(kernel: str, dim: int, s: float) -> float:
    """:math:`w_1(s) = \\int W(\\mathbf s)\\, d s_\\perp` for ``h = 1``: the kernel seen along
    one axis, by quadrature (:math:`\\int w_1\\, ds = 1`)."""
    return _projected(get_kernel(kernel).name, int(dim), float(s))


def half_space_profile(kernel: str, dim: int, form: str, depth: float) -> float:
    """Continuum :math:`|\\mathbf n|` at ``depth`` (in units of h) below the flat surface of a
    uniform half-space, by quadrature of :func:`projected_kernel`.

    first moment: :math:`\\int_z^{q_s} s\\, w_1(s)\\, ds`; colour gradient: :math:`w_1(z)`.
    """
    fid = _form_id(form)
    kern = get_kernel(kernel)
    z = max(float(depth), 0.0)
    if fid == 1:
        return projected_kernel(kern.name, dim, z)
    if z >= kern.support:
        return 0.0
    pts = [p for p in (_breaks(kern, kern.support) or []) if p > z] or None
    val, _ = integrate.quad(lambda s: s * projected_kernel(kern.name, dim, s), z, kern.support,
                            points=pts, epsabs=0.0, epsrel=1e-10, limit=200)
    return val


def second_moment(kernel: str, dim: int) -> float:
    """:math:`\\mu_2 = \\int x^2 W\\, dV = \\frac{1}{d}\\int r^2 W\\, dV` (h = 1), by quadrature."""
    kern = get_kernel(kernel)
    area = 2.0 * np.pi ** (dim / 2) / __import__("math").gamma(dim / 2)
    val, _ = integrate.quad(lambda q: float(kern.shape(q, dim)) * q ** (dim + 1), 0.0,
                            kern.support, points=_breaks(kern, kern.support), **_QUAD)
    return area * kern.sigma(dim) * val / dim


@lru_cache(maxsize=None)
def _calibration(kernel: str, dim: int, form: str) -> float:
    kern = get_kernel(kernel)
    pts = _breaks(kern, kern.support)
    depth_integral, _ = integrate.quad(lambda z: half_space_profile(kern.name, dim, form, z),
                                       0.0, kern.support, points=pts, epsabs=0.0,
                                       epsrel=1e-9, limit=200)
    return 1.0 / depth_integral


def calibration_constant(kernel: str, dim: int, form: str = "first-moment") -> float:
    """:math:`C` with :math:`\\int_0^\\infty C|\\mathbf n|(z)\\, dz = h` for a flat surface.

    Computed by quadrature of the half-space depth profile (:func:`half_space_profile`);
    analytically :math:`C = 2/\\mu_2` (first moment) and :math:`C = 2` (colour gradient).

    Examples
    --------
    >>> round(calibration_constant("cubic", 1, "colour-gradient"), 8)
    2.0
    >>> round(calibration_constant("cubic", 1) * second_moment("cubic", 1) / 2, 8)
    1.0
    """
    if int(dim) not in (1, 2, 3):
        raise ValueError(f"dimension must be 1, 2 or 3, got {dim!r}")
    _form_id(form)
    return _calibration(get_kernel(kernel).name, int(dim), form)


@lru_cache(maxsize=None)
def _ball_factor(kernel: str, form: str, eps: float) -> float:
    kern = get_kernel(kernel)
    fid = _form_id(form)
    qs = kern.support
    C = calibration_constant(kern.name, 3, form)
    sigma = kern.sigma(3)

    def radial(r):
        # radial component of n at radius r of a unit ball, h = eps; the neighbours at
        # distance s inside the ball have cos(theta) < mu*, so int mu dmu = (mu*^2 - 1)/2
        def integrand(s):
            mu = np.clip((1.0 - r * r - s * s) / (2.0 * r * s), -1.0, 1.0)
            shell = np.pi * (mu * mu - 1.0)
            if fid == 0:
                return shell * s**3 * sigma * float(kern.shape(s / eps, 3)) / eps**4
            return -shell * s**2 * sigma * float(kern.shape_derivative(s / eps, 3)) / eps**3
        val, _ = integrate.quad(integrand, max(1.0 - r, 1e-300), qs * eps,
                                epsabs=0.0, epsrel=1e-10, limit=200)
        return abs(val)

    inner = max(1.0 - qs * eps, 0.0)
    val, _ = integrate.quad(lambda r: C * radial(r) / eps * r * r, inner, 1.0,
                            epsabs=0.0, epsrel=1e-9, limit=200)
    return val


def ball_luminosity_factor(kernel: str, form: str, eps: float) -> float:
    r"""Continuum :math:`L / (4\pi R^2 \sigma T^4)` of a uniform ball at :math:`h/R = \epsilon`.

    The calibration is exact for a flat surface; on a ball the surface layer curves, so the
    term radiates :math:`1 - O(\epsilon)` of the black-body luminosity. Computed by quadrature
    of the exact continuum surface vector of a ball (axisymmetric: the neighbours at distance
    :math:`s` of a point at radius :math:`r` lie inside for
    :math:`\cos\theta < (R^2 - r^2 - s^2)/(2rs)`); valid for :math:`q_s\epsilon \le 1`.
    """
    eps = float(eps)
    if not (0 < eps and get_kernel(kernel).support * eps <= 1.0):
        raise ValueError(f"h/R must be positive and at most 1/support, got {eps!r}")
    return _ball_factor(get_kernel(kernel).name, form, round(eps, 14))


def flat_lattice_column(dim: int, h_factor: float, kernel: str = "cubic", depth: int = 0):
    r"""A flat free surface on a unit cubic lattice: a column of ``depth`` layers below the
    surface at :math:`x_0 = 0` (layers at :math:`x_0 = -(l + 1/2)`), with periodic images
    across the sides and mirror images below, so that only the top surface is free.

    Returns (x, is_column): all particles and a mask of the column's own (one lattice site
    per layer) particles.
    """
    kern = get_kernel(kernel)
    reach = kern.support * h_factor
    depth = depth or int(np.ceil(2.0 * reach)) + 2
    layers = -(np.arange(depth) + 0.5)
    m = int(np.ceil(reach)) + 1
    side = np.arange(-m, m + 1, dtype=float)
    x = np.stack(np.meshgrid(layers, *([side] * (dim - 1)), indexing="ij"), -1).reshape(-1, dim)
    column = np.all(x[:, 1:] == 0.0, axis=1)
    ghost = x.copy()  # the stack mirrored below its bottom: no second surface there
    ghost[:, 0] = -2.0 * depth - ghost[:, 0]
    return np.concatenate([x, ghost]), np.concatenate([column, np.zeros(len(ghost), bool)])


@lru_cache(maxsize=None)
def _lattice_flux(kernel: str, dim: int, h_factor: float, form: str) -> float:
    x, column = flat_lattice_column(dim, h_factor, kernel)
    n = surface_vector(x, 1.0, h_factor, form=form, kernel=kernel)
    q = surface_function(n, kernel=kernel, form=form)[column]
    return float(q.sum() / h_factor)


def lattice_flux(kernel: str, dim: int, h_factor: float, form: str = "first-moment") -> float:
    r"""Flux :math:`\sum_i V_i q_i/h` of a uniform flat lattice surface per unit area, in units
    of :math:`\sigma T^4`: 1 up to the lattice-quadrature error of the continuum calibration.

    Examples
    --------
    >>> abs(lattice_flux("cubic", 1, 1.5) - 1.0) < 0.02
    True
    """
    if not (h_factor > 0 and np.isfinite(h_factor)):
        raise ValueError(f"h/spacing must be positive and finite, got {h_factor!r}")
    return _lattice_flux(get_kernel(kernel).name, int(dim), float(h_factor), form)


def surface_function(n: np.ndarray, *, kernel: str = "cubic",
                     form: str = "first-moment") -> np.ndarray:
    """:math:`q_i = C |\\mathbf n_i|` with the calibration constant of the kernel and form."""
    n = np.asarray(n, dtype=float)
    if n.ndim != 2:
        raise ValueError(f"surface vectors must have shape (N, d), got {n.shape}")
    return calibration_constant(kernel, n.shape[1], form) * np.linalg.norm(n, axis=1)


# -- cooling laws (per unit volume) ----------------------------------------------------------

def radiative_cooling(T, q, h, sigma: float, T_ext: float) -> np.ndarray:
    """Cooling rate per unit volume :math:`q\\, \\sigma (T^4 - T_{ext}^4)/h` (DESIGN.md 2.3)."""
    return np.asarray(q) * physics.radiative_flux(T, sigma, T_ext) / h


def robin_cooling(T, q, h, H: float, T_ext: float) -> np.ndarray:
    """Linear law :math:`q\\, H (T - T_{ext})/h`: the SPH form of Newton cooling
    :math:`-k\\, \\partial_n T = H (T - T_{ext})`."""
    return np.asarray(q) * physics.robin_flux(T, H, T_ext) / h


def paper_cooling(T, q, h, k) -> np.ndarray:
    """Brookshaw's own form :math:`q' k T/h^2` (1994, eq. 18), :math:`q' = \\tfrac{3}{16} q`.

    With :math:`k = 16\\sigma T^3/(3\\kappa\\rho)` and :math:`\\kappa\\rho h = 1` it equals
    :math:`q\\sigma T^4/h`; the factor 3/16 is the constant the paper absorbs in q. It has no
    ambient term: a cold surrounding (:math:`T_{ext} = 0`) is assumed.
    """
    T = physics.check_temperature(T)
    k = np.asarray(k, dtype=float)
    if np.any(~(k >= 0)):
        raise ValueError(f"conductivity k must be non-negative, got {k[~(k >= 0)].flat[0]!r}")
    return 3.0 / 16.0 * np.asarray(q) * k * T / h**2


# -- detection -------------------------------------------------------------------------------

def detection_threshold(kernel: str, dim: int, form: str, depth: float) -> float:
    """The continuum :math:`|\\mathbf n|` at ``depth`` (units of h) below a flat surface: the
    threshold above which a particle is called a surface particle by Brookshaw's vectors."""
    return half_space_profile(kernel, dim, form, depth)


def detect_surface(x, h, *, volume=None, method: str = "eigenvalue", kernel: str = "cubic",
                   spacing: float | np.ndarray | None = None,
                   neighbours: NeighbourList | None = None) -> np.ndarray:
    """Boolean mask of free-surface particles.

    Parameters
    ----------
    method : ``"eigenvalue"``: :math:`\\lambda_i <` :data:`DETECTION_EIGENVALUE` with
        number-density volumes (Marrone et al. 2010; volumes ignored); ``"first-moment"`` or
        ``"colour-gradient"``: Brookshaw's :math:`|\\mathbf n_i|` above the flat-surface
        profile at one particle spacing of depth (:func:`detection_threshold`), with the given
        volumes.
    spacing : particle spacing (scalar or per particle) for the vector thresholds; default
        :math:`V_i^{1/d}`.
    """
    x, h, kern, neighbours = neighbours_for(x, h, kernel, neighbours)
    n, dim = x.shape
    if method == "eigenvalue":
        vol = number_density_volume(x, h, kernel=kern.name, neighbours=neighbours)
        lam = renormalisation_eigenvalue(x, vol, h, kernel=kern.name, neighbours=neighbours)
        return lam < DETECTION_EIGENVALUE
    _form_id(method)
    if volume is None:
        raise ValueError(f"method {method!r} needs the particle volumes")
    volume = as_particle_field("volume V", volume, n, positive=True)
    size = np.linalg.norm(surface_vector(x, volume, h, form=method, kernel=kern.name,
                                         neighbours=neighbours), axis=1)
    spacing = volume ** (1.0 / dim) if spacing is None else np.broadcast_to(spacing, (n,))
    depth = np.asarray(spacing) / h
    thresholds = np.array([detection_threshold(kern.name, dim, method, float(z))
                           for z in np.round(depth, 12)]) if np.ptp(depth) > 0 else \
        np.full(n, detection_threshold(kern.name, dim, method, float(depth[0])))
    return size > thresholds


# -- the cooling term ------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class SurfaceTerm:
    """The surface cooling term on fixed particles: :math:`q_i` computed once.

    ``rate(T)`` is the cooling per unit volume :math:`\\Lambda_i` of the first ``n_real``
    particles (ghosts only shape the surface vectors) and ``luminosity(T)`` is
    :math:`L = \\sum_i V_i \\Lambda_i`, the power leaving the body.

    Build it with :meth:`build`.
    """

    q: np.ndarray
    h: np.ndarray
    volume: np.ndarray
    law: str
    coefficient: float
    T_ext: float

    @classmethod
    def build(cls, x, volume, h, *, n_real: int | None = None, kernel="cubic",
              form="first-moment", law="radiative", coefficient=1.0, T_ext=0.0,
              curvature_radius: float | None = None, lattice_h_factor: float | None = None,
              neighbours=None,
              backend="numba") -> "SurfaceTerm":
        """Surface vectors of all particles in ``x`` (real then ghosts), q of the real ones.

        ``law``: ``"radiative"`` (``coefficient`` = sigma), ``"robin"`` (``coefficient`` = H) or
        ``"paper"`` (``coefficient`` unused; k is passed to :meth:`rate`).
        ``curvature_radius``: for a near-spherical body of that radius, divide q by the
        continuum ball factor :func:`ball_luminosity_factor` at :math:`h/R` (3D only), which
        removes the :math:`O(h/R)` curvature bias of the flat calibration.
        ``lattice_h_factor``: h/spacing of a lattice; divide q by :func:`lattice_flux` at that
        ratio, removing the lattice-quadrature error of the continuum calibration (which does
        not shrink at fixed h/spacing).
        """
        if law not in SURFACE_LAWS:
            raise ValueError(f"unknown surface law {law!r}; known: {', '.join(SURFACE_LAWS)}")
        coefficient, T_ext = float(coefficient), float(T_ext)
        name = "sigma" if law == "radiative" else "H"
        if law != "paper" and not (np.isfinite(coefficient) and coefficient > 0):
            raise ValueError(f"surface law {law!r} needs a positive coefficient {name}, "
                             f"got {name} = {coefficient!r}")
        if not (np.isfinite(T_ext) and T_ext >= 0):
            raise ValueError(f"ambient temperature T_ext must be finite and non-negative, "
                             f"got T_ext = {T_ext!r}")
        x = as_positions(x)
        n_real = len(x) if n_real is None else int(n_real)
        vec = surface_vector(x, volume, h, form=form, kernel=kernel, neighbours=neighbours,
                             backend=backend)
        q = surface_function(vec, kernel=kernel, form=form)[:n_real]
        if lattice_h_factor is not None:
            q = q / lattice_flux(kernel, x.shape[1], lattice_h_factor, form)
        if curvature_radius is not None:
            if x.shape[1] != 3:
                raise ValueError("the ball curvature correction applies to 3D bodies only")
            h_mean = float(np.mean(np.broadcast_to(h, (len(x),))))
            q = q / ball_luminosity_factor(kernel, form, h_mean / float(curvature_radius))
        vol = np.broadcast_to(np.asarray(volume, dtype=float), (len(x),))[:n_real].copy()
        hh = np.broadcast_to(np.asarray(h, dtype=float), (len(x),))[:n_real].copy()
        # a body with no surface particles cannot radiate: the term would silently do nothing
        if not np.any(q > 1e-8 * calibration_constant(kernel, x.shape[1], form)):
            raise ValueError(f"no surface particles: |n| vanishes on all {n_real} particles "
                             f"(max q = {float(q.max()):.3g}); the body has no free surface")
        return cls(q=q, h=hh, volume=vol, law=law, coefficient=coefficient, T_ext=T_ext)

    def rate(self, T, k=None) -> np.ndarray:
        """Cooling per unit volume :math:`\\Lambda_i` (subtract it from :math:`\\rho \\dot u`)."""
        if self.law == "radiative":
            return radiative_cooling(T, self.q, self.h, self.coefficient, self.T_ext)
        if self.law == "robin":
            return robin_cooling(T, self.q, self.h, self.coefficient, self.T_ext)
        return paper_cooling(T, self.q, self.h, k)

    def rate_dT(self, T, k=None) -> np.ndarray:
        """:math:`\\partial\\Lambda_i/\\partial T_i` (the term's own stiffness, for time steps);
        the paper's form is differentiated at fixed k."""
        T = physics.check_temperature(T)
        if self.law == "radiative":
            return self.q * 4.0 * self.coefficient * T**3 / self.h
        if self.law == "robin":
            return self.q * self.coefficient / self.h
        return 3.0 / 16.0 * self.q * np.asarray(k) / self.h**2

    def luminosity(self, T, k=None) -> float:
        """:math:`L = \\sum_i V_i \\Lambda_i`."""
        return float(np.dot(self.volume, self.rate(T, k)))
