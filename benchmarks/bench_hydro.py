"""Per-step cost of the moving-particle SPH (neighbour search + density, pressure forces,
gravity) and the tree's accuracy against the direct sum by opening angle.

    python benchmarks/bench_hydro.py [--n 1000 2000 4000] [--repeat 3] [--json OUT]
    python benchmarks/bench_hydro.py --star N [--option key=value ...]
    python benchmarks/bench_hydro.py --evaluate N [--repeat 5]

Default: particles of an n = 1.5 polytrope (G = M = R = 1) on a stretched glass, equal masses
(``harness.polytrope_particles``); per N the best of ``--repeat`` calls after a warm-up call
(numba compilation excluded) of the smoothing, the pair forces, the tree and direct gravity
(direct up to N = 20000) and one KDK step; then, at the first N, the tree's error against the
direct sum per opening angle theta (acceleration error over the rms acceleration, potential
error over max |phi|).

``--star N``: relax the ``sph-star`` scene with about N particles (the default options, or
those given) and tabulate the relaxation's phases (smoothing with the neighbour search,
pressure forces with the softening term, gravity, conduction, the surface vector and
detector, the thermal solves), summed over the run by
:data:`sphverify.sph.hydro.model.PHASE_SECONDS`. One relaxation, not repeated; one evaluation of
a 200-particle star comes first, untimed, so that the march's compilation is not in it.

``--evaluate N``: the cost of one right-hand side of that star: the scene's initial particles
and physics (as its adapter builds them), one warm-up evaluation, then ``--repeat``
evaluations of the same state, each phase's wall seconds per evaluation (the mean): what one
step of the relaxation pays, twice per KDK step less the shared half-kick.
"""

import time

import numpy as np
from harness import (Benchmark, best, polytrope_particles, star_start,   # benchmarks/harness.py
                     warm_star)

from sphverify.sph.hydro import Physics, SelfGravity, adapt_smoothing, direct_gravity, tree_gravity
from sphverify.sph.hydro.forces import pair_forces
from sphverify.sph.hydro.integrate import kdk_step
from sphverify.sph.hydro.model import evaluate

FORMATS = {k: ".4f" for k in ("smoothing s", "forces s", "tree s", "direct s", "step s")}
FORMATS.update({"pairs/N": ".1f", "theta": ".2f", "rms": ".2e", "max": ".2e", "phi max": ".2e",
                "s": ".4f", "share": ".1%"})


def steps(bench, sizes, repeat):
    for n in sizes:
        p = polytrope_particles(n)
        sol = adapt_smoothing(p.x, p.m, p.h)
        P = (2.0 / 3.0) * sol.rho * p.u
        c = np.sqrt(5.0 / 3.0 * P / sol.rho)
        physics = Physics(gravity=SelfGravity(theta=0.5))
        rates = evaluate(p, physics)
        bench.row(part="step", N=len(p.x), **{
            "pairs/N": len(sol.indices) / len(p.x),
            "smoothing s": best(lambda: adapt_smoothing(p.x, p.m, sol.h), repeat),
            "forces s": best(lambda: pair_forces(p.x, p.v, p.m, P, c, sol), repeat),
            "tree s": best(lambda: tree_gravity(p.x, p.m, sol.h, theta=0.5), repeat),
            "direct s": (best(lambda: direct_gravity(p.x, p.m, sol.h), repeat) if n <= 20000
                         else None),
            "step s": best(lambda: kdk_step(p, rates, physics, 1e-5), repeat)})
    p = polytrope_particles(sizes[0])
    sol = adapt_smoothing(p.x, p.m, p.h)
    a, phi = direct_gravity(p.x, p.m, sol.h)
    scale = np.sqrt(np.mean(np.sum(a * a, axis=1)))
    for theta in (0.3, 0.4, 0.5, 0.6, 0.7, 0.9):
        at, pt = tree_gravity(p.x, p.m, sol.h, theta=theta)
        err = np.linalg.norm(at - a, axis=1) / scale
        bench.row(part="tree vs direct", N=len(p.x), theta=theta,
                  rms=np.sqrt(np.mean(err**2)), max=err.max(),
                  **{"phi max": np.abs(pt - phi).max() / np.abs(phi).max(),
                     "tree s": best(lambda: tree_gravity(p.x, p.m, sol.h, theta=theta), repeat)})


def star(bench, n, options):
    from sphverify.methods import solve
    from sphverify.catalogue import make_scene
    from sphverify.sph.hydro.model import PHASE_SECONDS

    warm_star(200, options)  # warm-up: compilation of the march's kernels
    PHASE_SECONDS.clear()
    t0, cpu = time.perf_counter(), time.process_time()
    s = solve(make_scene("sph-star"), "sph", n, options)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu
    m = s.meta
    solves = m["thermal_solves"]
    phases = dict(PHASE_SECONDS)
    phases["thermal solves"] = sum(r["wall_s"] for r in solves)
    bench.note(particles=m["particles"], options=options, wall_s=wall, cpu_s=cpu,
               steps=m["steps"], time=m["time"], thermal_solves=len(solves),
               balance=m["luminosity"] / m["generation"] - 1, K_over_Omega=m["K"] / abs(m["Omega"]),
               virial=m["virial"], R_sph_over_R_ode=m["radius"] / m["radius_ode"],
               thermal_path=f"{m['thermal']}: {m['thermal_path']}")
    for name, sec in sorted(phases.items(), key=lambda item: -item[1]):
        bench.row(phase=name, s=sec, share=sec / wall)


def star_evaluations(bench, n, repeat):
    from sphverify.sph.hydro.model import PHASE_SECONDS

    p, physics = star_start(n, {"thermal": "explicit"})
    evaluate(p, physics)  # warm-up: compilation, h from the initial guess
    h = p.h.copy()
    PHASE_SECONDS.clear()
    t0 = time.perf_counter()
    for _ in range(repeat):
        p.h = h.copy()
        evaluate(p, physics)
    wall = (time.perf_counter() - t0) / repeat
    bench.note(particles=len(p.x), evaluation_s=wall, evaluations=repeat)
    for name, sec in sorted(PHASE_SECONDS.items(), key=lambda item: -item[1]):
        bench.row(phase=name, s=sec / repeat, share=sec / repeat / wall)


def option(text):
    """``key=value`` of the star's options, the value of the option's type."""
    from sphverify.methods.star import STAR_OPTIONS

    key, _, value = text.partition("=")
    if key not in STAR_OPTIONS:
        raise ValueError(f"unknown star option {key!r}")
    kind = type(STAR_OPTIONS[key])
    return key, (value.lower() in ("1", "true", "yes") if kind is bool else kind(value))


def main(argv=None):
    bench = Benchmark(__file__, __doc__, repeat=3, formats=FORMATS)
    mode = bench.parser.add_mutually_exclusive_group()
    mode.add_argument("--star", type=int, metavar="N", help="relax the sph-star scene, by phase")
    mode.add_argument("--evaluate", type=int, metavar="N",
                      help="one right-hand side of the star's initial state, by phase")
    bench.parser.add_argument("--n", type=int, nargs="+", default=[1000, 2000, 4000],
                              help="polytrope particles (default 1000 2000 4000)")
    bench.parser.add_argument("--option", type=option, action="append", default=[],
                              metavar="KEY=VALUE", help="a star option (with --star)")
    args = bench.parse(argv)
    if args.star is not None:
        star(bench, args.star, dict(args.option))
    elif args.evaluate is not None:
        star_evaluations(bench, args.evaluate, args.repeat)
    else:
        steps(bench, args.n, args.repeat)
    bench.finish()


if __name__ == "__main__":
    main()
