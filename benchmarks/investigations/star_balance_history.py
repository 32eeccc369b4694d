"""The balanced SPH star over its thermal solves: what the coupled hydro-thermal relaxation
does between the pauses (docs/notes/star-balance.md, docs/notes/star-thermal-paths.md).

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_balance_history N ['{"thermal": "split", "eta": 1.0}']

Relaxes one star with the SPH options given as JSON (default: the scene's defaults) and prints,
at every thermal solve (a pause where the criteria failed, on the state the march reached,
before T is reset): the time, K/|Omega|, the balance L/int eps dm - 1, the outermost particle
R_sph and the 90 % mass radius (units of the ODE radius), the radiating particles (count and
median radius), the enclosed mass at 0.3 R_ode against the ODE's, the luminosity per unit
radiating area L/(4 pi R_rad^2) against the ODE's sigma T_eff^4 = L_ODE/(4 pi R_ODE^2) with
R_rad the radiating particles' median radius, the solve's wall, pseudo-steps and Newton
iterations, the change of L and of int eps dm over the march since the last solve
(relative to the last solve's L = int eps dm), and the radiating particles' median T after
the solve over T_eff, sigma T_eff^4 = L/(4 pi R_rad^2) (above 1: the surface term radiates
less per unit area than a photosphere at the particles' T). Then the run's wall, steps, solves and final balance.
"""

import importlib
import json
import sys
import time

import numpy as np
from benchmarks.harness import patched, star_run_line

import sphverify.sph.hydro.star as st   # where relax_star calls _thermal_solve
from sphverify.methods import solve
from sphverify.catalogue import make_scene


def main(argv):
    n = int(argv[0])
    options = json.loads(argv[1]) if len(argv) > 1 else {}
    scene = make_scene("sph-star")
    ref = scene.exact
    R, L_ode = ref.radius, ref.luminosity
    m03 = float(ref.profile([0.3 * R])["m"][0])
    flux_ode = L_ode / (4.0 * np.pi * R**2)
    original = st._thermal_solve
    print(f"{'solve':>5} {'t':>6} {'K/|Om|':>8} {'balance':>8} {'R_sph':>6} {'R_90':>6} "
          f"{'nrad':>5} {'r_rad':>6} {'m03/ode':>7} {'L/L_ode':>7} {'flux/ode':>8} "
          f"{'wall':>5} {'ps':>3} {'nw':>3} {'dL/L':>7} {'dG/G':>7} {'T/Teff':>6}")
    last = {}
    count = [0]

    def traced(particles, rates, laws, physics, c_v, **kw):
        record = original(particles, rates, laws, physics, c_v, **kw)
        count[0] += 1
        x, m = particles.x, particles.m
        centre = np.sum(m[:, None] * x, axis=0) / m.sum()
        r = np.linalg.norm(x - centre, axis=1)
        order = np.argsort(r)
        enclosed = np.cumsum(m[order])
        r90 = r[order][np.searchsorted(enclosed, 0.9 * m.sum())]
        inside = float(np.sum(m[r < 0.3 * R]))
        mask = laws.surface_mask
        r_rad = float(np.median(r[mask])) if mask is not None and mask.any() else float("nan")
        K = 0.5 * float(np.sum(m * np.sum(particles.v**2, axis=1)))
        Omega = 0.5 * float(np.sum(m * rates.potential))
        L = laws.luminosity
        # the radiating particles' median T (the solved one) against the photospheric T_eff
        # of a sphere of their median radius radiating the solved L: sigma T_eff^4 = L / (4 pi r_rad^2)
        T_solved = particles.u / c_v
        t_rad = float(np.median(T_solved[mask])) if mask is not None and mask.any() \
            else float("nan")
        t_eff = (record["generation_after"] / (4.0 * np.pi * r_rad**2 * laws.sigma)) ** 0.25
        print(f"{count[0]:>5} {t_now[0]:>6.2f} {K / abs(Omega):>8.1e} "
              f"{record['balance_before']:>+8.4f} {r.max() / R:>6.3f} {r90 / R:>6.3f} "
              f"{int(mask.sum()) if mask is not None else 0:>5} {r_rad / R:>6.3f} "
              f"{inside / m03:>7.3f} {L / L_ode:>7.3f} "
              f"{L / (4 * np.pi * r_rad**2) / flux_ode:>8.3f} {record['wall_s']:>5.2f} "
              f"{record['pseudo_steps']:>3} {record['newton_iterations']:>3} "
              f"{record['luminosity_before'] / last.get('G', np.nan) - 1:>+7.4f} "
              f"{record['generation_before'] / last.get('G', np.nan) - 1:>+7.4f} "
              f"{t_rad / t_eff:>6.2f}", flush=True)
        last["G"] = record["generation_after"]   # = L after the solve, to 1e-8
        return record

    # the time of the pause: the relaxation's history is not reachable from the hook, so
    # the KDK step is wrapped to sum its steps
    rl = importlib.import_module("sphverify.sph.hydro.relax")
    t_now = [0.0]
    step = rl.kdk_step

    def timed(p, rates, physics, dt):
        t_now[0] += dt
        return step(p, rates, physics, dt)

    start, cpu = time.perf_counter(), time.process_time()
    with patched(rl, kdk_step=timed), patched(st, _thermal_solve=traced):
        sol = solve(scene, "sph", n, options)
    meta = sol.meta
    print(star_run_line(n, meta, R, options, time.perf_counter() - start,
                        time.process_time() - cpu))


if __name__ == "__main__":
    main(sys.argv[1:])
