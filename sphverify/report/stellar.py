"""Report section of the stellar references: constants, tolerance study, radiative star.

The star models and polytropes are the section's computation: :func:`_star_data`,
:func:`_polytrope_data` and :func:`_theta_curve` keep their profiles and numbers in the report's
store (:func:`sphverify.store.stored`), and the figures and tables are drawn from them. Each
figure's data is written beside it (``STEM.csv``, :func:`sphverify.report.figures.write_data`)
and linked next to it.
"""

from __future__ import annotations

import csv
import math
from importlib.resources import files
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from sphverify.report.figures import data_link, plt, write_data
from sphverify.stellar import DEFAULT_STAR, radiative_star, structure_residuals
from sphverify.stellar.lane_emden import lane_emden
from sphverify.store import stored

__all__ = ["stellar_section", "TITLE"]

TITLE = "Stellar references: Lane-Emden polytropes and the radiative star"

TABLE = files("sphverify.references") / "lane_emden_constants.csv"
HIGH_NU = 18.0


@stored
def _polytrope_data(n, rtol=None) -> dict:
    """The Lane-Emden constants of index ``n`` (at the integrator's ``rtol`` if given)."""
    p = lane_emden(n) if rtol is None else lane_emden(n, rtol=rtol)
    return {"xi1": p.xi1, "mass_constant": p.mass_constant,
            "central_condensation": p.central_condensation}


def _polytrope(n, rtol=None) -> SimpleNamespace:
    return SimpleNamespace(**_polytrope_data(n, rtol))


@stored
def _theta_curve(n, xi_max, points=300) -> list:
    """theta(xi) of index ``n`` at ``points`` radii from 0 to ``xi_max``."""
    return lane_emden(n).theta(np.linspace(0, xi_max, points))


def _table_rows():
    with TABLE.open() as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def _constants_row(n, published, p, condensation_digits) -> str:
    """A row of the constants table: index ``n``, then each of xi1, -xi1^2 theta'(xi1) and
    rho_c/rho_mean as ``published`` (text) beside the integrated ``p``."""
    xi1, mass, condensation = published
    return (f"| {n} | {xi1} | {p.xi1:.10f} | {mass} | {p.mass_constant:.10f} | "
            f"{condensation} | {p.central_condensation:.{condensation_digits}f} |")


def _constants_table() -> str:
    lines = ["| n | xi1 (table) | xi1 (ode) | -xi1^2 theta'1 (table) | (ode) | rho_c/rho_mean "
             "(table) | (ode) |", "|---|---|---|---|---|---|---|"]
    closed = {0.0: (math.sqrt(6), 2 * math.sqrt(6), 1.0), 1.0: (math.pi, math.pi,
                                                                math.pi**2 / 3)}
    for n, values in closed.items():
        lines.append(_constants_row(f"{n:g}", [f"{v:.10f} (closed)" for v in values],
                                    _polytrope(n), 10))
    for row in _table_rows():
        published = [row[q] for q in ("xi1", "mass_constant", "central_condensation")]
        lines.append(_constants_row(row["n"], published, _polytrope(float(row["n"])), 6))
    p5 = _polytrope(5.0)
    lines.append(f"| 5 | inf (closed) | {p5.xi1} | sqrt(3) (limit) | {p5.mass_constant:.10f} "
                 "| inf | inf |")
    return "\n".join(lines)



def _save(fig, outdir: Path, name: str, columns, series) -> str:
    """Lay out, write ``outdir / name`` at 110 dpi and close ``fig``; its file name. The
    figure's data, ``series`` (label, x, y) under ``columns``, is written beside it."""
    write_data(outdir / name, columns, series)
    fig.tight_layout()
    fig.savefig(outdir / name, dpi=110)
    plt.close(fig)
    return name


def _tolerance_study(outdir: Path, plt) -> tuple[str, str]:
    ks = np.arange(3, 14)
    # n = 0 and 1 against their closed forms; n = 3 against its own run at rtol 1e-13
    references = {0.0: (math.sqrt(6), ks), 1.0: (math.pi, ks),
                  3.0: (_polytrope(3.0, rtol=1e-13).xi1, ks[:-1])}
    errors = {n: [abs(_polytrope(n, rtol=10.0**-k).xi1 - ref) for k in rtols]
              for n, (ref, rtols) in references.items()}
    fig, ax = plt.subplots(figsize=(5, 3.6))
    series = []  # the errors themselves, a zero one included (drawn at 1e-17)
    for n, err in errors.items():
        rt = 10.0 ** -ks[: len(err)]
        label = f"n = {n:g}" + (" (vs rtol 1e-13)" if n == 3.0 else " (vs closed form)")
        ax.loglog(rt, np.maximum(err, 1e-17), "o-", label=label)
        series.append((label, rt, err))
    ax.loglog(10.0**-ks, 10.0**-ks, "k--", label="error = rtol")
    ax.set_xlabel("integrator rtol")
    ax.set_ylabel("|xi1 - reference|")
    ax.legend(fontsize=8)
    png = _save(fig, outdir, "stellar_xi1_tolerance.png",
                ("series", "integrator rtol", "|xi1 - reference|"), series)
    rows = ["| rtol | n = 1: xi1 - pi | n = 3: xi1 - xi1(1e-13) |", "|---|---|---|"]
    for i, k in enumerate(ks):
        e3 = f"{errors[3.0][i]:.2e}" if i < len(errors[3.0]) else "(reference)"
        rows.append(f"| 1e-{k} | {errors[1.0][i]:.2e} | {e3} |")
    return png, "\n".join(rows)


def _lane_emden_figure(outdir: Path, plt) -> str:
    fig, ax = plt.subplots(figsize=(5, 3.6))
    series = []
    for n in (0.0, 1.0, 1.5, 3.0, 4.0):
        xi1 = _polytrope(n).xi1
        xi, theta = np.linspace(0, xi1, 300), _theta_curve(n, xi1)
        ax.plot(xi, theta, label=f"n = {n:g}")
        series.append((f"n = {n:g}", xi, theta))
    xi, theta = np.linspace(0, 16, 300), _theta_curve(5.0, 16.0)
    ax.plot(xi, theta, "--", label="n = 5 (no surface)")
    series.append(("n = 5 (no surface)", xi, theta))
    ax.set_xlim(0, 16)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("xi")
    ax.set_ylabel("theta")
    ax.legend(fontsize=8)
    return _save(fig, outdir, "stellar_lane_emden.png", ("series", "xi", "theta"), series)


def _star_figures(outdir: Path, plt, stars) -> tuple[str, str]:
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    star, series = stars["default"], []
    for name in ("rho", "P", "T", "m", "L"):
        values = getattr(star, name)
        scaled = values / np.max(values)
        ax.plot(star.r, scaled, label=f"{name} / max")
        series.append((f"{name} / max", star.r, scaled))
    ax.set_xlabel("r / R")
    ax.legend(fontsize=8)
    ax.set_title(f"default radiative star (nu = {DEFAULT_STAR['nu']:g})", fontsize=9)
    profiles = _save(fig, outdir, "stellar_radiative_profiles.png",
                     ("series", "r / R", "value / max"), series)
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    series = []
    for label, s in stars.items():
        ax.plot(s.r[:-1], s.grad_rad[:-1], label=f"grad_rad, {label}")
        series.append((f"grad_rad, {label}", s.r[:-1], s.grad_rad[:-1]))
    ax.axhline(0.4, color="k", ls="--", label="grad_ad = 0.4")
    ax.set_xlabel("r / R")
    ax.set_ylabel("dlnT/dlnP")
    ax.legend(fontsize=8)
    return profiles, _save(fig, outdir, "stellar_gradients.png",
                           ("series", "r / R", "dlnT/dlnP"), series)


#: the profiles and numbers of a star model the section draws and prints
_STAR_PROFILES = ("r", "rho", "P", "T", "m", "L", "grad_rad")
_STAR_NUMBERS = ("P_c", "T_c", "rho_c", "L_s", "eps0", "convective_core_radius")


@stored
def _star_data(**kwargs) -> dict:
    """A radiative star's profiles, eigenvalues and structure residuals (``kwargs`` go to
    :func:`~sphverify.stellar.radiative_star`)."""
    star = radiative_star(**kwargs)
    return {**{name: getattr(star, name) for name in _STAR_PROFILES + _STAR_NUMBERS},
            "residuals": structure_residuals(star)}


def _star(**kwargs) -> SimpleNamespace:
    """:func:`_star_data` with its profiles as arrays, read like a star's attributes."""
    data = _star_data(**kwargs)
    return SimpleNamespace(**{k: np.asarray(v) if k in _STAR_PROFILES else v
                              for k, v in data.items()})


def stellar_section(outdir: Path) -> str:
    """Write the stellar figures into ``outdir`` and return the markdown section."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    stars = {"default": _star(), f"nu = {HIGH_NU:g}": _star(nu=HIGH_NU)}
    bvp = _star(route="bvp")
    le_png = _lane_emden_figure(outdir, plt)
    tol_png, tol_table = _tolerance_study(outdir, plt)
    prof_png, grad_png = _star_figures(outdir, plt, stars)
    star, hot = stars["default"], stars[f"nu = {HIGH_NU:g}"]
    res = star.residuals
    route_rows = "\n".join(
        f"| {q} | {getattr(star, q):.12g} | {getattr(bvp, q):.12g} | "
        f"{abs(getattr(star, q) / getattr(bvp, q) - 1):.1e} |"
        for q in ("P_c", "T_c", "rho_c", "L_s", "eps0"))
    params = ", ".join(f"{k} = {v:g}" for k, v in DEFAULT_STAR.items())
    return f"""## {TITLE}

The ODE references the SPH radiating star is compared with (Brookshaw 1994, figures 4
and 5). Lane-Emden is integrated by DOP853 from the central series at xi = 0.01, with theta
as the independent variable for the last stretch to the surface; published constants from
Chandrasekhar (1939) Table 4 (`references/lane_emden_constants.csv`).

![Lane-Emden functions]({le_png}) {data_link(le_png)}

### Constants: integrated vs published

{_constants_table()}

### Accuracy reached against the integrator tolerance

![xi1 error vs rtol]({tol_png}) {data_link(tol_png)}

{tol_table}

### The radiative star ODE

Units: G = M = R = k_B/m_H = 1; time in sqrt(R^3/(G M)), pressure in G M^2/R^4, density in
M/R^3, temperature in G M m_H/(k_B R), luminosity in G^(3/2) M^(5/2) R^(-5/2)
(`sphverify.stellar.unit_conversions`; for the Sun 1594 s, 2.3e7 K, 2.4e45 erg/s).
Parameters: {params}; ideal gas, Kramers opacity kappa0 rho T^-3.5, eps = eps0 rho^lam T^nu,
zero surface conditions. The eigenvalue is eps0 (with P_c, T_c, L_s). L_s = {star.L_s:.4g} gives a
Kelvin-Helmholtz time G M^2/(R L) = {1 / star.L_s:.0f} dynamical times.

![radiative star profiles]({prof_png}) {data_link(prof_png)}

| eigenvalue | shooting (rtol 1e-12) | solve_bvp (tol 1e-9) | relative difference |
|---|---|---|---|
{route_rows}

Residuals of the structure equations on the returned profile (max |lhs - rhs| / max |rhs|):
mass {res['mass']:.1e}, hydrostatic {res['hydrostatic']:.1e}, energy {res['energy']:.1e},
radiative transfer {res['radiative']:.1e}.

![radiative vs adiabatic gradient]({grad_png}) {data_link(grad_png)}

The default star is radiative throughout (max grad_rad = {np.max(star.grad_rad):.3f} < 0.4, at
the centre); with nu = {HIGH_NU:g} (CNO-like) grad_rad reaches {np.max(hot.grad_rad):.2f} and
the model is flagged with a convective core out to r = {hot.convective_core_radius:.3f} R (the
model stays radiative there: the flag marks where a real star would convect).
"""
