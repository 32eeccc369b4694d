"""The calibration of Brookshaw's (1994) surface function :math:`q_i = C|\\mathbf n_i|`, by
quadrature.

The cooling term :math:`\\rho\\,\\dot u = -q\\,\\sigma (T^4 - T_{ext}^4)/h` reproduces the
radiative boundary condition when :math:`\\int q\\, dz = h` across the surface layer
(Brookshaw 1994, eq. 22). With :math:`q_i = C |\\mathbf n_i|` (the surface vectors of his
eqs. 23 and 24) this fixes :math:`C = h / \\int_0^\\infty |\\mathbf n|(z)\\, dz`, the integral
taken over the depth :math:`z` below a flat surface of a uniform half-space. Let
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
What the flat continuum calibration misses is measured the same way: the :math:`O(h/R)`
curvature bias on a ball (:func:`ball_luminosity_factor`) and the quadrature error of a lattice
at fixed h/spacing (:func:`lattice_flux`).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy import integrate, optimize

from sphverify.sph.kernels import CUBIC, DEFAULT_KERNEL, get_kernel
from sphverify.sph.surface.vectors import form_id, surface_vector

__all__ = [
    "DEFAULT_H_FACTOR", "projected_kernel", "half_space_profile", "second_moment",
    "calibration_constant", "ball_luminosity_factor", "flat_lattice_column", "lattice_flux",
    "surface_function", "surface_peak", "floor_factor",
]

#: h / particle spacing at which each kernel's flat-lattice flux error is smallest among the
#: tabulated ratios (the report's flux table shows the error against h/spacing); the SPH
#: method's own default is :data:`~sphverify.sph.kernels.H_FACTOR` for every kernel
DEFAULT_H_FACTOR = {"cubic": 1.5, "wendland-c2": 1.5, "wendland-c4": 1.8, "gaussian": 1.2}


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
    fid = form_id(form)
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
    area = 2.0 * np.pi ** (dim / 2) / math.gamma(dim / 2)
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
    >>> round(float(calibration_constant("cubic", 1) * second_moment("cubic", 1) / 2), 8)
    1.0
    """
    if int(dim) not in (1, 2, 3):
        raise ValueError(f"dimension must be 1, 2 or 3, got {dim!r}")
    form_id(form)
    return _calibration(get_kernel(kernel).name, int(dim), form)


@lru_cache(maxsize=None)
def _ball_factor(kernel: str, form: str, eps: float, floor: float) -> float:
    kern = get_kernel(kernel)
    fid = form_id(form)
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
    cut = floor_factor(kern.name, 3, form, floor)
    val, _ = integrate.quad(lambda r: max(C * radial(r) - floor, 0.0) * cut / eps * r * r,
                            inner, 1.0, epsabs=0.0, epsrel=1e-9, limit=200)
    return val


def ball_luminosity_factor(kernel: str, form: str, eps: float, floor: float = 0.0) -> float:
    r"""Continuum :math:`L / (4\pi R^2 \sigma T^4)` of a uniform ball at :math:`h/R = \epsilon`.

    The calibration is exact for a flat surface; on a ball the surface layer curves, so the
    term radiates :math:`1 - O(\epsilon)` of the black-body luminosity. Computed by quadrature
    of the exact continuum surface vector of a ball (axisymmetric: the neighbours at distance
    :math:`s` of a point at radius :math:`r` lie inside for
    :math:`\cos\theta < (R^2 - r^2 - s^2)/(2rs)`); valid for :math:`q_s\epsilon \le 1`.
    ``floor``: q cut and rescaled as in :func:`surface_function`.
    """
    eps = float(eps)
    if not (0 < eps and get_kernel(kernel).support * eps <= 1.0):
        raise ValueError(f"h/R must be positive and at most 1/support, got {eps!r}")
    return _ball_factor(get_kernel(kernel).name, form, round(eps, 14), float(floor))


def flat_lattice_column(dim: int, h_factor: float, kernel: str = DEFAULT_KERNEL, depth: int = 0):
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
def _lattice_flux(kernel: str, dim: int, h_factor: float, form: str, floor: float) -> float:
    x, column = flat_lattice_column(dim, h_factor, kernel)
    n = surface_vector(x, 1.0, h_factor, form=form, kernel=kernel)
    q = surface_function(n, kernel=kernel, form=form, floor=floor)[column]
    return float(q.sum() / h_factor)


def lattice_flux(kernel: str, dim: int, h_factor: float, form: str = "first-moment",
                 floor: float = 0.0) -> float:
    r"""Flux :math:`\sum_i V_i q_i/h` of a uniform flat lattice surface per unit area, in units
    of :math:`\sigma T^4`: 1 up to the lattice-quadrature error of the continuum calibration
    (``floor`` as for :func:`surface_function`).

    Examples
    --------
    >>> abs(lattice_flux("cubic", 1, 1.5) - 1.0) < 0.02
    True
    """
    if not (h_factor > 0 and np.isfinite(h_factor)):
        raise ValueError(f"h/spacing must be positive and finite, got {h_factor!r}")
    return _lattice_flux(get_kernel(kernel).name, int(dim), float(h_factor), form,
                         float(floor))


def surface_peak(kernel: str, dim: int, form: str = "first-moment") -> float:
    """:math:`q` at a flat surface, :math:`C|\\mathbf n|(0)`: the largest value of the
    calibrated half-space profile (it decreases with depth)."""
    return calibration_constant(kernel, dim, form) * half_space_profile(kernel, dim, form, 0.0)


@lru_cache(maxsize=None)
def _floor_factor(kernel: str, dim: int, form: str, floor: float) -> float:
    C = calibration_constant(kernel, dim, form)
    kern = get_kernel(kernel)
    edge = optimize.brentq(lambda z: C * half_space_profile(kernel, dim, form, z) - floor,
                           0.0, kern.support, xtol=1e-14)
    pts = [p for p in (_breaks(kern, edge) or []) if p < edge] or None
    kept, _ = integrate.quad(lambda z: C * half_space_profile(kernel, dim, form, z) - floor,
                             0.0, edge, points=pts, epsabs=0.0, epsrel=1e-10, limit=200)
    return 1.0 / kept


def floor_factor(kernel: str, dim: int, form: str, floor: float) -> float:
    """:math:`1/\\int_0^\\infty \\max(q(z) - q_f, 0)\\, dz` (h = 1) for the calibrated
    half-space profile q(z): the factor that keeps a flat layer's flux exact when q is cut
    at the floor :math:`q_f` (1 without a floor)."""
    if floor == 0.0:
        return 1.0
    return _floor_factor(get_kernel(kernel).name, int(dim), form, float(floor))


def surface_function(n: np.ndarray, *, kernel: str = DEFAULT_KERNEL, form: str = "first-moment",
                     floor: float = 0.0) -> np.ndarray:
    """:math:`q_i = C |\\mathbf n_i|` with the calibration constant of the kernel and form.

    With a ``floor`` :math:`q_f > 0`: :math:`q_i = \\max(C|\\mathbf n_i| - q_f, 0)` times
    :func:`floor_factor`, so that a flat layer still radiates exactly (continuum) while the
    small :math:`|\\mathbf n_i|` of disordered interior particles, which is noise, not surface,
    radiates nothing. On a glass at h = 1.5 spacings that noise is
    :math:`q \\approx 0.02` (largest 0.06) at every resolution, and without a floor its share of
    the luminosity grows as the particle number per radius (docs/notes/sphere-convergence.md).
    """
    n = np.asarray(n, dtype=float)
    if n.ndim != 2:
        raise ValueError(f"surface vectors must have shape (N, d), got {n.shape}")
    q = calibration_constant(kernel, n.shape[1], form) * np.linalg.norm(n, axis=1)
    floor = float(floor)
    if floor == 0.0:
        return q
    peak = surface_peak(kernel, n.shape[1], form)
    if not 0.0 < floor < peak:
        raise ValueError(f"surface floor q_f must lie in [0, {peak:.4g}) (the flat surface's "
                         f"q), got {floor!r}")
    return np.maximum(q - floor, 0.0) * floor_factor(kernel, n.shape[1], form, floor)
