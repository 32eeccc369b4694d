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

Timings are wall times on whatever the machine is doing (rkl2-cost: the best of ``--repeat``
runs after a compiling run at N = 8; bar and implicit: one run, compilation included); the
load average is in the header and the record. Run on one thread for reproducible figures:

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/bench_stability.py \\
        [--only SECTION ...] [--bar-n 25 50] [--json OUT]
"""

from __future__ import annotations

import time

import numpy as np
from harness import Benchmark, best   # benchmarks/harness.py (the script's directory)

from sphverify.methods import solve
from sphverify.catalogue import make_scene
from sphverify.stability import (eigen_limit, measured_limit, operator_matrix, particle_set,
                                 spectrum, spectrum_limit)
from sphverify.verify import errors_against, fit_order

SECTIONS = ("adjoint", "bar", "rkl2-limits", "rkl2-cost", "implicit")
OPERATORS = ("brookshaw", "double-sum", "double-adjoint")


def adjoint(bench, steps=300):
    """Operators on periodic sets (cubic, h = 1.5): eigen / measured limit (Heun) and
    max Re(lambda)/|lambda| per operator."""
    cases = [("cubic", "lattice", 1, 64), ("cubic", "jitter", 1, 64), ("cubic", "frac", 1, 64),
             ("gaussian", "jitter", 1, 64), ("gaussian", "frac", 1, 64),
             ("cubic", "jitter", 2, 16), ("cubic", "jitter", 3, 8), ("cubic", "glass", 3, 8)]
    for kernel, placement, dim, n in cases:
        pset = particle_set(placement, n, dim)
        limits = {}
        for op in OPERATORS:
            A, m = operator_matrix(pset, kernel=kernel, operator=op)
            eig = spectrum(A, m, symmetric=op != "double-sum", dense=True)
            limits[op] = spectrum_limit(eig, "modified-euler")
            meas = measured_limit(A, m, "modified-euler", steps=steps, rtol=1e-3)
            bench.row(section="adjoint", kernel=kernel, placement=placement, dim=dim, N=pset.n,
                      operator=op, eigen=limits[op], measured=meas,
                      **{"max Re/|l|": eig.real.max() / abs(eig).max(),
                         "adjoint/Brookshaw": (limits[op] / limits["brookshaw"]
                                               if op == "double-adjoint" else None)})


def bar(bench, ns=(25, 50, 100, 200)):
    """bar-steady's L2 error over N (order by least squares)."""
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
            bench.row(section="bar", placement=placement, operator=op,
                      N=" ".join(str(n) for n in ns), l2=" ".join(f"{e:.2e}" for e in errors),
                      order=fit_order(list(ns), errors).order,
                      **{"max Re(l)": meta.get("max_real_eigenvalue", float("nan")),
                         "wall s": time.perf_counter() - start})


def rkl2_limits(bench, stages=(4, 10, 11, 20), steps=300):
    """RKL2: eigen-limit over Euler's against (s^2 + s - 2)/4; measured over eigen."""
    for placement, dim, n in (("frac", 1, 64), ("jitter", 2, 16), ("glass", 3, 8)):
        A, m = operator_matrix(particle_set(placement, n, dim))
        euler = eigen_limit(A, m, "euler", symmetric=True)
        for s in stages:
            eigen = eigen_limit(A, m, "rkl2", symmetric=True, stages=s)
            measured = measured_limit(A, m, "rkl2", steps=steps, rtol=1e-3, stages=s)
            bench.row(section="rkl2-limits", placement=placement, dim=dim, stages=s,
                      eigen=eigen, **{"eigen/Euler": eigen / euler,
                                      "formula": (s * s + s - 2) / 4,
                                      "measured/eigen": measured / eigen})


def rkl2_cost(bench, ns=(64, 128), stages=(4, 10, 20), repeat=1):
    """slab-robin, SPH: Euler / Heun / RKL2 at cfl 0.4 of their own Gershgorin step."""
    scene = make_scene("slab-robin")
    for n in ns:
        reference = solve(scene, "sph", n, {"integrator": "modified-euler", "cfl": 0.025})
        ref = reference.fields["T"]
        runs = [("euler", {}), ("modified-euler", {})] + [("rkl2", {"stages": s}) for s in stages]
        for integrator, extra in runs:
            options = {"integrator": integrator, **extra}
            solve(scene, "sph", 8, options)  # compile outside
            wall = best(lambda: solve(scene, "sph", n, options), repeat, warm=False)
            run = solve(scene, "sph", n, options)
            per_step = extra.get("stages", 2 if integrator == "modified-euler" else 1)
            bench.row(section="rkl2-cost", N=n,
                      integrator=integrator + (f" s={extra['stages']}" if extra else ""),
                      steps=run.cost.steps, evaluations=run.cost.steps * per_step,
                      **{"wall s": wall,
                         "time error": float(np.linalg.norm(run.fields["T"] - ref)
                                             / np.linalg.norm(ref)),
                         "l2": errors_against(run, exact=scene.exact)["l2"]})


def implicit(bench, ns=(32, 64)):
    """slab-radiative, SPH: Heun at its sharp limit against TR-BDF2 at equal time error."""
    from sphverify.report.stability import implicit_rows
    for row in implicit_rows(ns, max_steps=4096):
        n = row["n"]
        bench.row(section="implicit", N=n, integrator=f"Heun cfl {row['cfl']:.3f}",
                  steps=row["explicit_steps"], evaluations=2 * row["explicit_steps"],
                  **{"wall s": row["explicit_wall_s"], "time error": row["explicit_error"]})
        for run in row["implicit"]:
            bench.row(section="implicit", N=n, integrator="TR-BDF2", steps=run["steps"],
                      **{"wall s": run["wall_s"], "time error": run["error"]})


FORMATS = {"eigen": ".4f", "measured": ".4f", "max Re/|l|": "+.1e", "adjoint/Brookshaw": ".2f",
           "order": "+.2f", "max Re(l)": "+.2e", "wall s": ".3f", "eigen/Euler": ".3f",
           "formula": ".3f", "measured/eigen": ".4f", "time error": ".2e", "l2": ".4e"}


def main(argv=None):
    bench = Benchmark(__file__, __doc__, repeat=1, formats=FORMATS)
    bench.parser.add_argument("--only", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    bench.parser.add_argument("--bar-n", type=int, nargs="+", default=[25, 50, 100, 200])
    args = bench.parse(argv)
    for name in args.only:
        if name == "bar":
            bar(bench, tuple(args.bar_n))
        elif name == "rkl2-cost":
            rkl2_cost(bench, repeat=args.repeat)
        else:
            {"adjoint": adjoint, "rkl2-limits": rkl2_limits, "implicit": implicit}[name](bench)
    bench.finish()


if __name__ == "__main__":
    main()
