"""The SPH thermal equilibrium on particles frozen at the ODE star's own structure: which of
the thermal terms puts the balanced star's core low and its envelope high
(docs/notes/star-balance.md, "The frozen ODE star", issue 23).

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_frozen_ode N [ETA] [SEED] [--relaxed PATH.npz]
            [--rho ode|sph]

The particles are the star's initial placement (the glass stretched to the ODE m(r)), with
rho = rho_ODE(r_i) and h = eta (m/rho)^(1/3): no hydro, no estimator error, so what departs
from the ODE's T is the thermal operator and the surface condition alone. With
``--relaxed PATH.npz`` the positions and h are instead those of the hydrostatic star relaxed
at the ODE's T (the report's path: ``thermal = explicit``, ``balance_tolerance = 0.99``,
softening 0.5; relaxed once and saved to PATH, loaded after), whose m(r) is the ODE's to
0.5 % (docs/notes/star-envelope.md) and whose h is its own summation's, so the detector
sees the geometry the balanced star's solves see; ``--rho sph`` then takes the star's own
summation density for the thermal laws instead of rho_ODE(r_i). Printed:

1. conduction at the ODE's T: per 0.05 R bin the particles' conductive heating over -eps
   (1 where the operator carries the ODE's flux), and the luminosity the operator carries
   out through r, -sum_{r_i < r} m_i Q_i, against the particles' sum_{r_i < r} m_i eps_i;
2. the surface layers: the detector's mask and the "true" outer layer (particles within
   one h of the outermost radius), their radii and the ODE's T there against T_eff;
3. the frozen equilibrium for each surface condition (local, photosphere, each on the
   detector's mask and on the true layer; the Eddington grey layer; and the layer held
   at the ODE's T, a Dirichlet test of conduction alone): per bin the median T/T_ODE - 1,
   int eps dm / L_ODE.
"""
import sys

import numpy as np

from sphverify.catalogue import make_scene
from sphverify.sph.hydro.initial import stretched_ball
from sphverify.sph.hydro.star import StarLaws
from sphverify.sph.hydro.thermal import (FrozenThermal, ThermalLaws, frozen_neighbours,
                                         thermal_equilibrium)
from sphverify.sph.surface import SurfaceTerm, detect_surface


def frozen_ode_star(n, eta=0.95, seed=0):
    scene = make_scene("sph-star")
    ref = scene.exact
    R = ref.radius
    x, m = stretched_ball(n, lambda r: 0.0 if r <= 0 else float(ref.profile([r])["m"][0]),
                          R, seed=seed, samples=800)
    centre = m @ x / m.sum()
    r = np.linalg.norm(x - centre, axis=1)
    ode = ref.profile(r)
    rho = ode["rho"].copy()
    h = eta * (m / rho) ** (1.0 / 3.0)
    p = scene.params
    c_v = p["gas_constant"] / ((5.0 / 3.0 - 1.0) * p["mu"])
    return scene, ref, x, m, r, rho, h, ode, c_v


def relaxed_ode_star(n, eta, seed, path, rho_from="ode"):
    """Positions, masses and h of the hydrostatic star (relaxed at the ODE's T), saved to
    ``path`` on the first call; rho is rho_ODE(r_i) or the star's own (``rho_from``)."""
    import os
    scene = make_scene("sph-star")
    ref = scene.exact
    if not os.path.exists(path):
        from benchmarks.harness import relaxed_star
        opts = {"thermal": "explicit", "balance_tolerance": 0.99, "eta": eta,
                "softening": 0.5, "seed": seed}
        _, cap = relaxed_star(n, opts)
        run = cap["run"]
        np.savez(path, x=run.particles.x, m=run.particles.m, h=run.rates.h,
                 rho=run.rates.rho, u=run.particles.u, c_v=cap["c_v"])
    d = np.load(path)
    x, m, h = d["x"], d["m"], d["h"]
    centre = m @ x / m.sum()
    r = np.linalg.norm(x - centre, axis=1)
    ode = ref.profile(r)
    rho = ode["rho"].copy() if rho_from == "ode" else d["rho"].copy()
    p = scene.params
    c_v = p["gas_constant"] / ((5.0 / 3.0 - 1.0) * p["mu"])
    return scene, ref, x, m, r, rho, h, ode, c_v


def binned(r, v, R, bins=20):
    idx = np.floor(r / (0.05 * R)).astype(int)
    return " ".join(f"{100 * np.median(v[idx == k]):6.1f}" if np.any(idx == k) else "     -"
                    for k in range(bins))


def laws_with(base: StarLaws, cooling, cooling_dT) -> ThermalLaws:
    return ThermalLaws(conductivity=base.conductivity, conductivity_dT=base.conductivity_dT,
                       generation=base.generation, generation_dT=base.generation_dT,
                       cooling=cooling, cooling_dT=cooling_dT)


def main(argv):
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return
    relaxed = rho_from = None
    if "--relaxed" in argv:
        k = argv.index("--relaxed"); relaxed = argv[k + 1]; del argv[k:k + 2]
    if "--rho" in argv:
        k = argv.index("--rho"); rho_from = argv[k + 1]; del argv[k:k + 2]
    n = int(argv[0])
    eta = float(argv[1]) if len(argv) > 1 else 0.95
    seed = int(argv[2]) if len(argv) > 2 else 0
    if relaxed:
        scene, ref, x, m, r, rho, h, ode, c_v = relaxed_ode_star(n, eta, seed, relaxed,
                                                                 rho_from or "ode")
    else:
        scene, ref, x, m, r, rho, h, ode, c_v = frozen_ode_star(n, eta, seed)
    R, L_ode = ref.radius, ref.luminosity
    p = scene.params
    base = StarLaws(p, ref.eps0)
    pairs = frozen_neighbours(x, h)
    T_ode = ode["T"]
    print(f"n = {n}, eta = {eta}, seed = {seed}, geometry "
          f"{'relaxed ' + relaxed if relaxed else 'initial'}, rho {rho_from or 'ode'}: outermost particle r/R = {r.max() / R:.3f}, "
          f"L_ODE = {L_ode:.4e}")
    print("bins from the centre, 0.05 R each:")

    # 1. conduction at the ODE's T
    dummy = laws_with(base, lambda T: np.zeros(n), lambda T: np.zeros(n))
    system = FrozenThermal(x, m, rho, h, c_v, dummy, neighbours=pairs)
    Q = system.heating(T_ode)
    eps = base.generation(rho, T_ode)
    print(f"  sum m eps at T_ODE / L_ODE = {np.dot(m, eps) / L_ode:.4f}")
    print("  1. conduction at T_ODE, heating / (-eps) (%):")
    print("     ", binned(r, -Q / eps, R))
    order = np.argsort(r)
    carried = -np.cumsum(m[order] * Q[order])
    generated = np.cumsum(m[order] * eps[order])
    print("     luminosity carried out through r (operator) / generated inside r, at bin edges:")
    edges = np.arange(1, 20) * 0.05 * R
    row_c, row_g, row_o = [], [], []
    for e in edges:
        k = np.searchsorted(r[order], e) - 1
        if k < 0 or e > r.max():
            continue
        row_c.append(f"{carried[k] / generated[k]:6.3f}")
        row_g.append(f"{generated[k] / float(ref.profile([e])['L'][0]):6.3f}")
        row_o.append(f"{e / R:6.2f}")
    print("      r/R      ", " ".join(row_o))
    print("      carried/gen", " ".join(row_c))
    print("      gen/L_ODE(r)", " ".join(row_g))

    # 2. the layers
    term = SurfaceTerm.build(x, m / rho, h, form="first-moment", law="radiative",
                             coefficient=base.sigma, q_floor=base.q_floor, neighbours=pairs)
    detected = detect_surface(x, h, method="eigenvalue", neighbours=pairs) & (term.q > 0)
    true_layer = r > r.max() - h
    for name, mask in (("detector", detected), ("true outer layer (r > r_max - h)", true_layer)):
        rr = r[mask]
        T_eff = (L_ode / (4 * np.pi * np.median(rr) ** 2 * base.sigma)) ** 0.25
        print(f"  2. {name}: {int(mask.sum())} particles, r/R median {np.median(rr) / R:.3f}"
              f" [{rr.min() / R:.3f}, {rr.max() / R:.3f}], median T_ODE/T_eff(L_ODE) "
              f"{np.median(T_ode[mask]) / T_eff:.3f}; of them with q > 0: "
              f"{int(np.count_nonzero(mask & (term.q > 0)))}")
    kap = base.kappa0 * rho**base.a * T_ode**base.b
    print(f"     the ODE's optical depth from r to R: ", end="")
    from scipy import integrate
    grid = np.linspace(0, R * (1 - 1e-6), 4001)
    prof = ref.profile(grid)
    kr = base.kappa0 * prof["rho"] ** (1 + base.a) * np.maximum(prof["T"], 1e-30) ** base.b
    tau = integrate.cumulative_trapezoid(kr[::-1], -grid[::-1], initial=0)[::-1]
    for e in (0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95):
        print(f"tau({e}) = {np.interp(e * R, grid, tau):.3g}", end="; ")
    print()

    # 3. the frozen equilibria
    def solve(label, cooling, cooling_dT, T0=None):
        laws = laws_with(base, cooling, cooling_dT)
        T0 = T_ode.copy() if T0 is None else T0
        k = base.conductivity(T0, rho)
        dt0 = 10.0 * float(np.min(0.1 * h**2 * rho * c_v / k))
        eq = thermal_equilibrium(x, m, rho, h, T0, c_v, laws, dt0=dt0, neighbours=pairs,
                                 tol=1e-8, max_steps=400)
        gen = float(np.dot(m, base.generation(rho, eq.T)))
        print(f"  3. {label}: int eps dm / L_ODE {gen / L_ode:.3f}, L / L_ODE "
              f"{eq.luminosity / L_ode:.3f}")
        print("     T/T_ODE - 1 %", binned(r, eq.T / T_ode - 1, R))
        return eq

    sig = base.sigma

    def masked(mask, factor=1.0, q=term.q):
        qq = np.where(mask, q, 0.0) * factor
        return (lambda T: qq * sig * T**4 / h), (lambda T: qq * 4 * sig * T**3 / h)

    def photo_factor(mask):
        power = np.where(mask, term.volume * term.q / term.h, 0.0)
        r2 = np.sum((x - m @ x / m.sum()) ** 2, axis=1)
        return 4 * np.pi * float(power @ r2) / float(power.sum()) ** 2

    solve("local, detector", *masked(detected))
    solve("photosphere, detector", *masked(detected, photo_factor(detected)))
    solve("local, true layer", *masked(true_layer))
    solve("photosphere, true layer", *masked(true_layer, photo_factor(true_layer)))
    # Dirichlet: the detector's layer pinned to T_ODE by a stiff linear exchange
    C = 1e6 * float(np.max(eps * rho / T_ode))
    pin = detected.astype(float) * C
    solve("detector layer held at T_ODE (conduction alone)",
          lambda T: pin * (T - T_ode), lambda T: pin)
    pin2 = true_layer.astype(float) * C
    solve("true layer held at T_ODE (conduction alone)",
          lambda T: pin2 * (T - T_ode), lambda T: pin2)


if __name__ == "__main__":
    main(sys.argv[1:])
