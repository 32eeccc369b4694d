"""What the benchmarks share: the best-of timer and the printed rows of a star run.

Imported by the scripts as ``from _timing import ...``: ``python benchmarks/x.py`` puts the
script's directory first on ``sys.path``, so this works from the repository root (and from
anywhere else). The figures are wall times (``time.perf_counter``); the minimum of several
calls is the least disturbed by other work on the machine.
"""

from __future__ import annotations

import time

import numpy as np

import numpy as np

__all__ = ["best", "percent_row", "star_run_line"]


def best(fn, repeat: int, *, warm: bool = True) -> float:
    """The shortest wall time of ``repeat`` calls of ``fn()``, in seconds; with ``warm`` one
    call first, untimed (numba compilation, first-touch of the arrays)."""
    if not repeat >= 1:
        raise ValueError(f"repeat must be at least 1, got {repeat!r}")
    if warm:
        fn()
    times = []
    for _ in range(int(repeat)):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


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


class _Captured(Exception):
    """Raised by :func:`star_start`'s stand-in relaxation, to stop the adapter there."""


def _with_relaxation(stand_in, n, options):
    """``solve`` the ``sph-star`` scene at ``n`` particles with ``options``, the adapter's
    relaxation (``sphverify.methods.star._relax_star``, which it calls by that name) replaced
    by ``stand_in(original, *args)`` for the call; returns the Solution (None if stopped)."""
    from sphverify.methods import solve
    from sphverify.methods import star as star_method
    from sphverify.scene import make_scene

    original = star_method._relax_star
    star_method._relax_star = lambda *args: stand_in(original, *args)
    try:
        return solve(make_scene("sph-star"), "sph", n, options)
    except _Captured:
        return None
    finally:
        star_method._relax_star = original


def star_start(n, options):
    """The particles and physics the star's adapter hands to its relaxation (not relaxed)."""
    state = {}

    def capture(original, particles, physics, *args):
        state["particles"], state["physics"] = particles, physics
        raise _Captured

    _with_relaxation(capture, n, options)
    return state["particles"], state["physics"]


def relaxed_star(n, options):
    """The relaxed star: its Solution and what the adapter's relaxation had and returned
    (``run``, ``laws``, ``physics``, ``c_v``: the Solution reduces the particles to radii)."""
    state = {}

    def keep(original, particles, physics, laws, c_v, *args):
        run, solves = original(particles, physics, laws, c_v, *args)
        state.update(run=run, laws=laws, physics=physics, c_v=c_v)
        return run, solves

    return _with_relaxation(keep, n, options), state
