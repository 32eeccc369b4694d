"""Run a scene over resolutions: local process pool (or in-process), results store, progress.

Every run becomes a plain record (JSON-able dict): scene, method, n, params (the scene's),
options (the method's), errors, cost, profile, functionals (the field's volume-weighted mean,
for the GCI studies), luminosity, energy budget, meta. Records are
what the CLI prints and the report reads; a sweep's records also say whether they were
``reused`` from the store or computed now. Each run is stored as soon as it is measured, so a
sweep killed at any moment loses no finished run (``tests/test_resume.py``).
"""

from __future__ import annotations

import json
import math
import threading
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from tqdm import tqdm

from sphverify.cluster import worker_lost
from sphverify.methods import get_method, resolve_options, solve
from sphverify.pinned import load_pinned
from sphverify.pools import process_pool, worker_start
from sphverify.scene import Scene
from sphverify.catalogue import expectation, make_scene
from sphverify.solution import Solution
from sphverify.store import ResultStore, run_key, to_json
from sphverify.verify import errors_against, fit_order
from sphverify.verify.gci import volume_mean

__all__ = ["record_of", "run_case", "sweep", "start_sweep", "PendingSweep", "Sweep",
           "reference_for", "reference_job", "reference_resolution", "submit",
           "SharedReference", "reference_source", "planned_reference"]


def reference_resolution(scene: Scene, quick: bool = False) -> int:
    """Resolution of the run that stands in for the exact solution: the scene's own, or four
    times the finest of the reference method's sweep (the same for every method compared)."""
    if scene.reference is None:
        raise ValueError(f"scene {scene.name!r} has neither an exact solution nor a reference")
    return scene.reference_resolution or 4 * max(expectation(scene).sweep_resolutions(scene.reference, quick))


def reference_for(scene: Scene, quick: bool = False, announce=None) -> Solution | None:
    """The reference run (the reference method with its default options), or None when the
    scene has a closed form: the pinned reference in ``references/`` when it was made with
    the scene's parameters at the reference resolution or finer (:mod:`sphverify.pinned`),
    else a new run.

    ``announce`` (a callable taking one line) is told before a new run is computed, with its
    method and resolution, and after it, with the seconds it took: a reference computed on
    the fly can cost far more than the run it measures."""
    if scene.exact is not None:
        return None
    resolution = reference_resolution(scene, quick)
    pinned = load_pinned(scene, min_resolution=resolution)
    if pinned is not None:
        return pinned
    if announce is not None:
        announce(f"no pinned reference for {scene.name} at these parameters: computing "
                 f"{scene.reference} at n={resolution} (a fine run: expect tens of seconds or more)")
    reference = solve(scene, scene.reference, resolution)
    if announce is not None:
        announce(f"reference {scene.reference} n={resolution} computed in "
                 f"{reference.cost.wall_s:.1f} s")
    return reference


def reference_source(reference: Solution | None) -> dict:
    """What a run was measured against: ``{"source": "exact"}``, the pinned file, or a reference
    computed now (its method, resolution and seconds)."""
    if reference is None:
        return {"source": "exact"}
    entry = {"method": reference.method, "n": reference.resolution}
    if "pinned" in reference.meta:
        return {"source": "pinned", "file": reference.meta["pinned"], **entry}
    return {"source": "computed", **entry, "wall_s": reference.cost.wall_s}


def planned_reference(scene: Scene, quick: bool = False) -> dict:
    """The reference :func:`reference_for` takes for ``scene`` (``quick``: a preview's), as a
    run records it (:func:`reference_source`), without solving: ``{"source": "exact"}`` for a
    closed form, else the pinned file at the reference resolution or finer, else the reference
    method at that resolution. With ``quick`` false it is the one ``sphverify sweep``, and so a
    sweep's reproduce command, measures against. A run's store key holds it
    (:class:`PendingSweep`)."""
    if scene.exact is not None:
        return {"source": "exact"}
    resolution = reference_resolution(scene, quick)
    pinned = load_pinned(scene, min_resolution=resolution)
    if pinned is not None:
        return reference_source(pinned)
    return {"source": "computed", "method": scene.reference, "n": resolution}


def _functionals(solution: Solution, field: str) -> dict:
    """The functionals of the GCI studies (:mod:`sphverify.verify.gci`): the measured field's
    volume-weighted mean on the run's own points (None for a field that is not one value a
    point)."""
    values = np.asarray(solution.fields[field], dtype=float)
    return {"volume_mean": volume_mean(values, solution.weights) if values.ndim == 1 else None}


def record_of(solution: Solution, scene: Scene, reference: Solution | None = None) -> dict:
    """The stored, printed form of a run."""
    errors = errors_against(solution, exact=scene.exact, reference=reference, field=scene.field,
                            inner=scene.inner_radius)
    luminosity = None
    if solution.luminosity is not None:
        t, L = solution.luminosity
        luminosity = {"t": list(map(float, t)), "L": list(map(float, L))}
    return {
        "scene": scene.name,
        "method": solution.method,
        "n": solution.resolution,
        "params": dict(scene.params),
        "options": dict(solution.options),
        "errors": errors,
        "wall_s": solution.cost.wall_s,
        "steps": solution.cost.steps,
        "dof": solution.cost.dof,
        "t": solution.t if math.isfinite(solution.t) else None,
        "profile": {"x": solution.x.tolist(), scene.field: solution.fields[scene.field].tolist()},
        "energy_error": solution.energy_error,
        "functionals": _functionals(solution, scene.field),
        "luminosity": luminosity,
        "meta": dict(solution.meta),
        "reference": reference_source(reference if scene.exact is None else None),
    }


def reference_job(name: str, overrides: Mapping[str, Any], quick: bool = False):
    """:func:`reference_for` by scene name, for pools (a Scene holds closures, not picklable)."""
    return reference_for(make_scene(name, dict(overrides)), quick)


def _rebuild_error(cls, args, state):
    """An exception of type ``cls`` with ``args`` and attributes ``state``, made without
    calling its ``__init__`` (whose signature may differ from ``args``)."""
    err = cls.__new__(cls, *args)
    err.args = args
    err.__dict__.update(state)
    return err


def _reduce_error(err):
    return _rebuild_error, (type(err), err.args, dict(err.__dict__))


def _crossing(err: BaseException) -> None:
    """Make ``err`` survive the trip from a pool worker to the parent process.

    Pickle rebuilds an exception as ``type(err)(*err.args)``; one whose ``__init__`` takes
    other arguments than it passes on (``StarNotRelaxed(message, history)`` keeps only the
    message in ``args``) fails to unpickle in the parent, and ``concurrent.futures`` then
    declares the whole pool broken: every other run of a report dies with it. Such a type
    gets a reducer that rebuilds it from its ``args`` and attributes (the history travels)."""
    import copyreg
    import pickle

    try:
        pickle.loads(pickle.dumps(err))
    except Exception:
        copyreg.pickle(type(err), _reduce_error)


#: the set-ups (method, scene, parameters, options) whose first-call cost this process paid
_WARM: set[str] = set()
_WARM_LOCK = threading.Lock()   # one warm-up per set-up when threads share the process


def timed_solve(scene: Scene, method: str, n: int, options: Mapping[str, Any] | None = None):
    """:func:`~sphverify.methods.solve`, its wall time free of the process's first-call cost
    (numba's compilation or cache loads, first imports): the first time this process meets a
    set-up (method, scene, parameters and options) it solves the scene once, untimed, at the
    smallest resolution of the scene's quick sweep, then times the run. A bar at 25 particles
    took 1.11 s as the first run of a process, 7 ms after one. The SPH star is not warmed:
    its first-call share is small beside a relaxation, which would double its cost. Nor is a
    method of another package: running its code once more than asked is not ours to do."""
    key = to_json({"method": method, "scene": scene.name, "params": dict(scene.params),
                   "options": dict(options or {})})
    own = get_method(method).package is None
    # held through the warm-up: a thread with the same set-up waits for it, then times its run
    with _WARM_LOCK:
        if key not in _WARM and scene.kind != "sph-star" and own:
            try:
                small = min(expectation(scene).sweep_resolutions(method, quick=True,
                                                                 options=options) or (n,))
                quiet = {**(options or {}), "progress": False} if "progress" in (options or {}) \
                    else options   # the warm-up shows no bar
                solve(scene, method, min(small, n), quiet)
            except Exception:   # noqa: BLE001 - the timed run below raises what is wrong
                pass
        _WARM.add(key)
    return solve(scene, method, n, options)


def _solve_job(args) -> Solution:
    name, overrides, method, n, options = args
    try:
        return timed_solve(make_scene(name, overrides), method, n, options)
    except Exception as err:
        _crossing(err)
        raise


def run_case(scene: Scene, method: str, n: int, options: Mapping[str, Any] | None = None,
             announce=None) -> dict:
    """One run, measured against the exact solution or the scene's reference (``announce``:
    see :func:`reference_for`)."""
    solution = timed_solve(scene, method, n, options)  # first: bad options fail early
    return record_of(solution, scene, reference_for(scene, announce=announce))


class _Later:
    """The interface of a future for work done in this process when its result is first
    asked for (no executor): a sweep then runs, and stores, one run at a time."""

    def __init__(self, fn, *args):
        self._call = (fn, args)
        self._value, self._error = None, None

    def result(self):
        if self._call is not None:
            fn, args = self._call
            self._call = None
            try:
                self._value = fn(*args)
            except Exception as err:
                self._error = err
        if self._error is not None:
            raise self._error
        return self._value


def submit(executor: Executor | None, fn, *args):
    """``executor.submit(fn, *args)``, or the call made on demand when there is no executor."""
    return executor.submit(fn, *args) if executor is not None else _Later(fn, *args)


def _as_finished(pending: Mapping[int, tuple[str, Any]]):
    """``(n, key, future)`` of ``pending`` runs as each finishes: the runs of a pool in the
    order they end, the on-demand ones one after another."""
    futures = {future: n for n, (_, future) in pending.items() if isinstance(future, Future)}
    for n, (key, future) in pending.items():
        if future not in futures:
            yield n, key, future
    while futures:
        done, _ = wait(futures, return_when=FIRST_COMPLETED)
        for future in done:
            n = futures.pop(future)
            yield n, pending[n][0], future


class SharedReference:
    """A scene's reference run, submitted when a sweep first needs it: the sweeps of one scene
    share it, and sweeps whose runs are all stored (a re-rendered report) never compute it."""

    def __init__(self, executor: Executor | None, name: str, overrides: Mapping[str, Any],
                 quick: bool = False):
        self._job = (executor, name, dict(overrides), quick)
        self._future = None
        self._lock = threading.Lock()

    def future(self):
        with self._lock:
            if self._future is None:
                executor, name, overrides, quick = self._job
                self._future = submit(executor, reference_job, name, overrides, quick)
            return self._future

    def result(self):
        return self.future().result()

    def planned(self) -> dict:
        """The reference this run will be, known without solving it (:func:`planned_reference`
        for its scene and quick flag)."""
        _, name, overrides, quick = self._job
        return planned_reference(make_scene(name, overrides), quick)


def _measured_against(scene: Scene, reference) -> dict:
    """What a sweep's runs are measured against, given the ``reference`` passed to it: a
    :class:`SharedReference` the one it plans (a preview's quick one, say), a reference
    :class:`~sphverify.solution.Solution` itself, None the reference the sweep submits beside
    it (the full sweep's); a closed form ``{"source": "exact"}``. Their store key holds it."""
    if scene.exact is not None:
        return {"source": "exact"}
    if reference is None:
        return planned_reference(scene)
    if isinstance(reference, SharedReference):
        return reference.planned()
    if isinstance(reference, Solution):
        return reference_source(reference)
    raise TypeError(f"a sweep's reference is a SharedReference, a Solution or None, not "
                    f"{type(reference).__name__}: its runs' store key names it")


@dataclass(frozen=True)
class Sweep:
    scene: str
    method: str
    runs: tuple[dict, ...]
    options: Mapping[str, Any]

    @property
    def resolutions(self) -> list[int]:
        return [r["n"] for r in self.runs]

    def errors(self, norm: str) -> list[float]:
        """The runs' errors; a non-finite one (stored as None) is NaN."""
        return [math.nan if r["errors"][norm] is None else r["errors"][norm] for r in self.runs]

    def order(self, norm: str) -> float:
        errors = self.errors(norm)
        if not all(math.isfinite(e) for e in errors):
            return math.nan  # no order through a non-finite error
        try:
            return fit_order(self.resolutions, errors).order
        except ValueError:
            return math.nan

    def order_fit(self, norm: str) -> tuple[float, float]:
        """The least-squares order of ``norm``'s errors in the resolution and its standard
        error (NaN for both through a non-finite error or with one run)."""
        errors = self.errors(norm)
        if not all(math.isfinite(e) for e in errors):
            return math.nan, math.nan
        try:
            fit = fit_order(self.resolutions, errors)
        except ValueError:
            return math.nan, math.nan
        return fit.order, fit.stderr

    def as_json(self) -> dict[str, Any]:
        fits = {norm: self.order_fit(norm) for norm in ("l1", "l2", "linf")}
        return {"scene": self.scene, "method": self.method, "options": dict(self.options),
                "runs": list(self.runs),
                "order": {norm: fit[0] for norm, fit in fits.items()},
                "order_stderr": {norm: fit[1] for norm, fit in fits.items()}}


class PendingSweep:
    """A sweep whose runs are submitted; :meth:`result` collects, measures and stores them.

    With an executor a thread collects the runs as they finish, measures them and stores each
    at once, so a run is stored when it ends, not when :meth:`result` is first asked for (a
    report asks for its sweeps in order, and a report killed before it reached one keeps the
    runs of that sweep that had finished). The thread stops at the first run that raises;
    :meth:`result` raises its exception."""

    def __init__(self, scene: Scene, overrides, method: str, options, resolutions, store,
                 executor, reference=None, progress: bool = False, announce=None):
        self.scene, self.method, self.options, self.store = scene, method, options, store
        self.resolutions = resolutions
        self.records: dict[int, dict] = {}
        self.pending: dict[int, tuple[str, Any]] = {}
        # the key names the reference the runs are measured against: a preview's quick
        # reference may be another run than the full sweep's
        against = _measured_against(scene, reference)
        keys = {n: run_key(scene.name, method, n, scene.params, options, against)
                for n in resolutions}
        # every stored row is read before any run is submitted: a store that cannot be read
        # fails before the work
        stored = {n: store.get(key) if store is not None else None for n, key in keys.items()}
        for n, key in keys.items():
            if stored[n] is not None:
                self.records[n] = {**stored[n], "reused": True}
            else:
                job = (scene.name, dict(overrides), method, n, dict(options))
                self.pending[n] = (key, submit(executor, _solve_job, job))
        if self.pending and scene.exact is None and reference is None:
            if announce is not None and against["source"] == "computed":
                announce(f"no pinned reference for {scene.name} at these parameters: computing "
                         f"{against['method']} at n={against['n']} beside the sweep (a fine "
                         "run: expect tens of seconds or more)")
            reference = submit(executor, reference_job, scene.name, dict(overrides))
        if self.pending and isinstance(reference, SharedReference):
            reference = reference.future()
        if isinstance(reference, Solution):  # already computed: a finished future of it
            reference, solution = Future(), reference
            reference.set_result(solution)
        self.reference = reference
        self.progress = progress
        self._error: BaseException | None = None
        self._thread = None
        futures = [future for _, future in self.pending.values()]
        if futures and all(isinstance(f, Future) for f in futures + [reference or futures[0]]):
            self._thread = threading.Thread(target=self._collect_or_keep_error, daemon=True)
            self._thread.start()

    def _collect(self) -> None:
        """Measure and store every pending run as it finishes."""
        reference = self.reference.result() if self.pending and self.reference else None
        bar = tqdm(total=len(self.resolutions), initial=len(self.records),
                   desc=f"{self.scene.name} {self.method}", disable=not self.progress,
                   leave=False)
        try:
            for n, key, future in _as_finished(self.pending):
                try:
                    solution = future.result()
                except Exception as err:
                    lost = worker_lost(err, self.scene.name, self.method, n)
                    if lost is None:
                        raise
                    raise lost from err
                self._keep(n, key, solution, reference)
                bar.update(1)
        except BaseException:
            # the runs that had ended well beside the one that raised are stored too
            for n, (key, future) in self.pending.items():
                if (n not in self.records and isinstance(future, Future) and future.done()
                        and not future.cancelled() and future.exception() is None):
                    self._keep(n, key, future.result(), reference)
            raise
        finally:
            bar.close()
        self.pending = {}

    def _keep(self, n: int, key: str, solution: Solution, reference) -> None:
        # the JSON round trip makes a fresh record what a stored one reads back as (a
        # non-finite number None, named in the record's "nonfinite" note)
        record = json.loads(to_json(record_of(solution, self.scene, reference)))
        if self.store is not None:
            self.store.put(key, record)  # stored as each finishes: a kill loses none
        self.records[n] = {**record, "reused": False}

    def _collect_or_keep_error(self) -> None:
        try:
            self._collect()
        except BaseException as err:  # raised again by result()
            self._error = err

    def result(self) -> Sweep:
        if self._thread is not None:
            self._thread.join()
            if self._error is not None:
                raise self._error
        else:
            self._collect()
        return Sweep(scene=self.scene.name, method=self.method,
                     runs=tuple(self.records[n] for n in self.resolutions),
                     options=dict(self.options))


def start_sweep(name: str, method: str, resolutions, overrides: Mapping[str, Any] | None = None,
                options: Mapping[str, Any] | None = None, *, store: ResultStore | None = None,
                executor: Executor | None = None, reference=None,
                progress: bool = False, announce=None) -> PendingSweep:
    """Validate and submit a sweep's missing runs; collect them with ``.result()``.

    ``reference`` (a :class:`SharedReference`, or a reference run already computed) lets many
    sweeps of one scene share it; without it the sweep submits the full sweep's reference
    (:func:`planned_reference`). The runs' store key names the reference they are measured
    against, so a preview's runs against a quick reference are not served to a full sweep;
    ``announce`` (a callable taking one line) is told when the reference is computed on the
    fly (no pinned file serves these parameters), as :func:`reference_for` tells it.
    """
    overrides = dict(overrides or {})
    scene = make_scene(name, overrides)
    resolved = resolve_options(scene, method, options)
    resolutions = sorted(set(int(n) for n in resolutions))
    if not resolutions or resolutions[0] < 2:
        raise ValueError(f"resolutions must be integers >= 2, got {resolutions}")
    return PendingSweep(scene, overrides, method, resolved, resolutions, store, executor,
                        reference, progress, announce)


def sweep(name: str, method: str, resolutions, overrides: Mapping[str, Any] | None = None,
          options: Mapping[str, Any] | None = None, *, store: ResultStore | None = None,
          workers: int = 1, progress: bool = True, executor: Executor | None = None,
          announce=None) -> Sweep:
    """Run scene ``name`` (with ``overrides``) by ``method`` (with ``options``) at each
    resolution.

    Stored runs are reused; new ones are stored as each finishes, so an interrupted sweep
    loses nothing. ``workers > 1`` runs them in a local process pool; ``executor`` (any
    ``concurrent.futures.Executor``, e.g. a pool shared by many sweeps, or a
    ``dask.distributed`` client's executor) takes precedence.
    """
    if executor is None and workers > 1:
        with process_pool(ProcessPoolExecutor(max_workers=workers,
                                              initializer=worker_start)) as pool:
            return start_sweep(name, method, resolutions, overrides, options, store=store,
                               executor=pool, progress=progress, announce=announce).result()
    return start_sweep(name, method, resolutions, overrides, options, store=store,
                       executor=executor, progress=progress, announce=announce).result()
