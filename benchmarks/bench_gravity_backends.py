"""Gravity backends on point masses: pytreegrav's tree as the star calls it, fmm3dpy's Laplace
FMM, and the direct sum as the accuracy check (docs/notes/gravity-backends.md).

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_gravity_backends.py [--n 10000 50000 200000]
        [--distribution plummer|ball] [--eps 1e-3 1e-6] [--targets 2000] [--backends ...]
        [--repeat 3] [--threads 2] [--quick] [--json OUT]

The particles: ``--n`` equal masses (total 1, G = 1) drawn with a fixed seed from a Plummer
sphere (scale 1, cut at 10 scale radii) or a uniform unit ball, each with the smoothing length
h = eta (m/rho)^(1/3) of the sampled density, eta and the softening factor f the ``sph-star``
scene's defaults (the softening length is f h, the kernel's support 2 f h).

The backends (:data:`BACKENDS`):

- ``pytreegrav``: the star's call above ``DIRECT_MAX`` particles,
  :func:`sphverify.sph.hydro.gravity.gravity` with ``method="tree"`` and
  :class:`~sphverify.sph.hydro.model.SelfGravity`'s ``theta``; softened, accelerations and
  potentials. It walks the tree serially; at more than one thread the row runs the same calls
  with pytreegrav's ``parallel=True``, which the star does not use today.
- ``fmm3d``: fmm3dpy's ``lfmm3d`` at each precision ``--eps``, unsoftened point masses
  (charges the masses; its kernel is 1/(4 pi r), so phi = -4 pi G u and a = 4 pi G grad u).

Each backend runs in a fresh process per thread count 1 .. ``--threads`` (NUMBA_NUM_THREADS
and OMP_NUM_THREADS set to it), on the same particles. ``startup s``: the backend's import
and first call, compilation included (pytreegrav's jitclass is compiled in every process;
its other kernels come from numba's cache once one run has filled it). ``T thr s``: the best
of ``--repeat`` calls after that first one. ``spread``: the largest |a(T) - a(1)| over all
particles at any T, over the rms |a(1)|.

The reference is the direct sum over all sources, for ``--targets`` randomly chosen targets
(all when fewer): the softened sum (the package's per-target loop of ``direct_gravity``) for
the tree, the Newtonian one for the FMM. ``a rms``: the rms of |a - a_direct| over the rms
|a_direct|; ``a max``: the largest |a - a_direct| over the same rms; ``a rms/soft``: that
rms miss over the rms softened |a| (for the FMM, the error of softened gravity computed as
the point-mass FMM plus the exact correction over the neighbour pairs, since the correction
adds no error of its own); ``phi rms``: the rms of phi - phi_direct over the rms phi_direct. Under the table, per N: the direct sum's time for
the targets and the softening's share of the acceleration (rms |a_soft - a_point| over rms
|a_soft|), the part a point-mass FMM would get from a correction over the neighbour pairs.

``--quick``: 2000 particles, 200 targets, ``--eps 1e-3``, one timed call.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
from harness import Benchmark   # benchmarks/harness.py (the script's directory)

from sphverify.sph.hydro.gravity import _dphi, _phi

#: the default particle counts
COUNTS = (10_000, 50_000, 200_000)
#: fmm3dpy's requested precisions: about the tree's accuracy, and three digits past it
PRECISIONS = (1e-3, 1e-6)
QUICK = {"n": [2000], "targets": 200, "eps": [1e-3], "repeat": 1}
SEED = 20260101
#: the Plummer sphere is cut at this many scale radii (it holds 98.5 % of the infinite one)
PLUMMER_CUT = 10.0


# --------------------------------------------------------------------------- the particles


def star_softening() -> tuple[float, float, float]:
    """The star's eta, softening factor f and tree opening angle theta, as its code sets them."""
    from sphverify.methods.star import STAR_TABLE
    from sphverify.sph.hydro.model import SelfGravity

    defaults = STAR_TABLE.defaults()
    return float(defaults["eta"]), float(defaults["softening"]), float(SelfGravity().theta)


def point_masses(n: int, distribution: str, eta: float, seed: int = SEED):
    """Positions (n, 3), equal masses (total 1) and smoothing lengths eta (m/rho)^(1/3) of
    ``n`` points drawn from ``distribution`` ('plummer' or 'ball'), rho the sampled density."""
    rng = np.random.default_rng(seed)
    if distribution == "plummer":
        # M(<r) = r^3 / (1 + r^2)^(3/2), inverted at a uniform mass fraction below the cut's
        enclosed = PLUMMER_CUT**3 / (1.0 + PLUMMER_CUT**2) ** 1.5
        u = rng.uniform(0.0, enclosed, n)
        r = 1.0 / np.sqrt(u ** (-2.0 / 3.0) - 1.0)
        rho = 3.0 / (4.0 * np.pi) * (1.0 + r**2) ** -2.5 / enclosed
    elif distribution == "ball":
        r = rng.uniform(0.0, 1.0, n) ** (1.0 / 3.0)
        rho = np.full(n, 3.0 / (4.0 * np.pi))
    else:
        raise ValueError(f"unknown distribution {distribution!r}: plummer or ball")
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    m = np.full(n, 1.0 / n)
    return r[:, None] * direction, m, eta * (m / rho) ** (1.0 / 3.0)


# --------------------------------------------------------------------------- the backends


def tree_backend(x, m, h, threads: int, *, eta: float, softening: float, theta: float,
                 eps=None):
    """The star's tree gravity; at more than one thread pytreegrav's parallel walk."""
    from sphverify.sph.hydro.gravity import gravity

    if threads == 1:
        return gravity(x, m, h, method="tree", theta=theta, softening=softening)
    import pytreegrav

    # gravity(method="tree")'s calls (tree_gravity), with the walk spread over the threads
    support = 2.0 * softening * h
    tree = pytreegrav.ConstructTree(x, m, support)
    common = {"softening_target": support, "softening_source": support, "tree": tree,
              "theta": theta, "method": "tree", "parallel": True}
    return pytreegrav.AccelTarget(x, x, m, **common), pytreegrav.PotentialTarget(x, x, m, **common)


def fmm_backend(x, m, h, threads: int, *, eps: float, **star):
    """fmm3dpy's Laplace FMM on point masses at precision ``eps`` (``h`` unused)."""
    import fmm3dpy

    out = fmm3dpy.lfmm3d(eps=eps, sources=np.asfortranarray(x.T), charges=m, pg=2)
    # its kernel is 1/(4 pi r): u = sum m/(4 pi r), phi = -4 pi G u, a = -grad phi
    return 4.0 * np.pi * out.grad.T, -4.0 * np.pi * out.pot


#: name -> (function, the law it computes, whether it takes a precision)
BACKENDS = {"pytreegrav": (tree_backend, "softened", False),
            "fmm3d": (fmm_backend, "point", True)}


# --------------------------------------------------------------------------- the reference


@numba.njit(cache=True)
def _target(i, x, m, eps):
    # acceleration (over -G) and potential (over G) at particle i from every other, in index
    # order, with the package's pair law (direct_gravity's, which sums each pair once over
    # all particles: too many at 2e5 particles, hence a sample of targets here)
    a0 = a1 = a2 = phi = 0.0
    for j in range(x.shape[0]):
        if j == i:
            continue
        d0 = x[i, 0] - x[j, 0]
        d1 = x[i, 1] - x[j, 1]
        d2 = x[i, 2] - x[j, 2]
        r2 = d0 * d0 + d1 * d1 + d2 * d2
        e = max(eps[i], eps[j])
        if r2 >= 4.0 * e * e:
            inv = 1.0 / np.sqrt(r2)
            f = m[j] * inv * inv * inv
            phi -= m[j] * inv
        else:
            r = np.sqrt(r2)
            f = m[j] * _dphi(r, e) / r
            phi += m[j] * _phi(r, e)
        a0 += f * d0
        a1 += f * d1
        a2 += f * d2
    return a0, a1, a2, phi


@numba.njit(cache=True, parallel=True)
def _direct_targets(targets, x, m, eps):
    # the direct sum at a sample of targets (G = 1); eps = 0 makes every pair Newtonian
    # (r^2 >= 0 always takes its point-mass branch)
    acc = np.empty((targets.size, 3))
    pot = np.empty(targets.size)
    for k in numba.prange(targets.size):
        a0, a1, a2, phi = _target(targets[k], x, m, eps)
        acc[k, 0] = -a0
        acc[k, 1] = -a1
        acc[k, 2] = -a2
        pot[k] = phi
    return acc, pot


def direct_reference(x, m, h, targets, softening: float):
    """The direct sum at ``targets``: ``{"softened": (acc, pot), "point": (acc, pot)}`` and
    the seconds each took (compilation excluded)."""
    zero = np.zeros_like(h)
    _direct_targets(np.zeros(1, dtype=targets.dtype), x[:2], m[:2], zero[:2])  # compile
    # (or load) outside the times, on a target inside the two-particle arrays
    out, seconds = {}, {}
    for law, eps in (("softened", softening * h), ("point", zero)):
        start = time.perf_counter()
        out[law] = _direct_targets(targets, x, m, np.ascontiguousarray(eps))
        seconds[law] = time.perf_counter() - start
    return out, seconds


def rms(acc) -> float:
    """The rms of |a| over the rows of ``acc`` (n, 3)."""
    return math.sqrt(np.mean(np.sum(acc**2, axis=1)))


def errors(acc, pot, reference, softened):
    """``a rms``, ``a max``, ``a rms/soft`` and ``phi rms`` of (acc, pot) against
    ``reference`` (module doc); ``softened`` the softened direct accelerations."""
    acc_ref, pot_ref = reference
    miss = np.linalg.norm(acc - acc_ref, axis=1)
    return {"a rms": math.sqrt(np.mean(miss**2)) / rms(acc_ref),
            "a max": float(miss.max()) / rms(acc_ref),
            "a rms/soft": math.sqrt(np.mean(miss**2)) / rms(softened),
            "phi rms": math.sqrt(np.mean((pot - pot_ref) ** 2) / np.mean(pot_ref**2))}


# --------------------------------------------------------------------------- one process


def run_worker(args) -> None:
    """In a fresh process: time the backend's start-up and its calls, save its result."""
    data = np.load(args.worker[0])
    x, m, h = (np.ascontiguousarray(data[k]) for k in ("x", "m", "h"))
    function = BACKENDS[args.backend][0]
    star = dict(zip(("eta", "softening", "theta"), data["star"]))
    threads = numba.config.NUMBA_NUM_THREADS
    start = time.perf_counter()
    acc, pot = function(x, m, h, threads, eps=args.precision, **star)
    startup = time.perf_counter() - start
    seconds = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        function(x, m, h, threads, eps=args.precision, **star)
        seconds.append(time.perf_counter() - start)
    np.savez(args.worker[1], acc=acc, pot=pot, startup=startup, seconds=seconds)


def run_backend(script, particles, out, backend, precision, threads, repeat):
    """The backend's result, start-up and best call at ``threads`` threads, from a fresh
    process; or a one-line error."""
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads), "OMP_NUM_THREADS": str(threads),
           "OPENBLAS_NUM_THREADS": "1"}
    command = [sys.executable, str(script), "--worker", str(particles), str(out), "--backend",
               backend, "--repeat", str(repeat)]
    if precision is not None:
        command += ["--precision", repr(precision)]
    done = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    if done.returncode != 0:
        lines = (done.stderr.strip() or "no output").splitlines()
        return None, lines[-1][:120]
    with np.load(out) as result:
        return {k: result[k] for k in result.files}, None


def main(argv=None):
    bench = Benchmark(__file__, __doc__, repeat=3,
                      formats={"a rms": ".2e", "a max": ".2e", "phi rms": ".2e",
                               "a rms/soft": ".2e", "spread": ".1e"})
    parser = bench.parser
    parser.add_argument("--n", type=int, nargs="+", default=list(COUNTS),
                        help="particle counts (default 10000 50000 200000)")
    parser.add_argument("--distribution", choices=("plummer", "ball"), default="plummer",
                        help="point masses from a Plummer sphere (default) or a uniform ball")
    parser.add_argument("--eps", type=float, nargs="+", default=list(PRECISIONS),
                        help="fmm3dpy's requested precisions (default 1e-3 1e-6)")
    parser.add_argument("--targets", type=int, default=2000,
                        help="targets of the direct reference, chosen at random (default 2000)")
    parser.add_argument("--backends", nargs="+", choices=tuple(BACKENDS),
                        default=list(BACKENDS), help="backends to run (default all)")
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run: 2000 particles, 200 targets, eps 1e-3, one call")
    # one backend's process (run_backend), not for the command line
    parser.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    parser.add_argument("--backend", choices=tuple(BACKENDS), help=argparse.SUPPRESS)
    parser.add_argument("--precision", type=float, help=argparse.SUPPRESS)
    args = bench.parse(argv)
    if args.worker:
        return run_worker(args)
    if args.quick:
        for key, value in QUICK.items():
            setattr(args, key, value)
    eta, f, theta = star_softening()
    bench.note(distribution=args.distribution, eta=eta, softening=f, theta=theta)
    rng = np.random.default_rng(SEED + 1)
    with tempfile.TemporaryDirectory() as scratch:
        particles, out = Path(scratch) / "particles.npz", Path(scratch) / "result.npz"
        for n in args.n:
            x, m, h = point_masses(n, args.distribution, eta)
            np.savez(particles, x=x, m=m, h=h, star=[eta, f, theta])
            targets = np.sort(rng.choice(n, min(args.targets, n), replace=False))
            reference, direct_s = direct_reference(x, m, h, targets, f)
            acc_s, acc_p = reference["softened"][0], reference["point"][0]
            bench.note(**{f"N={n} direct s ({targets.size} targets, {args.threads} thr)":
                          round(direct_s["point"], 4),
                          f"N={n} softening share": rms(acc_s - acc_p) / rms(acc_s)})
            for backend in args.backends:
                law, precise = BACKENDS[backend][1:]
                for precision in (args.eps if precise else [None]):
                    row = {"backend": backend, "eps": precision, "N": n, "law": law}
                    first = None
                    for threads in range(1, args.threads + 1):
                        got, error = run_backend(__file__, particles, out, backend, precision,
                                                 threads, args.repeat)
                        if error:
                            row["error"] = f"{threads} thr: {error}"
                            break
                        if first is None:
                            first = got
                            row.update(errors(got["acc"][targets], got["pot"][targets],
                                              reference[law], acc_s))
                            row.update({"spread": 0.0, "same bits": True})
                        spread = np.linalg.norm(got["acc"] - first["acc"], axis=1).max()
                        row["spread"] = max(row["spread"], float(spread) / rms(first["acc"]))
                        row["same bits"] &= bool(np.array_equal(got["acc"], first["acc"]))
                        row[f"{threads} thr s"] = float(np.min(got["seconds"]))
                        row[f"startup {threads} thr s"] = float(got["startup"])
                        bench.formats[f"{threads} thr s"] = ".3f"
                        bench.formats[f"startup {threads} thr s"] = ".1f"
                    print(row, flush=True)
                    bench.row(**row)
    bench.finish()


if __name__ == "__main__":
    main()
