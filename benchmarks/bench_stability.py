"""Stability figures that take too long for the tests: the adjoint double summation (Biriukov
& Price 2019) against the first double summation and Brookshaw's operator, and RKL2
super-time-stepping (Meyer, Balsara & Aslam 2014) against Euler and Heun.

Sections (``--only`` picks some):

- ``adjoint``: on periodic sets (cubic, h = 1.5 spacings), each operator's eigen-limit of
  modified Euler (dt kappa/spacing^2), its limit measured by bisection (300 steps), and
  max Re(lambda)/|lambda| (> 1e-10: the operator grows, limit 0).
- ``bar``: bar-steady's L2 error and fitted order over N for the three operators on uniform,
  frac and jittered particles (marched to t = 1.5 with Heun at half Gershgorin's step; the
  steady solve for Brookshaw). About 20 minutes to N = 200 on one thread.
- ``rkl2-limits``: RKL2's eigen-limit over forward Euler's against the formula
  (s^2 + s - 2)/4, and the measured limit over the eigen-limit.
- ``implicit``: slab-radiative (SPH) with Heun at its largest stable step (the sharp limit
  of the Jacobian at T0, ``RadiatingBody.sharp_step``) against TR-BDF2 with 2, 4, 8, ...
  fixed steps until its time error (against Heun at 1/20 of Gershgorin's step) is no larger
  than Heun's: steps (and Heun's rate evaluations), wall time.
- ``rkl2-cost``: slab-robin (SPH, fixed particles) with Euler, Heun (cfl 0.4 of their
  Gershgorin step) and RKL2 (the same fraction of its own): steps, rate evaluations, wall
  time, the time error (L2 against Heun at 1/16 of the step on the same particles, relative)
  and the error against the eigen-series.

Timings are wall times of one run on whatever the machine is doing; the load average is
printed. Run on one thread for reproducible figures:

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/bench_stability.py [--only ...]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from sphverify.methods import solve
from sphverify.scene import make_scene
from sphverify.stability import (eigen_limit, measured_limit, operator_matrix, particle_set,
                                 spectrum, spectrum_limit)
from sphverify.verify import errors_against, fit_order

SECTIONS = ("adjoint", "bar", "rkl2-limits", "rkl2-cost", "implicit")
OPERATORS = ("brookshaw", "double-sum", "double-adjoint")


def adjoint(steps=300):
    print("## operators on periodic sets (cubic, h = 1.5): eigen / measured limit (Heun), "
          "max Re(lambda)/|lambda|")
    cases = [("cubic", "lattice", 1, 64), ("cubic", "jitter", 1, 64), ("cubic", "frac", 1, 64),
             ("gaussian", "jitter", 1, 64), ("gaussian", "frac", 1, 64),
             ("cubic", "jitter", 2, 16), ("cubic", "jitter", 3, 8), ("cubic", "glass", 3, 8)]
    for kernel, placement, dim, n in cases:
        pset = particle_set(placement, n, dim)
        cells = []
        limits = {}
        for op in OPERATORS:
            A, m = operator_matrix(pset, kernel=kernel, operator=op)
            eig = spectrum(A, m, symmetric=op != "double-sum", dense=True)
            limits[op] = spectrum_limit(eig, "modified-euler")
            meas = measured_limit(A, m, "modified-euler", steps=steps, rtol=1e-3)
            cells.append(f"{op} {limits[op]:.4f}/{meas:.4f} {eig.real.max() / abs(eig).max():+.1e}")
        ratio = limits["double-adjoint"] / limits["brookshaw"]
        print(f"{kernel:8s} {placement:7s} {dim}D N={pset.n:4d} | " + " | ".join(cells)
              + f" | adjoint/Brookshaw {ratio:.2f}")


def bar(ns=(25, 50, 100, 200)):
    print("## bar-steady L2 error over N (order by least squares)")
    scene = make_scene("bar-steady")
    for placement in ("uniform", "frac", "jitter"):
        for op in OPERATORS:
            options = {"operator": op, "placement": placement}
            start = time.perf_counter()
            errors, meta = [], {}
            for n in ns:
                run = solve(scene, "sph", n, options)
                errors.append(errors_against(run, exact=scene.exact)["l2"])
                meta = run.meta
            order = fit_order(list(ns), errors).order
            print(f"{placement:7s} {op:14s} " + " ".join(f"{e:.2e}" for e in errors)
                  + f"  order {order:+.2f}  max Re(lambda) at N={ns[-1]}: "
                  f"{meta.get('max_real_eigenvalue', float('nan')):+.2e}"
                  f"  ({time.perf_counter() - start:.0f} s)")


def rkl2_limits(stages=(4, 10, 11, 20), steps=300):
    print("## RKL2: eigen-limit / Euler's against (s^2 + s - 2)/4, measured / eigen")
    for placement, dim, n in (("frac", 1, 64), ("jitter", 2, 16), ("glass", 3, 8)):
        A, m = operator_matrix(particle_set(placement, n, dim))
        euler = eigen_limit(A, m, "euler", symmetric=True)
        for s in stages:
            eigen = eigen_limit(A, m, "rkl2", symmetric=True, stages=s)
            measured = measured_limit(A, m, "rkl2", steps=steps, rtol=1e-3, stages=s)
            print(f"{placement:7s} {dim}D s={s:2d}: eigen {eigen:9.4f} = {eigen / euler:7.3f} "
                  f"Euler (formula {(s * s + s - 2) / 4:7.3f}), measured/eigen "
                  f"{measured / eigen:.4f}")


def rkl2_cost(ns=(64, 128), stages=(4, 10, 20)):
    print("## slab-robin, SPH: Euler / Heun / RKL2 at cfl 0.4 of their own Gershgorin step")
    scene = make_scene("slab-robin")
    for n in ns:
        reference = solve(scene, "sph", n, {"integrator": "modified-euler", "cfl": 0.025})
        ref = reference.fields["T"]
        runs = [("euler", {}), ("modified-euler", {})] + [("rkl2", {"stages": s}) for s in stages]
        for integrator, extra in runs:
            solve(scene, "sph", 8, {"integrator": integrator, **extra})  # compile outside
            start = time.perf_counter()
            run = solve(scene, "sph", n, {"integrator": integrator, **extra})
            wall = time.perf_counter() - start
            per_step = extra.get("stages", 2 if integrator == "modified-euler" else 1)
            time_error = float(np.linalg.norm(run.fields["T"] - ref) / np.linalg.norm(ref))
            space = errors_against(run, exact=scene.exact)["l2"]
            label = integrator + (f" s={extra['stages']}" if extra else "")
            print(f"N={n:4d} {label:15s} steps {run.cost.steps:6d} evaluations "
                  f"{run.cost.steps * per_step:6d} wall {wall:7.3f} s  time error "
                  f"{time_error:.2e}  L2 vs exact {space:.4e}")


def implicit(ns=(32, 64)):
    from sphverify.report.stability import implicit_rows
    print("## slab-radiative, SPH: Heun at its sharp limit against TR-BDF2 at equal time error")
    for row in implicit_rows(ns, max_steps=4096):
        n = row["n"]
        print(f"N={n:3d} Heun cfl {row['cfl']:.3f}: steps {row['explicit_steps']:6d} "
              f"evaluations {2 * row['explicit_steps']:6d} wall {row['explicit_wall_s']:.3f} s "
              f"time error {row['explicit_error']:.2e}")
        for run in row["implicit"]:
            print(f"N={n:3d} TR-BDF2 steps {run['steps']:5d} wall {run['wall_s']:.3f} s "
                  f"time error {run['error']:.2e}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    parser.add_argument("--bar-n", type=int, nargs="+", default=[25, 50, 100, 200])
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()}")
    start = time.perf_counter()
    for name in args.only:
        if name == "bar":
            bar(tuple(args.bar_n))
        else:
            {"adjoint": adjoint, "rkl2-limits": rkl2_limits, "rkl2-cost": rkl2_cost,
             "implicit": implicit}[name]()
        print()
    print(f"load average after: {os.getloadavg()}; {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
