"""The benchmark suite's harness: common arguments, the best-of timer, one printed table and
one JSON record per run; and the star helpers the investigations share.

Every suite benchmark (``benchmarks/bench_*.py``, ``grid_orders.py``, ``rerender.py``) builds
its command line with :class:`Benchmark`, which adds

- ``--repeat K``: timed calls per figure, after one untimed warm-up call (numba compilation
  and first-touch allocation excluded); the figure is the best (least disturbed) of the K;
- ``--threads T``: numba's thread count for the run (default: ``NUMBA_NUM_THREADS``, the
  cores unless set); benchmarks that compare thread counts go up to T;
- ``--json OUT``: write the run's record to OUT.

The record holds the benchmark's name and arguments, the machine (platform, processor, cpu
count), the load average at the start and the end (``os.getloadavg``), the library versions
(:func:`sphverify.store.software_versions`: numpy, numba, scipy, fipy, scikit-fem, the package
and a hash of its source), the git commit (``git rev-parse HEAD``, "unknown" outside a
checkout), the numba threads and the figures: one row per measurement, the rows of the one
table the benchmark prints.

Suite benchmarks import this as ``from harness import ...`` (``python benchmarks/x.py`` puts the
script's directory first on ``sys.path``); the investigations, run as modules from the
repository root (``python -m benchmarks.investigations.x``), as ``benchmarks.harness``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from sphverify.store import jsonable

__all__ = ["Benchmark", "best", "timings", "load_average", "machine", "git_commit",
           "percent_row", "star_run_line", "binned_h", "star_start", "relaxed_star",
           "warm_star", "polytrope_particles", "patched"]

ROOT = Path(__file__).resolve().parent.parent


# --------------------------------------------------------------------------- timing


def timings(fn, repeat: int, *, warm: bool = True) -> list[float]:
    """Wall seconds of ``repeat`` calls of ``fn()``; with ``warm`` one call first, untimed
    (numba compilation, first-touch of the arrays)."""
    if not repeat >= 1:
        raise ValueError(f"repeat must be at least 1, got {repeat!r}")
    if warm:
        fn()
    out = []
    for _ in range(int(repeat)):
        start = time.perf_counter()
        fn()
        out.append(time.perf_counter() - start)
    return out


def best(fn, repeat: int, *, warm: bool = True) -> float:
    """The shortest wall time of ``repeat`` calls of ``fn()``, in seconds (see :func:`timings`)."""
    return min(timings(fn, repeat, warm=warm))


# --------------------------------------------------------------------------- the record


def load_average() -> list[float]:
    """The 1, 5 and 15 minute load averages (empty where the platform has none)."""
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except (OSError, AttributeError):
        return []


def machine() -> dict:
    return {"platform": platform.platform(), "machine": platform.machine(),
            "processor": platform.processor(), "python": platform.python_version(),
            "cpu_count": os.cpu_count()}


def git_commit() -> str:
    """``git rev-parse HEAD`` of the checkout holding the benchmarks, or "unknown"."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() if out.returncode == 0 and out.stdout.strip() else "unknown"


def versions() -> dict:
    from sphverify.store import software_versions

    return dict(software_versions())


def _cell(value, fmt: str | None) -> str:
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if fmt is not None and isinstance(value, (int, float, np.integer, np.floating)):
        return format(value, fmt)
    if isinstance(value, (float, np.floating)):
        return f"{value:.4g}"
    return str(value)


class Benchmark:
    """One benchmark's command line, rows and record.

    ``Benchmark(__file__, __doc__)`` then ``parser`` (add the benchmark's own arguments),
    ``args = parse(argv)``, ``row(**figures)`` per measurement, ``finish()``: prints the
    table (columns in the order first given; ``formats`` maps a column to a format spec) and
    writes the record if ``--json`` was given.
    """

    def __init__(self, file: str, doc: str | None, *, repeat: int = 3,
                 formats: dict[str, str] | None = None):
        self.name = Path(file).stem
        doc = (doc or self.name).strip()
        self.parser = argparse.ArgumentParser(
            prog=f"benchmarks/{Path(file).name}", description=doc.splitlines()[0],
            epilog="\n".join(doc.splitlines()[1:]).strip() or None,
            formatter_class=argparse.RawDescriptionHelpFormatter)
        common = self.parser.add_argument_group("suite options")
        common.add_argument("--repeat", type=int, default=repeat, metavar="K",
                            help=f"timed calls per figure after one untimed warm-up, the best "
                                 f"kept (default {repeat})")
        common.add_argument("--threads", type=int, default=None, metavar="T",
                            help="numba threads (default: NUMBA_NUM_THREADS)")
        common.add_argument("--json", metavar="OUT", default=None,
                            help="write the run's record (machine, load, versions, commit, "
                                 "figures) to OUT")
        self.formats = dict(formats or {})
        self.rows: list[dict] = []
        self.notes: dict = {}
        self.args = None
        self._start = None

    def parse(self, argv=None) -> argparse.Namespace:
        args = self.parser.parse_args(argv)
        if args.repeat < 1:
            self.parser.error(f"--repeat must be at least 1, got {args.repeat}")
        import numba

        most = numba.config.NUMBA_NUM_THREADS
        if args.threads is None:
            args.threads = most
        if not 1 <= args.threads <= most:
            self.parser.error(f"--threads must be in 1..{most} (NUMBA_NUM_THREADS), "
                              f"got {args.threads}")
        numba.set_num_threads(args.threads)
        self.args = args
        self._start = (time.perf_counter(), load_average(), time.strftime("%Y-%m-%dT%H:%M:%S%z"))
        return args

    def row(self, **figures) -> dict:
        self.rows.append(figures)
        return figures

    def note(self, **items) -> None:
        """Figures of the run that are not rows (printed under the table, kept in the record)."""
        self.notes.update(items)

    def table(self) -> str:
        columns: list[str] = []
        for r in self.rows:
            columns += [k for k in r if k not in columns]
        cells = [[_cell(r.get(c), self.formats.get(c)) for c in columns] for r in self.rows]
        width = [max([len(c)] + [len(row[i]) for row in cells]) for i, c in enumerate(columns)]
        lines = [" ".join(f"{c:>{w}}" for c, w in zip(columns, width))]
        lines += [" ".join(f"{v:>{w}}" for v, w in zip(row, width)) for row in cells]
        return "\n".join(lines)

    def record(self) -> dict:
        wall0, load0, started = self._start or (time.perf_counter(), load_average(), None)
        import numba

        args = {k: v for k, v in vars(self.args or argparse.Namespace()).items()}
        # strict JSON as the results store writes it: a non-finite figure is null, and named
        return jsonable({
            "benchmark": self.name, "argv": sys.argv[1:], "arguments": args,
            "started": started, "wall_s": time.perf_counter() - wall0,
            "machine": machine(), "load_average": {"start": load0, "end": load_average()},
            "threads": numba.get_num_threads(), "versions": versions(),
            "commit": git_commit(), "notes": self.notes, "figures": self.rows})

    def finish(self) -> dict:
        record = self.record()
        print(f"{self.name}: threads {record['threads']}, repeat "
              f"{record['arguments'].get('repeat')}, load {record['load_average']['start']} -> "
              f"{record['load_average']['end']}, commit {record['commit'][:12]}")
        print(self.table())
        for key, value in self.notes.items():
            print(f"{key}: {_cell(value, self.formats.get(key))}")
        out = getattr(self.args, "json", None)
        if out:
            Path(out).parent.mkdir(parents=True, exist_ok=True)
            Path(out).write_text(json.dumps(record, indent=1) + "\n")
            print(f"record: {out}")
        return record


# --------------------------------------------------------------------------- star runs


def percent_row(values, scale: float = 100.0) -> str:
    """``values`` times ``scale`` (default: in percent), each as ``%5.1f``, space-separated."""
    return " ".join(f"{scale * v:5.1f}" for v in np.asarray(values, dtype=float))


def star_run_line(n, meta, radius_ode, options, wall, cpu, label="") -> str:
    """One line on a relaxed ``sph-star`` run: requested and actual particles, ``options``
    (and ``label``), wall and CPU seconds, steps, time, thermal solves, R_sph/R_ode, the
    thermal balance L/int eps dm - 1 at the stop, K/|Omega|, the virial residual,
    L_sph/L_ode and the thermal path."""
    return (f"n = {n}: {meta['particles']} particles, options {options}{label}: "
            f"{wall:.1f} s wall (CPU {cpu:.1f} s), {meta['steps']} steps, "
            f"t = {meta['time']:.2f}, {len(meta['thermal_solves'])} thermal solves, "
            f"R_sph/R_ode {meta['radius'] / radius_ode:.3f}, "
            f"balance {meta['luminosity'] / meta['generation'] - 1:+.4f}, "
            f"K/|Omega| {meta['K'] / abs(meta['Omega']):.1e}, virial {meta['virial']:+.1e}, "
            f"L_sph/L_ode {meta['luminosity'] / meta['luminosity_ode']:.3f}, "
            f"path {meta['thermal']}")


def binned_h(r, m, rho, eta, radius, width, bins):
    """Per radial bin of ``width`` x ``radius`` from the centre: the bins' centres, each
    particle's bin index and the bin's median h = eta (m/rho)^(1/3) (NaN when empty)."""
    h = eta * (np.asarray(m) / np.asarray(rho)) ** (1.0 / 3.0)
    centres = (np.arange(bins) + 0.5) * width * radius
    which = np.floor(np.asarray(r) / (width * radius)).astype(int)
    h_bin = np.array([np.median(h[which == k]) if np.any(which == k) else np.nan
                      for k in range(bins)])
    return centres, which, h_bin


def scale_length(ref, field, r, dr=1e-4):
    """|f / f'| of the ODE star's ``field`` at radii ``r`` (central difference of width
    ``2 dr`` R): the length over which T or rho changes by its own size, which h has to
    resolve where both fall to zero at R."""
    R = ref.radius
    up, down = ref.profile(r + dr * R)[field], ref.profile(r - dr * R)[field]
    return np.abs(ref.profile(r)[field] * 2.0 * dr * R / (up - down))


@contextlib.contextmanager
def patched(module, **replacements):
    """Within the block, ``module``'s attributes named as the keywords are the values given;
    the originals (yielded as a dict) are put back on leaving, however the block ends."""
    originals = {name: getattr(module, name) for name in replacements}
    try:
        for name, value in replacements.items():
            setattr(module, name, value)
        yield originals
    finally:
        for name, value in originals.items():
            setattr(module, name, value)


class _Captured(Exception):
    """Raised by :func:`star_start`'s stand-in relaxation, to stop the adapter there."""


def _with_relaxation(stand_in, n, options):
    """``solve`` the ``sph-star`` scene at ``n`` particles with ``options``, the adapter's
    relaxation (``sphverify.methods.star.relax_star``, which it calls by that name) replaced
    by ``stand_in(original, *args)`` for the call and restored after it; returns the Solution
    (None if stopped)."""
    from sphverify.methods import solve
    from sphverify.methods import star as star_method
    from sphverify.catalogue import make_scene

    original = star_method.relax_star
    star_method.relax_star = lambda *args: stand_in(original, *args)
    try:
        return solve(make_scene("sph-star"), "sph", n, options)
    except _Captured:
        return None
    finally:
        star_method.relax_star = original


def star_start(n, options):
    """The particles and physics the star's adapter hands to its relaxation (not relaxed)."""
    state = {}

    def capture(original, particles, physics, *args):
        state["particles"], state["physics"] = particles, physics
        raise _Captured

    _with_relaxation(capture, n, options)
    return state["particles"], state["physics"]


def warm_star(n=200, options=None):
    """Compile the star's right-hand side: one evaluation of the initial state of an
    ``n``-particle ``sph-star`` (its adapter's particles and physics), untimed, so that the
    numba compilation of the march's kernels is outside a relaxation's figures."""
    from sphverify.sph.hydro.model import evaluate

    particles, physics = star_start(n, dict(options or {}))
    evaluate(particles, physics)


def relaxed_star(n, options):
    """The relaxed star: its Solution and what the adapter's relaxation had and returned
    (``run``, ``laws``, ``physics``, ``c_v``: the Solution reduces the particles to radii)."""
    state = {}

    def keep(original, particles, physics, laws, c_v, *args):
        run, solves = original(particles, physics, laws, c_v, *args)
        state.update(run=run, laws=laws, physics=physics, c_v=c_v)
        return run, solves

    return _with_relaxation(keep, n, options), state


# --------------------------------------------------------------------------- a polytrope


def polytrope_particles(n_particles, index: float = 1.5, gamma: float = 5.0 / 3.0):
    """An n = ``index`` polytrope (G = M = R = 1, :class:`sphverify.stellar.PolytropicStar`)
    as SPH particles: a glass stretched to m(r) (equal masses), u from the SPH density on the
    adiabat P = K rho^gamma, at rest. The benchmarks' moving-particle workload."""
    from sphverify.sph.hydro import Particles, adapt_smoothing, stretched_ball
    from sphverify.stellar import PolytropicStar, lane_emden

    star = PolytropicStar(lane_emden(index), M=1.0, R=1.0, mu=1.0)
    inside = lambda r: np.clip(r, 0.0, star.R)  # noqa: E731

    x, m = stretched_ball(n_particles, lambda r: float(star.m(inside(r))), star.R,
                          density=lambda r: star.rho(inside(r)))
    sol = adapt_smoothing(x, m, 0.1)
    u = star.K * sol.rho ** (gamma - 1.0) / (gamma - 1.0)
    return Particles.create(x, m, u, h=sol.h)
