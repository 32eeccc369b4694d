"""Where the SPH star's central deficit comes from (docs/notes/star-centre.md).

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_centre [N ...] [--eta 1.2,1.0] [--masses equal]

For each requested particle count, on the *initial* particles (the glass stretched to the ODE
m(r), before any motion), prints per 0.05 R bin:

- the median of rho_SPH/rho_ODE - 1, rho_SPH the summation density (h = eta (m/rho)^(1/3)):
  the estimator's own bias on a condensed profile;
- the median of g_SPH/(G m(r)/r^2) - 1, g_SPH the softened direct gravity's radial
  component: the softening's deficit;
- the median of a_P/(G m(r)/r^2) - 1, a_P the radial SPH pressure acceleration (grad-h
  form, u = c_v T_ODE, P = (gamma - 1) rho_SPH u): the pressure gradient's error against the
  ODE's hydrostatic balance, which the softened gravity has to hold;
- the median h / R.

The relaxed star's figures are printed by ``benchmarks/investigations/star_relaxed.py``.
"""

import sys

import numpy as np

from sphverify.catalogue import make_scene
from sphverify.sph.hydro import adapt_smoothing, direct_gravity, stretched_ball
from sphverify.sph.hydro.forces import hydro_forces

BIN = 0.05


def medians(r, values, R, bins=10):
    index = np.floor(r / (BIN * R)).astype(int)
    return [float(np.median(values[index == k])) if np.any(index == k) else float("nan")
            for k in range(bins)]


def row(label, values, scale=100.0):
    print(f"  {label:<22}" + " ".join(f"{scale * v:6.1f}" for v in values))


def main(argv):
    counts = [int(a) for a in argv if a.isdigit()] or [1000]
    etas = [1.2]
    if "--eta" in argv:
        etas = [float(e) for e in argv[argv.index("--eta") + 1].split(",")]
    masses = argv[argv.index("--masses") + 1] if "--masses" in argv else "equal"
    scene = make_scene("sph-star")
    ref, p = scene.exact, scene.params
    R = ref.radius
    for n in counts:
        density = (lambda r: float(ref.profile([r])["rho"][0])) if masses == "variable" \
            else None
        x, m = stretched_ball(n, lambda r: 0.0 if r <= 0 else float(ref.profile([r])["m"][0]),
                              R, density=density, floor=0.05 if density else None,
                              seed=0, samples=800)
        r = np.linalg.norm(x, axis=1)
        ode = ref.profile(r)
        print(f"n = {n}: {len(x)} particles, {masses} masses; per {BIN} R bin from the centre")
        for eta in etas:
            sol = adapt_smoothing(x, m, np.full(len(x), 0.1 * R), eta=eta)
            row(f"eta {eta}: rho err %", medians(r, sol.rho / ode["rho"] - 1.0, R))
            a, _ = direct_gravity(x, m, sol.h, G=p["G"])
            g = -np.sum(a * x, axis=1) / r
            row(f"eta {eta}: g err %", medians(r, g / (p["G"] * ode["m"] / r**2) - 1.0, R))
            c_v = p["gas_constant"] / ((5.0 / 3.0 - 1.0) * p["mu"])
            P = (5.0 / 3.0 - 1.0) * sol.rho * c_v * ode["T"]
            a, _, _ = hydro_forces(x, np.zeros_like(x), m, sol.h, sol.rho, sol.omega, P,
                                   np.sqrt(5.0 / 3.0 * P / sol.rho), sol.indptr, sol.indices)
            aP = np.sum(a * x, axis=1) / r
            row(f"eta {eta}: a_P err %", medians(r, aP / (p["G"] * ode["m"] / r**2) - 1.0, R))
            row(f"eta {eta}: h/R x100", medians(r, sol.h / R, R))
            print(f"  eta {eta}: neighbours per particle (median) "
                  f"{np.median(np.diff(sol.indptr)):.0f}")


if __name__ == "__main__":
    main(sys.argv[1:])
