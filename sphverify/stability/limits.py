"""Explicit time-step limits of an assembled operator: eigen-limit, Gershgorin, measured.

All limits are :math:`\\Delta t_{max}\\,\\kappa/\\Delta^2` (the operators of
:mod:`sphverify.stability.particles` are in those units).

- *eigen*: the sharp limit of the spectrum (:func:`sphverify.stability.regions.spectrum_limit`).
  Brookshaw's operator with mass weights is self-adjoint in the mass inner product
  (:math:`m_i A_{ij} = m_j A_{ji}`), so :math:`S = D^{1/2} A D^{-1/2}`, :math:`D =
  \\mathrm{diag}(m)`, is symmetric with the same real spectrum: its extreme eigenvalue comes
  from ``numpy.linalg.eigvalsh`` (dense, N <= 200) or ``eigsh`` (ARPACK). The double
  summation's matrix is not symmetric off the lattice: all its eigenvalues come from dense
  ``eigvals`` (N <= 3000), complex ones judged on each integrator's region.
- *gershgorin*: :math:`\\beta / \\max_i \\sum_j |A_{ij}|` with :math:`[-\\beta, 0]` the
  integrator's real stability interval: the bound the cooling scenes use (rigorous for a real
  spectrum; for Brookshaw's operator it is :math:`1/\\max_i |A_{ii}|`).
- *measured*: the largest :math:`\\Delta t` (by bisection) for which ``steps`` steps of the
  registered integrator do not increase the mass-weighted norm
  :math:`\\|T\\|_m = (\\sum_i m_i T_i^2)^{1/2}` of a seeded random zero-mean perturbation.
  A step a fraction :math:`\\epsilon` above the sharp limit amplifies the worst mode by about
  :math:`1 + 2\\epsilon` per step, so the measured limit exceeds the sharp one by at most about
  :math:`\\ln(\\|T_0\\|_m / |c_{top}|)/(2\\,\\mathrm{steps})` (the perturbation's component on
  that mode, :math:`|c_{top}| \\sim \\|T_0\\|_m/\\sqrt N`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from sphverify.sph.integrate import explicit_step
from sphverify.stability.regions import explicit_integrators, real_interval, spectrum_limit

__all__ = ["DENSE_MAX", "DENSE_SYMMETRIC_MAX", "spectrum", "eigen_limit", "gershgorin_limit",
           "measured_limit",
           "amplification"]

#: largest N for dense eigenvalues (all of them); a symmetric operator beyond
#: DENSE_SYMMETRIC_MAX gets its extreme eigenvalue from ARPACK instead
DENSE_MAX = 3000
DENSE_SYMMETRIC_MAX = 200


def _symmetrised(A, m):
    root = np.sqrt(m)
    S = (scipy.sparse.diags(root) @ A @ scipy.sparse.diags(1.0 / root)).tocsr()
    asym = abs(S - S.T).max()
    if asym > 1e-10 * abs(S).max():
        raise ValueError(f"operator is not self-adjoint in the mass inner product "
                         f"(asymmetry {asym:.3e})")
    return S


def spectrum(A, m, *, symmetric: bool, dense: bool | None = None) -> np.ndarray:
    """Eigenvalues of A: all (dense) when N <= :data:`DENSE_SYMMETRIC_MAX` (symmetric) or
    :data:`DENSE_MAX` (not), else, for a symmetric operator only, the largest in magnitude
    (``eigsh``); ``dense=True`` asks for all of them whatever N."""
    n = A.shape[0]
    if symmetric:
        S = _symmetrised(A, m)
        if dense or (dense is None and n <= DENSE_SYMMETRIC_MAX):
            # LAPACK's divide and conquer (numpy's driver): scipy's default, the relatively
            # robust driver, took 100x longer on a shared 2-core machine (0.013 s against
            # 2.3 s at N = 343)
            return np.linalg.eigvalsh(S.toarray())
        return scipy.sparse.linalg.eigsh(S, k=1, which="LM", tol=1e-10,
                                         return_eigenvectors=False)
    if n > DENSE_MAX:
        raise ValueError(f"the double summation's spectrum is computed densely: N = {n} "
                         f"exceeds {DENSE_MAX}")
    return scipy.linalg.eigvals(A.toarray())


def eigen_limit(A, m, integrator, *, symmetric: bool, stages: int | None = None) -> float:
    """The sharp limit :math:`\\Delta t_{max}` from A's spectrum (``stages`` for RKL2)."""
    return spectrum_limit(spectrum(A, m, symmetric=symmetric), integrator, stages=stages)


def gershgorin_limit(A, integrator, stages: int | None = None) -> float:
    """:math:`\\beta / \\max_i \\sum_j |A_{ij}|`."""
    radius = float(np.asarray(abs(A).sum(axis=1)).max())
    return real_interval(integrator, stages) / radius


def _step(integrator, stages=None):
    if integrator not in explicit_integrators():
        raise ValueError(f"unknown explicit integrator {integrator!r}; known: "
                         f"{', '.join(explicit_integrators())}")
    return explicit_step(integrator, stages)


def amplification(A, m, integrator, dt, *, steps=2000, seed=0, stages=None) -> float:
    """:math:`\\|T_{steps}\\|_m / \\|T_0\\|_m` for a seeded random zero-mean :math:`T_0`."""
    if not (dt > 0 and np.isfinite(dt)):
        raise ValueError(f"time step must be positive and finite, got {dt!r}")
    step = _step(integrator, stages)
    T = np.random.default_rng(seed).standard_normal(A.shape[0])
    T -= np.dot(m, T) / m.sum()  # the conserved mode (eigenvalue 0) is left out
    norm0 = np.sqrt(np.dot(m, T * T))

    def rate(v):
        return A @ v

    for _ in range(steps):
        T, _ = step(rate, T, dt)
        size = np.sqrt(np.dot(m, T * T))
        if size > 1e6 * norm0:  # clearly unstable: stop before overflow
            return size / norm0
    return np.sqrt(np.dot(m, T * T)) / norm0


def measured_limit(A, m, integrator, *, steps=2000, seed=0, rtol=1e-4, start=None,
                   stages=None) -> float:
    """Largest :math:`\\Delta t` with :func:`amplification` <= 1, by bisection to ``rtol``.

    The bracket is found by doubling or halving from ``start`` (default the Gershgorin limit);
    returns 0 if no step above :math:`10^{-6}` of the start keeps the amplification <= 1.
    """
    dt = gershgorin_limit(A, integrator, stages) if start is None else float(start)

    def stable(value):
        return amplification(A, m, integrator, value, steps=steps, seed=seed,
                             stages=stages) <= 1.0

    if stable(dt):
        lo, hi = dt, 2.0 * dt
        while stable(hi):
            lo, hi = hi, 2.0 * hi
    else:
        lo, hi = 0.5 * dt, dt
        while not stable(lo):
            lo, hi = 0.5 * lo, lo
            if lo < 1e-6 * dt:
                return 0.0
    while hi - lo > rtol * lo:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo
