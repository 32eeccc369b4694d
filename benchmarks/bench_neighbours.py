"""The fixed-h neighbour list: ``find_neighbours`` (the compiled cell search) against the former
cKDTree path it replaced, on one thread, on bench_pysph's particles.

    python benchmarks/bench_neighbours.py [--side 58] [--repeat 5] [--json OUT]

Particles: bench_pysph's jittered cubic lattice of ``side``^3 sites (58^3 = 195 112), h = 1.2
spacings, the cubic B-spline (support 2h), once in lattice (spatially ordered) order, once
shuffled by a seeded permutation; and, ordered, a variable h, 1.2 spacings times
1 + 0.2 sin(2 pi x), on which both filter to the mean support q_s (h_i + h_j)/2. Runs without
PySPH.

- new: ``sphverify.sph.neighbours.find_neighbours`` (cell grid by counting sort, each
  particle's row from the cells its reach touches, CSR rows sorted);
- old: ``find_neighbours_kdtree`` of benchmarks/reference_neighbours.py, the former
  ``find_neighbours`` (cell-sort order, ``cKDTree.query_pairs`` at the largest support, the
  mean-support filter when h varies, ``pairs_to_csr``), kept as the reference.

Each figure is one call after a warm-up call (compilation excluded), repeated ``repeat`` times,
min and median of the wall and of the CPU time (one thread: the CPU time is the work, the wall
time adds whatever else the machine runs). Before the timing the two lists are checked to be
the same pair set. The ratio is old over new (> 1: the new one faster). The load average at the
start and the end is printed and recorded. Results: docs/notes/pysph-comparison.md.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import statistics  # noqa: E402

import numpy as np  # noqa: E402
from bench_pysph import H_FACTOR, particles, timed  # noqa: E402  (the script's directory)
from harness import Benchmark  # noqa: E402
from reference_neighbours import find_neighbours_kdtree  # noqa: E402

from sphverify.sph.neighbours import find_neighbours  # noqa: E402

KERNEL = "cubic"


def _pair_keys(nl) -> np.ndarray:
    i, j = nl.pairs()
    return np.sort(i.astype(np.int64) * nl.n + j)


def measure(bench, label: str, x: np.ndarray, h: np.ndarray, repeat: int) -> None:
    new = find_neighbours(x, h, kernel=KERNEL)
    old = find_neighbours_kdtree(x, h, kernel=KERNEL)
    if not np.array_equal(_pair_keys(new), _pair_keys(old)):
        raise AssertionError(f"{label}: the two lists differ")
    bench.note(**{f"{label}: particles": len(x), f"{label}: directed pairs": new.n_pairs,
                  f"{label}: same pair set": True})
    t = {"new: find_neighbours (cell search)": timed(
             lambda: find_neighbours(x, h, kernel=KERNEL), repeat),
         "old: cKDTree.query_pairs + filter + CSR": timed(
             lambda: find_neighbours_kdtree(x, h, kernel=KERNEL), repeat)}
    stats = {}
    for name, times in t.items():
        stats[name] = {
            "wall min": min(w for w, _ in times),
            "wall med": statistics.median(w for w, _ in times),
            "cpu min": min(c for _, c in times),
            "cpu med": statistics.median(c for _, c in times)}
        bench.row(particles=label, measured=name, **stats[name],
                  **{"pairs/s (cpu min)": new.n_pairs / stats[name]["cpu min"]})
    a, b = (stats[k] for k in t)
    bench.row(particles=label, measured="ratio old/new",
              **{k: b[k] / a[k] for k in ("wall min", "wall med", "cpu min", "cpu med")})


FORMATS = {k: ".3f" for k in ("wall min", "wall med", "cpu min", "cpu med")}
FORMATS["pairs/s (cpu min)"] = ".3e"


def main(argv=None):
    bench = Benchmark(__file__, __doc__, repeat=5, formats=FORMATS)
    bench.parser.add_argument("--side", type=int, default=58, help="lattice sites per side")
    args = bench.parse(argv)
    for shuffle in (False, True):
        x, dx = particles(args.side, shuffle)
        measure(bench, "shuffled" if shuffle else "spatially ordered", x,
                np.full(len(x), H_FACTOR * dx), args.repeat)
    x, dx = particles(args.side, False)
    measure(bench, "ordered, variable h", x,
            H_FACTOR * dx * (1.0 + 0.2 * np.sin(2.0 * np.pi * x[:, 0])), args.repeat)
    bench.finish()


if __name__ == "__main__":
    main()
