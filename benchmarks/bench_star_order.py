"""The balanced SPH star (scene ``sph-star``, its defaults) over particle number: the
inner-half error's observed order in N, with its standard error.

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python benchmarks/bench_star_order.py [--n 1000 2000 4000 8000] [--json OUT]

Each count is one relaxation of the default star (``solve(make_scene("sph-star"), "sph",
N)``: ``thermal = split``, the grey layer, eta 0.95, softening 0.5), after one untimed
evaluation of a ``--warm-up``-particle star's initial state (numba's compilation, and the
tree's above :data:`~sphverify.methods.star.DIRECT_MAX` particles, outside the figures). A row
per count: wall and CPU seconds of the relaxation, steps and thermal solves, the balance
L/int eps dm - 1 at the stop, L_sph/L_ode, the 5 % radius of T and rho (``within_5pct``,
in R_ode), their inner-half relative L2 errors (``l2_inner``, volume weighted) and their
per-particle rms relative errors inside 0.3 R_ode and R_ode/2 (``rms_inner``; the targets
are 1.5 % and 2 %), each printed as it finishes. A star that does not relax
(``StarNotRelaxed``) is a row with its error, left out of the fits.

Under the table: per error, the least-squares order p of error ~ N^-p over the relaxed
counts (:func:`sphverify.verify.fit_order`) with its standard error (infinite with two
counts), and the order in N^(1/3), the particles per radius (the inverse mean spacing:
three times p). Second order in the spacing is p = 2/3.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from harness import Benchmark, warm_star   # benchmarks/harness.py (the script's directory)

from sphverify.catalogue import make_scene
from sphverify.methods import solve
from sphverify.methods.star import DIRECT_MAX, StarNotRelaxed
from sphverify.verify import fit_order
from sphverify.verify.profile import RMS_RADII

#: the default counts: 1000 (the sph-star case's) doubling to 8000
COUNTS = (1000, 2000, 4000, 8000)
FIELDS = ("T", "rho")


def figures(solution, cpu_s: float) -> dict:
    """The row of one relaxed star (module doc), from its Solution's meta and the CPU
    seconds its solve took."""
    meta = solution.meta
    balance = meta["history"]["balance"][-1]
    row = {"particles": meta["particles"], "wall s": solution.cost.wall_s, "cpu s": cpu_s,
           "steps": meta["steps"], "solves": len(meta["thermal_solves"]),
           "balance": np.nan if balance is None else float(balance),
           "L/L_ode": meta["luminosity"] / meta["luminosity_ode"]}
    for name in FIELDS:
        row[f"{name} within 5%"] = meta["within_5pct"][name]
    for name in FIELDS:
        row[f"L2 {name}"] = meta["l2_inner"][name]
    for edge in RMS_RADII:
        for name in FIELDS:
            row[f"rms {name} <{edge:g}R"] = meta["rms_inner"][name][f"{edge:g}"]
    return row


def orders(rows) -> dict:
    """Per error column (``L2 ...``, ``rms ...``), the order fits over the relaxed rows (module
    doc): ``{column: {"N": [p, se], "N^(1/3)": [3p, 3se]}}``, p of error ~ N^-p; empty with
    fewer than two relaxed rows."""
    relaxed = [r for r in rows if "error" not in r]
    if len(relaxed) < 2:
        return {}
    N = np.array([r["particles"] for r in relaxed], dtype=float)
    out = {}
    for column in [c for c in relaxed[0] if c.startswith(("L2 ", "rms "))]:
        errors = np.array([r[column] for r in relaxed], dtype=float)
        if not np.all(np.isfinite(errors) & (errors > 0)):
            continue  # an exact profile has no order (log 0)
        in_n, per_radius = fit_order(N, errors), fit_order(np.cbrt(N), errors)
        out[column] = {"N": [in_n.order, in_n.stderr],
                       "N^(1/3)": [per_radius.order, per_radius.stderr]}
    return out


def main(argv=None):
    bench = Benchmark(__file__, __doc__, repeat=1, formats={
        "wall s": ".1f", "cpu s": ".1f", "balance": "+.4f", "L/L_ode": ".3f",
        "T within 5%": ".2f", "rho within 5%": ".2f", **{c: ".4f" for c in
                                          ["L2 T", "L2 rho"] + [f"rms {f} <{e:g}R" for e in
                                                                RMS_RADII for f in FIELDS]}})
    bench.parser.add_argument("--n", type=int, nargs="+", default=list(COUNTS), metavar="N",
                              help="particle counts (default %(default)s)")
    bench.parser.add_argument("--warm-up", type=int, default=200, metavar="N",
                              help="evaluate an N-particle star's initial state first, untimed "
                                   "(default 200; 0: none)")
    args = bench.parse(argv)
    if args.repeat != 1:
        bench.parser.error("--repeat: each count is one relaxation (a star takes minutes)")
    if args.warm_up:
        warm_star(args.warm_up)  # compilation, outside the figures
        if max(args.n) > DIRECT_MAX:
            warm_star(args.warm_up, {"gravity": "tree"})  # the tree's jitclass is not cached
    scene = make_scene("sph-star")
    for n in args.n:
        start, cpu = time.perf_counter(), time.process_time()
        try:
            solution = solve(scene, "sph", n, {})
        except StarNotRelaxed as err:
            row = bench.row(n=n, error=f"raised after {time.perf_counter() - start:.0f} s: "
                                       f"{str(err).splitlines()[0]}")
        else:
            row = bench.row(n=n, **figures(solution, time.process_time() - cpu))
        # each row as it finishes: a long sweep stopped early keeps what it measured
        print(f"done: {row}", file=sys.stderr, flush=True)
    fits = orders(bench.rows)
    bench.note(**{"fitted counts": [r["particles"] for r in bench.rows if "error" not in r]})
    if not fits:
        bench.note(order="fewer than two stars relaxed: no order fitted")
    for column, fit in fits.items():
        # four decimals of an order are ample; the record keeps the same numbers
        bench.note(**{f"order of {column} [p, se]": {
            key: [round(value, 4) for value in pair] for key, pair in fit.items()}})
    bench.finish()


if __name__ == "__main__":
    main()
