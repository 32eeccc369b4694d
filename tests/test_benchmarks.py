"""The benchmark suite's scripts: each answers ``--help`` through the shared harness, and no
script in benchmarks/ does work when imported (no output, no relaxation, no timing)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BENCHMARKS = ROOT / "benchmarks"
SUITE = sorted(p for p in BENCHMARKS.glob("*.py") if p.name not in ("__init__.py", "harness.py"))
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
    for path in [*SUITE, *INVESTIGATIONS, BENCHMARKS / "harness.py"]:
        text = path.read_text()
        assert "from tests" not in text and "import tests" not in text, path.name


@pytest.mark.parametrize("path", SUITE, ids=lambda p: p.stem)
def test_suite_benchmark_help_names_the_harness_options(probe, path):
    code, text = probe["helps"][str(path)]
    assert code in (0, None), text
    for option in ("--repeat", "--threads", "--json"):
        assert option in text, f"{path.name} --help lacks {option}"
