"""Does the balanced variable-mass star survive its thermal solves when they start from the
hydrostatic star instead of the stretched placement? (docs/notes/star-masses.md, "The
balanced variable-mass star", issue 26.)

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_hydro_first N

The adapter's relaxation is run twice on the same particles: first with no thermal laws
(the balanced path's march is adiabatic, so this is the hydrostatic star at the ODE's T),
stopped at K/|Omega| < 1e-4 and a virial residual below 0.01 (star_varmass.py's criteria),
then the scene's balanced path (``thermal = split``, every default) from there; ``masses =
variable``, knee 0.1, floor 1e-3. The progress bar shows K/|Omega|, the virial residual and
the balance through the second phase; a finished run prints the star's figures.
"""
import dataclasses
import json
import sys
import time

from benchmarks.harness import _with_relaxation


def main(argv):
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return
    n = int(argv[0])
    options = {"masses": "variable", "mass_knee": 0.1, "mass_floor": 1e-3, "progress": True}

    def hydro_first(original, particles, physics, laws, c_v, settings, t_dyn, implicit=None):
        start = time.perf_counter()
        hydro = dataclasses.replace(settings, kinetic_fraction=1e-4, virial_tolerance=1e-2)
        run, _ = original(particles, physics, None, c_v, hydro, t_dyn, implicit)
        print(f"\nhydrostatic phase: {time.perf_counter() - start:.0f} s, "
              f"{len(run.history['t'])} states", flush=True)
        return original(run.particles, physics, laws, c_v, settings, t_dyn, implicit)

    start = time.perf_counter()
    sol = _with_relaxation(hydro_first, n, options)
    m = sol.meta
    print(f"\nwall {time.perf_counter() - start:.0f} s; {m['steps']} steps, "
          f"{len(m['thermal_solves'])} solves, K/|Omega| {m['K'] / abs(m['Omega']):.2e}, "
          f"virial {m['virial']:+.1e}, L_sph/L_ode {m['luminosity'] / m['luminosity_ode']:.3f}, "
          f"R_sph/R_ode {m['radius'] / m['radius_ode']:.3f}, within_5pct {m['within_5pct']}")
    print("median |error| per bin:", json.dumps(m["profile_median"]))


if __name__ == "__main__":
    main(sys.argv[1:])
