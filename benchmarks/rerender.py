"""Time a report re-rendered from a filled store, phase by phase, in this process.

Fill a store first with ``sphverify report [--quick] --store STORE`` (the same code), then

    python benchmarks/rerender.py --store STORE [--quick] [--out DIR] [--repeat K] [--json OUT]

builds the report once (untimed: imports, caches) and then ``--repeat`` times more without a pool (every section and case in this process, so that
each phase's time is its own) and tabulates, per re-render (the phases' mean; the wall time the
best): each section beside the sweeps (the SPH sphere and star studies among them), submitted
and finished; the case sections (tables and figures); the HTML pages; the time matplotlib
spent in ``savefig``; how many runs and section values were computed rather than read (0 and
0 when the store is filled with this code: nothing recomputed). Figures are seconds on this
machine; other jobs on it change them, so the load average is in the header and the record.
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import replace
from pathlib import Path

from harness import Benchmark, best   # benchmarks/harness.py (the script's directory)
from matplotlib.figure import Figure

import sphverify.report.build as build
import sphverify.sweep as sweep_module
from sphverify.store import ResultStore

TIMES: dict[str, float] = defaultdict(float)
COUNTS: dict[str, int] = defaultdict(int)


def _timed(label, fn):
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            TIMES[label] += time.perf_counter() - start
            COUNTS[label] += 1
    return wrapper


def _instrument() -> list:
    """Wrap the report's phases with timers; the stored values computed are counted."""
    computed = []
    # each section's start (its runs submitted, the store read) and finish (tables, figures)
    build.SECTIONS = tuple(
        replace(section, start=_timed(f"section submitted: {section.title}", section.start),
                finish=_timed(f"section: {section.title}", section.finish))
        for section in build.SECTIONS)
    build.finish_case = _timed("case sections (tables, figures)", build.finish_case)
    build.start_case = _timed("case sweeps submitted (store reads)", build.start_case)
    build.write_html = _timed("HTML pages", build.write_html)
    Figure.savefig = _timed("matplotlib savefig (in the phases above)", Figure.savefig)
    sweep_module.solve = _timed("runs solved", sweep_module.solve)
    finish = build._finish_section

    def finish_section(future, store):
        computed.extend(future.result()[1].computed)
        return finish(future, store)

    build._finish_section = finish_section
    return computed


def main(argv=None) -> None:
    bench = Benchmark(__file__, __doc__, repeat=1, formats={"s": ".2f", "wall s": ".1f"})
    bench.parser.add_argument("--store", required=True)
    bench.parser.add_argument("--quick", action="store_true")
    bench.parser.add_argument("--out", default="/tmp/sphverify-rerender")
    args = bench.parse(argv)
    if not Path(args.store).exists():
        bench.parser.error(f"no store at {args.store!r}: fill one with sphverify report first")
    computed = _instrument()
    store = ResultStore(args.store)

    def render():
        build.write_report(Path(args.out), quick=args.quick, store=store, workers=1)

    render()  # warm-up: imports, numba's cache, matplotlib's fonts
    TIMES.clear(), COUNTS.clear(), computed.clear()
    wall = best(render, args.repeat, warm=False)
    bench.note(**{"wall s": wall, "quick": args.quick,
                  "runs solved": COUNTS["runs solved"] / args.repeat,
                  "section values computed": len(computed) / args.repeat})
    for label, seconds in TIMES.items():
        bench.row(phase=label, s=seconds / args.repeat, calls=COUNTS[label] / args.repeat)
    bench.finish()


if __name__ == "__main__":
    main()
