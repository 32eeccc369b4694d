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
estimator); per 0.05 R bin out to R, the particle count, the median h (h = eta
(m/rho)^(1/3)) and, for T and rho, the median error, the ODE's scale length |f/f'| at the
bin's centre and h over it (the envelope's resolution: docs/hydro.md, "Variable masses at
3544 particles").

``--softening S`` is the SPH option ``softening`` (the gravity's softening length S h instead
of h, in the sum, the tree and the softening's grad-h term), the same as ``"softening": S``
in the JSON: the measurement of the softening's share of the deficit.
``--json PATH`` writes the run's record (the report's stored form).
"""

import json
import sys
import time

import numpy as np
from _timing import percent_row, star_run_line   # benchmarks/_timing.py (the script's directory)

from sphverify.methods import solve
from sphverify.methods.star import STAR_OPTIONS
from sphverify.report.star import figures_of_merit
from sphverify.scene import make_scene
from sphverify.sweep import record_of


BIN = 0.05


def scale_length(ref, field, r, dr=1e-4):
    """|f / f'| of the ODE star's ``field`` at radii ``r`` (central difference of width
    ``2 dr`` R): the length over which T or rho changes by its own size, which h has to
    resolve where both fall to zero at R."""
    R = ref.radius
    up, down = ref.profile(r + dr * R)[field], ref.profile(r - dr * R)[field]
    return np.abs(ref.profile(r)[field] * 2.0 * dr * R / (up - down))


def envelope_rows(r, m, rho, medians, ref, eta, bins=20):
    """Print per 0.05 R bin out to R: the particles, the median h = eta (m/rho)^(1/3), and
    for T and rho the median error, the ODE's |f/f'| at the bin's centre and h over it."""
    R = ref.radius
    h = eta * (np.asarray(m) / np.asarray(rho))**(1.0 / 3.0)
    centres = (np.arange(bins) + 0.5) * BIN * R
    which = np.floor(np.asarray(r) / (BIN * R)).astype(int)
    h_bin = np.array([np.median(h[which == k]) if np.any(which == k) else np.nan
                      for k in range(bins)])
    print("  per 0.05 R bin to R: particles " + " ".join(
        f"{np.count_nonzero(which == k)}" for k in range(bins)))
    print("  median h/R x100 " + percent_row(h_bin / R))
    for f in ("T", "rho"):
        print(f"  {f:>3}: median % per bin to R " + percent_row(medians[f][:bins]))
        L = scale_length(ref, f, centres)
        print(f"  {f:>3}: ODE |f/f'|/R x100 " + percent_row(L / R)
              + "; h/|f/f'| " + " ".join(f"{v:5.2f}" for v in h_bin / L))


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
    # the balance at the stop: L / int eps dm - 1, the history's last entry (the same bits)
    print(star_run_line(n, meta, R, options, time.perf_counter() - start,
                        time.process_time() - cpu, label=f", softening {factor:g} h"))
    record = json.loads(json.dumps(record_of(sol, scene), default=float))
    merit = figures_of_merit(record, ref)
    for f in ("T", "rho"):
        print(f"  {f:>3}: within_5pct {meta['within_5pct'][f]:.2f}, band "
              f"{merit[f]['band']}, l2_inner {meta['l2_inner'][f]:.4f}; median % per bin "
              + percent_row(meta["profile_median"][f][:12]))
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
          + percent_row(mp / ref.profile(radii)["m"] - 1.0))
    envelope_rows(r, sol.fields["m"], sol.fields["rho"], meta["profile_median"], ref,
                  options.get("eta", STAR_OPTIONS["eta"]))
    if "--json" in argv:
        with open(argv[argv.index("--json") + 1], "w") as out:
            json.dump(record, out)


if __name__ == "__main__":
    main(sys.argv[1:])
