"""Cost of the direct gravity sum on the SPH star's initial particles: the serial loop and the
parallel one (targets over numba's threads) at 1, 2, ... threads, and whether they agree bit
for bit (docs/hydro.md, "Serial loops, and one parallel sum").

    PYTHONPATH=. OPENBLAS_NUM_THREADS=1 python benchmarks/bench_gravity.py [n ...] [--softening f]

``n``: the particles asked of the ``sph-star`` scene (default 1000 3544, each star exactly
that many), placed and smoothed as its adapter does (default SPH options, ``eta`` 1.0 as
the report's star). The threads go up to numba's ``NUMBA_NUM_THREADS`` (the cores unless
set). Each figure is the best of ``REPEAT`` calls after a warm-up call (numba compilation
excluded): on a shared machine the best is the least disturbed.
"""

import sys

import numba
import numpy as np

from _timing import best, star_start   # benchmarks/_timing.py (the script's directory)

from sphverify.sph.hydro import adapt_smoothing, direct_gravity

REPEAT = 7


def star_particles(n):
    """The particles the star's adapter hands to its relaxation, and their smoothing lengths."""
    p, physics = star_start(n, {"thermal": "explicit", "eta": 1.0})
    h = adapt_smoothing(p.x, p.m, p.h, eta=physics.eta).h
    return p, h


def main(argv):
    f = float(argv[argv.index("--softening") + 1]) if "--softening" in argv else 1.0
    sizes = [int(a) for a in argv if a.isdigit()] or [1000, 3544]
    most = numba.config.NUMBA_NUM_THREADS
    print(f"direct gravity sum, softening {f:g} h, best of {REPEAT}; numba threads up to {most}")
    print(f"{'N':>6} {'pairs':>9} {'serial s':>9} " + " ".join(
        f"{f'par {t} thr s':>12}" for t in range(1, most + 1)) + f" {'ns/pair':>8} same bits")
    old = numba.get_num_threads()
    for n in sizes:
        p, h = star_particles(n)
        eps = f * h
        serial = direct_gravity(p.x, p.m, eps, parallel=False)
        t_serial = best(lambda: direct_gravity(p.x, p.m, eps, parallel=False), REPEAT)
        t_par, same = [], True
        try:
            for t in range(1, most + 1):
                numba.set_num_threads(t)
                got = direct_gravity(p.x, p.m, eps, parallel=True)
                same &= np.array_equal(got[0], serial[0]) and np.array_equal(got[1], serial[1])
                t_par.append(best(lambda: direct_gravity(p.x, p.m, eps, parallel=True), REPEAT))
        finally:
            numba.set_num_threads(old)
        pairs = len(p.x) * (len(p.x) - 1)
        print(f"{len(p.x):>6} {pairs:>9} {t_serial:>9.4f} "
              + " ".join(f"{t:>12.4f}" for t in t_par)
              + f" {1e9 * t_serial / pairs:>8.2f} {same}")


if __name__ == "__main__":
    main(sys.argv[1:])
