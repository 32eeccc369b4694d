"""How much of Brookshaw's surface layer the star's detector mask keeps (docs/notes/star-balance.md,
"The surface mask against the layer's calibration").

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_surface_mask [--relaxed]
        python -m benchmarks.investigations.star_surface_mask [--renormalised] --history N ['{...}']

The star's loss is :math:`\\Lambda_i = q_i\\sigma T_i^4/h_i`, q from the first-moment surface
vector cut at ``q_floor`` = 0.1 (calibrated so that :math:`\\int q\\,dz = h` across a flat
layer, Brookshaw 1994 eq. 22), kept only where the renormalisation-eigenvalue detector
(Marrone et al. 2010) marks a surface particle (``StarLaws.cooling`` in
sphverify/sph/hydro/star.py). With T = 1 and sigma = 1 everywhere, for each particle set this
prints

- ``L_all/4piR^2`` and ``L_mask/4piR^2``: :math:`\\sum_i V_i\\Lambda_i` without and with the
  mask over the area of the sphere of radius R (the ball's radius; for a star the outermost
  particle's radius), against the continuum ball factor
  :func:`sphverify.sph.surface.ball_luminosity_factor` at the outer layer's h/R;
- ``mask/all``: the fraction of the layer's :math:`\\sum_i V_i q_i/h_i` (per unit area, the
  layer's :math:`\\int q\\,dz/h`) the masked particles carry;
- ``L_mask/4pi r_rad^2``: the masked luminosity per unit area of the sphere through the
  masked particles' median radius r_rad, which is :math:`(T_\\mathrm{eff}/T)^4` of
  benchmarks/investigations/star_balance_history.py for a uniform T;
- per depth bin below R (units of the outer layer's mean h): the share of the unmasked
  :math:`\\sum V q/h` and the fraction of it the mask keeps.

Particle sets: uniform balls from :func:`sphverify.sph.hydro.stretched_ball` (the star's
construction with m(r) = r^3) at eta = 1.0 and 1.2 with the summation density's h; the
adapter's initial star particles (ODE m(r)); with ``--relaxed`` also the 1000-particle star
relaxed on the hydrostatic path (eta 1.0, softening 0.5), at T = 1 and at its frozen thermal
equilibrium (the radiating particles' median T over T_eff there). ``--history``: a balanced
run instead, printing at every tenth thermal solve the mask's geometry at T = 1 beside the
solved T/T_eff of benchmarks/investigations/star_balance_history.py; with ``--renormalised`` that run
carries the remedy, the SPH option ``surface_flux = photosphere``
(:func:`sphverify.methods.star.photosphere_factor`).
"""

import sys
import time

import numpy as np
from benchmarks.harness import patched, relaxed_star as relax_star

from sphverify.catalogue import make_scene
from sphverify.sph.hydro.initial import stretched_ball
from sphverify.sph.hydro.smoothing import adapt_smoothing
from sphverify.sph.surface import SurfaceTerm, ball_luminosity_factor, detect_surface

Q_FLOOR = 0.1          # the star's default (STAR_OPTIONS["q_floor"])
DEPTH_BINS = np.arange(0.0, 3.01, 0.5)


def layer(x, m, h, rho):
    """(per-particle V q/h at T = 1, sigma = 1; the detector's mask; radii; V)."""
    from sphverify.sph.neighbours import neighbours_for
    _, _, _, nl = neighbours_for(x, h, "cubic", None)
    term = SurfaceTerm.build(x, m / rho, h, kernel="cubic", form="first-moment",
                             law="radiative", coefficient=1.0, q_floor=Q_FLOOR, neighbours=nl)
    mask = detect_surface(x, h, method="eigenvalue", kernel="cubic", neighbours=nl)
    return term.volume * term.rate(np.ones(len(x))), mask & (term.q > 0)


def report(label, x, m, h, rho, R=None, T=None):
    centre = np.sum(m[:, None] * x, axis=0) / m.sum()
    r = np.linalg.norm(x - centre, axis=1)
    R = float(r.max()) if R is None else float(R)
    power, mask = layer(x, m, h, rho)
    L_all, L_mask = float(power.sum()), float(power[mask].sum())
    area = 4.0 * np.pi * R**2
    outer = r > R - 2.0 * h
    h_out = float(np.mean(h[outer]))
    r_rad = float(np.median(r[mask]))
    ball = ball_luminosity_factor("cubic", "first-moment", h_out / R, Q_FLOOR) \
        if 2.0 * h_out <= R else float("nan")
    print(f"{label}: N {len(x)}, R {R:.4f}, outer h/R {h_out / R:.3f} "
          f"(ball factor {ball:.3f}); radiating (q > 0) {int(np.count_nonzero(power > 0))}, "
          f"masked {int(mask.sum())}")
    print(f"  L_all/4piR^2 {L_all / area:.3f}  L_mask/4piR^2 {L_mask / area:.3f}  "
          f"mask/all {L_mask / L_all:.3f}  r_rad/R {r_rad / R:.3f}  "
          f"L_mask/4pi r_rad^2 {L_mask / (4.0 * np.pi * r_rad**2):.3f}")
    depth = (R - r) / h_out
    which = np.digitize(depth, DEPTH_BINS) - 1
    cells = []
    for b in range(len(DEPTH_BINS) - 1):
        sel = which == b
        share = power[sel].sum() / L_all
        kept = power[sel & mask].sum() / power[sel].sum() if power[sel].sum() > 0 else 0.0
        cells.append(f"{DEPTH_BINS[b]:.1f}-{DEPTH_BINS[b + 1]:.1f}: {share:.2f}/{kept:.2f}")
    print("  depth/h  share of L_all / kept by mask:  " + "  ".join(cells))
    if T is not None:
        Lt = float(np.dot(power[mask], T[mask] ** 4))
        t_eff = (Lt / (4.0 * np.pi * r_rad**2)) ** 0.25
        print(f"  at its T: L_mask {Lt:.4e}, median T of masked / T_eff "
              f"{np.median(T[mask]) / t_eff:.3f}, the T^4-weighted mean "
              f"{(np.sum(power[mask] * T[mask]**4) / power[mask].sum())**0.25 / t_eff:.3f}")
    return L_mask / L_all


def uniform_ball(n, eta):
    x, m = stretched_ball(n, lambda r: r**3, 1.0, seed=0, samples=800)
    sol = adapt_smoothing(x, m, eta * (m / 1.0) ** (1 / 3), eta=eta)
    report(f"uniform ball n={n} eta={eta}", x, m, sol.h, sol.rho, R=1.0)


def initial_star(n, eta):
    ref = make_scene("sph-star").exact
    R = ref.radius
    x, m = stretched_ball(n, lambda r: 0.0 if r <= 0 else float(ref.profile([r])["m"][0]), R,
                          seed=0, samples=800)
    rho0 = ref.profile(np.linalg.norm(x, axis=1))["rho"]
    sol = adapt_smoothing(x, m, eta * (m / np.maximum(rho0, 1e-3 * rho0.max())) ** (1 / 3),
                          eta=eta)
    report(f"initial star n={n} eta={eta} (R = outermost particle)", x, m, sol.h, sol.rho)


def relaxed_star():
    import sphverify.methods.star as st
    import sphverify.sph.hydro.star as hydro_star
    start = time.process_time()
    _, cap = relax_star(1000, {"eta": 1.0, "thermal": "explicit",
                               "balance_tolerance": 0.99, "softening": 0.5})
    run, laws, physics, c_v = cap["run"], cap["laws"], cap["physics"], cap["c_v"]
    p, rates = run.particles, run.rates
    print(f"relaxed star: {run.steps} steps, t = {run.time:.2f}, "
          f"CPU {time.process_time() - start:.0f} s")
    report("relaxed star n=1000 eta=1.0, T = 1", p.x, p.m, rates.h, rates.rho)
    hydro_star._thermal_solve(p, rates, laws, physics, c_v)
    report("relaxed star, its frozen thermal equilibrium", p.x, p.m, rates.h, rates.rho,
           T=p.u / c_v)


def history(n, options):
    """At every ``every``-th thermal solve of a balanced run: the mask's geometry at T = 1
    (its flux over the sphere through r_rad, and the T/T_eff it implies for a uniform T)
    against the solved median T of the masked particles over T_eff."""
    import importlib

    import sphverify.sph.hydro.star as st   # where relax_star calls _thermal_solve
    from sphverify.methods import solve
    scene = make_scene("sph-star")
    R = scene.exact.radius
    original = st._thermal_solve
    rl = importlib.import_module("sphverify.sph.hydro.relax")
    t_now, count = [0.0], [0]
    step = rl.kdk_step

    def timed(p, rates, physics, dt):
        t_now[0] += dt
        return step(p, rates, physics, dt)

    def traced(particles, rates, laws, physics, c_v, **kw):
        record = original(particles, rates, laws, physics, c_v, **kw)
        count[0] += 1
        if count[0] % 10 != 1:
            return record
        term, surface = laws.frozen_surface
        mask = laws.surface_mask
        power = term.volume * term.rate(np.ones(len(term.q))) / laws.sigma
        x, m = particles.x, particles.m
        r = np.linalg.norm(x - np.sum(m[:, None] * x, axis=0) / m.sum(), axis=1)
        r_rad = float(np.median(r[mask]))
        flux = float(power[mask].sum()) / (4.0 * np.pi * r_rad**2)
        T = particles.u / c_v
        t_eff = (record["generation_after"] / (4.0 * np.pi * r_rad**2 * laws.sigma)) ** 0.25
        outer = float(power[r > r.max() - 2.0 * rates.h].sum()) / (4.0 * np.pi * r.max()**2)
        print(f"{count[0]:>5} {t_now[0]:>6.2f} {r.max() / R:>6.3f} {int(mask.sum()):>5} "
              f"{r_rad / R:>6.3f} {power[mask].sum() / power.sum():>8.3f} "
              f"{outer:>9.3f} {flux:>8.3f} {flux ** -0.25:>8.3f} "
              f"{np.median(T[mask]) / t_eff:>7.3f}", flush=True)
        return record

    print(f"n = {n}, {options}; at T = 1: mask/all of sum V q/h, the unmasked sum within 2 h "
          f"of R_sph over 4 pi R_sph^2, the masked over 4 pi r_rad^2 (flux) and flux^-1/4; "
          f"the solved median T of the masked over T_eff")
    print(f"{'solve':>5} {'t':>6} {'R_sph':>6} {'nmask':>5} {'r_rad':>6} {'mask/all':>8} "
          f"{'outer/4piR':>9} {'flux':>8} {'flux^-¼':>8} {'T/Teff':>7}")
    start = time.process_time()
    try:
        with patched(rl, kdk_step=timed), patched(st, _thermal_solve=traced):
            sol = solve(scene, "sph", n, options)
    except st.StarNotRelaxed as err:
        print(f"not relaxed (CPU {time.process_time() - start:.0f} s): {str(err)[:200]}")
        return
    meta = sol.meta
    print(f"{meta['particles']} particles: {meta['steps']} steps, t = {meta['time']:.2f}, "
          f"{len(meta['thermal_solves'])} solves, CPU {time.process_time() - start:.0f} s; "
          f"balance {meta['luminosity'] / meta['generation'] - 1:+.4f}, K/|Omega| "
          f"{meta['K'] / abs(meta['Omega']):.1e}, virial {meta['virial']:+.1e}, R_sph/R_ode "
          f"{meta['radius'] / R:.3f}, L/L_ode {meta['luminosity'] / meta['luminosity_ode']:.3f}, "
          f"radiating {meta['surface_particles']}")
    print(f"  within 5% T {meta['within_5pct']['T']:.2f} rho {meta['within_5pct']['rho']:.2f}; "
          f"inner-half L2 T {meta['l2_inner']['T']:.3f} rho {meta['l2_inner']['rho']:.3f}")
    for name in ("T", "rho"):
        print(f"  median |{name}/ODE - 1| % per 0.05 R: " + " ".join(
            f"{100 * v:.1f}" for v in meta["profile_median"][name]))


def main(argv):
    if "--history" in argv:
        import json
        at = argv.index("--history")
        options = json.loads(argv[at + 2]) if len(argv) > at + 2 else {}
        if "--renormalised" in argv:    # the remedy: the product's photosphere flux
            options["surface_flux"] = "photosphere"
        history(int(argv[at + 1]), options)
        return
    for n in (1000, 3544):
        for eta in (1.0, 1.2):
            uniform_ball(n, eta)
    for n in (1000, 3544):
        initial_star(n, 1.0)
    if "--relaxed" in argv:
        relaxed_star()


if __name__ == "__main__":
    main(sys.argv[1:])
