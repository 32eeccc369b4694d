"""The balanced star with one thermal candidate replaced by the ODE's, to see which one
moves its core and envelope (docs/notes/star-balance.md, "The candidates on the balanced
star", issue 23).

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_balance_candidates N CANDIDATE ['{"option": ...}']

Runs the balanced star (``thermal = split``, ``surface_flux = photosphere``,
``warm_start``, eta 0.95, softening 0.5, the options given on top) with its thermal solves
(:func:`sphverify.sph.hydro.star._thermal_solve`) wrapped so that:

- ``none``: nothing changes (the baseline);
- ``k-ode-rho``: the conductivity is evaluated with rho_ODE(r_i) instead of the particle's
  summation density (a diagnostic: the envelope's estimator bias taken out of k alone);
- ``layer-ode-T``: after each solve the radiating layer's T is reset to T_ODE(r_i) and the
  interior solved again with the layer held there (a diagnostic: the ODE's own surface
  temperature, the balance then not the surface term's);
- ``both``: the two together;
- ``pin-outside:X``: after each solve every particle beyond X R_ODE is held at T_ODE(r_i)
  and the inside solved again (the core's own operator and generation, under the ODE's
  envelope);
- ``T-of-m``: instead of each solve, T is set to the ODE's T at the particle's enclosed
  mass, T_ODE(r_ODE(m(<r_i))) (a thermal state in the mass coordinate: the SPH hydrostatic
  star at the ODE's T(m), its rho against the ODE's the hydro's own error);
- ``k-scale:F``: the conductivity times F (the sensitivity of the balanced star to its
  transport).

``--start PATH.npz`` starts from the particles saved there (by ``star_frozen_ode --relaxed
PATH.npz``: the hydrostatic star) instead of the stretched glass: a staged relaxation.

Prints the run's stop line, binned medians of T and rho (signed, %), int eps dm / L_ODE and
L / L_ODE.
"""
import json
import sys
import time

import numpy as np

import sphverify.sph.hydro.star as hydro_star
from benchmarks.harness import relaxed_star
from sphverify.catalogue import make_scene
from sphverify.sph.hydro.thermal import ThermalLaws, frozen_neighbours, thermal_equilibrium


def signed(r, v, R, bins=14):
    idx = np.floor(r / (0.05 * R)).astype(int)
    return " ".join(f"{100 * np.median(v[idx == k]):6.1f}" if np.any(idx == k) else "     -"
                    for k in range(bins))


def main(argv):
    if len(argv) < 2:
        print(__doc__)
        return
    if "--start" in argv:
        k = argv.index("--start")
        saved = np.load(argv[k + 1])
        del argv[k:k + 2]
        import sphverify.methods.star as adapter
        adapter.stretched_ball = lambda *a, **kw: (saved["x"].copy(), saved["m"].copy())
    n, candidate = int(argv[0]), argv[1]
    opts = {"thermal": "split", "surface_flux": "photosphere", "warm_start": True,
            "eta": 0.95, "softening": 0.5}
    opts.update(json.loads(argv[2]) if len(argv) > 2 else {})
    ref = make_scene("sph-star").exact
    R = ref.radius
    original = hydro_star._thermal_solve

    def radii(particles):
        c = particles.m @ particles.x / particles.m.sum()
        return np.linalg.norm(particles.x - c, axis=1)

    def wrapped(particles, rates, laws, physics, c_v, warm=None):
        return dispatch(candidate, particles, rates, laws, physics, c_v, warm)

    def dispatch(candidate, particles, rates, laws, physics, c_v, warm=None):
        if candidate == "both":
            rho_ode = ref.profile(radii(particles))["rho"]
            base = type(laws).conductivity
            laws.conductivity = lambda T, rho: base(laws, T, rho_ode)
            laws.conductivity_dT = lambda T, rho: (3.0 - laws.b) * base(laws, T, rho_ode) / T
            try:
                return dispatch("layer-ode-T", particles, rates, laws, physics, c_v, warm)
            finally:
                del laws.conductivity, laws.conductivity_dT
        if candidate.startswith("k-scale:"):
            F = float(candidate.split(":")[1])
            base = type(laws).conductivity
            laws.conductivity = lambda T, rho: F * base(laws, T, rho)
            laws.conductivity_dT = lambda T, rho: F * (3.0 - laws.b) * base(laws, T, rho) / T
            try:
                return original(particles, rates, laws, physics, c_v, warm)
            finally:
                del laws.conductivity, laws.conductivity_dT
        if candidate == "T-of-m":   # no solve: its record only names the pause
            rec = {"balance_before": float("nan"), "balance_after": float("nan"),
                   "dt_last": 1.0}
            r = radii(particles)
            order = np.argsort(r)
            m_in = np.empty(len(r))
            m_in[order] = np.cumsum(particles.m[order]) - 0.5 * particles.m[order]
            grid = np.linspace(0.0, R * (1 - 1e-6), 4001)
            prof = ref.profile(grid)
            T = np.interp(m_in, prof["m"], prof["T"])
            particles.u = c_v * np.maximum(T, 1e-6 * float(prof["T"][0]))
            return rec
        if candidate == "none":
            return original(particles, rates, laws, physics, c_v, warm)
        if candidate == "k-ode-rho":
            rho_ode = ref.profile(radii(particles))["rho"]
            base = type(laws).conductivity
            laws.conductivity = lambda T, rho: base(laws, T, rho_ode)
            laws.conductivity_dT = lambda T, rho: (3.0 - laws.b) * base(laws, T, rho_ode) / T
            try:
                return original(particles, rates, laws, physics, c_v, warm)
            finally:
                del laws.conductivity, laws.conductivity_dT
        if candidate == "layer-ode-T" or candidate.startswith("pin-outside:"):
            rec = original(particles, rates, laws, physics, c_v, warm)
            mask = laws.surface_mask
            if candidate.startswith("pin-outside:"):
                mask = radii(particles) > float(candidate.split(":")[1]) * R
            T_ode = ref.profile(radii(particles))["T"]
            T0 = particles.u / c_v
            T0[mask] = T_ode[mask]
            C = 1e6 * float(np.max(laws.generation(rates.rho, T0) * rates.rho / T0))
            pin = mask * C
            frozen = ThermalLaws(laws.conductivity, laws.conductivity_dT, laws.generation,
                                 laws.generation_dT, lambda T: pin * (T - T0),
                                 lambda T: pin)
            pairs = frozen_neighbours(particles.x, rates.h, kernel=physics.kernel)
            eq = thermal_equilibrium(particles.x, particles.m, rates.rho, rates.h, T0, c_v,
                                     frozen, dt0=rec["dt_last"] / 16, neighbours=pairs,
                                     max_steps=400)
            particles.u = c_v * eq.T
            return rec
        raise SystemExit(f"unknown candidate {candidate!r}")

    hydro_star._thermal_solve = wrapped
    start = time.perf_counter()
    try:
        sol, cap = relaxed_star(n, opts)
    finally:
        hydro_star._thermal_solve = original
    wall = time.perf_counter() - start
    meta = sol.meta
    r = np.asarray(sol.x)
    ode = ref.profile(r)
    T, rho = np.asarray(sol.fields["T"]), np.asarray(sol.fields["rho"])
    laws = cap["laws"]
    print(f"n={n} {candidate} {opts}: {meta['steps']} steps, t = {meta['time']:.2f}, "
          f"{len(meta['thermal_solves'])} solves, wall {wall:.0f} s; R_sph/R "
          f"{meta['radius'] / R:.3f}, int eps dm / L_ODE {meta['generation'] / ref.luminosity:.3f}, "
          f"L / L_ODE {meta['luminosity'] / ref.luminosity:.3f}, within_5pct T "
          f"{meta['within_5pct']['T']:.2f} rho {meta['within_5pct']['rho']:.2f}, l2_inner T "
          f"{100 * meta['l2_inner']['T']:.2f} % rho {100 * meta['l2_inner']['rho']:.2f} %")
    print("  T/T_ODE - 1 %    ", signed(r, T / ode["T"] - 1, R))
    print("  rho/rho_ODE - 1 %", signed(r, rho / ode["rho"] - 1, R))
    m_in = np.cumsum(np.asarray(sol.fields["m"]))   # the Solution's radii are sorted
    edges = np.array([0.1, 0.2, 0.3, 0.4, 0.5]) * R
    k = np.searchsorted(r, edges)
    print("  m(<r)/m_ODE(r) - 1 % at r/R = 0.1 0.2 0.3 0.4 0.5:",
          " ".join(f"{100 * (m_in[i - 1] / float(ref.profile([e])['m'][0]) - 1):5.1f}"
                   for i, e in zip(k, edges)))


if __name__ == "__main__":
    main(sys.argv[1:])
