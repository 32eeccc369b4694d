"""Per-step cost of the moving-particle SPH (neighbour search + density, pressure forces,
gravity) and the tree's accuracy against the direct sum by opening angle.

    PYTHONPATH=. python benchmarks/bench_hydro.py [N ...]
    PYTHONPATH=. python benchmarks/bench_hydro.py --star N [--option key=value ...]
    PYTHONPATH=. python benchmarks/bench_hydro.py --evaluate N [repeat]

``--star N``: relax the ``sph-star`` scene with about N particles (the default options, or
those given) and print the relaxation's wall time and its phases (smoothing with the
neighbour search, pressure forces with the softening term, gravity, conduction, the surface
vector and detector, the thermal solves), summed over the run by
:data:`sphverify.sph.hydro.model.PHASE_SECONDS`.

``--evaluate N``: the cost of one right-hand side of that star: the scene's initial particles
and physics (as its adapter builds them), one warm-up evaluation, then ``repeat`` (default 5)
evaluations of the same state, each phase's wall seconds per evaluation (the mean): what one
step of the relaxation pays, twice per KDK step less the shared half-kick.

Particles: an n = 1.5 polytrope (G = M = R = 1) on a stretched glass, equal masses. Each
figure is the best of ``REPEAT`` calls after a warm-up call (numba compilation excluded).
"""

import sys
import time

import numpy as np
from _timing import best, star_start   # benchmarks/_timing.py (the script's directory)

from sphverify.sph.hydro import Physics, SelfGravity, adapt_smoothing, direct_gravity, tree_gravity
from sphverify.sph.hydro.forces import pair_forces
from sphverify.sph.hydro.integrate import kdk_step
from sphverify.sph.hydro.model import evaluate

sys.path.insert(0, ".")
from tests.test_hydro_helpers import Polytrope, polytrope_particles  # noqa: E402

REPEAT = 3


def main(sizes):
    poly = Polytrope(1.5)
    print(f"{'N':>6} {'pairs/N':>7} {'smoothing s':>11} {'forces s':>9} {'tree s':>8} "
          f"{'direct s':>9} {'step s':>8}")
    for n in sizes:
        p = polytrope_particles(n, poly)
        sol = adapt_smoothing(p.x, p.m, p.h)
        P = (2.0 / 3.0) * sol.rho * p.u
        c = np.sqrt(5.0 / 3.0 * P / sol.rho)
        t_smooth = best(lambda: adapt_smoothing(p.x, p.m, sol.h), REPEAT)
        t_forces = best(lambda: pair_forces(p.x, p.v, p.m, P, c, sol), REPEAT)
        t_tree = best(lambda: tree_gravity(p.x, p.m, sol.h, theta=0.5), REPEAT)
        t_direct = (best(lambda: direct_gravity(p.x, p.m, sol.h), REPEAT) if n <= 20000
                    else float("nan"))
        physics = Physics(gravity=SelfGravity(theta=0.5))
        rates = evaluate(p, physics)
        t_step = best(lambda: kdk_step(p, rates, physics, 1e-5), REPEAT)
        print(f"{len(p.x):>6} {len(sol.indices) / len(p.x):>7.1f} {t_smooth:>11.4f} "
              f"{t_forces:>9.4f} {t_tree:>8.4f} {t_direct:>9.4f} {t_step:>8.4f}")
    p = polytrope_particles(sizes[0], poly)
    sol = adapt_smoothing(p.x, p.m, p.h)
    a, phi = direct_gravity(p.x, p.m, sol.h)
    scale = np.sqrt(np.mean(np.sum(a * a, axis=1)))
    print(f"\ntree vs direct at N = {len(p.x)} (acceleration error over the rms acceleration; "
          "potential error over max |phi|)")
    print(f"{'theta':>6} {'rms':>9} {'max':>9} {'phi max':>9} {'tree s':>8}")
    for theta in (0.3, 0.4, 0.5, 0.6, 0.7, 0.9):
        at, pt = tree_gravity(p.x, p.m, sol.h, theta=theta)
        err = np.linalg.norm(at - a, axis=1) / scale
        t = best(lambda: tree_gravity(p.x, p.m, sol.h, theta=theta), REPEAT)
        print(f"{theta:>6.2f} {np.sqrt(np.mean(err**2)):>9.2e} {err.max():>9.2e} "
              f"{np.abs(pt - phi).max() / np.abs(phi).max():>9.2e} {t:>8.4f}")


def star(n, options):
    from sphverify.methods import solve
    from sphverify.scene import make_scene
    from sphverify.sph.hydro.model import PHASE_SECONDS

    PHASE_SECONDS.clear()
    t0, cpu = time.perf_counter(), time.process_time()
    s = solve(make_scene("sph-star"), "sph", n, options)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu
    m = s.meta
    solves = m["thermal_solves"]
    phases = dict(PHASE_SECONDS)
    phases["thermal solves"] = sum(r["wall_s"] for r in solves)
    print(f"sph-star, {m['particles']} particles, options {options}: wall {wall:.1f} s (CPU {cpu:.1f} s), "
          f"{m['steps']} steps to t = {m['time']:.3f}, {len(solves)} thermal solves, balance "
          f"{m['luminosity'] / m['generation'] - 1:+.2e}, K/|Omega| {m['K'] / abs(m['Omega']):.1e}, "
          f"virial {m['virial']:+.1e}, R_sph/R_ode {m['radius'] / m['radius_ode']:.3f}")
    print(f"thermal path ({m['thermal']}): {m['thermal_path']}")
    print(f"{'phase':>18} {'s':>8} {'share':>6}")
    for name, sec in sorted(phases.items(), key=lambda item: -item[1]):
        print(f"{name:>18} {sec:>8.2f} {sec / wall:>6.1%}")


def star_evaluations(n, repeat=5):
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
    print(f"sph-star initial state, {len(p.x)} particles: one evaluation {wall:.4f} s "
          f"(mean of {repeat}, wall)")
    print(f"{'phase':>18} {'s':>8} {'share':>6}")
    for name, sec in sorted(PHASE_SECONDS.items(), key=lambda item: -item[1]):
        print(f"{name:>18} {sec / repeat:>8.4f} {sec / repeat / wall:>6.1%}")


if __name__ == "__main__":
    args = sys.argv[1:]
    if args and args[0] == "--evaluate":
        star_evaluations(int(args[1]), *(int(a) for a in args[2:3]))
    elif args and args[0] == "--star":
        opts = {}
        for pair in args[2:]:
            if pair != "--option":
                key, _, value = pair.partition("=")
                kind = type(__import__("sphverify.methods.star", fromlist=["x"])
                            .STAR_OPTIONS[key])
                opts[key] = value.lower() in ("1", "true", "yes") if kind is bool \
                    else kind(value)
        star(int(args[1]), opts)
    else:
        main([int(a) for a in args] or [1000, 2000, 4000])
