"""Assembling the conduction operator from 8 to 1e6 particles: wall time, memory, eigen-limit.

For each N: a periodic cubic lattice (1D, or 3D with n^3 particles), the cubic kernel at
h = 1.5 spacings, the neighbour list (timed alone) and Brookshaw's assembled operator with its
images and summation density (`sphverify.stability.operator_matrix`, timed). Printed: wall
times (the best of ``--repeat`` calls after a warm-up call), the bytes of the operator's CSR
arrays (data, indices, indptr), the peak resident set of the process so far
(`resource.getrusage`, a high-water mark: it only grows along the table), and the eigen-limit dt kappa/spacing^2 of modified Euler (ARPACK's largest eigenvalue
of the mass-symmetrised operator) up to ``--eigen-max`` particles (on a lattice the
top of the spectrum is clustered and ARPACK converges slowly: N = 32768 in 1D took over 4
minutes). The 3D series starts at 4^3: a periodic box of 2 or 3 spacings is smaller than
the operator's reach (3 spacings).

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/bench_particle_number.py \\
        [--max-n 1000000] [--eigen-max 5000] [--dims 1 3] [--repeat 1] [--json OUT]
"""

from __future__ import annotations

import resource

from harness import Benchmark, best   # benchmarks/harness.py (the script's directory)

from sphverify.sph.neighbours import find_neighbours
from sphverify.stability import eigen_limit, operator_matrix, particle_set

H_FACTOR = 1.5


def sizes(dim, max_n):
    if dim == 1:
        n, out = 8, []
        while n <= max_n:
            out.append(n)
            n *= 8
        return out + ([max_n] if out[-1] != max_n else [])
    return [n for n in (4, 8, 16, 32, 64, 100) if n**3 <= max_n]


def main(argv=None):
    bench = Benchmark(__file__, __doc__, repeat=1, formats={
        "neighbours s": ".3f", "operator s": ".3f", "bytes/row": ".1f", "peak RSS MB": ".1f",
        "eigen": ".5f"})
    bench.parser.add_argument("--max-n", type=int, default=1_000_000)
    bench.parser.add_argument("--eigen-max", type=int, default=5_000)
    bench.parser.add_argument("--dims", type=int, nargs="+", default=[1, 3])
    args = bench.parse(argv)
    for dim in args.dims:
        for n in sizes(dim, args.max_n):
            pset = particle_set("lattice", n, dim)
            t_nl = best(lambda: find_neighbours(pset.x, H_FACTOR, kernel="cubic"), args.repeat)
            t_op = best(lambda: operator_matrix(pset, kernel="cubic", h_factor=H_FACTOR),
                        args.repeat)
            A, m = operator_matrix(pset, kernel="cubic", h_factor=H_FACTOR)
            csr = A.data.nbytes + A.indices.nbytes + A.indptr.nbytes
            rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # kB on Linux
            eigen = (eigen_limit(A, m, "modified-euler", symmetric=True)
                     if pset.n <= args.eigen_max else None)
            bench.row(d=dim, N=pset.n, **{"neighbours s": t_nl, "operator s": t_op,
                                           "CSR bytes": csr, "bytes/row": csr / pset.n,
                                           "peak RSS MB": rss, "eigen": eigen})
    bench.finish()


if __name__ == "__main__":
    main()
