"""Frozen at the hydrostatic star's particles, does the variable-mass star's thermal
equilibrium give the ODE's T, as the equal-mass star's does? (docs/notes/star-masses.md,
"The balanced variable-mass star", issue 26.)

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
        python -m benchmarks.investigations.star_frozen_masses N [KNEE] [FLOOR] [--rho ode|sph]
            [--masses equal|variable]

For equal masses and for ``masses = variable`` (or only the one ``--masses`` names; m ~ rho
below KNEE rho_c down to FLOOR m_max, 0.1 and 1e-3 unless given) the particles are the star
relaxed on the hydrostatic path at the
ODE's T (star_varmass.py's, eta and softening the scene's defaults; relaxed once and saved in
/tmp, loaded after), with rho = rho_ODE(r_i) (or ``--rho sph``, the star's own summation) for
the thermal laws. Printed for each, per 0.05 R_ode bin from the centre (medians):

1. the particles per bin, h/R (%) and rho_SPH/rho_ODE - 1 (%);
2. Brookshaw's conduction at the ODE's T over -eps (100 where the operator carries the
   ODE's flux; meaningless where eps has fallen to nothing, beyond ~0.35 R);
3. the frozen thermal equilibrium under the scene's own laws (the default grey layer, the
   detector's mask): T/T_ODE - 1 (%), the shares of the luminosity radiated per bin, the
   luminosity and generation over L_ODE and where the radiating particles are;
4. why the detector marks what it marks: per bin the particles it marks with the star's h
   and with the number-density h (h = eta n^(-1/3), n = sum_j W(h_i): the star's h for equal
   masses), and for the marked and the unmarked particles the median number of neighbours
   inside 2h, h over the number-density h and the renormalisation eigenvalue.
"""
import os
import sys

import numpy as np
from scipy.spatial import cKDTree

from sphverify.catalogue import make_scene
from sphverify.methods.star import STAR_OPTIONS
from sphverify.sph.hydro.smoothing import adapt_smoothing
from sphverify.sph.hydro.star import StarLaws
from benchmarks.investigations.star_frozen_ode import laws_with
from sphverify.sph.hydro.thermal import FrozenThermal, frozen_neighbours, thermal_equilibrium
from sphverify.sph.surface import detect_surface
from sphverify.sph.surface.detect import number_density_volume
from sphverify.sph.surface.renormalisation import renormalisation_eigenvalue


def relaxed(n, floor, knee, eta, path):
    """x, m, h and the summation rho of the star relaxed on the hydrostatic path at the
    ODE's T (star_varmass.py's: the thermal terms slowed 10^6 times, K/|Omega| < 1e-4, a
    virial residual below 0.01: the 1e4-particle stars hover above 1e-6), stopped by the hydro
    criteria alone (the relaxation handed no laws, so no balance: the variable-mass star's
    light edge, at the ODE's T, radiates hundreds of times its generation through the grey
    layer), relaxed once and saved to ``path``, loaded after; x about the centre of mass."""
    if not os.path.exists(path):
        from benchmarks.harness import _with_relaxation
        opts = {"thermal": "explicit", "thermal_speedup": 1e-6, "eta": eta, "softening": 0.5,
                "kinetic_fraction": 1e-4, "virial_tolerance": 0.01}
        if floor is not None:
            opts.update(masses="variable", mass_knee=knee, mass_floor=floor)
        cap = {}

        def hydro_only(original, particles, physics, laws, c_v, *args):
            cap["run"], solves = original(particles, physics, None, c_v, *args)
            return cap["run"], solves

        _with_relaxation(hydro_only, n, opts)
        run = cap["run"]
        np.savez(path, x=run.particles.x, m=run.particles.m, h=run.rates.h,
                 rho=run.rates.rho)
    d = np.load(path)
    x, m = d["x"], d["m"]
    return x - m @ x / m.sum(), m, d["h"], d["rho"]


def row(label, r, v, R, fmt="{:6.1f}", bins=20, agg=np.median):
    idx = np.floor(r / (0.05 * R)).astype(int)
    cells = [fmt.format(agg(v[idx == k])) if np.any(idx == k) else "     -"
             for k in range(bins)]
    print(f"  {label:<22s}" + " ".join(cells))


def study(scene, n, floor, knee, eta, rho_from):
    ref = scene.exact
    R, L_ode = ref.radius, ref.luminosity
    p = scene.params
    tag = "equal" if floor is None else f"variable-{knee:g}-{floor:g}"
    x, m, h, rho_sph = relaxed(n, floor, knee, eta, f"/tmp/star-{tag}-{n}-{eta:g}.npz")
    r = np.linalg.norm(x, axis=1)
    ode = ref.profile(r)
    T_ode = ode["T"].copy()
    rho = ode["rho"].copy() if rho_from == "ode" else rho_sph.copy()
    c_v = p["gas_constant"] / ((5.0 / 3.0 - 1.0) * p["mu"])
    laws = StarLaws(p, ref.eps0, grey=STAR_OPTIONS["grey_offset"])
    pairs = frozen_neighbours(x, h)
    eps = laws.generation(rho, T_ode)
    name = "equal masses" if floor is None else f"variable masses, knee {knee:g}, floor {floor:g}"
    print(f"{name}, rho {rho_from}: n = {n}, eta = {eta}, outermost r/R {r.max() / R:.3f}, "
          f"m_max/m_min {m.max() / m.min():.3g}, sum m eps(T_ODE) / L_ODE "
          f"{np.dot(m, eps) / L_ode:.4f}")
    row("r/R (bin start)", np.arange(20) * 0.05 * R + 1e-9 * R, np.arange(20) * 0.05, R,
        "{:6.2f}")
    row("particles", r, np.ones(n), R, "{:6.0f}", agg=np.sum)
    row("h/R %", r, 100 * h / R, R)
    row("rho_SPH/rho_ODE-1 %", r, 100 * (rho_sph / ode["rho"] - 1), R)
    zero = laws_with(laws, lambda T: np.zeros(n), lambda T: np.zeros(n))
    Q = FrozenThermal(x, m, rho, h, c_v, zero, neighbours=pairs).heating(T_ode)
    row("conduction / -eps %", r, -100 * Q / eps, R)
    eq, frozen = frozen_equilibrium(laws, x, m, rho, h, T_ode, c_v, pairs)
    row("equilibrium T/T_ODE-1 %", r, 100 * (eq.T / T_ode - 1), R)
    loss = frozen.cooling(eq.T) * m / rho
    row("radiated share %", r, 100 * loss / loss.sum(), R, agg=np.sum)
    mask = laws.surface_mask
    print(f"  equilibrium: L / L_ODE {eq.luminosity / L_ode:.3f}, int eps dm / L_ODE "
          f"{eq.generation / L_ode:.3f}; {int(mask.sum())} radiating particles at r/R "
          f"{np.percentile(r[mask], 10) / R:.3f}-{np.percentile(r[mask], 90) / R:.3f} "
          f"(10-90 %), {eq.steps} pseudo-steps")
    detector(x, h, r, R, eta, pairs)
    return eq


def frozen_equilibrium(laws, x, m, rho, h, T0, c_v, pairs):
    """The thermal equilibrium of the frozen particles under ``laws`` (a StarLaws), from T0,
    its first pseudo-step ten explicit diffusion limits as in the star's own solves; returns
    it and the frozen ThermalLaws."""
    frozen = laws.frozen(x, m, rho, h, neighbours=pairs)
    dt0 = 10.0 * float(np.min(0.1 * h**2 * rho * c_v / laws.conductivity(T0, rho)))
    eq = thermal_equilibrium(x, m, rho, h, T0, c_v, frozen, dt0=dt0, tol=1e-8,
                             max_steps=400, neighbours=pairs)
    return eq, frozen


def detector(x, h, r, R, eta, pairs):
    """Section 4 of the module doc, on ``pairs``, the list for (x, h)."""
    h_number = adapt_smoothing(x, 1.0, h, eta=eta).h
    mask = detect_surface(x, h, method="eigenvalue", neighbours=pairs)
    number_mask = detect_surface(x, h_number, method="eigenvalue",
                                 neighbours=frozen_neighbours(x, h_number))
    for label, marked in (("marked, star's h", mask), ("marked, number h", number_mask)):
        row(label, r, marked.astype(float), R, "{:6.0f}", agg=np.sum)
    lam = renormalisation_eigenvalue(x, number_density_volume(x, h, neighbours=pairs), h,
                                     neighbours=pairs)
    count = cKDTree(x).query_ball_point(x, 2.0 * h, return_length=True) - 1
    for label, sel in (("marked", mask), ("unmarked", ~mask)):
        for name, v, fmt in (("neighbours", count, "{:6.0f}"), ("h/h_number", h / h_number,
                                                                   "{:6.2f}"),
                             ("eigenvalue", lam, "{:6.3f}")):
            row(f"{label} {name}", r[sel], v[sel], R, fmt)


def main(argv):
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return
    rho_from = "ode"
    if "--rho" in argv:
        k = argv.index("--rho"); rho_from = argv[k + 1]; del argv[k:k + 2]
    which = ("equal", "variable")
    if "--masses" in argv:
        k = argv.index("--masses"); which = (argv[k + 1],); del argv[k:k + 2]
    n = int(argv[0])
    knee = float(argv[1]) if len(argv) > 1 else 0.1
    floor = float(argv[2]) if len(argv) > 2 else 1e-3
    scene = make_scene("sph-star")
    eta = STAR_OPTIONS["eta"]
    if "equal" in which:
        study(scene, n, None, 1.0, eta, rho_from)
    if "variable" in which:
        study(scene, n, floor, knee, eta, rho_from)


if __name__ == "__main__":
    main(sys.argv[1:])
