"""The thermal equilibrium of the hydrostatic SPH star, frozen: where the balanced star's
luminosity deficit and hot envelope come from (docs/notes/star-balance.md).

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_frozen_balance N ['{"eta": 1.0}']

Relaxes one star on the hydrostatic path (the report's criteria), then replaces T by the
thermal equilibrium of the frozen particles (the scene's thermal solve,
:func:`sphverify.sph.hydro.star._thermal_solve`, L = int eps dm to 1e-8) and prints per 0.05 R
bin the median T/T_ODE - 1 before and after, int eps dm / L_ODE at both temperatures and where
the radiating particles lie.
"""
import json
import sys
import time

import numpy as np
import sphverify.methods.star as st
import sphverify.sph.hydro.star as hydro_star
from benchmarks.harness import relaxed_star
from sphverify.catalogue import make_scene


def main(argv):
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return
    n = int(argv[0])
    opts = {"thermal": "explicit", "balance_tolerance": 0.99}
    opts.update(json.loads(argv[1]) if len(argv) > 1 else {})
    scene = make_scene("sph-star"); ref = scene.exact; R = ref.radius
    # keep the relaxation's final particles (the Solution reduces them to radii)
    sol, cap = relaxed_star(n, opts)
    run, laws, physics, c_v = cap["run"], cap["laws"], cap["physics"], cap["c_v"]
    p, rates = run.particles, run.rates
    centre = np.sum(p.m[:, None] * p.x, axis=0) / p.m.sum(); r = np.linalg.norm(p.x - centre, axis=1)
    ode = ref.profile(r)
    def med(v):
        idx = np.floor(r / (0.05 * R)).astype(int)
        return " ".join(f"{100*np.median(v[idx == k]):6.1f}" if np.any(idx == k) else "   nan" for k in range(18))
    T0 = p.u / c_v
    print(f"n={n} {opts}: R_sph/R {r.max()/R:.3f}")
    print("  hydrostatic T/T_ode-1 %", med(T0 / ode["T"] - 1))
    t = time.perf_counter()
    rec = hydro_star._thermal_solve(p, rates, laws, physics, c_v)
    T1 = p.u / c_v
    gen = float(np.sum(p.m * laws.generation(rates.rho, T1)))
    print(f"  frozen thermal equilibrium ({time.perf_counter()-t:.1f} s, balance after {rec['balance_after']:.1e}): int eps dm / L_ode {gen / ref.luminosity:.3f}; at the hydrostatic T: {float(np.sum(p.m * laws.generation(rates.rho, T0)))/ref.luminosity:.3f}")
    print("  balanced T/T_ode-1 %   ", med(T1 / ode["T"] - 1))
    print("  balanced T/hydrost.-1 %", med(T1 / T0 - 1))
    frozen_mask = laws.surface_mask
    print(f"  radiating particles {int(np.count_nonzero(frozen_mask))}, their r/R median {np.median(r[frozen_mask])/R:.3f}, min {r[frozen_mask].min()/R:.3f}; R_sph/R {r.max()/R:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
