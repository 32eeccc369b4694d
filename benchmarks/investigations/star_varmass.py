"""The variable-mass SPH star against the ODE star at the particle counts its envelope needs
(docs/notes/star-masses.md, "Beyond
3544 particles").

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_varmass N ['{"mass_knee": 0.1, ...}'] [--steps S] \\
        [--save PATH.npz]

Relaxes one star on the hydrostatic path at the ODE's temperature: ``thermal = explicit``
with the thermal terms slowed 10^6 times (``thermal_speedup`` 1e-6: the same hydrostatic
equilibrium, T changed by adiabatic and viscous work only) and ``balance_tolerance``
0.999999 (the hydro criteria only: the envelope's particles reach near the ODE's edge, where
T_ODE falls to zero, and cool as they expand, so L is about 2e-3 of the generation), eta
1.0, softening 0.5 h, ``masses = variable``, ``mass_knee`` 0.1, ``mass_floor`` 1e-3; the
JSON updates these options. Why 1e-6 and not the 0.01 of the 3544-particle
runs: with ``mass_floor`` 1e-3 the envelope's light particles reach densities where the
Kramers diffusivity (k/(rho c_v), k ~ T^6.5/rho^2) is largest, and at 0.01 the explicit
diffusion limit pulled the step of the 20000-particle star to ~1e-4 by step 391
(docs/notes/star-masses.md, "Beyond
3544 particles"). ``thermal = split`` with a
tolerance near 1 is not the same run: below ``t_min`` the criteria fail at every pause, so
each pause solves for the thermal equilibrium.

``--steps S`` is a sizing run: the budget ``max_steps`` S, and at the budget's
``StarNotRelaxed`` it prints the wall and CPU per step, the time reached and the last steps'
dt, so that the steps to t = 2.5 (the stop is tested from there on) and the wall of a full
run can be estimated. A finished run prints the figures of ``benchmarks/investigations/star_relaxed.py``
that issue 9's target is judged on: ``within_5pct``, the per 0.05 R bin medians of |T/T_ode
- 1| and |rho/rho_ode - 1|, the particles and median h per bin, h over the ODE's scale
lengths |f/f'|, and 0.1 (h/L_rho)^2, the envelope's smoothing error law measured at 3544
particles (docs/notes/star-masses.md, "3544 particles").
"""

import json
import sys
import time

import numpy as np
from benchmarks.harness import binned_h, scale_length

from sphverify.methods import solve
from sphverify.methods.star import StarNotRelaxed
from sphverify.catalogue import make_scene

BIN = 0.05
#: the hydro criteria are stated (K/|Omega| < 1e-4, virial < 1 %: the recorded runs'), not
#: left to the scene, whose defaults became the balanced star's stricter 1e-6 and 1e-3
OPTIONS = {"masses": "variable", "thermal": "explicit", "thermal_speedup": 1e-6,
           "balance_tolerance": 0.999999, "eta": 1.0, "softening": 0.5,
           "mass_knee": 0.1, "mass_floor": 1e-3, "kinetic_fraction": 1e-4,
           "virial_tolerance": 0.01}


def bin_rows(r, m, rho, medians, ref, eta, bins=20):
    """Per 0.05 R bin out to R: particles, median h/R, and for T and rho the median error,
    h/|f/f'| at the bin's centre; for rho also the law 0.1 (h/L_rho)^2."""
    R = ref.radius
    centres, which, h_bin = binned_h(r, m, rho, eta, R, BIN, bins)
    print("  r/R (bin start)  " + " ".join(f"{BIN * k:5.2f}" for k in range(bins)))
    print("  particles        " + " ".join(f"{np.count_nonzero(which == k):5d}"
                                           for k in range(bins)))
    print("  h/R, %           " + " ".join(f"{100 * v:5.1f}" for v in h_bin / R))
    for f in ("T", "rho"):
        L = scale_length(ref, f, centres)
        print(f"  {f:>3} error, %     " + " ".join(f"{100 * v:5.1f}" for v in medians[f][:bins]))
        print(f"  h/L_{f:<3}         " + " ".join(f"{v:5.2f}" for v in h_bin / L))
        if f == "rho":
            print("  0.1 (h/L_rho)^2 %" + " ".join(f"{10 * v**2:5.1f}" for v in h_bin / L))


def signed_rows(r, fields, ref, bins=20):
    """Per 0.05 R bin the median of f/f_ODE - 1 with its sign (high or low), for T and rho,
    (the median |f/f_ODE - 1| does not say which)."""
    R = ref.radius
    ode = ref.profile(r)
    which = np.floor(r / (BIN * R)).astype(int)
    for f in ("T", "rho"):
        rel = np.asarray(fields[f]) / ode[f] - 1.0
        print(f"  {f:>3} signed, %    " + " ".join(
            f"{100 * np.median(rel[which == k]):+5.1f}" if np.any(which == k) else "  nan"
            for k in range(bins)))


def main(argv):
    n = int(argv[0])
    options = dict(OPTIONS)
    if len(argv) > 1 and argv[1].startswith("{"):
        options.update(json.loads(argv[1]))
    if "--steps" in argv:
        options["max_steps"] = int(argv[argv.index("--steps") + 1])
    scene = make_scene("sph-star")
    ref = scene.exact
    R = ref.radius
    start, cpu = time.perf_counter(), time.process_time()
    try:
        sol = solve(scene, "sph", n, options)
    except StarNotRelaxed as err:
        wall, used = time.perf_counter() - start, time.process_time() - cpu
        hist = err.history
        steps = len(hist.get("dt", []))
        t = hist["t"][-1] if hist.get("t") else float("nan")
        dt = np.asarray(hist.get("dt", [np.nan]))
        print(f"n = {n}, options {options}: not relaxed after {steps} steps, t = {t:.3f}; "
              f"wall {wall:.1f} s, CPU {used:.1f} s (setup and compilation included), "
              f"{wall / max(steps, 1):.3f} s wall per step; dt first {dt[0]:.2e}, median of "
              f"the last 20 {np.median(dt[-20:]):.2e}; K/|Omega| "
              f"{hist['K'][-1] / abs(hist['Omega'][-1]):.1e}; at the last dt t = 2.5 needs "
              f"{max(0.0, 2.5 - t) / np.median(dt[-20:]):.0f} more steps")
        print(f"  {err}")
        return
    wall, used = time.perf_counter() - start, time.process_time() - cpu
    meta = sol.meta
    dt = np.asarray(meta["history"]["dt"])
    print(f"n = {n}: {meta['particles']} particles, options {options}, gravity "
          f"{meta['gravity']}: {wall:.1f} s wall (CPU {used:.1f} s), {meta['steps']} steps "
          f"({wall / meta['steps']:.3f} s wall per step), t = {meta['time']:.2f}, dt median "
          f"{np.median(dt):.2e} (last 20: {np.median(dt[-20:]):.2e}), R_sph/R_ode "
          f"{meta['radius'] / R:.3f}, K/|Omega| {meta['K'] / abs(meta['Omega']):.1e}, virial "
          f"{meta['virial']:+.1e}, L/int eps dm - 1 "
          f"{meta['luminosity'] / meta['generation'] - 1.0:+.3e}, L_sph/L_ode "
          f"{meta['luminosity'] / meta['luminosity_ode']:.3f}")
    for f in ("T", "rho"):
        print(f"  {f:>3}: within_5pct {meta['within_5pct'][f]:.2f}, l2_inner "
              f"{meta['l2_inner'][f]:.4f}")
    m = np.asarray(sol.fields["m"])
    print(f"  masses: max/min {m.max() / m.min():.1f}, max {m.max():.3e}")
    bin_rows(np.asarray(sol.x), m, sol.fields["rho"], meta["profile_median"], ref,
             options["eta"])
    signed_rows(np.asarray(sol.x), sol.fields, ref)
    if "--save" in argv:   # the relaxed particles, for a later look at the profile
        np.savez(argv[argv.index("--save") + 1], r=sol.x, T=sol.fields["T"],
                 rho=sol.fields["rho"], m=m)


if __name__ == "__main__":
    main(sys.argv[1:])
