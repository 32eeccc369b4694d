"""Stability regions of the explicit integrators and the sharp step limit from a spectrum.

A one-step method applied to :math:`\\dot T = \\lambda T` multiplies T by its stability
polynomial :math:`R(z)`, :math:`z = \\lambda\\Delta t`: forward Euler :math:`R = 1 + z`,
modified Euler (Heun, Brookshaw's predictor-corrector) :math:`R = 1 + z + z^2/2`, RKL2 with s
stages (Meyer, Balsara & Aslam 2014) :math:`R = a_s + b_s P_s(1 + w_1 z)`, :math:`P_s` the
Legendre polynomial, :math:`w_1 = 4/(s^2 + s - 2)`, :math:`b_s = (s^2 + s - 2)/(2s(s+1))`,
:math:`a_s = 1 - b_s` (:mod:`sphverify.sph.integrate`). The step is
stable when :math:`|R(z)| \\le 1` for every eigenvalue. Euler and Heun have the real interval
:math:`[-2, 0]`, so for a real, non-positive spectrum the limit is
:math:`\\Delta t_{max} = 2/|\\lambda|_{max}`; RKL2's interval is :math:`[-2/w_1, 0]`
(:math:`|P_s| \\le 1` on :math:`[-1, 1]`), :math:`(s^2 + s - 2)/4` times Euler's. For even s,
:math:`R(-2/w_1) = a_s + b_s = 1` and R leaves the unit interval there; for odd s,
:math:`R(-2/w_1) = 1 - 2 b_s > -1` and the interval reaches a little beyond, to the root of
:math:`R = -1`, which :func:`real_interval` finds. For a complex eigenvalue the ray
:math:`\\tau\\lambda`, :math:`\\tau > 0`, leaves the region at the first positive root of
:math:`|R(\\tau\\lambda)|^2 = 1`; the limit is the smallest such :math:`\\tau` over the
spectrum, and 0 when some eigenvalue has a positive real part (the ray starts outside).
"""

from __future__ import annotations

import numpy as np

from sphverify.sph.integrate import INTEGRATORS, RKL2_STAGES

__all__ = ["STABILITY_POLYNOMIALS", "explicit_integrators", "ray_limit", "spectrum_limit",
           "real_interval", "rkl2_polynomial", "stability_polynomial"]


def rkl2_polynomial(stages: int) -> np.polynomial.Polynomial:
    """RKL2's :math:`R(z) = a_s + b_s P_s(1 + w_1 z)` for ``stages`` = s >= 2."""
    if isinstance(stages, bool) or not isinstance(stages, (int, np.integer)) or stages < 2:
        raise ValueError(f"RKL2 needs an integer number of stages >= 2, got {stages!r}")
    s = int(stages)
    w1 = 4.0 / (s * s + s - 2.0)
    b = (s * s + s - 2.0) / (2.0 * s * (s + 1.0))
    legendre = np.polynomial.Legendre.basis(s).convert(kind=np.polynomial.Polynomial)
    return (1.0 - b) + b * legendre(np.polynomial.Polynomial([1.0, w1]))


#: coefficients of R(z), lowest power first, for each explicit integrator of the registry
#: (RKL2 at its default number of stages)
STABILITY_POLYNOMIALS = {"euler": (1.0, 1.0), "modified-euler": (1.0, 1.0, 0.5),
                         "rkl2": tuple(rkl2_polynomial(RKL2_STAGES).coef)}


def explicit_integrators() -> list[str]:
    """The explicit integrators of :data:`sphverify.sph.integrate.INTEGRATORS` that have a
    stability polynomial here."""
    return [name for name, spec in INTEGRATORS.items()
            if not spec.implicit and name in STABILITY_POLYNOMIALS]


def stability_polynomial(integrator: str, stages: int | None = None):
    """:math:`R(z)` of an explicit integrator (``stages`` for RKL2 only)."""
    if integrator not in STABILITY_POLYNOMIALS:
        raise ValueError(f"unknown explicit integrator {integrator!r}; known: "
                         f"{', '.join(STABILITY_POLYNOMIALS)}")
    if integrator == "rkl2":
        return rkl2_polynomial(RKL2_STAGES if stages is None else stages)
    if stages is not None:
        raise ValueError(f"stages apply to integrator 'rkl2' only, not {integrator!r}")
    return np.polynomial.Polynomial(STABILITY_POLYNOMIALS[integrator])


_polynomial = stability_polynomial


def ray_limit(lam: complex, integrator: str, stages: int | None = None) -> float:
    """Largest :math:`\\tau` with :math:`|R(t\\lambda)| \\le 1` for all :math:`0 < t \\le \\tau`
    (inf for :math:`\\lambda = 0`, 0 when the ray leaves the region at once)."""
    R = _polynomial(integrator, stages)
    lam = complex(lam)
    if lam == 0:
        return np.inf
    if integrator == "rkl2":
        return _rkl2_ray_limit(lam, RKL2_STAGES if stages is None else stages)
    # |R(t lam)|^2 - 1 as a real polynomial in t: R(t lam) = sum c_n lam^n t^n
    coef = R.coef * lam ** np.arange(R.degree() + 1)
    p = np.polynomial.Polynomial(coef.real) ** 2 + np.polynomial.Polynomial(coef.imag) ** 2 - 1
    # p(0) = 0; its slope there, 2 Re(lam), says whether the ray starts inside
    q = np.polynomial.Polynomial(p.coef[1:])
    if q(0.0) >= 0.0:
        return 0.0
    roots = q.roots()
    real = roots[(np.abs(roots.imag) <= 1e-12 * np.abs(roots)) & (roots.real > 0)].real
    return float(real.min()) if real.size else np.inf


def _rkl2_ray_limit(lam: complex, stages: int, samples: int = 20000) -> float:
    """RKL2's ray limit by scanning :math:`|R(t\\lambda)|` along the ray and bisecting the first
    exit. The roots of :math:`|R|^2 - 1`, of degree 2s, lose their accuracy from s ~ 10 on
    (at s = 20 they put the real interval at 61 instead of 209), while R evaluated as a
    Legendre series (Clenshaw's recurrence) stays accurate. The region lies within
    :math:`|1 + w_1 z| \\le 3` (beyond, :math:`|P_s| > (1 + a_s)/b_s`), so the scan ends at
    :math:`|z| = 4/w_1`."""
    s = int(stages)
    w1 = 4.0 / (s * s + s - 2.0)
    b = (s * s + s - 2.0) / (2.0 * s * (s + 1.0))
    legendre = np.polynomial.Legendre.basis(s)

    def size(t):
        return np.abs((1.0 - b) + b * legendre(1.0 + w1 * t * lam))

    if lam.real >= 0.0:
        return 0.0
    t = np.linspace(0.0, 4.0 / w1 / abs(lam), samples + 1)[1:]
    outside = np.nonzero(size(t) > 1.0 + 1e-12)[0]
    if outside.size == 0:
        return np.inf
    first = outside[0]
    lo, hi = (t[first - 1] if first else 0.0), t[first]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if size(mid) <= 1.0 + 1e-12 else (lo, mid)
    return float(lo)


def real_interval(integrator: str, stages: int | None = None) -> float:
    """Length :math:`\\beta` of the stability interval :math:`[-\\beta, 0]` on the real axis."""
    return ray_limit(-1.0, integrator, stages)


def spectrum_limit(eigenvalues, integrator: str, *, growth_tolerance: float = 1e-10,
                   stages: int | None = None) -> float:
    """The sharp step limit of a spectrum: the smallest :func:`ray_limit` over it.

    Eigenvalues whose real part is below ``growth_tolerance`` times the spectral radius in
    size are taken as the conserved mode (round-off of a zero eigenvalue) when real, and as
    on the imaginary axis otherwise; a larger positive real part means the operator itself
    grows and gives 0.
    """
    lam = np.asarray(eigenvalues, dtype=complex).ravel()
    radius = float(np.abs(lam).max())
    if radius == 0.0:
        return np.inf
    small = np.abs(lam) <= growth_tolerance * radius
    lam = lam[~small]
    if np.any(lam.real > growth_tolerance * radius):
        return 0.0
    lam = np.where(lam.real > 0, 1j * lam.imag, lam)
    real = np.abs(lam.imag) <= growth_tolerance * radius
    limit = (real_interval(integrator, stages) / float(np.abs(lam[real]).max()) if real.any()
             else np.inf)
    # complex eigenvalues come in conjugate pairs with the same limit: one of each will do
    return min([limit] + [ray_limit(value, integrator, stages)
                          for value in lam[~real & (lam.imag > 0)]])
