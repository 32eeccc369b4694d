"""Cost of the SPH star (scene ``sph-star``) per particle number and option set: wall time,
steps, the stopping time, the thermal balance at the stop and the figures of merit the
report's star section tabulates (:mod:`sphverify.report.star`).

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python benchmarks/bench_star.py [--records DIR] [--json OUT] N[:masses[:balance_tolerance]] ...

e.g. ``1000 1000:variable 2000:equal:0.99``. Each run is one relaxation, after one untimed
evaluation of a ``--warm-up``-particle star's initial state (the march's numba compilation
outside the figures; ``--warm-up 0`` leaves it in the first run's wall time, as in a fresh
report worker). ``--records DIR`` writes each run's
record (the report's stored form) to ``DIR``.

    python benchmarks/bench_star.py --section [--quick] [--workers 2] [--out DIR] [--store PATH]

builds the report's star section (:mod:`sphverify.report.star`) alone in the report's pool
of ``--workers`` processes (every run computed, unless ``--store`` names a results store
holding it: then it is reused, and the runs computed are kept there) and tabulates its wall time, each
run's wall time and steps, and writes the section to ``DIR/README.md`` (default
``star-section``) with its figures.
"""

import json
import time
from pathlib import Path

from harness import Benchmark, warm_star   # benchmarks/harness.py (the script's directory)

from sphverify.methods import solve
from sphverify.catalogue import make_scene
from sphverify.sweep import record_of


def parse(spec: str):
    parts = spec.split(":")
    options = {}
    if len(parts) > 1 and parts[1]:
        options["masses"] = parts[1]
    if len(parts) > 2 and parts[2]:
        options["balance_tolerance"] = float(parts[2])
    return int(parts[0]), options


def section(bench, args):
    from sphverify.report.build import _pool, _Shared
    from sphverify.report.star import collect_star_study, render_star_section, start_star_study

    store = None
    if args.store:
        from sphverify.store import ResultStore

        store = ResultStore(args.store)
    out = Path(args.out)
    start = time.perf_counter()
    executor = _Shared(_pool(args.workers)) if args.workers > 1 else None
    try:
        data = collect_star_study(start_star_study(args.quick, store, executor))
    finally:
        if executor is not None:
            executor.shutdown()
    text = render_star_section(data, out / "fig")
    out.mkdir(parents=True, exist_ok=True)
    (out / "README.md").write_text(text)
    bench.note(**{"section wall s": time.perf_counter() - start, "workers": args.workers,
                  "quick": args.quick})
    # with one worker every run is relaxed in this process, so its CPU time is the section's
    if args.workers == 1:
        bench.note(**{"section cpu s": time.process_time()})
    for run in data.runs:
        if "error" in run:
            bench.row(masses=run["masses"], n=run["n"], error=run["error"])
        else:
            bench.row(masses=run["masses"], n=run["n"], particles=run["particles"],
                      **{"wall s": run["wall_s"]}, steps=run["steps"], balance=run["balance"])


def runs(bench, args):
    scene = make_scene("sph-star")
    records = Path(args.records) if args.records else None
    if records is not None:
        records.mkdir(parents=True, exist_ok=True)
    if args.warm_up:
        warm_star(args.warm_up)  # compilation, outside the figures
    for spec in args.specs:
        n, options = parse(spec)
        start, cpu = time.perf_counter(), time.process_time()
        try:
            solution = solve(scene, "sph", n, options)
        except ValueError as err:
            bench.row(n=n, options=json.dumps(options),
                      error=f"raised after {time.perf_counter() - start:.0f} s: {err}")
            continue
        record = record_of(solution, scene)
        meta = record["meta"]
        bench.row(n=n, options=json.dumps(options), particles=meta["particles"],
                  **{"wall s": record["wall_s"], "cpu s": time.process_time() - cpu,
                     "steps": record["steps"], "t": meta["time"],
                     "balance": meta["history"]["balance"][-1],
                     "R/R_ode": meta["radius"] / meta["radius_ode"],
                     "L/L_ode": meta["luminosity"] / meta["luminosity_ode"],
                     "L2(T)": record["errors"]["l2"]})
        if records is not None:
            name = f"star-{n}-{options.get('masses', 'equal')}-" \
                   f"{options.get('balance_tolerance', 'default')}.json"
            (records / name).write_text(json.dumps(record))


def main(argv=None):
    bench = Benchmark(__file__, __doc__, repeat=1, formats={
        "wall s": ".1f", "cpu s": ".1f", "t": ".2f", "balance": ".3f", "R/R_ode": ".3f",
        "L/L_ode": ".3f", "L2(T)": ".4f", "section wall s": ".0f", "section cpu s": ".0f"})
    p = bench.parser
    p.add_argument("specs", nargs="*", default=["1000"], metavar="N[:masses[:tolerance]]",
                   help="star runs (default 1000)")
    p.add_argument("--warm-up", type=int, default=200, metavar="N",
                   help="evaluate an N-particle star's initial state first, untimed "
                        "(default 200; 0: none)")
    p.add_argument("--records", metavar="DIR", help="write each run's stored record to DIR")
    p.add_argument("--section", action="store_true", help="build the report's star section")
    p.add_argument("--quick", action="store_true", help="with --section: the quick report's")
    p.add_argument("--workers", type=int, default=2, help="with --section (default 2)")
    p.add_argument("--out", default="star-section", help="with --section (default star-section)")
    p.add_argument("--store", help="with --section: a results store to reuse and fill")
    args = bench.parse(argv)
    (section if args.section else runs)(bench, args)
    bench.finish()


if __name__ == "__main__":
    main()
