"""Brookshaw's (1994) radiative surface term on fixed particles.

The term :math:`\\rho\\,\\dot u_i = -\\Lambda_i` with :math:`\\Lambda_i = q_i F(T_i)/h_i` uses
the surface function :math:`q_i = C|\\mathbf n_i|` of Brookshaw's surface vectors (his eqs. 23
and 24), calibrated so that :math:`\\int q\\, dz = h` across a flat surface layer (eq. 22), and
optionally corrected for the curvature of a ball and the quadrature error of a lattice. The
flux :math:`F` is one of the cooling laws (black body, Robin, or the paper's eq. 18).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from sphverify import physics
from sphverify.sph.kernels import DEFAULT_KERNEL
from sphverify.sph.surface.calibration import (ball_luminosity_factor, calibration_constant,
                                               lattice_flux, surface_function)
from sphverify.sph.surface.cooling import (SURFACE_LAWS, paper_cooling, radiative_cooling,
                                           robin_cooling)
from sphverify.sph.surface.vectors import surface_vector
from sphverify.sph.validate import as_positions

__all__ = ["SurfaceTerm", "SurfaceSettings"]


@dataclass(frozen=True)
class SurfaceSettings:
    """What the surface term is (:meth:`SurfaceTerm.build`, whose defaults these are): the
    surface-vector ``form``, the cooling ``law`` with its ``coefficient`` (sigma or H) and
    ambient ``T_ext``, and the corrections (``curvature_radius`` of a ball,
    ``lattice_h_factor`` of a lattice, the interior noise floor ``q_floor``)."""

    form: str = "first-moment"
    law: str = "radiative"
    coefficient: float = 1.0
    T_ext: float = 0.0
    curvature_radius: float | None = None
    lattice_h_factor: float | None = None
    q_floor: float = 0.0

    def keywords(self) -> dict:
        """The settings as :meth:`SurfaceTerm.build`'s keyword arguments."""
        return asdict(self)


_S = SurfaceSettings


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
    def build(cls, x, volume, h, *, n_real: int | None = None, kernel=DEFAULT_KERNEL,
              form=_S.form, law=_S.law, coefficient=_S.coefficient, T_ext=_S.T_ext,
              curvature_radius: float | None = _S.curvature_radius,
              lattice_h_factor: float | None = _S.lattice_h_factor,
              q_floor: float = _S.q_floor, neighbours=None,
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
        ``q_floor``: cut q at this floor and rescale (:func:`surface_function`), so that the
        noise of disordered interior particles does not radiate; the lattice correction is
        computed with the same floor.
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
        q = surface_function(vec, kernel=kernel, form=form, floor=q_floor)[:n_real]
        if lattice_h_factor is not None:
            q = q / lattice_flux(kernel, x.shape[1], lattice_h_factor, form, floor=q_floor)
        if curvature_radius is not None:
            if x.shape[1] != 3:
                raise ValueError("the ball curvature correction applies to 3D bodies only")
            h_mean = float(np.mean(np.broadcast_to(h, (len(x),))))
            q = q / ball_luminosity_factor(kernel, form, h_mean / float(curvature_radius),
                                           q_floor)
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
