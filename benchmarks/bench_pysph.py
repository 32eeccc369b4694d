"""Per-step neighbour rebuild and pair sums of moving particles: sphverify against PySPH
1.0b2, on one thread, on the same particles.

    python benchmarks/bench_pysph.py [--side 58] [--repeat 3] [--profile] [--json OUT]
    NUMBA_NUM_THREADS=2 python benchmarks/bench_pysph.py --threads 2   # and on two threads

Needs PySPH (``pip install pysph``; not a dependency of sphverify). Particles: a cubic lattice
of ``side``^3 sites (58^3 = 195 112, about 2e5) in a unit-density box, each site jittered by a
seeded uniform offset of up to 0.1 spacings per axis, equal masses; once in lattice (spatially
ordered) order, once shuffled by a seeded permutation. h = 1.2 spacings everywhere, the cubic
B-spline (support 2h): about 57 neighbours a particle.

PySPH (``LinkedListNNPS`` with its neighbour cache, as ``SPHEvaluator`` builds it):

- rebuild: ``SPHEvaluator.update()`` (bin the particles into cells) then
  ``NeighborCache.find_all_neighbors()`` (fill the cache);
- density: one evaluation of ``SummationDensity`` (pairs from the filled cache);
- forces: one evaluation of ``wc.basic.MomentumEquation`` (pressure + Monaghan viscosity).

sphverify:

- rebuild: ``find_neighbours`` (the compiled cell search, rows over the cell order, CSR),
  fixed h (against its former cKDTree path: benchmarks/bench_neighbours.py);
- density: ``summation_density`` over that list;
- moving step: ``adapt_smoothing`` (the variable-h path: the compiled cell search for
  candidates, Newton-Raphson on h and rho to 1e-8, the force pairs listed once each) and
  ``pair_forces`` (pressure, viscosity, du/dt; each pair once, in the search's space order),
  started from the converged h as in a time march, as ``evaluate`` calls them;
- for comparison: the caller-order CSR of both directions that ``hydro_forces`` takes
  (``SmoothingSolution.indptr``, built on first use) and ``hydro_forces`` row by row over it.

Each figure is one call after a warm-up call (compilation excluded), repeated ``repeat`` times;
the min and the median of the wall and of the CPU time are tabulated (one thread: the CPU time is
the work, the wall time adds whatever else the machine runs); pairs/s counts directed pairs
j != i (PySPH's own cache also holds each particle itself, counted separately). The ratios are
PySPH's time over sphverify's, > 1 when sphverify is faster. With ``--threads T`` (T > 1)
sphverify's find_neighbours, summation_density, adapt_smoothing and pair_forces are timed
again on T threads (wall time: the CPU time then adds up over the threads), with their
speed-ups over one thread and whether the results are the same bits; PySPH stays on one.
Results and the profile: docs/notes/pysph-comparison.md.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
# numba's OpenMP workers sleep as soon as a parallel loop ends, instead of spinning on a core
# for a while: spinning would count in the process's CPU time of the one-thread steps timed
# after a --threads measurement (PySPH's among them)
os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from harness import Benchmark  # noqa: E402  benchmarks/harness.py (the script's directory)

from sphverify.sph.density import summation_density  # noqa: E402
from sphverify.sph.hydro.forces import hydro_forces, pair_forces  # noqa: E402
from sphverify.sph.hydro.smoothing import adapt_smoothing  # noqa: E402
from sphverify.sph.neighbours import find_neighbours  # noqa: E402

H_FACTOR = 1.2
JITTER = 0.1
SEED = 20261215


def particles(side: int, shuffle: bool):
    """Jittered lattice positions (N, 3) of spacing 1/side in the unit box, and its spacing."""
    dx = 1.0 / side
    axis = (np.arange(side) + 0.5) * dx
    x = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    rng = np.random.default_rng(SEED)
    x = x + rng.uniform(-JITTER, JITTER, size=x.shape) * dx
    if shuffle:
        x = x[rng.permutation(len(x))]
    return np.ascontiguousarray(x), dx


def timed(fun, repeat: int) -> list[tuple[float, float]]:
    """(wall, CPU) seconds of ``repeat`` calls after a warm-up call. On one thread the
    process's CPU time is the work done, less disturbed than the wall time by other jobs on
    a shared machine (on more, it adds up over the threads: compare the wall)."""
    fun()  # warm-up: compilation, first-touch allocation
    out = []
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        fun()
        out.append((time.perf_counter() - w0, time.process_time() - c0))
    return out


class PySPHStep:
    """The particles as one PySPH particle array, with evaluators for the summation density
    and the momentum equation (each with its own LinkedListNNPS and neighbour cache)."""

    def __init__(self, x, dx):
        from pysph.base.kernels import CubicSpline
        from pysph.base.utils import get_particle_array
        from pysph.sph.basic_equations import SummationDensity
        from pysph.sph.equation import Group
        from pysph.sph.wc.basic import MomentumEquation
        from pysph.tools.sph_evaluator import SPHEvaluator

        n = len(x)
        rng = np.random.default_rng(SEED + 1)
        self.pa = get_particle_array(
            name="fluid", x=x[:, 0], y=x[:, 1], z=x[:, 2], m=np.full(n, dx**3),
            h=np.full(n, H_FACTOR * dx), rho=np.ones(n), p=np.ones(n), cs=np.ones(n),
            u=rng.uniform(-0.1, 0.1, n), v=rng.uniform(-0.1, 0.1, n),
            w=rng.uniform(-0.1, 0.1, n), additional_props=["dt_cfl", "dt_force"])
        kernel = CubicSpline(dim=3)
        self.density = SPHEvaluator(
            [self.pa], [Group([SummationDensity("fluid", ["fluid"])], name="rho")], dim=3,
            kernel=kernel)
        self.forces = SPHEvaluator(
            [self.pa], [Group([MomentumEquation("fluid", ["fluid"], c0=1.0)], name="mom")],
            dim=3, kernel=kernel)

    @staticmethod
    def _rebuild(evaluator):
        evaluator.update()
        # one array: the one cache (destination 0, source 0); its search needs the context
        evaluator.nnps.set_context(0, 0)
        evaluator.nnps.cache[0].find_all_neighbors()

    def rebuild(self):
        self._rebuild(self.density)

    def rebuild_forces(self):
        self._rebuild(self.forces)

    def pairs(self) -> int:
        """Entries of the filled cache (each particle's own included)."""
        from cyarray.carray import UIntArray

        nbrs = UIntArray()
        nnps = self.density.nnps
        nnps.set_context(0, 0)
        total = 0
        for i in range(self.pa.get_number_of_particles()):
            nnps.get_nearest_particles(0, 0, i, nbrs)
            total += nbrs.length
        return total


#: sphverify's steps timed again on more threads (``--threads``), against their one-thread
#: wall time: each gives the same bits with any thread count
THREADED = ("sphverify find_neighbours", "sphverify summation_density",
            "sphverify adapt_smoothing", "sphverify pair_forces")


def _one_openmp_thread() -> None:
    """PySPH's OpenMP loops on one thread. A PySPH built with OpenMP shares libgomp with
    numba's threading layer, whose thread pool set the main thread's OpenMP thread count to
    numba's: OMP_NUM_THREADS alone no longer holds it to one (measured: PySPH's rebuild ran
    on two threads after numba's pool started)."""
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("gomp")
    if name is not None:
        ctypes.CDLL(name).omp_set_num_threads(1)


def measure(side: int, shuffle: bool, repeat: int, threads: int) -> dict[str, list[float]]:
    import numba

    numba.set_num_threads(1)
    x, dx = particles(side, shuffle)
    n = len(x)
    m = np.full(n, dx**3)
    h = np.full(n, H_FACTOR * dx)
    t = {}

    _one_openmp_thread()
    py = PySPHStep(x, dx)
    py.rebuild()
    cache_entries = py.pairs()
    t["pysph rebuild (update + cache fill)"] = timed(py.rebuild, repeat)
    t["pysph SummationDensity eval"] = timed(py.density.evaluate, repeat)
    py.rebuild_forces()
    t["pysph MomentumEquation eval"] = timed(py.forces.evaluate, repeat)

    nl = find_neighbours(x, h, kernel="cubic")
    t["sphverify find_neighbours"] = timed(lambda: find_neighbours(x, h, kernel="cubic"), repeat)
    t["sphverify summation_density"] = timed(
        lambda: summation_density(x, m, h, kernel="cubic", neighbours=nl), repeat)
    sol = adapt_smoothing(x, m, h, eta=H_FACTOR)
    t["sphverify adapt_smoothing"] = timed(lambda: adapt_smoothing(x, m, sol.h, eta=H_FACTOR),
                                           repeat)
    rng = np.random.default_rng(SEED + 1)
    v = rng.uniform(-0.1, 0.1, (n, 3))
    P, c = np.ones(n), np.ones(n)
    t["sphverify pair_forces"] = timed(lambda: pair_forces(x, v, m, P, c, sol), repeat)
    t["sphverify adapt_smoothing + caller CSR"] = timed(
        lambda: adapt_smoothing(x, m, sol.h, eta=H_FACTOR).indptr, repeat)
    t["sphverify hydro_forces (row by row)"] = timed(
        lambda: hydro_forces(x, v, m, sol.h, sol.rho, sol.omega, P, c, sol.indptr, sol.indices),
        repeat)
    steps = {
        "sphverify find_neighbours": lambda: find_neighbours(x, h, kernel="cubic"),
        "sphverify summation_density": lambda: summation_density(x, m, h, kernel="cubic",
                                                                 neighbours=nl),
        "sphverify adapt_smoothing": lambda: adapt_smoothing(x, m, sol.h, eta=H_FACTOR),
        "sphverify pair_forces": lambda: pair_forces(x, v, m, P, c, sol),
    }
    if threads > 1:
        one = {name: steps[name]() for name in THREADED}
        numba.set_num_threads(threads)
        for name in THREADED:
            t[f"{name} ({threads} threads)"] = timed(steps[name], repeat)
        many = {name: steps[name]() for name in THREADED}
        numba.set_num_threads(1)
        same = all(_same(one[k], many[k]) for k in THREADED)
    counts = {"N": n, "pysph cache entries": cache_entries, "fixed-h pairs": nl.n_pairs,
              "adapt_smoothing pairs": int(sol.indptr[-1]), "threads": threads,
              "same bits": same if threads > 1 else None}
    return t, counts


def _same(a, b) -> bool:
    """The same bits: arrays, tuples of arrays, or solutions' arrays."""
    if isinstance(a, tuple):
        return all(_same(p, q) for p, q in zip(a, b))
    if hasattr(a, "__dataclass_fields__") or hasattr(a, "indptr"):
        names = ("h", "rho", "omega", "order", "pair_indptr", "pair_indices", "pair_r2") \
            if hasattr(a, "pair_r2") else ("order", "indptr", "indices")
        return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in names)
    return np.array_equal(a, b)


def _stat(times, clock: int, f) -> float:
    return f([t[clock] for t in times])


def report(bench, label: str, t: dict, counts: dict) -> None:
    n = counts["N"]
    pairs = counts["fixed-h pairs"]
    bench.note(**{f"{label}: particles": n, f"{label}: fixed-h pairs j != i": pairs,
                  f"{label}: PySPH cache entries (self included)": counts["pysph cache entries"],
                  f"{label}: adapt_smoothing force pairs": counts["adapt_smoothing pairs"]})
    for name, times in t.items():
        p = counts["adapt_smoothing pairs"] if "forces" in name or "adapt" in name \
            or "CSR" in name else pairs
        bench.row(order=label, measured=name, **{
            "wall min": _stat(times, 0, min), "wall med": _stat(times, 0, statistics.median),
            "cpu min": _stat(times, 1, min), "cpu med": _stat(times, 1, statistics.median),
            "pairs/s (cpu min)": p / _stat(times, 1, min)})

    def total(names, clock, f):
        return sum(_stat(t[k], clock, f) for k in names)

    rows = [
        ("rebuild: pysph update + fill / find_neighbours",
         ("pysph rebuild (update + cache fill)",), ("sphverify find_neighbours",)),
        ("rebuild + density, fixed h: pysph / find_neighbours + summation_density",
         ("pysph rebuild (update + cache fill)", "pysph SummationDensity eval"),
         ("sphverify find_neighbours", "sphverify summation_density")),
        ("density pair loop: SummationDensity / summation_density",
         ("pysph SummationDensity eval",), ("sphverify summation_density",)),
        ("moving rebuild: pysph update + fill / adapt_smoothing",
         ("pysph rebuild (update + cache fill)",), ("sphverify adapt_smoothing",)),
        ("moving rebuild + density: pysph update + fill + density / adapt_smoothing",
         ("pysph rebuild (update + cache fill)", "pysph SummationDensity eval"),
         ("sphverify adapt_smoothing",)),
        ("force pair loop: MomentumEquation / pair_forces",
         ("pysph MomentumEquation eval",), ("sphverify pair_forces",)),
        ("force pair loop: MomentumEquation / hydro_forces (row by row)",
         ("pysph MomentumEquation eval",), ("sphverify hydro_forces (row by row)",)),
        ("moving step: pysph rebuild+density+momentum / adapt_smoothing+pair_forces",
         ("pysph rebuild (update + cache fill)", "pysph SummationDensity eval",
          "pysph MomentumEquation eval"),
         ("sphverify adapt_smoothing", "sphverify pair_forces")),
        ("  the same, sphverify with caller-order CSR + hydro_forces (row by row)",
         ("pysph rebuild (update + cache fill)", "pysph SummationDensity eval",
          "pysph MomentumEquation eval"),
         ("sphverify adapt_smoothing + caller CSR", "sphverify hydro_forces (row by row)")),
    ]
    for name, a, b in rows:
        cells = [total(a, clock, f) / total(b, clock, f)
                 for clock in (0, 1) for f in (min, statistics.median)]
        bench.row(order=label, measured="ratio PySPH/sphverify: " + name.strip(),
                  **dict(zip(("wall min", "wall med", "cpu min", "cpu med"), cells)))
    threads = counts["threads"]
    if threads == 1:
        return
    bench.note(**{f"{label}: the same bits on {threads} threads as on one":
                  counts["same bits"]})
    moving = ("sphverify adapt_smoothing", "sphverify pair_forces")
    pysph = ("pysph rebuild (update + cache fill)", "pysph SummationDensity eval",
             "pysph MomentumEquation eval")
    for name, one in [(k, (k,)) for k in THREADED] + [("moving step", moving)]:
        many = tuple(f"{k} ({threads} threads)" for k in one)
        cells = [total(one, 0, f) / total(many, 0, f) for f in (min, statistics.median)]
        bench.row(order=label, measured=f"speed-up on {threads} threads (wall): {name}",
                  **dict(zip(("wall min", "wall med"), cells)))
    cells = [total(pysph, 0, f) / total(tuple(f"{k} ({threads} threads)" for k in moving), 0, f)
             for f in (min, statistics.median)]
    bench.row(order=label, measured=f"ratio PySPH (1 thread)/sphverify ({threads} threads), "
              "wall: moving step", **dict(zip(("wall min", "wall med"), cells)))


def _cpu(fun) -> float:
    t0 = time.process_time()
    fun()
    return time.process_time() - t0


def profile(bench, side: int, shuffle: bool) -> None:
    """Where sphverify's moving step spends its CPU time: the phases of find_neighbours and
    of adapt_smoothing (the cell grid; the per-particle search, Newton iteration and force
    pairs listed once; for comparison the search alone into stored candidates), the pairs'
    both directions and their caller-order CSR (built on first use), pair_forces, and the
    mean-support list derived from the force pairs, each the least CPU time of three calls
    after a warm-up, the private phases called with the arguments adapt_smoothing gives
    them. cProfile cannot see inside numba's compiled code, so the phases are
    timed directly."""
    from sphverify.sph import cell_search as search
    from sphverify.sph.hydro import smoothing
    from sphverify.sph.kernels import get_kernel

    x, dx = particles(side, shuffle)
    n = len(x)
    m, h = np.full(n, dx**3), np.full(n, H_FACTOR * dx)
    kern = get_kernel("cubic")
    sol = adapt_smoothing(x, m, h, eta=H_FACTOR)
    reach = smoothing.REACH * kern.support * sol.h
    fixed_reach = np.full(n, kern.support * H_FACTOR * dx)
    fixed_grid = search.cell_grid(x, fixed_reach)
    grid = search.cell_grid(x, reach)
    order = grid.order
    hs, ms = sol.h[order], m[order]
    cand = search.candidates(grid, reach[order])
    sigma = kern.sigma(3)
    v = np.random.default_rng(SEED + 1).uniform(-0.1, 0.1, (n, 3))
    P = np.ones(n)

    def search_and_solve():
        out = (hs.copy(), np.zeros(n + 1, dtype=np.int64),
               np.empty(smoothing.GATHER_PER_PARTICLE * n), np.empty(n), np.empty(n),
               np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64))
        h_out, gptr, buf, rho, omega, status, its = out
        gidx = np.empty(buf.size, dtype=np.int64)
        row = smoothing._search_and_solve(
            grid.x, ms, h_out, grid.start, grid.lo, float(grid.side), grid.shape, H_FACTOR,
            kern.kid, 3, sigma, kern.support, smoothing.H_TOLERANCE, 50, 20, 0, 4096, gptr,
            gidx, buf, rho, omega, status, its)
        assert row == n, "buffers too small for the profile"
        return gptr, gidx[:gptr[n]], buf[:gptr[n]]

    gathered = search_and_solve()
    space = search.symmetric_pairs(*gathered)
    phases = {
        "find_neighbours (total)": lambda: find_neighbours(x, h, kernel="cubic"),
        "  its cell grid (counting sort)": lambda: search.cell_grid(x, fixed_reach),
        "  its rows (cell scan, CSR)": lambda: search._mean_support_rows(
            fixed_grid.x, h, fixed_reach[fixed_grid.order], fixed_grid.start, fixed_grid.lo,
            float(fixed_grid.side), fixed_grid.shape, kern.support * 0.5,
            (kern.support * H_FACTOR * dx) ** 2, True, 0, np.zeros(n + 1, dtype=np.int64),
            np.empty(64 * n + 1024, dtype=np.int64)),
        "adapt_smoothing (total)": lambda: adapt_smoothing(x, m, sol.h, eta=H_FACTOR),
        "  cell grid (counting sort)": lambda: search.cell_grid(x, reach),
        "  search + Newton, per particle": search_and_solve,
        "both directions (space order, first use)": lambda: search.symmetric_pairs(*gathered),
        "both directions to caller order (first use)": lambda: search.to_caller_order(
            *space[:2], order),
        "pair_forces (each pair once, space order)": lambda: pair_forces(
            x, v, m, P, P, sol),
        "search alone, stored as CSR": lambda: search.candidates(grid, reach[order]),
        "mean-support list from the force pairs": lambda: sol.neighbour_list(x),
    }
    cpu = {}
    for name, fun in phases.items():
        fun()  # warm-up
        cpu[name] = min(_cpu(fun) for _ in range(3))  # the least disturbed of three
    named = [k for k in cpu if k.startswith("  ") and not k.startswith("  its ")]
    cpu["  rest: reordering, checks"] = cpu["adapt_smoothing (total)"] - sum(cpu[k] for k in named)
    label = "shuffled" if shuffle else "spatially ordered"
    bench.note(**{f"{label}, N = {n}": (
        f"cells {'x'.join(str(int(k)) for k in grid.shape)} of {grid.side / dx:.2f} spacings, "
        f"{len(cand[1]) / n:.1f} candidates a particle (|r_ij| < 1.1 q_s h_i), "
        f"{len(gathered[1]) / n:.1f} force pairs listed once, {len(space[1]) / n:.1f} force "
        f"pairs, h from {sol.h.min() / dx:.2f} to {sol.h.max() / dx:.2f} spacings")})
    for name, value in cpu.items():
        bench.row(order=label, piece=name, **{"cpu s": value})


FORMATS = {k: ".3f" for k in ("wall min", "wall med", "cpu min", "cpu med", "cpu s")}
FORMATS["pairs/s (cpu min)"] = ".3e"


def main(argv=None):
    bench = Benchmark(__file__, __doc__, repeat=3, formats=FORMATS)
    bench.parser.add_argument("--side", type=int, default=58, help="lattice sites per side")
    bench.parser.add_argument("--profile", action="store_true",
                              help="profile sphverify's rebuild instead of timing both codes")
    args = bench.parse(argv)
    if args.profile:
        for shuffle in (False, True):
            profile(bench, args.side, shuffle)
        bench.finish()
        return
    try:
        import pysph
    except ImportError:
        bench.parser.error("PySPH is not installed (pip install pysph); --profile runs without it")
    bench.note(PySPH=pysph.__version__, OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS"))
    for shuffle in (False, True):
        t, counts = measure(args.side, shuffle, args.repeat, args.threads)
        report(bench, "shuffled" if shuffle else "spatially ordered", t, counts)
    bench.finish()


if __name__ == "__main__":
    main()
