"""The verification report: run (or reuse from the store) the registered sweeps, then write
``reports/README.md`` and its HTML pages, ``reports/index.html`` (the summary and the contents)
and ``reports/sections/*.html`` (one page per section and per case), the figures in
``reports/fig/``.

Every case gets a table of N, errors, observed orders, cost, and its pass/fail against the band
its scene states; figures show profiles against the reference, log-log error against N with
reference slopes, and error against wall time. The free-surface and stellar sections
(:mod:`sphverify.report.surface`, :mod:`sphverify.report.stellar`) run beside the sweeps; the
radiating SPH star (:mod:`sphverify.report.star`) and the SPH sphere's convergence study
(:mod:`sphverify.report.sphere`) submit their runs first, the star's (the longest) before the
sphere's.

Every part of the report beside the cases is a :class:`Section` of :data:`SECTIONS`, in the
cases' protocol: start (plan and submit the runs, stored ones reused), then finish (collect
and render). The studies (:func:`study`) submit sweeps of their own; a one-job section
(:func:`beside`) is ``section(fig_dir, quick)``, which writes its figures into ``fig_dir`` and
returns its markdown (it runs in the pool). Its heavy computations are functions of plain
arguments that return data, decorated with :func:`sphverify.store.stored`::

    from sphverify.store import stored

    @stored
    def _luminosities(resolutions: list[int]) -> dict: ...

The report runs each section inside :func:`sphverify.store.using_values` with the values of
its store for the current code, and puts the values a section computed into the store as soon
as the section ends; a report re-rendered from a filled store with the same code then
recomputes nothing and only formats the tables and draws the figures from the stored data. A
section without stored functions still works; it is recomputed every time.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import platform
import re
import time
import threading
import traceback
from collections import Counter
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

from tqdm import tqdm

from sphverify.pools import stop_pool
from sphverify.report.case_section import CaseResult, finish_case, start_case
from sphverify.report.case_section import CONFIRMED, FAIL, OBSERVED, PASS, REFUTED, STALLED
from sphverify.report.cases import GROUPS, ReportCase, group_of, report_cases
from sphverify.report.claims import bar_findings
from sphverify.report.render import slug, table, write_html
from sphverify.report.sphere import TITLE as SPHERE_TITLE
from sphverify.report.sphere import finish_sphere_study, sphere_summary, start_sphere_study
from sphverify.report.stability import TITLE as STABILITY_TITLE
from sphverify.report.stability import stability_section
from sphverify.report.star import TITLE as STAR_TITLE
from sphverify.report.star import finish_star_study, start_star_study
from sphverify.report.stellar import TITLE as STELLAR_TITLE
from sphverify.report.stellar import stellar_section
from sphverify.report.surface import TITLE as SURFACE_TITLE
from sphverify.report.surface import surface_section
from sphverify.store import (ResultStore, StoredValues, git_commit, software_versions,
                             using_values)
from sphverify.sweep import submit

__all__ = ["write_report", "cases_with_methods", "SECTIONS", "Section", "beside", "study"]


def _surface(fig_dir: Path, quick: bool) -> str:
    return surface_section(fig_dir, quick=quick)


def _stellar(fig_dir: Path, quick: bool) -> str:
    return stellar_section(fig_dir)




def _section_job(section, fig_dir: Path, quick: bool, values: StoredValues):
    """Run ``section`` reading the stored ``values``; its markdown and the values it computed."""
    with using_values(values):
        markdown = section(fig_dir, quick)
    return markdown, values


def _start_section(executor, store: ResultStore | None, section, fig_dir: Path, quick: bool):
    """Submit a section; its new values go into ``store`` as soon as it ends (a report killed
    later keeps them)."""
    values = store.values() if store is not None else StoredValues()
    future = submit(executor, _section_job, section, fig_dir, quick, values)
    if store is not None and isinstance(future, Future):
        future.add_done_callback(lambda f: f.exception() is None
                                 and store.put_values(f.result()[1].new))
    return future


def _finish_section(future, store: ResultStore | None) -> str:
    markdown, values = future.result()
    if store is not None and not isinstance(future, Future):
        store.put_values(values.new)  # computed in this process, on demand
    # sections name their figures (and their data) by bare file name in fig_dir; the report
    # sits above
    return re.sub(r"\]\(([^)/]+\.(?:png|csv))\)", r"](fig/\1)", markdown)


@dataclass(frozen=True)
class Section:
    """A part of the report beside the cases, in the cases' protocol (plan and submit the
    runs, then collect and render): ``start(quick, store, executor, fig_dir)`` submits its
    runs (stored ones reused) and returns a handle, ``finish(handle, fig_dir, store)``
    collects them and returns the section's markdown; ``summary(handle)``, if given, the
    lines it adds to the report's summary (after ``finish``). Sections start in ``priority``
    order (the pool is first in, first out) and appear in the order of :data:`SECTIONS`."""

    title: str
    start: Callable
    finish: Callable
    priority: int = 0
    summary: Callable | None = None


def beside(title: str, section: Callable[[Path, bool], str]) -> Section:
    """A section computed as one job in the pool, ``section(fig_dir, quick) -> markdown``,
    its stored functions' values read from and put into the store (module doc)."""
    return Section(title, lambda quick, store, executor, fig_dir:
                   _start_section(executor, store, section, fig_dir, quick),
                   lambda future, fig_dir, store: _finish_section(future, store))


def study(title: str, start: Callable, finish: Callable, priority: int,
          summary: Callable | None = None) -> Section:
    """A section whose runs are sweeps of their own, ``start(quick, store, executor)`` and
    ``finish(started, fig_dir) -> markdown`` (the SPH sphere and the radiating star), and
    ``summary(started) -> lines`` for the report's summary."""
    return Section(title, lambda quick, store, executor, fig_dir:
                   start(quick, store, executor),
                   lambda started, fig_dir, store: finish(started, fig_dir), priority, summary)


#: the heat diffusion cases' section: a page per case in the HTML
CASES_TITLE = "Heat diffusion cases"

#: the sections beside the cases, in the report's order; the studies' largest runs go to the
#: pool after the one-job sections and before the cases, the star's (the longest) first
SECTIONS = (study(SPHERE_TITLE, start_sphere_study, finish_sphere_study, priority=2,
                  summary=sphere_summary),
            beside(SURFACE_TITLE, _surface),
            beside(STELLAR_TITLE, _stellar),
            study(STAR_TITLE, start_star_study, finish_star_study, priority=1),
            beside(STABILITY_TITLE, stability_section))


#: thread counts of the BLAS libraries and numba in the report's worker processes: the
#: workers already fill the cores (numba's parallel loops, e.g. the star's direct gravity,
#: would put two threads on each of them), a threaded dot product sums in an order that
#: depends on the count, and each run's recorded cost is then one thread's
WORKER_ENVIRONMENT = {"OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                      "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def _pool(workers: int) -> ProcessPoolExecutor:
    """A process pool whose workers start from a fresh interpreter (``forkserver``): forking a
    process in which numba's OpenMP layer has started breaks the pool, and a fresh worker
    reads :data:`WORKER_ENVIRONMENT` before numpy loads its BLAS."""
    saved = {key: os.environ.get(key) for key in WORKER_ENVIRONMENT}
    os.environ.update(WORKER_ENVIRONMENT)
    try:
        pool = ProcessPoolExecutor(max_workers=workers,
                                   mp_context=multiprocessing.get_context("forkserver"))
        pool.submit(os.getpid).result()  # start the server and a worker with this environment
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
    return pool


class _Shared(Executor):
    """An executor that runs each distinct job once: the case sections and the SPH sphere
    study submit some of the same runs and reference runs, which then share one future.
    With ``progress`` a bar counts the report's jobs done against those submitted, with an
    estimate of the time left."""

    def __init__(self, executor: Executor, progress: bool = False):
        self._executor = executor
        self._futures: dict[str, Future] = {}
        self._bar = tqdm(total=0, desc="report jobs", unit="job", disable=not progress)
        self._lock = threading.Lock()

    def submit(self, fn, /, *args, **kwargs):
        key = json.dumps([fn.__module__, fn.__qualname__, args, kwargs], sort_keys=True,
                         default=repr)
        if key not in self._futures:
            future = self._executor.submit(fn, *args, **kwargs)
            self._futures[key] = future
            with self._lock:
                self._bar.total += 1
                self._bar.refresh()
            future.add_done_callback(self._done)
        return self._futures[key]

    def _done(self, future):
        with self._lock:
            self._bar.update(1)

    def close(self):
        """Close the progress bar (the wrapped executor is its owner's to shut down)."""
        self._bar.close()

    def shutdown(self, wait=True, **kwargs):
        self.close()
        self._executor.shutdown(wait=wait, **kwargs)


_SUMMARY_HEADER = ["case", "method", "finest N", "finest error", "order", "expected", "verdict"]


def _summary(results: dict[str, CaseResult], studies: list[str] = ()) -> list[str]:
    """The summary: verdict counts, then one table per group of what the cases verify, then
    the studies' lines (``studies``)."""
    groups: dict[str, list] = {}
    for result in results.values():
        groups.setdefault(group_of(result.case.scene), []).extend(result.summary)
    counts = Counter(_counted(row[-1]) for rows in groups.values() for row in rows)
    lines = ["## Summary", "", *_overview(results),
             "Verdicts: " + ", ".join(f"{counts[label]} {label}" for label in
                                      (PASS, STALLED, FAIL, CONFIRMED, REFUTED, OBSERVED)
                                      if counts[label]) + ". "
             "PASS: the fitted order and the finest pair's local order inside the band the "
             "scene states, and the finest error under its bound; *stalled at N*: the bound "
             "and the fitted order hold but the finest pair's order falls below the band (the "
             "sweep has left its asymptotic range: an error floor); FAIL: anything else; "
             "*predicted failure, confirmed / refuted*: a negative result (the paper's "
             "double summation, a source that keeps the lattice defect) that should fail its "
             "band; *observed*: no expectation, no verdict.", ""]
    for title in [t for t, _ in GROUPS] + ["Other"]:
        if title in groups:
            lines += [f"### {title}", "", table(_SUMMARY_HEADER, groups[title]), ""]
    return lines + list(studies)


_SHORT = {CONFIRMED: "confirmed", REFUTED: "refuted"}


def _counted(verdict: str) -> str:
    """A summary verdict as counted: ``stalled at N = 12`` counts as stalled."""
    verdict = verdict.replace(" (preview)", "")
    return STALLED if verdict.startswith("stalled at N") else verdict


def _overview(results: dict[str, CaseResult]) -> list[str]:
    """One screen: case x method, each cell the verdict, the fitted order and the finest
    error; the case names link to their sections."""
    methods: list[str] = []
    cells: dict[str, dict[str, str]] = {}
    for result in results.values():
        title = f"[{result.case.title}](#{slug(result.case.title)})"
        for _, method, _, error, fitted, _, verdict in result.summary:
            if method not in methods:
                methods.append(method)
            verdict = verdict.replace(" (preview)", "")
            cells.setdefault(title, {})[method] = (f"{_SHORT.get(verdict, verdict)}: "
                                                   f"{fitted}, {error}")
    columns = sorted(methods, key=lambda m: (m != "sph", m))
    rows = [[title] + [row.get(m, "") for m in columns] for title, row in cells.items()]
    return ["Each cell: verdict: fitted order, finest error.", "",
            table(["case"] + columns, rows), ""]


def _contents(body: list[str]) -> str:
    """A table of contents of the report's sections (links work on GitHub and in the HTML)."""
    titles = [line[3:] for block in body for line in block.splitlines()
              if line.startswith("## ")]  # sections arrive as whole markdown blocks
    seen, entries = set(), []
    for title in titles:
        if title not in seen:
            seen.add(title)
            entries.append(f"- [{title}](#{slug(title)})")
    return "## Contents\n\n" + "\n".join(entries) + "\n\n"


def _error_section(title: str, err: Exception, level: str = "###") -> str:
    return (f"{level} {title}\n\n**ERROR**: `{type(err).__name__}: {err}`\n\n```\n"
            f"{''.join(traceback.format_exception(err, limit=-4))}\n```\n")


def _header(quick: bool, elapsed: float) -> str:
    versions = software_versions()
    return "\n".join([
        "# sphverify verification report",
        "",
        f"Generated by `sphverify report{' --quick' if quick else ''}` in {elapsed:.0f} s at "
        f"git commit `{git_commit()}` on "
        f"{platform.machine()} with {os.cpu_count()} cores "
        f"({platform.python_implementation()} {versions['python']}); "
        + ", ".join(f"{k} {v}" for k, v in versions.items() if k != "python") + ". "
        "Reproduce it with the same command from that commit (`pip install -e .`); a run "
        "already in the results store is reused when nothing that shapes it changed.",
        "",
        "Errors are relative (L1 and L2 volume-weighted, Linf by the maximum) on each method's "
        "own points against the exact solution or, where there is none, the scene's reference "
        "method at a finer resolution (four times the finest unless the scene says). Orders "
        "are fitted by least squares on "
        "log(error) against log(N). PASS needs the fitted order in the band, the local order "
        "of the finest pair in the band too (the asymptotic range) and the finest error below "
        "its bound; \"stalled at N = n\" is a fit in its band whose finest pair is not; FAIL "
        "is anything else. Wall times exclude the first-call cost (numba's compilation, first "
        "imports): each process solves a set-up once, untimed, at its smallest resolution "
        "before the timed runs (the SPH star excepted). Each grid case also has a grid "
        "convergence index table (Roache) of the volume-weighted mean temperature, its data "
        "beside the figures in fig/, and a case measured against a pinned reference names "
        "the file, its settings and its estimated error.",
        "",
    ])


def cases_with_methods(cases: list[ReportCase], methods) -> list[ReportCase]:
    """The cases solved by any of ``methods`` (built-in or third-party), each restricted to
    them; a name that is no method raises ``ValueError`` naming it."""
    from sphverify.methods import get_method
    from sphverify.catalogue import make_scene

    for name in methods:
        get_method(name)
    kept = []
    for case in cases:
        available = case.methods or make_scene(case.scene, case.overrides).methods
        # a case that sets options is an SPH variant: for other methods it repeats a case
        chosen = tuple(m for m in available if m in methods and (m == "sph" or not case.options))
        if chosen:
            kept.append(replace(case, methods=chosen))
    return kept


def write_report(out: Path, *, quick: bool = False, store: ResultStore | None = None,
                 workers: int = 2, cases: list[ReportCase] | None = None,
                 sphere_study: bool = True, star_study: bool = True, methods=None,
                 executor: Executor | None = None, progress: bool = False) -> list[Path]:
    """Run every case (reusing stored runs) and write ``out/README.md`` and the HTML pages,
    ``out/index.html`` and ``out/sections/*.html`` (:func:`~sphverify.report.render.write_html`);
    the paths of the markdown and the index page.

    ``cases`` replaces the catalogue; ``sphere_study`` adds the SPH sphere's convergence
    section (:mod:`sphverify.report.sphere`), ``star_study`` the radiating SPH star's
    (:mod:`sphverify.report.star`). ``methods`` (names) keeps only the cases those
    methods solve, run by those methods alone, and leaves out the sections beside the sweeps
    (free surface, stellar, the SPH sphere and star studies), which are the built-in methods'
    own.
    ``executor`` (a Dask cluster's, say) runs everything instead of a pool of ``workers``.
    ``progress`` shows a bar of the report's jobs done against those submitted.

    A case that raises is shown in the report with its error, and the call then raises
    ``RuntimeError`` after writing, so a broken case is never silent.
    """
    start = time.perf_counter()
    out = Path(out)
    fig_dir = out / "fig"
    fig_dir.mkdir(parents=True, exist_ok=True)
    for old in [*fig_dir.glob("*.png"), *fig_dir.glob("*.csv")]:
        old.unlink()
    results: dict[str, CaseResult] = {}
    broken: list[str] = []
    sections: list[str] = []
    left_out = ({SPHERE_TITLE} if not sphere_study else set()) | \
        ({STAR_TITLE} if not star_study else set())
    beside_cases = [section for section in SECTIONS if section.title not in left_out]
    if methods:
        cases = cases_with_methods(cases or report_cases(), methods)
        if not cases:
            raise ValueError(f"no report case is solved by the methods {list(methods)}")
        beside_cases = []
    own_pool = executor is None and workers > 1
    pool = _pool(workers) if own_pool else None
    if own_pool:
        executor = pool
    shared = _Shared(executor, progress) if executor is not None else None
    executor = shared
    try:
        # the sections submit their runs before the cases, in priority order (SECTIONS)
        handles: dict[str, object] = {}
        for section in sorted(beside_cases, key=lambda section: section.priority):
            try:
                handles[section.title] = section.start(quick, store, executor, fig_dir)
            except Exception as err:  # shown in the report, then raised at the end
                broken.append(f"{section.title}: {type(err).__name__}: {err}")
                handles[section.title] = err
        started = []
        for case in cases or report_cases():
            try:
                started.append(start_case(case, quick, store, executor))
            except Exception as err:  # shown in the report, then raised at the end
                broken.append(f"{case.title}: {type(err).__name__}: {err}")
                sections.append(_error_section(case.title, err))
        for item in started:
            try:  # the report's own pool draws the figures (a cluster's may not see --out)
                result = finish_case(item, fig_dir, executor if own_pool else None)
            except Exception as err:
                broken.append(f"{item.case.title}: {type(err).__name__}: {err}")
                sections.append(_error_section(item.case.title, err))
                continue
            results[item.case.key] = result
            sections.append(result.markdown)
        extra, studies = [], []
        for section in beside_cases:
            handle = handles[section.title]
            try:
                if isinstance(handle, Exception):
                    raise handle
                extra.append(section.finish(handle, fig_dir, store))
            except Exception as err:
                if handle is not err:
                    broken.append(f"{section.title}: {type(err).__name__}: {err}")
                extra.append(_error_section(section.title, err, "##"))
                continue
            try:  # a summary that fails is an error in the summary; the section stands
                studies += section.summary(handle) if section.summary is not None else []
            except Exception as err:
                broken.append(f"{section.title}, its summary: {type(err).__name__}: {err}")
                studies.append(_error_section(f"{section.title}: its summary", err))
        for result in results.values():
            try:
                for figure in result.figures:
                    figure.result()
            except Exception as err:
                broken.append(f"{result.case.title}: figures: {type(err).__name__}: {err}")
    except BaseException:  # interrupted or failed: no worker may go on computing
        if pool is not None:
            stop_pool(pool)
            pool = None
        raise
    finally:
        if shared is not None:
            shared.close()
        if pool is not None:
            pool.shutdown()
    findings = "" if methods else bar_findings(results)  # the paper's claims are on SPH
    body = _summary(results, studies)
    if broken:
        body += ["**Cases that raised:** " + "; ".join(broken), ""]
    body += [f"## {CASES_TITLE}", "", findings] + sections + extra
    elapsed = time.perf_counter() - start
    text = _header(quick, elapsed) + _contents(body) + "\n".join(body)
    readme = out / "README.md"
    readme.write_text(text)
    html = write_html(text, out, "sphverify verification report",
                      paged=(slug(CASES_TITLE),))
    if broken:
        raise RuntimeError("report written, but these cases raised: " + "; ".join(broken))
    return [readme, html]
