"""Pair-interaction throughput of the Brookshaw conduction rate in 3D.

Particles: a jittered cubic lattice (seeded), shuffled so that the caller's order is random,
h = 1.15 spacing (about 49 neighbours with the cubic kernel's 2h support). The neighbour list
is built once (timed separately) and reused, as fixed-particle scenes do.

One table. Rows ``operator kernel``: the pair loop that evaluates the kernel for every pair
(``ConductionOperator``): serial (1 thr), parallel, and its numpy twin. Rows ``operator
weights`` set side by side

- (a) that loop on one thread (``ConductionOperator.rate_function``, its fast path),
- (b) the fixed-particle operator with precomputed pair weights (``conduction_operator``),
  ``op.rate`` on one thread,
- (c) the same on two threads,

for a per-particle k with the arithmetic and the harmonic mean, for a constant k, and for a
per-particle k fixed between calls (``op.rate_function(k)``: the weights multiplied by kappa_ij
once, 8 more bytes per pair held, the same bits as ``op.rate``). Beside them: the operator's
build time, the bytes a call reads per pair (a float64 weight and an int32 index) and the rate
at which (b) streams them, whether (b) and (c) give the same bits, and the time a call of (b)
spends outside its row loop (argument checks, the gather of T and k into space order and their
check, the scatter of the result back, allocation).

A pair interaction is one directed (i, j) term; figures are pairs per second, the best of
``--repeat`` calls; for the ``weights`` rows each round calls (a), (b), the bare row loop and (c)
once in turn, so that a busy spell of the machine falls on all of them alike (columns: (a)
``kernel 1 thr /s``, (b) ``1 thr /s``, (c) ``2 thr /s``, ``vs kernel`` b/a, ``speed-up`` c/b).
Other jobs change the figures (two threads suffer most when a core is taken): the load average
is in the header and the record, with the bandwidth of a numpy copy for scale.

    python benchmarks/bench_conduction.py [--n 20000 200000] [--repeat 9] [--no-numpy]
        [--threads T] [--json OUT]
"""

from __future__ import annotations

import time

import numba
import numpy as np
from harness import Benchmark, best   # benchmarks/harness.py (the script's directory)

from sphverify.sph import ConductionOperator, conduction_operator, find_neighbours
from sphverify.sph import operator_jit as jit


def lattice(n_target: int, rng) -> tuple[np.ndarray, float]:
    side = round(n_target ** (1 / 3))
    dx = 1.0 / side
    x = (np.indices((side,) * 3).reshape(3, -1).T + 0.5) * dx
    x += rng.normal(0.0, 0.05 * dx, x.shape)
    return x[rng.permutation(len(x))], dx


def interleaved(runs, repeat: int) -> list[float]:
    """Best time of each ``(threads, fn)`` over ``repeat`` rounds, one call of each per round,
    so that a busy spell of the machine falls on all of them alike."""
    times = [[] for _ in runs]
    for _ in range(repeat):
        for (threads, fn), spent in zip(runs, times):
            numba.set_num_threads(threads)
            start = time.perf_counter()
            fn()
            spent.append(time.perf_counter() - start)
    return [min(spent) for spent in times]


def copy_bandwidth(nbytes: int, repeat: int) -> float:
    """Bytes read and written per second by a numpy copy of ``nbytes``."""
    a = np.ones(nbytes // 8)
    b = np.empty_like(a)
    return 2 * a.nbytes / best(lambda: np.copyto(b, a), repeat, warm=False)


def kernel_loop_rows(bench, cases, repeat: int, with_numpy: bool, threads: int) -> None:
    for case in cases:
        x, m, rho, h, T, k, nl, list_time = case
        serial = ConductionOperator(x, m, h, neighbours=nl)
        parallel = ConductionOperator(x, m, h, neighbours=nl, parallel=True)
        serial.rate(T, k, rho), parallel.rate(T, k, rho)  # compile / load from cache
        numba.set_num_threads(1)
        t_serial = best(lambda: serial.rate(T, k, rho), repeat, warm=False)
        numba.set_num_threads(threads)
        t_parallel = best(lambda: parallel.rate(T, k, rho), repeat, warm=False)
        pairs = nl.n_pairs
        numpy_rate = None
        if with_numpy:
            twin = ConductionOperator(x, m, h, neighbours=nl, backend="numpy")
            numpy_rate = pairs / best(lambda: twin.rate(T, k, rho), 1, warm=False)
        bench.row(N=len(x), neigh=nl.mean_neighbours, **{"list s": list_time},
                  operator="kernel", k="array", mean="arithmetic", call="rate",
                  **{"1 thr /s": pairs / t_serial, f"{threads} thr /s": pairs / t_parallel,
                     "speed-up": t_serial / t_parallel, "numpy /s": numpy_rate})


def loop_only(op, T, k, premultiplied: bool) -> tuple:
    """The serial row loop of a call and its arguments, T and k already in space order."""
    order = op._order
    Ts = np.ascontiguousarray(T[order])
    out = np.empty(op.n)
    if np.ndim(k) == 0:
        args = (Ts, op._indptr, op._indices, op._c, op._kappa(float(k)), out)
        return jit.rows_fixed_serial, args
    ks = np.ascontiguousarray(k[order])
    if premultiplied:
        w = jit.premultiplied(ks, op._indptr, op._indices, op._c, op._harmonic)
        return jit.rows_fixed_serial, (Ts, op._indptr, op._indices, w, 1.0, out)
    args = (Ts, ks, op._indptr, op._indices, op._c, op._harmonic, out)
    return jit.rows_varying_serial, args


#: (k per particle or constant, mean, call): ``rate`` is ``op.rate(T, k)``, ``fixed k`` is
#: ``op.rate_function(k)(T)``, with the weights multiplied by kappa_ij once
FORMATS = {"neigh": ".1f", "list s": ".3f", "build s": ".3f", "B/pair": ".1f",
           "kernel 1 thr /s": ".2e", "1 thr /s": ".3e", "numpy /s": ".3e", "speed-up": ".2f",
           "vs kernel": ".2f", "GB/s": ".1f", "outside ms": ".2f", "copy_GB_per_s": ".1f"}
VARIANTS = [("array", "arithmetic", "rate"), ("array", "harmonic", "rate"),
            ("constant", "arithmetic", "rate"), ("array", "arithmetic", "fixed k"),
            ("array", "harmonic", "fixed k")]


def fixed_rows(bench, cases, repeat: int, threads: int) -> None:
    for case in cases:
        x, m, rho, h, T, k_array, nl, _ = case
        pairs = nl.n_pairs
        for kind, mean, call in VARIANTS:
            k = 1.0 if kind == "constant" else k_array
            kernel_loop = ConductionOperator(x, m, h, neighbours=nl, mean=mean).rate_function(
                k, rho)
            conduction_operator(x, m, rho, h, neighbours=nl, mean=mean)  # compile / load
            build = best(lambda: conduction_operator(x, m, rho, h, neighbours=nl, mean=mean),
                         3, warm=False)
            op = conduction_operator(x, m, rho, h, neighbours=nl, mean=mean)
            if call == "rate":
                serial = lambda: op.rate(T, k)  # noqa: E731
                parallel = lambda: op.rate(T, k, parallel=True)  # noqa: E731
            else:
                serial_fn, parallel_fn = op.rate_function(k), op.rate_function(k, parallel=True)
                serial = lambda: serial_fn(T)  # noqa: E731
                parallel = lambda: parallel_fn(T)  # noqa: E731
            loop, args = loop_only(op, T, k, call == "fixed k")
            kernel_loop(T), serial(), parallel(), loop(*args)
            t_a, t_b, t_loop, t_c = interleaved(
                [(1, lambda: kernel_loop(T)), (1, serial), (1, lambda: loop(*args)),
                 (threads, parallel)], repeat)
            numba.set_num_threads(1)
            one = serial()
            numba.set_num_threads(threads)
            same = np.array_equal(one, parallel())
            bench.row(N=len(x), operator="weights", k=kind, mean=mean, call=call, **{
                "build s": build, "B/pair": op.bytes_per_pair, "kernel 1 thr /s": pairs / t_a,
                "1 thr /s": pairs / t_b, f"{threads} thr /s": pairs / t_c,
                "speed-up": t_b / t_c, "vs kernel": t_a / t_b,
                "GB/s": op.bytes_per_pair * pairs / t_b / 1e9, "same bits": bool(same),
                "outside ms": (t_b - t_loop) * 1e3})


def main(argv=None) -> None:
    bench = Benchmark(__file__, __doc__, repeat=9, formats=FORMATS)
    bench.parser.add_argument("--n", type=int, nargs="+", default=[20_000, 200_000],
                              help="particles asked of the lattice (default 20000 200000)")
    bench.parser.add_argument("--no-numpy", action="store_true", help="skip the slow numpy twin")
    args = bench.parse(argv)
    rng = np.random.default_rng(12345)
    threads = min(2, args.threads)
    bench.formats.update({f"{threads} thr /s": ".3e"})
    bench.note(threads_compared=f"1 and {threads}",
               copy_GB_per_s=copy_bandwidth(80_000_000, args.repeat) / 1e9)
    cases = []
    for n_target in args.n:
        x, dx = lattice(n_target, rng)
        n = len(x)
        h = 1.15 * dx
        list_time = best(lambda: find_neighbours(x, h), 3, warm=True)
        nl = find_neighbours(x, h)
        cases.append((x, np.full(n, dx**3), np.ones(n), h, rng.random(n), 1.0 + rng.random(n),
                      nl, list_time))
    try:
        kernel_loop_rows(bench, cases, args.repeat, not args.no_numpy, threads)
        fixed_rows(bench, cases, args.repeat, threads)
    finally:
        numba.set_num_threads(args.threads)
    bench.finish()


if __name__ == "__main__":
    main()
