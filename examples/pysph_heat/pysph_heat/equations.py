"""Brookshaw's conduction operator as a PySPH ``Equation``.

L. Brookshaw, "Solving the heat diffusion equation in SPH" (1994), eq. 11, for constant
diffusivity kappa = k / (rho c_v):

    dT_i/dt = 2 kappa sum_j V_j (T_i - T_j) (x_ij . grad_i W_ij) / r_ij^2,

with x_ij = x_i - x_j and V_j = m_j / rho_j the particle volumes. grad_i W_ij = W'(r) x_ij / r,
so x_ij . grad_i W_ij / r_ij^2 = W'(r)/r <= 0 and each pair pulls T_i towards T_j.

PySPH translates ``initialize`` and ``loop`` to Cython (its ``SPHCompiler``); the particle
itself (x_ij = 0) is skipped explicitly, and r_ij^2 is not softened: PySPH's usual
``R2IJ + EPS`` (EPS = 0.01 h^2) would change the weight of the nearest neighbours by about one
per cent and with it the operator's second moment, i.e. the conductivity.
"""

from pysph.sph.equation import Equation

__all__ = ["BrookshawConduction"]


class BrookshawConduction(Equation):
    """``d_dTdt`` = Brookshaw's operator applied to ``T``; ``d_diag`` = sum_j c_ij, the
    operator's coupling strength per particle (c_ij = -2 kappa V_j W'(r_ij)/r_ij >= 0), whose
    maximum bounds its spectral radius by twice itself (Gershgorin, every mirror's factor
    |a| <= 1)."""

    def __init__(self, dest, sources, diffusivity=1.0):
        self.diffusivity = diffusivity
        super().__init__(dest, sources)

    def initialize(self, d_idx, d_dTdt, d_diag):
        d_dTdt[d_idx] = 0.0
        d_diag[d_idx] = 0.0

    def loop(self, d_idx, s_idx, d_T, s_T, s_m, s_rho, d_dTdt, d_diag, XIJ, DWIJ, R2IJ, HIJ):
        # the particle itself has x_ij = 0 and adds nothing (and 0/0 is avoided)
        if R2IJ > 1e-12 * HIJ * HIJ:
            xdw = XIJ[0] * DWIJ[0] + XIJ[1] * DWIJ[1] + XIJ[2] * DWIJ[2]
            c = -2.0 * self.diffusivity * s_m[s_idx] / s_rho[s_idx] * xdw / R2IJ
            d_dTdt[d_idx] += c * (s_T[s_idx] - d_T[d_idx])
            d_diag[d_idx] += c
