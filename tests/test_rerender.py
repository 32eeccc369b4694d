"""A report re-rendered from a filled store recomputes nothing; runs are stored as they end."""

import math
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import sphverify.report.figures as figures
import sphverify.sweep as sweep_module
from sphverify.report import build
from sphverify.report.cases import ReportCase
from sphverify.store import ResultStore, StoredValues, stored, using_values
from sphverify.sweep import start_sweep

CALLS = {"section": 0}


@stored
def _toy_values(n):
    """A section's heavy computation: counted, with an array and a non-finite number."""
    CALLS["section"] += 1
    return {"x": np.linspace(0.0, 1.0, n), "limit": math.inf}


def _toy_section(fig_dir, quick):
    values = _toy_values(4)
    return f"## Toy\n\nlast x {values['x'][-1]:g}, limit {values['limit']}\n"


def test_stored_value_is_computed_once_and_reads_back_as_computed():
    CALLS["section"] = 0
    values = StoredValues()
    with using_values(values):
        first = _toy_values(3)
        second = _toy_values(3)
        _toy_values(5)  # other arguments: another value
    assert CALLS["section"] == 2
    # the fresh value made the JSON round trip too, so both print alike; inf survives it
    assert first == second == {"x": [0.0, 0.5, 1.0], "limit": math.inf}
    assert len(values.new) == 2
    with using_values(StoredValues({k: text for k, (_, text) in values.new.items()})):
        assert _toy_values(3) == first
    assert CALLS["section"] == 2


def test_stored_value_refuses_an_object_that_is_not_data():
    @stored
    def _bad():
        return object()

    with pytest.raises(TypeError, match="JSON-able data, got object"):
        _bad()


#: the bar at two small resolutions: a case that takes a fraction of a second
TINY = [ReportCase("bar-tiny", "Bar, tiny", "bar-steady", methods=("sph",))]


def _counting_solve(counter):
    real = sweep_module.solve

    def solve(*args, **kwargs):
        counter.append(args[2])
        return real(*args, **kwargs)

    return solve


def _blank_png(fig, path):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"\x89PNG")
    figures.plt.close(fig)
    return path


@pytest.mark.parametrize("pool", [False, True])
def test_report_built_twice_from_one_store_recomputes_nothing(tmp_path, monkeypatch, pool):
    """The second report reuses every run and every section value: no solve, no section
    computation, and the same markdown (but for the header's build time). With a pool the
    section's values are stored from the future's completion, without one in process."""
    solves = []
    monkeypatch.setattr(sweep_module, "solve", _counting_solve(solves))
    monkeypatch.setattr(sweep_module, "_WARM", set())   # this process has warmed nothing
    from sphverify.expected import Expectation
    monkeypatch.setattr(Expectation, "sweep_resolutions",
                        lambda self, method, quick=False, options=None: [20, 40])
    monkeypatch.setattr(build, "SECTIONS", (build.beside("Toy", _toy_section),))
    monkeypatch.setattr(figures, "_save", _blank_png)  # the figures' layout is not tested here
    store = ResultStore(tmp_path / "store.sqlite")
    texts = []
    for out in ("first", "second"):
        CALLS["section"] = 0
        solves.clear()
        executor = ThreadPoolExecutor(2) if pool else None
        try:
            build.write_report(tmp_path / out, quick=True, store=store, workers=1, cases=TINY,
                               sphere_study=False, star_study=False,
                                   executor=executor)
        finally:
            if executor is not None:
                executor.shutdown()
        texts.append((tmp_path / out / "README.md").read_text().split("\n", 3)[3])
        if out == "first":
            # the untimed first-call run of the set-up at the smallest resolution, then both
            assert sorted(solves) == [20, 20, 40] and CALLS["section"] == 1
            assert store.count() == 2 and store.count_values() == 1
    assert solves == [] and CALLS["section"] == 0
    assert texts[0] == texts[1]
    assert "last x 1, limit inf" in texts[1]


def test_a_run_is_stored_when_it_ends_not_when_its_sweep_is_collected(tmp_path, monkeypatch):
    """A sweep's finished run is in the store while another run of it is still going (the
    report collects sweeps in order; a report killed before it collects one keeps these)."""
    release = threading.Event()
    real = sweep_module.solve

    def solve(scene, method, n, options=None):
        if n == 40:
            assert release.wait(30), "the test never released the run"
        return real(scene, method, n, options)

    monkeypatch.setattr(sweep_module, "solve", solve)
    store = ResultStore(tmp_path / "store.sqlite")
    with ThreadPoolExecutor(2) as pool:
        pending = start_sweep("bar-steady", "sph", [20, 40], store=store, executor=pool)
        deadline = time.monotonic() + 30
        while store.count() < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        stored_before = store.count()
        release.set()
        result = pending.result()
    assert stored_before == 1  # n = 20, measured and stored before anything asked for it
    assert store.count() == 2 and result.resolutions == [20, 40]


def test_a_failed_run_raises_from_the_collected_sweep_with_the_others_stored(tmp_path,
                                                                              monkeypatch):
    real = sweep_module.solve

    def solve(scene, method, n, options=None):
        if n == 40:
            raise FloatingPointError("run 40 diverged")
        return real(scene, method, n, options)

    monkeypatch.setattr(sweep_module, "solve", solve)
    store = ResultStore(tmp_path / "store.sqlite")
    with ThreadPoolExecutor(1) as pool:  # one worker: n = 20 ends before n = 40 starts
        pending = start_sweep("bar-steady", "sph", [20, 40], store=store, executor=pool)
        with pytest.raises(FloatingPointError, match="run 40 diverged"):
            pending.result()
    assert store.count() == 1


def test_a_section_that_raises_is_shown_in_its_place_and_the_report_then_raises(tmp_path,
                                                                                 monkeypatch):
    """Every section beside the cases goes through one protocol (start, then finish): one
    that fails at its start or at its finish is an error section under its own title, in its
    place, and the report raises after writing."""
    from sphverify.expected import Expectation

    def broken_start(quick, store, executor, fig_dir):
        raise FloatingPointError("planned runs diverged")

    def broken_finish(handle, fig_dir, store):
        raise KeyError("no such run")

    monkeypatch.setattr(Expectation, "sweep_resolutions",
                        lambda self, method, quick=False, options=None: [20, 40])
    monkeypatch.setattr(figures, "_save", _blank_png)
    monkeypatch.setattr(build, "SECTIONS", (
        build.Section("Early", broken_start, lambda *args: ""),
        build.beside("Toy", _toy_section),
        build.Section("Late", lambda *args: None, broken_finish)))
    with pytest.raises(RuntimeError, match="Early: FloatingPointError.*Late: KeyError"):
        build.write_report(tmp_path, quick=True, workers=1, cases=TINY)
    text = (tmp_path / "README.md").read_text()
    early, toy, late = (text.index(f"## {title}\n") for title in ("Early", "Toy", "Late"))
    assert early < toy < late
    assert "planned runs diverged" in text and "no such run" in text


def test_a_summary_that_raises_is_one_error_in_the_summary_and_its_section_stands(
        tmp_path, monkeypatch):
    """A section whose own markdown is made but whose summary hook raises: the section is in
    its place once, under its one title, and the error is in the summary, named by it."""
    from sphverify.expected import Expectation

    def broken_summary(handle):
        raise KeyError("no run at 32")

    monkeypatch.setattr(Expectation, "sweep_resolutions",
                        lambda self, method, quick=False, options=None: [20, 40])
    monkeypatch.setattr(figures, "_save", _blank_png)
    monkeypatch.setattr(build, "SECTIONS", (
        build.study("Toy", lambda quick, store, executor: None,
                    lambda started, fig_dir: _toy_section(fig_dir, False), 0, broken_summary),))
    with pytest.raises(RuntimeError, match="Toy, its summary: KeyError"):
        build.write_report(tmp_path, quick=True, workers=1, cases=TINY)
    text = (tmp_path / "README.md").read_text()
    assert text.count("**ERROR**") == 1 and "**Cases that raised:** Toy, its summary" in text
    assert text.count("## Toy\n") == 1 and "last x 1" in text
    summary = text[text.index("## Summary\n"):text.index(f"## {build.CASES_TITLE}\n")]
    assert "### Toy: its summary\n\n**ERROR**: `KeyError: 'no run at 32'`" in summary
