"""The relaxed SPH star's envelope density against the ODE star: estimator or structure
(docs/notes/star-envelope.md).

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_envelope run N '{"eta": 1.0, ...}' PATH.npz
    python -m benchmarks.investigations.star_envelope show PATH.npz [PATH.npz ...] [--relaxed]

``run`` relaxes one star on the hydrostatic path (``thermal = explicit``,
``balance_tolerance = 0.99`` unless the JSON says otherwise) and saves its initial and final
particles (x, m, h, rho, T; radii from the centre of mass) with the options. ``show`` prints,
for each saved star (``--relaxed``: the relaxed particles only) the inner-half L2 errors
(the adapter's ``l2_inner``) and per 0.05 R bin (and finer near 0.45-0.5 R):

- the *signed* median of T/T_ODE - 1 and of rho_SPH/rho_ODE - 1, and the fraction of
  particles above the ODE;
- the structure: the particles' enclosed mass against the ODE's m(r), and the shell density
  Delta m / Delta V of the particles (no kernel) against the ODE's over the same shell;
- the estimator: rho_SPH against the ODE density smoothed by the cubic spline at the
  particle's own h (:func:`smoothed`, the continuum summation density of the ODE star,
  exact to quadrature, truncated at R_ode), and against the particles' own shell density
  smoothed the same way (the continuum summation density of the structure the particles
  hold: what is left is the kernel's discrete error, its self term and the free surface);
- the free surface: the depth below the outermost particle, in units of h;
- "corrected": rho less its leading smoothing error (:func:`corrected_density`).

It does the same for the initial particles (the glass stretched to the ODE m(r), before any
motion), where the structure is the ODE's by construction.
"""

import contextlib
import json
import sys
import time

import numpy as np
from benchmarks.harness import patched

import sphverify.methods.star as star_module
from sphverify.methods import solve
from sphverify.catalogue import make_scene
from sphverify.sph.kernels import get_kernel

BIN = 0.05


@contextlib.contextmanager
def _capture():
    """Within the block, the adapter's relaxation keeps the run's initial and final particles
    and rates in the dict yielded; the original relaxation is restored on leaving."""
    kept = {}
    original = star_module.relax_star

    def relax_and_keep(particles, physics, laws, c_v, o, t_dyn, implicit=None):
        kept["initial"] = (particles.x.copy(), particles.m.copy(), particles.u.copy())
        run, solves = original(particles, physics, laws, c_v, o, t_dyn, implicit)
        kept["run"], kept["c_v"] = run, c_v
        return run, solves

    with patched(star_module, relax_star=relax_and_keep):
        yield kept


def run(n, options, path):
    from sphverify.sph.hydro.smoothing import adapt_smoothing
    o = {"thermal": "explicit", "balance_tolerance": 0.99}
    o.update(options)
    with _capture() as kept:
        start = time.perf_counter()
        sol = solve(make_scene("sph-star"), "sph", n, o)
        wall = time.perf_counter() - start
    fin, rates, c_v = kept["run"].particles, kept["run"].rates, kept["c_v"]
    eta = o.get("eta", star_module.STAR_OPTIONS["eta"])
    x0, m0, u0 = kept["initial"]
    init = adapt_smoothing(x0, m0, eta * (m0.sum() / len(m0))**(1 / 3), eta=eta)
    np.savez(path, x=fin.x, m=fin.m, h=rates.h, rho=rates.rho, T=fin.u / c_v,
             x0=x0, m0=m0, h0=init.h, rho0=init.rho, T0=u0 / c_v,
             options=json.dumps(o), n=n, steps=sol.meta["steps"], t=sol.meta["time"],
             wall=wall, within=json.dumps(sol.meta["within_5pct"]),
             medians=json.dumps(sol.meta["profile_median"]))
    print(f"n = {n}, {o}: {len(fin.m)} particles, {sol.meta['steps']} steps, "
          f"t = {sol.meta['time']:.2f}, wall {wall:.0f} s, within_5pct {sol.meta['within_5pct']}")
    print("  rho median % per bin " + " ".join(
        f"{100 * v:.1f}" for v in sol.meta["profile_median"]["rho"][:13]))
    print("  T   median % per bin " + " ".join(
        f"{100 * v:.1f}" for v in sol.meta["profile_median"]["T"][:13]))


def smoothed(density, r, h, R, nodes=24):
    """The cubic-spline smoothing of a spherical density ``density(r')`` (zero beyond R) at
    radius r with smoothing length h: :math:`\\int \\rho(|x'|) W(|x - x'|, h) d^3x'`, in
    spherical shells about the centre, :math:`2\\pi\\int r'^2\\rho(r') dr'\\int_{-1}^{1}
    W(d, h) d\\mu`, :math:`d^2 = r^2 + r'^2 - 2rr'\\mu`; the angular integral as
    :math:`(rr')^{-1}\\int_{|r-r'|}^{\\min(r+r', 2h)} W(d, h)\\, d\\, \\mathrm{d}d`.
    Gauss-Legendre in r' over [r - 2h, r + 2h] (clipped to [0, R]) and in d, each split at
    the kernel's kink (q = 1)."""
    kern = get_kernel("cubic")
    sigma = kern.sigma(3)
    g, wg = np.polynomial.legendre.leggauss(nodes)

    def pieces(a, b, kinks):
        cuts = np.unique(np.clip(np.concatenate([[a], kinks, [b]]), a, b))
        lo, hi = cuts[:-1, None], cuts[1:, None]
        return (0.5 * (hi - lo) * (g + 1) + lo).ravel(), (0.5 * (hi - lo) * wg).ravel()

    out = np.empty(len(r))
    for i, (ri, hi) in enumerate(zip(r, h)):
        ri = max(ri, 1e-4 * hi)      # the centre as the limit r -> 0
        rp, wr = pieces(max(0.0, ri - 2 * hi), min(R, ri + 2 * hi),
                        ri + hi * np.array([-1.0, 0.0, 1.0]))
        angular = np.empty(len(rp))
        for k, x in enumerate(rp):
            lo, up = abs(ri - x), min(ri + x, 2 * hi)
            if not up > lo:
                angular[k] = 0.0
                continue
            d, wd = pieces(lo, up, np.array([hi]))
            angular[k] = np.sum(wd * sigma / hi**3 * kern.shape(d / hi, 3) * d) / (ri * x)
        out[i] = 2 * np.pi * np.sum(wr * rp**2 * density(rp) * angular)
    return out


def corrected_density(x, m, h, rho):
    """The summation density less its leading smoothing error,
    :math:`\\rho - \\tfrac{\\langle r^2\\rangle}{6}\\nabla^2\\rho`, with
    :math:`\\langle r^2\\rangle = 0.9 h^2` the cubic spline's second moment (3D) and
    :math:`\\nabla^2\\rho` Brookshaw's operator applied to rho itself (k = 1: the rate
    :math:`\\nabla^2\\rho/\\rho`). A measurement of what the particles' structure holds
    once the kernel's h^2 bias is taken out, not the star's dynamics (which use rho)."""
    from sphverify.sph.conduction import conduction_rate
    lap = conduction_rate(x, m, rho, h, rho, 1.0) * rho
    return rho - 0.15 * h**2 * lap


def shell_profile(r, m, edges):
    """The particles' mass per shell volume over ``edges`` (no kernel)."""
    counts = np.histogram(r, edges, weights=m)[0]
    return counts / (4 * np.pi / 3 * np.diff(edges**3))


def describe(label, r, m, h, rho, T, ref, R, corrected=None):
    ode = ref.profile(r)
    err = rho / ode["rho"] - 1.0
    err_c = None if corrected is None else corrected / ode["rho"] - 1.0
    err_T = T / ode["T"] - 1.0
    inner = r < 0.5 * R
    V = m / rho
    l2 = {f: float(np.sqrt(np.sum(V[inner] * (v[inner] - ode[f][inner])**2)
                          / np.sum(V[inner] * ode[f][inner]**2)))
          for f, v in (("T", T), ("rho", rho))}
    edges = np.arange(0.0, 1.0 + 1e-9, BIN) * R
    fine = np.arange(0.0, 1.0 + 1e-9, 0.0125) * R
    # the structure's density: shell densities on fine shells, interpolated at the particle
    shell = shell_profile(r, m, fine)
    mid = 0.5 * (fine[1:] + fine[:-1])
    struct = lambda x: np.interp(x, mid, shell, right=0.0)        # noqa: E731
    ode_rho = lambda x: ref.profile(x)["rho"]                        # noqa: E731
    s_ode = smoothed(ode_rho, r, h, R)
    s_struct = smoothed(struct, r, h, R)
    R_sph = r.max()
    order = np.argsort(r)
    enclosed = np.cumsum(m[order])

    def within(x):
        """The particles' mass inside radius x."""
        return enclosed[np.searchsorted(r[order], x) - 1]

    ode_m = lambda x: ref.profile([x])["m"][0]                      # noqa: E731
    print(f"{label}: {len(r)} particles, R_sph/R_ode {R_sph / R:.3f}, inner-half L2 "
          f"T {100 * l2['T']:.2f}%, rho {100 * l2['rho']:.2f}%")
    rows = {"particles": [], "T signed": [], "signed": [], "above": [], "shell/ODE": [],
            "m/m_ODE": [], "SPH/W*ODE": [], "W*ODE/ODE": [], "SPH/W*shell": [], "W*shell/shell": [],
            "depth/h": [], "h/R%": []}
    for b in range(len(edges) - 1):
        sel = (r >= edges[b]) & (r < edges[b + 1])
        if not sel.any():
            break
        rows["particles"].append(f"{sel.sum()}")
        rows["T signed"].append(f"{100 * np.median(err_T[sel]):+.1f}")
        rows["signed"].append(f"{100 * np.median(err[sel]):+.1f}")
        rows["above"].append(f"{np.mean(err[sel] > 0):.2f}")
        if err_c is not None:
            rows.setdefault("corrected", []).append(f"{100 * np.median(err_c[sel]):+.1f}")
        sh = shell_profile(r, m, edges[b:b + 2])[0]
        ode_shell = (ref.profile([edges[b + 1]])["m"][0] - ref.profile([edges[b]])["m"][0]) \
            / (4 * np.pi / 3 * (edges[b + 1]**3 - edges[b]**3))
        rows["shell/ODE"].append(f"{100 * (sh / ode_shell - 1):+.1f}")
        rows["m/m_ODE"].append(f"{100 * (within(edges[b + 1]) / ode_m(edges[b + 1]) - 1):+.2f}")
        rows["SPH/W*ODE"].append(f"{100 * np.median(rho[sel] / s_ode[sel] - 1):+.1f}")
        rows["W*ODE/ODE"].append(f"{100 * np.median(s_ode[sel] / ode['rho'][sel] - 1):+.1f}")
        rows["SPH/W*shell"].append(f"{100 * np.median(rho[sel] / s_struct[sel] - 1):+.1f}")
        rows["W*shell/shell"].append(
            f"{100 * np.median(s_struct[sel] / struct(r[sel]) - 1):+.1f}")
        rows["depth/h"].append(f"{np.median((R_sph - r[sel]) / h[sel]):.1f}")
        rows["h/R%"].append(f"{100 * np.median(h[sel]) / R:.1f}")
    print("  bin r/R        " + " ".join(f"{BIN * b:>6.2f}" for b in range(len(rows["signed"]))))
    for key, values in rows.items():
        print(f"  {key:<14} " + " ".join(f"{v:>6}" for v in values))
    # the bin of the target, finer
    sel = (r >= 0.45 * R) & (r < 0.5 * R)
    print(f"  0.45-0.50 R: {sel.sum()} particles, rho_SPH/rho_ODE - 1 quartiles "
          + " ".join(f"{100 * q:+.1f}" for q in np.percentile(err[sel], [25, 50, 75]))
          + f"; m(0.45 R), m(0.5 R) against the ODE's: "
          + " ".join(f"{100 * (within(x * R) / ode_m(x * R) - 1):+.2f}%" for x in (0.45, 0.5)))
    for x in (0.4, 0.5, 0.6, 0.7):
        print(f"    mass beyond {x:.1f} R: particles {1 - within(x * R) / enclosed[-1]:.4f}, "
              f"ODE {1 - ode_m(x * R) / ode_m(R):.4f}")


def show(paths, flags=()):
    ref = make_scene("sph-star").exact
    R = ref.radius
    for path in paths:
        d = np.load(path)
        print(f"== {path}: n = {int(d['n'])}, options {str(d['options'])}, "
              f"{int(d['steps'])} steps, t = {float(d['t']):.2f}, within {str(d['within'])}")
        states = (("initial", ("x0", "m0", "h0", "rho0", "T0")),
                  ("relaxed", ("x", "m", "h", "rho", "T")))
        for label, keys in states[1:] if "--relaxed" in flags else states:
            x, m, h, rho, T = (d[k] for k in keys)
            centre = m @ x / m.sum()
            r = np.linalg.norm(x - centre, axis=1)
            describe(label, r, m, h, rho, T, ref, R, corrected_density(x, m, h, rho))


def main(argv):
    if argv[:1] == ["run"] and len(argv) == 4:
        run(int(argv[1]), json.loads(argv[2]), argv[3])
    elif argv[:1] == ["show"] and len(argv) > 1:
        show([a for a in argv[1:] if not a.startswith("--")],
             [a for a in argv[1:] if a.startswith("--")])
    else:
        print(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
