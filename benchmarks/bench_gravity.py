"""Cost of the direct gravity sum on the SPH star's initial particles: the serial loop and the
parallel one (blocks of pairs over numba's threads) at 1, 2, ... threads, whether they agree
bit for bit (docs/hydro.md, "Every loop on any thread count, the same bits"), and with
``--tree`` pytreegrav's tree on the same particles (its walk serial; its compilation, 30 to
50 s in a fresh process, excluded like numba's).

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_gravity.py [--n 1000 3544] [--softening f]
        [--tree] [--repeat 7] [--threads T] [--json OUT]

``--n``: the particles asked of the ``sph-star`` scene (each star exactly that many), placed
and smoothed as its adapter does (default SPH options, ``eta`` 1.0). The parallel sum runs at
1 .. ``--threads`` threads. Each figure is the best of ``--repeat`` calls after a warm-up call
(numba compilation excluded): on a shared machine the best is the least disturbed.
"""

import numba
import numpy as np
from harness import Benchmark, best, star_start   # benchmarks/harness.py (the script's directory)

from sphverify.sph.hydro import adapt_smoothing, direct_gravity, tree_gravity


def star_particles(n):
    """The particles the star's adapter hands to its relaxation, and their smoothing lengths."""
    p, physics = star_start(n, {"thermal": "explicit", "eta": 1.0})
    h = adapt_smoothing(p.x, p.m, p.h, eta=physics.eta).h
    return p, h


def main(argv=None):
    bench = Benchmark(__file__, __doc__, repeat=7, formats={"serial s": ".4f", "ns/pair": ".2f"})
    bench.parser.add_argument("--n", type=int, nargs="+", default=[1000, 3544],
                              help="particles of the sph-star scene (default 1000 3544)")
    bench.parser.add_argument("--softening", type=float, default=1.0,
                              help="softening length over h (default 1)")
    bench.parser.add_argument("--tree", action="store_true",
                              help="also time the tree (theta 0.5) on the same particles")
    args = bench.parse(argv)
    f, most = args.softening, args.threads
    for n in args.n:
        p, h = star_particles(n)
        eps = f * h
        serial = direct_gravity(p.x, p.m, eps, parallel=False)
        t_serial = best(lambda: direct_gravity(p.x, p.m, eps, parallel=False), args.repeat)
        pairs = len(p.x) * (len(p.x) - 1) // 2  # each evaluated once
        row = {"N": len(p.x), "softening/h": f, "pairs": pairs, "serial s": t_serial}
        if args.tree:
            row["tree s"] = best(lambda: tree_gravity(p.x, p.m, eps), args.repeat)
            bench.formats["tree s"] = ".4f"
        same = True
        try:
            for t in range(1, most + 1):
                numba.set_num_threads(t)
                got = direct_gravity(p.x, p.m, eps, parallel=True)
                same &= np.array_equal(got[0], serial[0]) and np.array_equal(got[1], serial[1])
                row[f"par {t} thr s"] = best(lambda: direct_gravity(p.x, p.m, eps, parallel=True),
                                             args.repeat)
                bench.formats[f"par {t} thr s"] = ".4f"
        finally:
            numba.set_num_threads(most)
        row.update({"ns/pair": 1e9 * t_serial / pairs, "same bits": bool(same)})
        bench.row(**row)
    bench.finish()


if __name__ == "__main__":
    main()
