"""The benchmark suite's scripts: each answers ``--help`` through the shared harness, and no
script in benchmarks/ does work when imported (no output, no relaxation, no timing);
``bench_star_order``'s order fit on rows of a known order, and (slow) the script on two tiny
stars."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BENCHMARKS = ROOT / "benchmarks"
#: the files of benchmarks/ that are no scripts: the package's marker and the modules the
#: scripts import
LIBRARY = ("__init__.py", "harness.py", "reference_neighbours.py")
SUITE = sorted(p for p in BENCHMARKS.glob("*.py") if p.name not in LIBRARY)
INVESTIGATIONS = sorted(p for p in (BENCHMARKS / "investigations").glob("star_*.py"))

# one interpreter imports every module, each with its output captured and its time taken,
# then runs each suite script as ``python benchmarks/x.py --help`` would (runpy, __main__)
_PROBE = r"""
import contextlib, importlib, io, json, runpy, sys, time
sys.path.insert(0, sys.argv[1])          # the suite's scripts import ``harness``
import numpy, sphverify.methods           # the shared imports, outside the modules' times
imports, helps = {}, {}
for name in sys.argv[2:]:
    if name.endswith(".py"):
        continue
    buffer, start = io.StringIO(), time.perf_counter()
    with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(buffer):
        importlib.import_module(name)
    imports[name] = [time.perf_counter() - start, buffer.getvalue()]
for path in sys.argv[2:]:
    if not path.endswith(".py"):
        continue
    buffer, code = io.StringIO(), None
    sys.argv = [path, "--help"]
    with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(buffer):
        try:
            runpy.run_path(path, run_name="__main__")
        except SystemExit as stop:
            code = stop.code
    helps[path] = [code, buffer.getvalue()]
print(json.dumps({"imports": imports, "helps": helps}))
"""


@pytest.fixture(scope="module")
def probe():
    names = [p.stem for p in SUITE] + [f"benchmarks.investigations.{p.stem}"
                                       for p in INVESTIGATIONS]
    done = subprocess.run([sys.executable, "-c", _PROBE, str(BENCHMARKS), *names,
                           *(str(p) for p in SUITE)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_suite_and_the_investigations_are_found():
    names = {p.stem for p in SUITE}
    assert {"bench_conduction", "bench_gravity", "bench_hydro", "bench_pysph",
            "bench_star"} <= names
    assert not any(n.startswith("star_") for n in names), "investigations belong in investigations/"
    assert len(INVESTIGATIONS) >= 8
    assert not (BENCHMARKS / "_timing.py").exists()


def test_nothing_in_benchmarks_runs_at_import(probe):
    assert len(probe["imports"]) == len(SUITE) + len(INVESTIGATIONS)
    for name, (seconds, printed) in probe["imports"].items():
        assert printed == "", f"{name} printed at import: {printed[:200]!r}"
        assert seconds < 3.0, f"{name} took {seconds:.1f} s to import"


def test_no_benchmark_imports_the_tests():
    for path in [*SUITE, *INVESTIGATIONS, *(BENCHMARKS / name for name in LIBRARY)]:
        text = path.read_text()
        assert "from tests" not in text and "import tests" not in text, path.name


@pytest.mark.parametrize("path", SUITE, ids=lambda p: p.stem)
def test_suite_benchmark_help_names_the_harness_options(probe, path):
    code, text = probe["helps"][str(path)]
    assert code in (0, None), text
    for option in ("--repeat", "--threads", "--json"):
        assert option in text, f"{path.name} --help lacks {option}"


# -- bench_star_order: the balanced star's order in N -----------------------------------------

def _bench_star_order():
    sys.path.insert(0, str(BENCHMARKS))  # the suite's scripts import ``harness``
    try:
        import bench_star_order
    finally:
        sys.path.remove(str(BENCHMARKS))
    return bench_star_order


def test_star_order_fits_the_order_the_rows_converge_with():
    # rows whose errors are c N^-p exactly: the fit recovers p in N and 3p in N^(1/3) (the
    # particles per radius) to rounding, with a zero standard error on a straight line; a
    # star that did not relax is left out of the fit
    bench = _bench_star_order()
    rows = [{"n": n, "particles": n, "L2 T": 0.5 * n ** (-2 / 3), "rms rho <0.5R": 3 * n**-0.25}
            for n in (1000, 2000, 4000)] + [{"n": 8000, "error": "raised after 1 s: budget"}]
    fits = bench.orders(rows)
    assert set(fits) == {"L2 T", "rms rho <0.5R"}
    assert fits["L2 T"]["N"][0] == pytest.approx(2 / 3, abs=1e-12)
    assert fits["L2 T"]["N^(1/3)"][0] == pytest.approx(2.0, abs=1e-12)
    assert fits["rms rho <0.5R"]["N"][0] == pytest.approx(0.25, abs=1e-12)
    assert fits["L2 T"]["N"][1] == pytest.approx(0.0, abs=1e-12)
    assert bench.orders(rows[:1] + rows[3:]) == {}  # one relaxed star: no order


def _run_star_order(tmp_path, *counts):
    out = tmp_path / "order.json"
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, str(BENCHMARKS / "bench_star_order.py"), "--n",
                           *map(str, counts), "--warm-up", "0", "--json", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr
    return json.loads(out.read_text())


@pytest.mark.slow
def test_star_order_runs_two_tiny_stars_and_fits_their_order(tmp_path):
    # slow: 200 and 300 particles take 15 s with numba's cache warm on an idle core, 25 s
    # and more on the shared two (the default suite's budget is under 20 s a test). Each row
    # holds every figure the module doc lists, each star stopped in balance (|balance|
    # below the default tolerance 1 %), and two stars give an order with no standard error
    # (a line through two points; inf is null in the record)
    record = _run_star_order(tmp_path, 200, 300)
    assert record["benchmark"] == "bench_star_order" and record["threads"] == 1
    rows = record["figures"]
    assert [row["particles"] for row in rows] == [200, 300]
    for row in rows:
        assert "error" not in row
        for column in ("wall s", "cpu s", "steps", "solves", "L/L_ode", "T within 5%",
                       "rho within 5%", "L2 T", "L2 rho", "rms T <0.3R", "rms rho <0.3R",
                       "rms T <0.5R", "rms rho <0.5R"):
            assert column in row, column
        assert abs(row["balance"]) < 0.01
        assert 0 < row["rms T <0.3R"] < 1 and 0 < row["L2 rho"] < 1
    assert record["notes"]["fitted counts"] == [200, 300]
    fit = record["notes"]["order of L2 T [p, se]"]
    assert math.isfinite(fit["N"][0]) and fit["N"][1] is None
    assert fit["N^(1/3)"][0] == pytest.approx(3 * fit["N"][0], abs=1e-3)  # 4-decimal rounding
