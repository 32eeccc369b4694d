"""Which mass law reaches 80 % of the radius with the fewest particles, by the envelope's
smoothing law alone (no SPH run): docs/notes/star-masses.md, "A mass law for the envelope".

    python -m benchmarks.investigations.star_mass_design [--n 20000 50000] [--eta 1.0]

For each law (equal masses; ``variable``, m ~ rho below the knee; ``scale``, m ~ rho L_rho^3
beyond it) and each knee and floor, the stretched ball's particle number density rho/m on
the ODE star's profile, scaled to N particles in all, gives h(r) = eta (m/rho)^(1/3), and
with it the envelope's smoothing error 0.1 (h/L_rho)^2 (L_rho = rho/|rho'|, measured on the
relaxed stars to within a factor 1 to 1.9, docs/notes/star-masses.md). Printed: the radius
where that error first reaches 5 %, h at 0.1 R (the core's resolution) and the mass ratio.
The mass laws are the library's own (:func:`sphverify.sph.hydro.initial.mass_weight`).
"""

import argparse

import numpy as np
from scipy import integrate

from sphverify.catalogue import make_scene
from sphverify.sph.hydro.initial import density_scale_length, mass_weight

#: the (law, knee, floor) rows printed
LAWS = [("equal", 1.0, 1.0)] + [("variable", k, f) for k, f in ((1.0, 1e-3), (0.1, 1e-3))] \
    + [("scale", k, f) for k in (0.3, 0.1, 0.03) for f in (1e-2, 3e-3, 1e-3, 3e-4)]
#: the star option "masses" -> the library's law
LAW_OF = {"variable": "density", "scale": "scale"}


def design(r, rho, L, n, eta, law, knee, floor):
    """(radius where 0.1 (h/L_rho)^2 reaches 5 %, in R; h(0.1 R)/R; m_max/m_min) of ``n``
    particles placed by ``law`` on the samples ``r``, ``rho`` (``L`` the scale length)."""
    R = r[-1]
    mu = np.ones_like(r) if law == "equal" else mass_weight(r, rho, knee, floor, LAW_OF[law])
    number = 4.0 * np.pi * r**2 * rho / mu
    mass = integrate.trapezoid(4.0 * np.pi * r**2 * rho, r)
    # m = mu c: n particles in all, carrying the star's mass
    c = mass / n * integrate.trapezoid(number, r) / integrate.trapezoid(number * mu, r)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = eta * (mu * c / rho) ** (1.0 / 3.0)
        error = 0.1 * (h / L) ** 2
    bad = np.nonzero((error >= 0.05) & (r > 0.02 * R))[0]
    return (r[bad[0]] / R if bad.size else 1.0, float(np.interp(0.1 * R, r, h)) / R,
            float(mu.max() / mu[rho > 0].min()))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=float, nargs="+", default=[2e4, 5e4])
    parser.add_argument("--eta", type=float, default=1.0)
    args = parser.parse_args(argv)
    ref = make_scene("sph-star").exact
    r = np.linspace(0.0, ref.radius, 4001)
    rho = ref.profile(r)["rho"]
    L = density_scale_length(r, rho)
    for n in args.n:
        for law, knee, floor in LAWS:
            r5, h_core, ratio = design(r, rho, L, n, args.eta, law, knee, floor)
            print(f"N {n:8.0f}  {law:8s} knee {knee:5.2f} floor {floor:7.1e}: 5 % to "
                  f"{r5:.3f} R, h(0.1 R) {100 * h_core:.2f} % R, mass ratio {ratio:8.0f}")


if __name__ == "__main__":
    main()
