"""Cost of the SPH star (scene ``sph-star``) per particle number and option set: wall time,
steps, the stopping time, the thermal balance at the stop and the figures of merit the
report's star section tabulates (:mod:`sphverify.report.star`).

    PYTHONPATH=. NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python benchmarks/bench_star.py [--json DIR] N[:masses[:balance_tolerance]] ...

e.g. ``1000 1000:variable 2000:equal:0.99``. Each run is one relaxation (numba compilation
included in the first run's wall time, as in a fresh report worker). ``--json DIR`` writes
each run's record (the report's stored form) to ``DIR``.

    PYTHONPATH=. python benchmarks/bench_star.py --section [--quick] [--workers 2] [--out DIR]
        [--store PATH]

builds the report's star section (:mod:`sphverify.report.star`) alone in the report's pool
of ``--workers`` processes (every run computed, unless ``--store`` names a results store
holding it: then it is reused, and the runs computed are kept there) and prints its wall time, each
run's wall time and steps, and writes the section to ``DIR/README.md`` (default
``star-section``) with its figures.
"""

import json
import sys
import time
from pathlib import Path

from sphverify.methods import solve
from sphverify.scene import make_scene
from sphverify.sweep import record_of


def parse(spec: str):
    parts = spec.split(":")
    options = {}
    if len(parts) > 1 and parts[1]:
        options["masses"] = parts[1]
    if len(parts) > 2 and parts[2]:
        options["balance_tolerance"] = float(parts[2])
    return int(parts[0]), options


def section(argv):
    from sphverify.report.build import _pool, _Shared
    from sphverify.report.star import collect_star_study, render_star_section, start_star_study

    quick = "--quick" in argv
    workers = int(argv[argv.index("--workers") + 1]) if "--workers" in argv else 2
    out = Path(argv[argv.index("--out") + 1]) if "--out" in argv else Path("star-section")
    store = None
    if "--store" in argv:
        from sphverify.store import ResultStore

        store = ResultStore(argv[argv.index("--store") + 1])
    start = time.perf_counter()
    executor = _Shared(_pool(workers)) if workers > 1 else None
    try:
        data = collect_star_study(start_star_study(quick, store, executor))
    finally:
        if executor is not None:
            executor.shutdown()
    text = render_star_section(data, out / "fig")
    (out / "README.md").write_text(text)
    # with one worker every run is relaxed in this process, so its CPU time is the section's
    print(f"star section{' (quick)' if quick else ''}: {time.perf_counter() - start:.0f} s "
          f"wall on {workers} worker(s)" + (f", {time.process_time():.0f} s CPU"
                                            if workers == 1 else ""))
    for run in data.runs:
        if "error" in run:
            print(f"  {run['masses']:>8} n = {run['n']:>5}: {run['error']}")
        else:
            print(f"  {run['masses']:>8} n = {run['n']:>5}: {run['particles']} particles, "
                  f"{run['wall_s']:.1f} s, {run['steps']} steps, balance {run['balance']:+.3f}")


def main(argv):
    if "--section" in argv:
        return section(argv)
    out = None
    if argv[:1] == ["--json"]:
        out, argv = Path(argv[1]), argv[2:]
        out.mkdir(parents=True, exist_ok=True)
    scene = make_scene("sph-star")
    print(f"{'n':>6} {'options':>40} {'particles':>9} {'wall s':>8} {'cpu s':>7} {'steps':>6} "
          f"{'t':>6} "
          f"{'balance':>8} {'R/R_ode':>7} {'L/L_ode':>7} {'L2(T)':>7}", flush=True)
    for spec in argv:
        n, options = parse(spec)
        start, cpu = time.perf_counter(), time.process_time()
        try:
            solution = solve(scene, "sph", n, options)
        except ValueError as err:
            print(f"{n:>6} {json.dumps(options):>40} raised after "
                  f"{time.perf_counter() - start:.0f} s: {err}", flush=True)
            continue
        record = record_of(solution, scene)
        meta = record["meta"]
        print(f"{n:>6} {json.dumps(options):>40} {meta['particles']:>9} "
              f"{record['wall_s']:>8.1f} {time.process_time() - cpu:>7.1f} "
              f"{record['steps']:>6} {meta['time']:>6.2f} "
              f"{meta['history']['balance'][-1]:>8.3f} "
              f"{meta['radius'] / meta['radius_ode']:>7.3f} "
              f"{meta['luminosity'] / meta['luminosity_ode']:>7.3f} "
              f"{record['errors']['l2']:>7.4f}", flush=True)
        if out is not None:
            name = f"star-{n}-{options.get('masses', 'equal')}-" \
                   f"{options.get('balance_tolerance', 'default')}.json"
            (out / name).write_text(json.dumps(record))


if __name__ == "__main__":
    main(sys.argv[1:])
