"""SPH on Brookshaw's 1D bar: :math:`T'' = -S` on [0, 1], :math:`T(0) = T(1) = 0`.

Particles of equal mass on [0, 1] (any placement, :mod:`sphverify.sph.particles`), mirror
particles beyond both ends carrying :math:`-T` (Dirichlet, :math:`T_b = 0`), summation
density, unit conductivity, density scale and heat capacity, so :math:`dT/dt = [\\nabla\\cdot
\\nabla T]_{SPH} + S`. The steady state is solved directly from the sparse operator, or
reached by time marching from T = 0 (the double summations, ``"double-sum"`` and
``"double-adjoint"`` of :mod:`sphverify.sph.conduction`, are always marched, so that the
first's growth can be seen).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.sparse import linalg as splinalg

from sphverify.sph.boundary import MirrorSet, Wall, mirror
from sphverify.sph.conduction import ConductionOperator
from sphverify.sph.density import summation_density
from sphverify.sph.integrate import check_explicit_budget, evaluations_per_step, march
from sphverify.sph.kernels import DEFAULT_KERNEL, H_FACTOR, get_kernel
from sphverify.sph.neighbours import find_neighbours
from sphverify.sph.sources import smoothed_source

__all__ = ["BarRun", "solve_bar", "reduced_operator", "spectrum", "BAR_INTEGRATORS",
           "DOUBLE_SUMS", "minimum_particles"]

#: "steady" solves the sparse system; the others march from T = 0
BAR_INTEGRATORS = ("steady", "euler", "modified-euler")
#: the operators that are only marched
DOUBLE_SUMS = ("double-sum", "double-adjoint")

#: the bar's marches are refused above this estimated wall time (s), before they start
#: (sphverify.sph.integrate.check_explicit_budget): its marched sweep reaches 200 particles,
#: 2.35e5 Heun steps, estimated 73 s, measured 46 s with Brookshaw's operator and 101 s with
#: the double sum; the next refinement, 400 particles (9.4e5 steps, estimated 306 s, measured
#: 556 s with the double sum), is refused
BAR_BUDGET_S = 200.0

# Dense eigenvalues are cheap up to here and tell whether an operator can grow at all.
_SPECTRUM_MAX_N = 800


@dataclass(frozen=True)
class BarRun:
    """The bar's answer: temperatures ``T`` at the particles, their volumes ``weights``
    (:math:`m/\\rho`), the time reached (inf when solved for the steady state), the steps
    taken and facts of the run (``meta``)."""

    T: np.ndarray
    weights: np.ndarray
    t: float
    steps: int
    meta: dict


def reduced_operator(op: ConductionOperator, mirrors: MirrorSet, k, rho):
    """Brookshaw's operator on the real particles as ``rate = -A T + b`` (A sparse).

    Each pair coefficient :math:`c_{ij}` enters row i's diagonal; a ghost neighbour's
    coefficient goes to its source particle's column with the mirror's sign, and its offset
    into ``b``.
    """
    n = mirrors.n_real
    i, j, c = op.brookshaw_coefficients(k, rho)
    real_row = i < n
    i, j, c = i[real_row], j[real_row], c[real_row]
    ghost = j >= n
    g = j[ghost] - n
    columns = np.where(ghost, 0, j)
    columns[ghost] = mirrors.source[g]
    weight = np.ones_like(c)
    weight[ghost] = mirrors.sign[g]
    A = sparse.coo_matrix((-c * weight, (i, columns)), shape=(n, n)).tocsr()
    A = A + sparse.diags(np.bincount(i, weights=c, minlength=n))
    b = np.zeros(n)
    np.add.at(b, i[ghost], c[ghost] * mirrors.offset[g])
    return A.tocsr(), b


def _check_chain(x_all, n, h, h_factor, kern):
    """Refuse an h/spacing whose support does not bridge every gap of the chain (particles
    and mirrors): a particle without neighbours, or a piece of the bar cut off from both
    walls, makes the operator singular. Names the smallest h/spacing that bridges them."""
    widest = float(np.diff(np.sort(x_all[:, 0])).max())
    if not kern.support * h > widest:
        raise ValueError(f"h/spacing = {h_factor!r} does not bridge the widest gap between "
                         f"these particles ({widest * n:.4g} spacings) with kernel "
                         f"{kern.name!r} (support {kern.support:g} h): it must exceed "
                         f"{widest * n / kern.support:.4g}")


def minimum_particles(h_factor: float, support: float, layers: int = 1) -> int:
    """The fewest particles on which the bar's mirrors hold a kernel's support: each end is
    mirrored once (the particles within ``layers`` supports of it), so that reach,
    :math:`\\mathrm{layers} \\times \\mathrm{support} \\times h` with :math:`h = h_f/n`, must
    fit within the bar's length 1; beyond it a particle's neighbourhood lacks the images of
    images it would need and the operator's answer is no bar's (at n = 2, h/spacing = 1.5:
    T = -0.0625 for T'' = -1 with T(0) = T(1) = 0)."""
    return max(2, int(np.ceil(layers * support * h_factor * (1.0 - 1e-12))))


def _check_reach(n, h_factor, kern, layers, operator):
    need = minimum_particles(h_factor, kern.support, layers)
    if n < need:
        what = f"operator {operator!r}'s two supports" if layers > 1 else "the kernel's support"
        raise ValueError(f"the bar needs at least {need} particles at h/spacing = {h_factor!r} "
                         f"with kernel {kern.name!r}: each end mirrors at most one bar length, "
                         f"less than {what}, {layers * kern.support * h_factor / n:.3g} bar "
                         f"lengths at n = {n}")


def spectrum(rate_linear, n: int) -> np.ndarray:
    """Eigenvalues of the linear map ``T -> rate_linear(T)`` on n values, assembled by columns."""
    M = np.column_stack([rate_linear(e) for e in np.eye(n)])
    return np.linalg.eigvals(M)


def solve_bar(x: np.ndarray, *, S: float = 1.0, h_factor: float = H_FACTOR,
              kernel: str = DEFAULT_KERNEL, mean: str = "arithmetic", operator: str = "brookshaw",
              source: str = "smoothed",
              integrator: str = "steady", cfl: float = 0.5, t_end: float = 1.5,
              allow_unstable: bool = False) -> BarRun:
    """Solve the bar on particles at ``x`` (n,) in [0, 1], of equal mass 1/n.

    Parameters
    ----------
    x : particle positions in [0, 1], at least :func:`minimum_particles` of them (refused
        below).
    S : source of :math:`T'' = -S`.
    h_factor : h times the number of particles (h / mean spacing).
    kernel, mean : kernel name; mean of k in the pair term (arithmetic | harmonic).
    operator : ``"brookshaw"``, ``"double-sum"`` (SPH gradient, then divergence) or
        ``"double-adjoint"`` (the gradient that is the divergence's adjoint, Biriukov & Price
        2019).
    source : ``"direct"`` (S on each particle) or ``"smoothed"`` (with the operator's weights).
    integrator : ``"steady"`` (a sparse solve, Brookshaw's operator only), ``"euler"`` or
        ``"modified-euler"`` (marched from T = 0 to ``t_end`` with ``cfl`` of the step limit).
    allow_unstable : march even when the step exceeds :math:`2/|\\lambda|_{max}`
        (possible only with ``cfl > 1``): refused otherwise on a real spectrum (Brookshaw's
        operator) and for Euler on any spectrum (outside its stability disc); the double
        summation's complex spectrum under modified Euler is not checked.
    """
    if operator not in DOUBLE_SUMS + ("brookshaw",):
        raise ValueError(f"operator must be 'brookshaw', 'double-sum' or 'double-adjoint', "
                         f"got {operator!r}")
    if source not in ("direct", "smoothed"):
        raise ValueError(f"source must be 'direct' or 'smoothed', got {source!r}")
    if integrator not in BAR_INTEGRATORS:
        raise ValueError(f"integrator must be one of {BAR_INTEGRATORS}, got {integrator!r}")
    if operator in DOUBLE_SUMS and integrator == "steady":
        raise ValueError(f"operator {operator!r} is time-marched: use integrator 'euler' or "
                         "'modified-euler', not 'steady'")
    x = np.asarray(x, dtype=float)
    n = len(x)
    kern = get_kernel(kernel)
    x = x[:, None]
    h = h_factor / n
    marching = integrator != "steady"
    layers = 2 if operator in DOUBLE_SUMS else 1  # the double sum's flux needs 2 supports
    _check_reach(n, h_factor, kern, layers, operator)
    mirrors = mirror(x, [Wall(0, 0.0, "dirichlet"), Wall(0, 1.0, "dirichlet")],
                     width=layers * kern.support * h)
    x_all = np.concatenate([x, mirrors.x])
    m_all = np.full(len(x_all), 1.0 / n)
    _check_chain(x_all, n, h, h_factor, kern)
    neighbours = find_neighbours(x_all, h, kernel=kern.name)
    rho_all = summation_density(x_all, m_all, h, kernel=kern.name, neighbours=neighbours)
    rho_all[n:] = rho_all[mirrors.source]  # ghosts far from the wall lack half their neighbours
    k_all = np.ones(len(x_all))
    # a ghost obeys the mirrored equation, whose source is the mirror's sign times S
    S_all = np.concatenate([np.full(n, S), S * mirrors.sign])
    # S is a heating rate per unit volume (k T'' + S = 0); per unit mass it is S / rho
    if source == "smoothed":
        heating = smoothed_source(x_all, m_all, rho_all, S_all, neighbours)[:n] / rho_all[:n]
    else:
        heating = S_all[:n] / rho_all[:n]
    brookshaw = ConductionOperator(x_all, m_all, h, kernel=kern.name, mean=mean,
                                   neighbours=neighbours)
    A, b = reduced_operator(brookshaw, mirrors, k_all, rho_all)
    meta = {"h": h, "neighbours": neighbours.mean_neighbours, "ghosts": mirrors.n_ghost,
            "operator": operator, "integrator": integrator}

    if not marching:
        T = splinalg.spsolve(A.tocsc(), b + heating)
        steps, t = 0, np.inf
    else:
        op = brookshaw if operator == "brookshaw" else ConductionOperator(
            x_all, m_all, h, kernel=kern.name, operator=operator, neighbours=neighbours)

        conduction = op.rate_function(k_all, rho_all)

        def rate_linear(T):
            return conduction(np.concatenate([T, mirrors.sign * T[mirrors.source]]))[:n]

        def rate(T):
            return conduction(mirrors.extend_temperature(T))[:n] + heating

        # on a real spectrum forward Euler and Heun are stable for dt |lambda|max <= 2;
        # Gershgorin bounds Brookshaw's |lambda|max by 2 max_i A_ii, so dt = cfl / max A_ii
        dt = cfl / float(A.diagonal().max())
        if n <= _SPECTRUM_MAX_N:
            eig = spectrum(rate_linear, n)
            meta["max_real_eigenvalue"] = float(eig.real.max())
            meta["spectral_radius"] = float(np.abs(eig).max())
            dt = min(dt, 2.0 * cfl / meta["spectral_radius"])
            # on a real spectrum both integrators are stable exactly for dt |lambda| <= 2; on a
            # complex one Euler's disc lies within |z| <= 2, so a step above 2/|lambda|max is
            # certainly unstable (the true limit may be smaller, 0 when some Re lambda > 0),
            # but Heun's region reaches |z| = 2.2 off the real axis, so no such bound there
            real = np.abs(eig.imag).max() <= 1e-10 * meta["spectral_radius"]
            unstable_above = 2.0 / meta["spectral_radius"]
            if (dt > unstable_above * (1.0 + 1e-12) and (real or integrator == "euler")
                    and not allow_unstable):
                raise ValueError(f"time step {dt:.6g} (cfl = {cfl!r}) exceeds 2/|lambda|max = "
                                 f"{unstable_above:.6g} of these particles, above which the "
                                 "step is certainly unstable (on a complex spectrum the true limit may "
                                 "be smaller: see sphverify.stability); set allow_unstable "
                                 "(sph option allow_unstable=true) to march beyond it")
        check_explicit_budget(t_end, dt, evaluations_per_step(integrator),
                              neighbours.n_pairs, what=f"the bar's {integrator} march on {n} "
                              f"particles", remedy="the steady solve (sph option "
                              "integrator=steady, Brookshaw's operator) takes no steps" if
                              operator == "brookshaw" else "use fewer particles or a shorter "
                              "t_march (sph options)", budget=BAR_BUDGET_S)
        result = march(rate, np.zeros(n), t_end, dt, integrator=integrator,
                       bound=S / 8.0)
        T, steps, t = result.T, result.steps, result.t
        meta.update(dt=dt, diverged=result.diverged,
                    growth=[list(s) for s in result.growth_history])
    return BarRun(T=T, weights=(m_all / rho_all)[:n], t=t, steps=steps, meta=meta)
