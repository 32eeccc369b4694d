"""Under the balanced path's reset of T to the frozen thermal equilibrium, how does the
variable-mass star's pressure answer a compression? (docs/notes/star-masses.md, "The balanced
variable-mass star", issue 26.)

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_reset_gamma N [EPS]

The hydrostatic star of star_frozen_masses.py (``masses = variable``, knee 0.1, floor 1e-3;
relaxed once and saved in /tmp) is scaled homologously, x and h by 1 +- EPS (0.02 unless
given), so each particle's summation density scales by (1 +- EPS)^-3 exactly; the thermal
equilibrium under the scene's laws is solved at each scale, and per 0.05 R_ode bin the
median of Gamma_reset = d ln P / d ln rho = 1 + d ln T / d ln rho (central difference) is
printed, with the pressure-volume weighted mean over the star and over its envelope (beyond
0.40 R_ode). A reset whose weighted Gamma is below 4/3 makes the star fall in under it
(the homologous virial argument); the adiabatic march between resets has 5/3.
"""
import sys

import numpy as np

from benchmarks.investigations.star_frozen_masses import frozen_equilibrium, relaxed, row
from sphverify.catalogue import make_scene
from sphverify.methods.star import STAR_OPTIONS
from sphverify.sph.hydro.star import StarLaws
from sphverify.sph.hydro.thermal import frozen_neighbours


def main(argv):
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return
    n = int(argv[0])
    eps = float(argv[1]) if len(argv) > 1 else 0.02
    scene = make_scene("sph-star")
    R = scene.exact.radius
    eta = STAR_OPTIONS["eta"]
    x, m, h, rho = relaxed(n, 1e-3, 0.1, eta, f"/tmp/star-variable-0.1-0.001-{n}-{eta:g}.npz")
    r = np.linalg.norm(x, axis=1)
    T0 = scene.exact.profile(r)["T"]
    p = scene.params
    laws = StarLaws(p, scene.exact.eps0, grey=STAR_OPTIONS["grey_offset"])
    c_v = p["gas_constant"] / ((5.0 / 3.0 - 1.0) * p["mu"])
    T = {}
    for s in (-eps, eps):
        f = 1.0 + s
        eq, _ = frozen_equilibrium(laws, x * f, m, rho / f**3, h * f, T0, c_v,
                                   frozen_neighbours(x * f, h * f))
        T[s] = eq.T
        print(f"scale 1 {s:+g}: L/L_ODE {eq.luminosity / scene.exact.luminosity:.4f}, "
              f"{eq.steps} pseudo-steps")
    dlnrho = -3.0 * (np.log1p(eps) - np.log1p(-eps))
    gamma = 1.0 + (np.log(T[eps]) - np.log(T[-eps])) / dlnrho
    print(f"n = {n}, eps = {eps}: Gamma_reset = d ln P / d ln rho per 0.05 R_ode bin (median)")
    row("r/R (bin start)", np.arange(20) * 0.05 * R + 1e-9 * R, np.arange(20) * 0.05, R,
        "{:6.2f}")
    row("Gamma_reset", r, gamma, R, "{:6.3f}")
    T_mid = np.sqrt(T[eps] * T[-eps])
    weight = m * T_mid   # P V = (m / rho) rho R T / mu, up to the constant
    for name, sel in (("star", r >= 0), ("envelope (r > 0.40 R)", r > 0.40 * R)):
        print(f"  P V weighted Gamma_reset, {name}: "
              f"{np.sum(weight[sel] * gamma[sel]) / np.sum(weight[sel]):.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
