"""The stability section of the verification report (Brookshaw 1994, linear stability).

For every kernel, dimension, explicit integrator and particle placement: the continuum
prediction (the paper's integral over the first Brillouin zone), the exact lattice symbol, the
eigen-limit of the assembled operator, the limit measured by bisection on marched runs, and
Gershgorin's bound, all as :math:`\\Delta t_{max}\\kappa/\\Delta^2`
(:mod:`sphverify.stability`); then the double summation against Brookshaw's operator, the
continuum prediction's error against h/spacing, and the paper's claims judged from the numbers;
the adjoint double summation (Biriukov & Price 2019) beside the other two, and RKL2
super-time-stepping (Meyer, Balsara & Aslam 2014): its limits and its cost against Euler.

The newer parts are data computed by functions (``adjoint_rows``, ``adjoint_bar_rows``,
``rkl2_limit_rows``, ``rkl2_cost_rows``, ``implicit_rows``: lists of plain dicts) and
rendered separately (``render_*``), so that the numbers can be stored and the text rebuilt
without recomputing them.

Each table row's numbers come from a function of plain arguments kept in the report's store
(:func:`sphverify.store.stored`), so a report re-rendered with the same code recomputes none
of them, and a row added to a table computes only itself.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from scipy import integrate

from sphverify.methods import solve
from sphverify.report.render import table
from sphverify.catalogue import make_scene
from sphverify.sph.density import summation_density
from sphverify.sph.kernels import H_FACTOR, get_kernel, kernel_names
from sphverify.stability import (eigen_limit, gershgorin_limit, max_rate, measured_limit,
                                 operator_matrix, particle_set, spectrum, spectrum_limit,
                                 symbol_limit)
from sphverify.stability.contact import contact_error
from sphverify.stability.regions import explicit_integrators
from sphverify.store import stored
from sphverify.verify import errors_against

__all__ = ["stability_section", "TITLE"]

TITLE = "Stability: explicit time-step limits (Brookshaw 1994, linear stability)"

STEPS = 300  # per marched run of a measured limit: a bias of at most ln(sqrt N)/(2 STEPS)
#: (placement, dimension, particles per axis)
PLACEMENTS = (("lattice", 1, 64), ("jitter", 1, 64), ("frac", 1, 64), ("lattice", 2, 16),
              ("jitter", 2, 16), ("lattice", 3, 6), ("jitter", 3, 6), ("glass", 3, 8))


def _f(value: float) -> str:
    return f"{value:.4f}"


#: RKL2's stages in the section's tables
RKL2_STAGES = (4, 10, 20)


def _limits_table(kernels, integrators, quick, steps):
    rows, worst = [], 0.0
    for kernel in kernels:
        for placement, dim, n in PLACEMENTS:
            if kernel == "gaussian" and dim == 3 and placement != "glass":
                if quick:
                    continue  # 1000 particles: most of the section's time
                n = 10  # the Gaussian's reach of 4.5 spacings needs a larger periodic box
            explicit = [i for i in integrators if i != "rkl2"]  # rkl2: its own table
            for integrator, lim in zip(explicit, _limits(kernel, placement, dim, n,
                                                         explicit, steps)):
                eigen, measured = lim["eigen"], lim["measured"]
                worst = max(worst, abs(measured / eigen - 1))
                rows.append([kernel, dim, integrator, placement, lim["particles"],
                             _f(lim["continuum"]), _f(lim["lattice"]), _f(eigen), _f(measured),
                             f"{measured / eigen:.4f}", _f(lim["gershgorin"])])
    header = ["kernel", "d", "integrator", "placement", "N", "continuum", "lattice", "eigen",
              "measured", "measured/eigen", "Gershgorin"]
    return table(header, rows), worst


@stored
def _limits(kernel, placement, dim, n, integrators, steps):
    """Per integrator: the continuum, lattice, eigen, measured and Gershgorin limits on the
    particle set, and its particle count."""
    pset = particle_set(placement, n, dim)
    A, m = operator_matrix(pset, kernel=kernel, h_factor=H_FACTOR)
    out = []
    for integrator in integrators:
        sym = dict(kernel=kernel, dim=dim, h_factor=H_FACTOR, integrator=integrator)
        out.append({"particles": pset.n, "continuum": symbol_limit(**sym, symbol="continuum"),
                    "lattice": symbol_limit(**sym),
                    "eigen": eigen_limit(A, m, integrator, symmetric=True),
                    "measured": measured_limit(A, m, integrator, steps=steps, rtol=1e-3),
                    "gershgorin": gershgorin_limit(A, integrator)})
    return out


@stored
def _operators(kernel, placement, dim, n, steps):
    """Brookshaw's operator and the double summation on one set (modified Euler): per
    operator the eigen-limit, the measured limit and max Re(lambda)/|lambda|; the count."""
    pset = particle_set(placement, n, dim)
    found = {"particles": pset.n}
    for operator in ("brookshaw", "double-sum"):
        A, m = operator_matrix(pset, kernel=kernel, h_factor=H_FACTOR, operator=operator)
        eig = spectrum(A, m, symmetric=operator == "brookshaw")
        found[operator] = (spectrum_limit(eig, "modified-euler"),
                           measured_limit(A, m, "modified-euler", steps=steps, rtol=1e-3),
                           eig.real.max() / abs(eig).max())
    return found


def _double_sum_table(cases, steps):
    """The table, and the (kernel, d, placement) whose double summation grows."""
    rows, growing = [], []
    for kernel, placement, dim, n in cases:
        found = _operators(kernel, placement, dim, n, steps)
        (b_eigen, b_measured, _), (d_eigen, d_measured, d_real) = (found["brookshaw"],
                                                                     found["double-sum"])
        if d_eigen == 0.0:
            growing.append(f"{kernel} {dim}D {placement}")
        rows.append([kernel, dim, placement, found["particles"], _f(b_eigen), _f(b_measured),
                     _f(d_eigen), _f(d_measured), f"{d_real:.1e}",
                     f"{d_measured / b_measured:.2f}"])
    header = ["kernel", "d", "placement", "N", "Brookshaw eigen", "Brookshaw measured",
              "double-sum eigen", "double-sum measured", "double-sum max Re(lambda)/abs(lambda)",
              "double-sum/Brookshaw (measured)"]
    return table(header, rows), growing


@stored
def adjoint_rows(cases, steps) -> list[dict]:
    """Per (kernel, placement, d, n): each operator's eigen-limit and measured limit (Heun) and
    its max Re(lambda)/|lambda|; the adjoint pair's matrix is checked self-adjoint."""
    rows = []
    for kernel, placement, dim, n in cases:
        pset = particle_set(placement, n, dim)
        row = {"kernel": kernel, "placement": placement, "dim": dim, "n": pset.n}
        for operator in ("brookshaw", "double-sum", "double-adjoint"):
            A, m = operator_matrix(pset, kernel=kernel, h_factor=H_FACTOR, operator=operator)
            eig = spectrum(A, m, symmetric=operator != "double-sum", dense=True)
            row[operator] = {"eigen": spectrum_limit(eig, "modified-euler"),
                             "measured": measured_limit(A, m, "modified-euler", steps=steps,
                                                        rtol=1e-3),
                             "max_real": float(eig.real.max() / abs(eig).max())}
        rows.append(row)
    return rows


def render_adjoint(rows) -> str:
    body = []
    for r in rows:
        b, d, a = r["brookshaw"], r["double-sum"], r["double-adjoint"]
        body.append([r["kernel"], r["dim"], r["placement"], r["n"], _f(b["eigen"]),
                     _f(d["eigen"]), f"{d['max_real']:.1e}", _f(a["eigen"]), _f(a["measured"]),
                     f"{a['max_real']:.1e}", f"{a['eigen'] / b['eigen']:.2f}"])
    header = ["kernel", "d", "placement", "N", "Brookshaw eigen", "double-sum eigen",
              "double-sum max Re/abs(lambda)", "adjoint eigen", "adjoint measured",
              "adjoint max Re/abs(lambda)", "adjoint/Brookshaw"]
    return table(header, body)


@stored
def adjoint_bar_rows(ns) -> list[dict]:
    """bar-steady's L2 error over ``ns`` per operator, on uniform and frac particles."""
    scene = make_scene("bar-steady")
    rows = []
    for placement in ("uniform", "frac"):
        for operator in ("brookshaw", "double-sum", "double-adjoint"):
            errors, real = [], float("nan")
            for n in ns:
                run = solve(scene, "sph", n, {"operator": operator, "placement": placement})
                errors.append(errors_against(run, exact=scene.exact)["l2"])
                real = run.meta.get("max_real_eigenvalue", float("nan"))
            rows.append({"placement": placement, "operator": operator, "n": list(ns),
                         "l2": errors, "max_real_eigenvalue": real})
    return rows


def render_adjoint_bar(rows) -> str:
    ns = rows[0]["n"]
    body = [[r["placement"], r["operator"]] + [f"{e:.2e}" for e in r["l2"]]
            + [f"{np.polyfit(np.log(ns), np.log(r['l2']), 1)[0]:+.2f}",
               "steady solve" if not np.isfinite(r["max_real_eigenvalue"])
               else f"{r['max_real_eigenvalue']:+.1e}"] for r in rows]
    return table(["placement", "operator"] + [f"L2 N={n}" for n in ns]
                 + ["slope", f"max Re(lambda) at N={ns[-1]}"], body)


@stored
def rkl2_limit_rows(cases, stages, steps) -> list[dict]:
    """RKL2's eigen-limit (over forward Euler's), measured limit, per set and stage count."""
    rows = []
    for placement, dim, n in cases:
        A, m = operator_matrix(particle_set(placement, n, dim), kernel="cubic",
                               h_factor=H_FACTOR)
        euler = eigen_limit(A, m, "euler", symmetric=True)
        for s in stages:
            eigen = eigen_limit(A, m, "rkl2", symmetric=True, stages=s)
            rows.append({"placement": placement, "dim": dim, "n": A.shape[0], "stages": s,
                         "eigen": eigen, "euler": euler,
                         "measured": measured_limit(A, m, "rkl2", steps=steps, rtol=1e-3,
                                                    stages=s)})
    return rows


def render_rkl2_limits(rows) -> str:
    body = [[r["placement"], r["dim"], r["n"], r["stages"], _f(r["eigen"]),
             f"{r['eigen'] / r['euler']:.3f}", f"{(r['stages'] ** 2 + r['stages'] - 2) / 4:.3f}",
             _f(r["measured"]), f"{r['measured'] / r['eigen']:.4f}"] for r in rows]
    return table(["placement", "d", "N", "stages s", "eigen", "eigen / Euler's",
                  "(s^2+s-2)/4", "measured", "measured/eigen"], body)


@stored
def rkl2_cost_rows(ns, stages) -> list[dict]:
    """slab-robin (SPH) with Euler, Heun and RKL2 at cfl 0.4 of each one's Gershgorin step:
    steps, rate evaluations, wall time, the time error against Heun at 1/16 of its step on
    the same particles, and the L2 error against the eigen-series."""
    scene = make_scene("slab-robin")
    rows = []
    for n in ns:
        ref = solve(scene, "sph", n, {"integrator": "modified-euler", "cfl": 0.025}).fields["T"]
        runs = [("euler", None), ("modified-euler", None)] + [("rkl2", s) for s in stages]
        for integrator, s in runs:
            options = {"integrator": integrator, **({"stages": s} if s else {})}
            run = solve(scene, "sph", n, options)
            per_step = s or (2 if integrator == "modified-euler" else 1)
            rows.append({"n": n, "integrator": integrator, "stages": s, "steps": run.cost.steps,
                         "evaluations": run.cost.steps * per_step, "wall_s": run.cost.wall_s,
                         "time_error": float(np.linalg.norm(run.fields["T"] - ref)
                                             / np.linalg.norm(ref)),
                         "l2": errors_against(run, exact=scene.exact)["l2"]})
    return rows


def render_rkl2_cost(rows) -> str:
    body = [[r["n"], r["integrator"] + (f" s={r['stages']}" if r["stages"] else ""), r["steps"],
             r["evaluations"], f"{r['wall_s']:.3f}", f"{r['time_error']:.2e}",
             f"{r['l2']:.4e}"] for r in rows]
    return table(["N", "integrator", "steps", "rate evaluations", "wall (s)",
                  "time error (rel. L2)", "L2 vs exact"], body)


@stored
def implicit_rows(ns, max_steps=1024) -> list[dict]:
    """slab-radiative (SPH): Heun at its largest stable step (0.999 of the sharp limit of the
    Jacobian at T0) against TR-BDF2 with 2, 4, 8, ... fixed steps until its time error (the
    relative L2 distance to Heun at 1/20 of Gershgorin's step) is no larger than Heun's."""
    from sphverify.methods import resolve_options
    from sphverify.methods.sph import cooling_body

    scene = make_scene("slab-radiative")
    rows = []
    for n in ns:
        ref = solve(scene, "sph", n, {"integrator": "modified-euler", "cfl": 0.05}).fields["T"]
        body = cooling_body(scene, n, resolve_options(scene, "sph", {}))
        T_max = max(scene.params["T0"], scene.params["T_ext"])
        cfl = 0.999 * body.sharp_step(T_max) / body.stable_step(T_max, 1.0)

        def time_error(run):
            return float(np.linalg.norm(run.fields["T"] - ref) / np.linalg.norm(ref))

        heun = solve(scene, "sph", n, {"integrator": "modified-euler", "cfl": cfl})
        target, steps = time_error(heun), 2
        row = {"n": n, "cfl": cfl, "explicit_steps": heun.cost.steps,
               "explicit_wall_s": heun.cost.wall_s, "explicit_error": target, "implicit": []}
        while True:
            run = solve(scene, "sph", n, {"integrator": "tr-bdf2", "n_steps": steps})
            row["implicit"].append({"steps": steps, "wall_s": run.cost.wall_s,
                                    "error": time_error(run)})
            if row["implicit"][-1]["error"] <= target or steps >= max_steps:
                break
            steps *= 2
        rows.append(row)
    return rows


def render_implicit(rows) -> str:
    body = []
    for r in rows:
        equal = r["implicit"][-1]
        cheap = next(i for i in r["implicit"] if i["steps"] == 8) if any(
            i["steps"] == 8 for i in r["implicit"]) else r["implicit"][0]
        body.append([r["n"], f"{r['cfl']:.3f}", r["explicit_steps"],
                     f"{r['explicit_wall_s']:.3f}", f"{r['explicit_error']:.1e}",
                     equal["steps"], f"{equal['wall_s']:.3f}", f"{equal['error']:.1e}",
                     cheap["steps"], f"{cheap['wall_s']:.3f}", f"{cheap['error']:.1e}"])
    return table(["N", "Heun cfl (sharp)", "Heun steps", "Heun wall (s)", "Heun time error",
                  "TR-BDF2 steps (equal error)", "wall (s)", "time error",
                  "TR-BDF2 steps (few)", "wall (s)", "time error"], body)


@stored
def _continuum_errors(kernel, dim, ratios):
    """The continuum limit's relative error against the lattice symbol's at each h/spacing."""
    return [symbol_limit(kernel=kernel, dim=dim, h_factor=r, symbol="continuum")
            / symbol_limit(kernel=kernel, dim=dim, h_factor=r) - 1 for r in ratios]


def _convergence_table(dims):
    ratios = (1.0, 1.5, 2.0, 3.0)
    rows = []
    for kernel in kernel_names():
        for dim in dims:
            errors = _continuum_errors(kernel, dim, ratios)
            rows.append([kernel, dim] + [f"{100 * e:+.2f}" for e in errors])
    return table(["kernel", "d"] + [f"h/dx={r}" for r in ratios], rows)


@stored
def _continuum_sup(kernel, dim):
    """:math:`\\Delta t\\,\\kappa/h^2` of modified Euler from the continuum over all k."""
    rate, k = max_rate(kernel=kernel, dim=dim, h_factor=1.0, symbol="continuum", zone=False)
    return 2.0 / rate, float(k[0])


@stored
def _variance(kernel):
    """:math:`\\int x^2 W dx / h^2` of the 1D kernel by quadrature: its width."""
    kern = get_kernel(kernel)
    value, _ = integrate.quad(lambda x: x * x * float(kern.w(abs(x), 1.0, 1)), -kern.support,
                              kern.support, points=[-1.0, 1.0], epsrel=1e-12, limit=200)
    return value


@stored
def _symbol_limit(kernel, dim, h_factor):
    return symbol_limit(kernel=kernel, dim=dim, h_factor=h_factor)


@stored
def _glass_densities():
    """The lowest and highest summation density of the glass tile a kernel support from its
    edges (no periodic images: the interior)."""
    glass = particle_set("glass", 8, 3)
    rho = summation_density(glass.x, 1.0, H_FACTOR, kernel="cubic")
    inner = np.all((glass.x > 3.0) & (glass.x < 5.0), axis=1)  # a kernel support from the box
    return [rho[inner].min(), rho[inner].max()]


@stored
def _contact_errors(n):
    """max |T - T_exact| at a 1e6 contact, arithmetic and harmonic pair means."""
    return [contact_error(n, 1e6), contact_error(n, 1e6, mean="harmonic")]


def _claims_text(growing, steps):
    g_sup, g_k = _continuum_sup("gaussian", 1)
    c_sup, c_k = _continuum_sup("cubic", 1)
    g_var, c_var = _variance("gaussian"), _variance("cubic")
    g_width, c_width = g_sup / (2 * g_var), c_sup / (2 * c_var)
    g_lat = _symbol_limit("gaussian", 1, 1.0)
    c_lat = _symbol_limit("cubic", 1, 1.0)
    fd = abs(g_sup - 0.5) < 5e-3
    restrictive_h, restrictive_width = c_sup < g_sup, c_width < g_width
    return [
        "### The paper's claims, judged", "",
        "1. *For the Gaussian kernel the predictor-corrector limit equals the explicit "
        "finite-difference criterion (dt kappa/spacing^2 = 1/2 in 1D).* The continuum symbol "
        "over all k gives dt kappa/h^2 = " + f"{g_sup:.4f} (most unstable kh = {g_k:.2f}): "
        + ("it holds for the continuum analysis, with the smoothing length h in place of the "
           "spacing (I(kh) = 2(1 - exp(-k^2 h^2/4)) rises to 2; the truncation at 3h moves it "
           f"by {0.5 - g_sup:.1e})." if fd else "it does not hold.")
        + f" On the particle chain itself (lattice symbol, h = spacing) the limit is "
        f"{g_lat:.4f}, not 1/2: the shortest wave the chain carries, k = pi/spacing, has "
        "kh = pi, where I is still below its supremum.", "",
        "2. *The B-spline limit is more restrictive.* Over all k the cubic spline's continuum "
        f"limit is dt kappa/h^2 = {c_sup:.4f} (kh -> {c_k:.3g}), "
        + ("below" if restrictive_h else "above") + f" the Gaussian's {g_sup:.4f} at equal h; "
        f"on the chain at h = spacing {c_lat:.4f} against {g_lat:.4f}"
        + (" (the cubic at h = spacing reaches only the nearest neighbours, with weight "
           "1/spacing^2 each: it is the finite-difference stencil itself, whose limit is 1/2)"
           if abs(c_lat - 0.5) < 1e-9 else "") + ". But the two kernels "
        f"have different widths at equal h (variance {c_var:.4f} h^2 against {g_var:.4f} "
        "h^2). Scaled by the width, dt kappa/(2 variance) = " + f"{c_width:.4f} (cubic) against "
        f"{g_width:.4f} (Gaussian): "
        + ("the cubic is more restrictive on either scale." if restrictive_width else
           "at equal width the cubic is *not* more restrictive, so the claim is a statement "
           "about the h convention (the cubic's support 2h against the Gaussian's 3h), not "
           "about the physics of the kernels." if restrictive_h else
           "the cubic is not more restrictive on either scale: the claim does not hold."), "",
        "3. *The double summation goes unstable on disordered particles.* "
        + ("Its spectrum has an eigenvalue with a positive real part (the operator grows, "
           "however small the step) on: " + ", ".join(growing) + "; Brookshaw's operator stays "
           "real and non-positive on every set. The growth is slow (max Re(lambda)/|lambda| in "
           f"the table), too slow for the {steps}-step runs of the measured limit to see, and "
           "on the other sets the double summation's measured step is about 5x Brookshaw's "
           "(the table's last column), because its symbol vanishes at k = pi/spacing: it "
           "does not damp the shortest wave at all." if growing else
           "No set in the table gives it an eigenvalue with a positive real part: not "
           "confirmed here."), ""]


def stability_section(outdir: Path, quick: bool) -> str:
    """The markdown of the stability section (no figures)."""
    start = time.perf_counter()
    kernels = ("cubic", "gaussian") if quick else tuple(kernel_names())
    integrators = ("modified-euler",) if quick else tuple(explicit_integrators())
    steps = STEPS
    limits, worst = _limits_table(kernels, integrators, quick, steps)
    rho_low, rho_high = _glass_densities()
    md = [f"## {TITLE}", "",
          f"Every limit is dt_max kappa / spacing^2 (kappa = k/(rho c_v), spacing = (V/N)^(1/d)), "
          f"Brookshaw's operator (both means coincide for constant k), h = {H_FACTOR} spacings. "
          "continuum: the paper's integral symbol, maximised over the first Brillouin zone; "
          "lattice: the exact lattice sum, maximised over the zone; eigen: 2/|lambda|max of the "
          "assembled operator (symmetrised with the masses, D^1/2 A D^-1/2; dense eigvalsh up "
          "to 200 particles, ARPACK's eigsh beyond); "
          f"measured: the largest step whose {steps} steps do not grow the mass-weighted norm of "
          "a seeded random perturbation (bisection to 0.1 %); Gershgorin: 2 / max row sum of "
          "|A|, the bound the cooling scenes use. Periodic sets (lattice, jitter of 0.3 "
          "spacings, the paper's frac(i alpha) chain, and a periodic glass tile relaxed to an rms "
          "density scatter of 2.5e-3) use periodic images. Densities are SPH summation "
          "densities, so the lattice's eigen-limit differs from the lattice symbol "
          "(uniform density) by the summation density's error.", "",
          limits, "",
          f"Largest |measured/eigen - 1| over the table: {100 * worst:.2f} % (target 2 %). "
          "Euler and modified Euler share the real stability interval [-2, 0], so on "
          "Brookshaw's real spectrum their eigen-limits are the same; just above the limit "
          "their growth factors, 1 + 2e and 1 + 2e + 2e^2 for a step (1 + e) times the limit, "
          "differ at second order, so their measured limits agree too. On the glass the "
          "summation densities away from the tile's edges lie between "
          f"{rho_low:.3f} and {rho_high:.3f}, and Brookshaw's pair weight "
          "goes as 1/(rho_i rho_j): its limit is set by its densest, closest pairs.",
          ""]
    cases = [(k, p, 1, 64) for k in ("cubic", "gaussian") for p in ("lattice", "jitter", "frac")]
    if not quick:
        cases += [("cubic", "jitter", 2, 16), ("cubic", "lattice", 3, 8),
                  ("cubic", "jitter", 3, 8)]
    ds_table, growing = _double_sum_table(cases, steps)
    md += ["### The double summation against Brookshaw's operator (modified Euler)", "",
           "The double summation's matrix is not symmetric: all eigenvalues by dense eigvals, "
           "complex ones judged on Heun's stability region; an eigenvalue with a positive real "
           "part above 1e-10 of the spectral radius means the operator itself grows (eigen "
           "limit 0), though the measured runs may be too short to see it.", "",
           ds_table, ""]
    adjoint_cases = [(k, p, 1, 64) for k in ("cubic", "gaussian") for p in ("jitter", "frac")]
    if not quick:
        adjoint_cases += [("cubic", "jitter", 2, 16), ("cubic", "glass", 3, 8)]
    md += ["### The adjoint double summation (Biriukov & Price 2019)", "",
           "The differenced gradient (1/rho_i) sum_j m_j (T_j - T_i) grad W_ij is the negative "
           "adjoint of the symmetric divergence in the mass inner product, so the operator is "
           "-D* K D: self-adjoint and non-positive on any particle set "
           "(`sphverify/sph/conduction.py`). The first double summation weights the gradient "
           "by m_j/rho_j instead. Heun's limits, dt kappa/spacing^2; all eigenvalues dense.", "",
           render_adjoint(adjoint_rows(adjoint_cases, steps)), ""]
    if not quick:
        md += ["bar-steady (marched with Heun to t = 1.5; Brookshaw's steady solve), L2 error:",
               "", render_adjoint_bar(adjoint_bar_rows((25, 50, 100))), "",
               "Stable is not accurate: the adjoint pair never grows, but its slowest modes on "
               "disordered particles are nearly undamped (|lambda| ~ 1e-3 against pi^2), the "
               "source drives them far from the answer, and on uniform particles it shares the "
               "first double summation's odd-even zero mode and first-order error.", ""]
    rkl2_sets = [("frac", 1, 64), ("jitter", 2, 16)] + ([] if quick else [("glass", 3, 8)])
    md += ["### RKL2 super-time-stepping (Meyer, Balsara & Aslam 2014)", "",
           "s stages per step, second order, stable on the real interval "
           "[-(s^2 + s - 2)/2, 0] (exactly for even s; a little beyond for odd s), i.e. "
           "(s^2 + s - 2)/4 forward-Euler steps; Brookshaw's operator, cubic, h = 1.5 spacings; "
           f"measured by bisection with {steps} steps.", "",
           render_rkl2_limits(rkl2_limit_rows(rkl2_sets, RKL2_STAGES, steps)), "",
           "Cost at equal accuracy, slab-robin with SPH on fixed particles (wall times on a "
           "shared machine):", "",
           render_rkl2_cost(rkl2_cost_rows((32,) if quick else (64, 128), RKL2_STAGES)), ""]
    if not quick:
        md += ["### Explicit at its sharp limit against TR-BDF2 (slab-radiative, SPH)", "",
               "Time errors against Heun at 1/20 of Gershgorin's step on the same particles; "
               "TR-BDF2's fixed steps doubled until its error is no larger than Heun's (wall "
               "times on a shared machine). The explicit limit is set by the shortest waves, "
               "so Heun's time error there is far below what accuracy needs.", "",
               render_implicit(implicit_rows((32, 64))), ""]
    md += ["### Continuum prediction against the lattice symbol (% error of the limit)", "",
           _convergence_table((1,) if quick else (1, 2, 3)), ""]
    rows = [[n, *(f"{e:.3e}" for e in _contact_errors(n))] for n in (50, 100, 200)]
    md += ["### Extreme: conductivity contrast 1e6 across a contact", "",
           "Steady heat flow through two slabs in series (k = 1 and 1e6, T = 0 and 1 at the "
           "ends, uniform particles, cubic, h = 1.5 spacings): max |T - T_exact|. The "
           "arithmetic pair k_i + k_j conducts like the good conductor and short-circuits "
           "the poor one's particles within a support of the contact; the harmonic mean "
           "(Cleary & Monaghan 1999) conducts like the poor one.", "",
           table(["N", "arithmetic", "harmonic"], rows), ""]
    md += _claims_text(growing, steps)
    md += [f"Section built in {time.perf_counter() - start:.1f} s.", ""]
    return "\n".join(md)
