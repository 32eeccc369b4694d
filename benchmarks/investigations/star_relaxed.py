"""The relaxed SPH star's centre against the ODE star: which term sets its deficit
(docs/notes/star-centre.md; the initial particles:
``benchmarks/investigations/star_centre.py``).

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_relaxed N ['{"eta": 1.0, ...}'] [--softening S] [--json PATH]

Relaxes one star on the hydrostatic path (``thermal = explicit``, ``balance_tolerance =
0.99``, the report's criteria) with the SPH options given as JSON, and prints: wall time and
steps; ``within_5pct`` and ``l2_inner`` (the adapter's ``meta``) and the report's 5 % bands
(:func:`sphverify.report.star.figures_of_merit`); the median |relative error| of T and rho
per 0.05 R bin; over r < 0.15 R the mean of ln(T/T_ode) and ln(rho/rho_ode) and their ratio
(2/3 if the core changed adiabatically, :math:`T\\propto\\rho^{2/3}` at fixed entropy); the
particles' enclosed mass against the ODE's m(r) (the structure, apart from the density
estimator); per 0.05 R bin out to R, the particle count, the median h (h = eta
(m/rho)^(1/3)) and, for T and rho, the median error, the ODE's scale length |f/f'| at the
bin's centre and h over it (the envelope's resolution: docs/notes/star-masses.md, "3544
particles").

``--softening S`` is the SPH option ``softening`` (the gravity's softening length S h instead
of h, in the sum, the tree and the softening's grad-h term), the same as ``"softening": S``
in the JSON: the measurement of the softening's share of the deficit.
``--json PATH`` writes the run's record (the report's stored form).

For the paths with thermal solves (docs/notes/star-thermal-paths.md):
the stop's line also gives the radiating particles' median T over T_eff
(``radiating_T_over_T_eff``) and the detector's ``interior_surface_particles``.
``--trace K`` prints every K-th thermal solve's pause (on the state the march reached, before
T is reset): t, steps so far, K/|Omega|, the balance, R_sph/R_ode (outermost particle from
the centre of mass), the 90 %-mass radius, ``within_5pct`` and ``l2_inner`` of T and rho
there, the solve's pseudo-steps and Newton iterations and the CPU so far; and at the end
dR_sph/dt per dynamical time fitted over the pauses after ``t`` = ``--fit-from T0`` (default
the run's first half). ``--cpu-limit S`` ends the run at the first pause past S seconds of
CPU and prints how far it got (the last traced pause) instead of the stop's figures.
"""

import importlib
import json
import sys
import time

import numpy as np
from benchmarks.harness import binned_h, percent_row, scale_length, star_run_line

import sphverify.methods.star as st
from sphverify.methods import solve
from sphverify.methods.star import STAR_OPTIONS
from sphverify.report.star import figures_of_merit
from sphverify.catalogue import make_scene
from sphverify.sweep import record_of


BIN = 0.05


def envelope_rows(r, m, rho, medians, ref, eta, bins=20):
    """Print per 0.05 R bin out to R: the particles, the median h = eta (m/rho)^(1/3), and
    for T and rho the median error, the ODE's |f/f'| at the bin's centre and h over it."""
    R = ref.radius
    centres, which, h_bin = binned_h(r, m, rho, eta, R, BIN, bins)
    print("  per 0.05 R bin to R: particles " + " ".join(
        f"{np.count_nonzero(which == k)}" for k in range(bins)))
    print("  median h/R x100 " + percent_row(h_bin / R))
    for f in ("T", "rho"):
        print(f"  {f:>3}: median % per bin to R " + percent_row(medians[f][:bins]))
        L = scale_length(ref, f, centres)
        print(f"  {f:>3}: ODE |f/f'|/R x100 " + percent_row(L / R)
              + "; h/|f/f'| " + " ".join(f"{v:5.2f}" for v in h_bin / L))


class CpuBudget(Exception):
    """The run passed ``--cpu-limit`` seconds of CPU at a pause."""


def trace_pauses(ref, c_v, every, cpu_limit):
    """Wrap the star's thermal solve and the KDK step (the pause's time and step count are
    not reachable from the hook otherwise): returns the list of the pauses' rows and the
    function that restores both."""
    rl = importlib.import_module("sphverify.sph.hydro.relax")
    lib = importlib.import_module("sphverify.sph.hydro.star")   # where relax_star calls it
    R = ref.radius
    clock = {"t": 0.0, "steps": 0}
    rows = []
    step, original = rl.kdk_step, lib._thermal_solve
    cpu0 = time.process_time()

    def timed(p, rates, physics, dt):
        clock["t"] += dt
        clock["steps"] += 1
        return step(p, rates, physics, dt)

    def traced(particles, rates, laws, physics, c_v_, **kw):
        x, m = particles.x, particles.m
        centre = m @ x / m.sum()
        r = np.linalg.norm(x - centre, axis=1)
        order = np.argsort(r)
        enclosed = np.cumsum(m[order])
        r90 = float(r[order][np.searchsorted(enclosed, 0.9 * m.sum())])
        K = 0.5 * float(np.sum(m * np.sum(particles.v**2, axis=1)))
        Omega = 0.5 * float(np.sum(m * rates.potential))
        T = particles.u / c_v_
        err = st._profile_errors(r[order], {"T": T[order], "rho": rates.rho[order]},
                                 m[order] / rates.rho[order], ref)
        record = original(particles, rates, laws, physics, c_v_, **kw)
        row = {"solve": len(rows) + 1, "t": clock["t"], "steps": clock["steps"],
               "kinetic": K / abs(Omega), "balance": record["balance_before"],
               "R_sph": float(r.max()) / R, "R_90": r90 / R,
               "within": (err["within_5pct"]["T"], err["within_5pct"]["rho"]),
               "l2": (err["l2_inner"]["T"], err["l2_inner"]["rho"]),
               "ps": record["pseudo_steps"], "nw": record["newton_iterations"],
               "cpu": time.process_time() - cpu0}
        rows.append(row)
        if row["solve"] % every == 0 or row["solve"] == 1:
            print_row(row)
        if cpu_limit is not None and row["cpu"] > cpu_limit:
            raise CpuBudget()
        return record

    def restore():
        rl.kdk_step, lib._thermal_solve = step, original

    rl.kdk_step, lib._thermal_solve = timed, traced
    return rows, restore


def print_row(row):
    print(f"  solve {row['solve']:>4} t {row['t']:6.2f} steps {row['steps']:>5} K/|Om| "
          f"{row['kinetic']:.1e} balance {row['balance']:+.4f} R_sph {row['R_sph']:.3f} "
          f"R_90 {row['R_90']:.3f} within_5pct T {row['within'][0]:.2f} rho "
          f"{row['within'][1]:.2f} l2_inner T {row['l2'][0]:.4f} rho {row['l2'][1]:.4f} "
          f"ps {row['ps']} nw {row['nw']} CPU {row['cpu']:.0f} s", flush=True)


def creep(rows, t_from):
    """dR_sph/dt and dR_90/dt (R_ode per dynamical time, least squares) over the pauses at
    t >= ``t_from``, printed with the number of pauses fitted."""
    t = np.array([row["t"] for row in rows])
    use = t >= t_from
    if np.count_nonzero(use) < 3:
        print(f"  creep: fewer than 3 pauses after t = {t_from:.2f}")
        return
    for key in ("R_sph", "R_90"):
        y = np.array([row[key] for row in rows])[use]
        slope = np.polyfit(t[use], y, 1)[0]
        print(f"  d{key}/dt over t {t[use][0]:.2f}-{t[use][-1]:.2f} "
              f"({np.count_nonzero(use)} pauses): {slope:+.4f} R_ode per dynamical time "
              f"({y[0]:.3f} -> {y[-1]:.3f})")


def main(argv):
    n = int(argv[0])
    options = {"thermal": "explicit", "balance_tolerance": 0.99}
    if len(argv) > 1 and argv[1].startswith("{"):
        options.update(json.loads(argv[1]))
    if "--softening" in argv:
        options["softening"] = float(argv[argv.index("--softening") + 1])
    factor = options.get("softening", 1.0)
    scene = make_scene("sph-star")
    ref = scene.exact
    R = ref.radius
    rows = restore = None
    if "--trace" in argv or "--cpu-limit" in argv:
        every = int(argv[argv.index("--trace") + 1]) if "--trace" in argv else 10**9
        limit = float(argv[argv.index("--cpu-limit") + 1]) if "--cpu-limit" in argv else None
        c_v = scene.params["gas_constant"] / ((5.0 / 3.0 - 1.0) * scene.params["mu"])
        rows, restore = trace_pauses(ref, c_v, every, limit)
    t_from = float(argv[argv.index("--fit-from") + 1]) if "--fit-from" in argv else None
    start, cpu = time.perf_counter(), time.process_time()
    try:
        sol = solve(scene, "sph", n, options)
    except (CpuBudget, st.StarNotRelaxed) as err:
        print(f"n = {n}, options {options}: ended ({type(err).__name__}: {err}) after "
              f"{time.perf_counter() - start:.1f} s wall (CPU {time.process_time() - cpu:.1f} s)")
        if rows:
            print("  the last pause reached:")
            print_row(rows[-1])
            creep(rows, rows[-1]["t"] / 2 if t_from is None else t_from)
        return
    finally:
        if restore is not None:
            restore()
    meta = sol.meta
    # the balance at the stop: L / int eps dm - 1, the history's last entry (the same bits)
    print(star_run_line(n, meta, R, options, time.perf_counter() - start,
                        time.process_time() - cpu, label=f", softening {factor:g} h"))
    t_rad = meta.get("radiating_T_over_T_eff")
    print(f"  radiating particles {meta['surface_particles']}, their median T/T_eff "
          f"{'n/a' if t_rad is None else f'{t_rad:.3f}'}, interior_surface_particles "
          f"{meta['interior_surface_particles']}")
    if rows:
        creep(rows, meta["time"] / 2 if t_from is None else t_from)
    record = json.loads(json.dumps(record_of(sol, scene), default=float))
    merit = figures_of_merit(record, ref)
    for f in ("T", "rho"):
        print(f"  {f:>3}: within_5pct {meta['within_5pct'][f]:.2f}, band "
              f"{merit[f]['band']}, l2_inner {meta['l2_inner'][f]:.4f}; median % per bin "
              + percent_row(meta["profile_median"][f][:12]))
    print(f"  L2 of T over every particle {record['errors']['l2']:.4f}")
    r = np.asarray(sol.x)
    ode = ref.profile(r)
    core = r < 0.15 * R
    lt = float(np.mean(np.log(sol.fields["T"][core] / ode["T"][core])))
    lr = float(np.mean(np.log(sol.fields["rho"][core] / ode["rho"][core])))
    print(f"  r < 0.15 R: ln(T/T_ode) {lt:+.4f}, ln(rho/rho_ode) {lr:+.4f}, ratio {lt / lr:.3f}"
          " (adiabatic: 2/3)")
    radii = np.array([0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5]) * R
    enclosed = np.cumsum(sol.fields["m"])
    mp = np.array([enclosed[np.searchsorted(r, x) - 1] for x in radii])
    print("  enclosed mass / ODE m(r) - 1, % at r/R = 0.1 0.15 0.2 0.25 0.3 0.4 0.5: "
          + percent_row(mp / ref.profile(radii)["m"] - 1.0))
    envelope_rows(r, sol.fields["m"], sol.fields["rho"], meta["profile_median"], ref,
                  options.get("eta", STAR_OPTIONS["eta"]))
    if "--json" in argv:
        with open(argv[argv.index("--json") + 1], "w") as out:
            json.dump(record, out)


if __name__ == "__main__":
    main(sys.argv[1:])
