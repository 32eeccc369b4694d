"""The relaxed SPH star's centre against the ODE star: which term sets its deficit
(docs/hydro.md, "The SPH star"; the initial particles are in ``benchmarks/star_centre.py``).

    PYTHONPATH=. NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python benchmarks/star_relaxed.py N ['{"eta": 1.0, ...}'] [--softening S] [--json PATH]

Relaxes one star on the hydrostatic path (``thermal = explicit``, ``balance_tolerance =
0.99``, the report's criteria) with the SPH options given as JSON, and prints: wall time and
steps; ``within_5pct`` and ``l2_inner`` (the adapter's ``meta``) and the report's 5 % bands
(:func:`sphverify.report.star.figures_of_merit`); the median |relative error| of T and rho
per 0.05 R bin; over r < 0.15 R the mean of ln(T/T_ode) and ln(rho/rho_ode) and their ratio
(2/3 if the core changed adiabatically, :math:`T\\propto\\rho^{2/3}` at fixed entropy); the
particles' enclosed mass against the ODE's m(r) (the structure, apart from the density
estimator).

``--softening S`` is the SPH option ``softening`` (the gravity's softening length S h instead
of h, in the sum, the tree and the softening's grad-h term), the same as ``"softening": S``
in the JSON: the measurement of the softening's share of the deficit.
``--json PATH`` writes the run's record (the report's stored form).
"""

import json
import sys
import time

import numpy as np

from sphverify.methods import solve
from sphverify.report.star import figures_of_merit
from sphverify.scene import make_scene
from sphverify.sweep import record_of


def main(argv):
    n = int(argv[0])
    options = {"thermal": "explicit", "balance_tolerance": 0.99}
    if len(argv) > 1 and argv[1].startswith("{"):
        options.update(json.loads(argv[1]))
    if "--softening" in argv:
        options["softening"] = float(argv[argv.index("--softening") + 1])
    factor = options.get("softening", 1.0)
    scene = make_scene("sph-star")
    ref = scene.exact
    R = ref.radius
    start, cpu = time.perf_counter(), time.process_time()
    sol = solve(scene, "sph", n, options)
    meta = sol.meta
    print(f"n = {n}: {meta['particles']} particles, options {options}, softening {factor:g} h: "
          f"{time.perf_counter() - start:.1f} s wall (CPU {time.process_time() - cpu:.1f} s), "
          f"{meta['steps']} steps, t = {meta['time']:.2f}, "
          f"{len(meta['thermal_solves'])} thermal solves, R_sph/R_ode {meta['radius'] / R:.3f}, "
          f"balance {meta['history']['balance'][-1]:+.4f}, K/|Omega| "
          f"{meta['K'] / abs(meta['Omega']):.1e}, virial {meta['virial']:+.1e}, L_sph/L_ode "
          f"{meta['luminosity'] / meta['luminosity_ode']:.3f}, path {meta['thermal']}")
    record = json.loads(json.dumps(record_of(sol, scene), default=float))
    merit = figures_of_merit(record, ref)
    for f in ("T", "rho"):
        print(f"  {f:>3}: within_5pct {meta['within_5pct'][f]:.2f}, band "
              f"{merit[f]['band']}, l2_inner {meta['l2_inner'][f]:.4f}; median % per bin "
              + " ".join(f"{100 * v:5.1f}" for v in meta["profile_median"][f][:12]))
    print(f"  L2 of T over every particle {record['errors']['l2']:.4f}")
    r = np.asarray(sol.x)
    ode = ref.profile(r)
    core = r < 0.15 * R
    lt = float(np.mean(np.log(sol.fields["T"][core] / ode["T"][core])))
    lr = float(np.mean(np.log(sol.fields["rho"][core] / ode["rho"][core])))
    print(f"  r < 0.15 R: ln(T/T_ode) {lt:+.4f}, ln(rho/rho_ode) {lr:+.4f}, ratio {lt / lr:.3f}"
          " (adiabatic: 2/3)")
    radii = np.array([0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5]) * R
    enclosed = np.cumsum(sol.fields["m"])
    mp = np.array([enclosed[np.searchsorted(r, x) - 1] for x in radii])
    print("  enclosed mass / ODE m(r) - 1, % at r/R = 0.1 0.15 0.2 0.25 0.3 0.4 0.5: "
          + " ".join(f"{100 * v:5.1f}" for v in mp / ref.profile(radii)["m"] - 1.0))
    if "--json" in argv:
        with open(argv[argv.index("--json") + 1], "w") as out:
            json.dump(record, out)


if __name__ == "__main__":
    main(sys.argv[1:])
