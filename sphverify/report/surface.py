"""The free-surface section of the verification report (Brookshaw 1994, section 5).

:func:`surface_section` writes its figures into ``outdir`` and returns markdown: the surface
vectors on a slice of a ball (the paper's figure 3), the flat-surface flux error against
h/spacing for every kernel, the ball luminosity's convergence with its observed order, normal
angle errors, the false-positive table at a 10:1 contact, and SPH profiles against the grid
references on the slab and sphere scenes.

The SPH runs and lattice sums behind the figures and tables are functions of plain arguments
that return data, kept in the report's store (:func:`sphverify.store.stored`); the figures are
drawn from that data, so a report re-rendered with the same code recomputes none of them.
Each figure's data is written beside it (``STEM.csv``,
:func:`sphverify.report.figures.write_data`) and linked next to it.
"""

from __future__ import annotations

import pathlib
import time

import numpy as np

from sphverify.methods import solve
from sphverify.report.figures import data_link, plt, write_data
from sphverify.report.render import table
from sphverify.catalogue import make_scene
from sphverify.sph.bodies import ball_lattice
from sphverify.sph.kernels import kernel_names
from sphverify.store import stored
from sphverify.sph.surface import (DEFAULT_H_FACTOR, SURFACE_FORMS, calibration_constant,
                                   lattice_flux, outward_normals, second_moment,
                                   surface_function, surface_vector)
from sphverify.verify import errors_against, fit_order

__all__ = ["surface_section", "PROFILE_SCENES", "TITLE"]

TITLE = "Radiative free surface (Brookshaw 1994, section 5)"

#: the diffusion scenes with an SPH set-up, and the grid method each is compared with
PROFILE_SCENES = {"slab-radiative": "skfem-p2", "slab-robin": "exact",
                  "sphere-radiative": "skfem-p2", "sphere-robin": "exact",
                  "sphere-kramers": "skfem-p2"}


@stored
def _normal_slice(n):
    """Positions, first-moment vectors and q of a ball's particles within h of z = 0."""
    x, d = ball_lattice(n)
    h = DEFAULT_H_FACTOR["cubic"] * d
    vec = surface_vector(x, d**3, h)
    q = surface_function(vec)
    near = np.abs(x[:, 2]) < h
    return {"x": x[near, 0], "y": x[near, 1], "u": -vec[near, 0], "v": -vec[near, 1],
            "q": q[near]}



def _normals_figure(outdir, n):
    s = _normal_slice(n)
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.quiver(s["x"], s["y"], s["u"], s["v"], s["q"], cmap="viridis", scale=12.0,
              width=0.004)
    ax.add_patch(plt.Circle((0, 0), 1.0, fill=False, ls="--", color="grey"))
    ax.set_aspect("equal")
    ax.set_title(f"-n (first moment), |z| < h, ball n = {n}")
    path = outdir / "surface_normals.png"
    # an arrow a row: its particle's position, the vector drawn (-n) and q, its colour
    write_data(path, ("series", "x", "y", "-n_x", "-n_y", "q"),
               [(f"ball n = {n}, |z| < h", s["x"], s["y"], s["u"], s["v"], s["q"])])
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path.name


@stored
def _normal_angles(kernel, form, n):
    x, d = ball_lattice(n)
    normals = outward_normals(surface_vector(x, d**3, DEFAULT_H_FACTOR[kernel] * d, form=form,
                                             kernel=kernel))
    outer = np.linalg.norm(x, axis=1) > 1.0 - d
    radial = x[outer] / np.linalg.norm(x[outer], axis=1, keepdims=True)
    cosine = np.clip(np.sum(normals[outer] * radial, axis=1), -1.0, 1.0)
    return float(np.median(np.degrees(np.arccos(cosine))))


@stored
def _luminosity_ratios(form, resolutions):
    """The uniform ball's L / (4 pi R^2 sigma T^4) with the paper's calibration and the
    corrected one, and the particle counts, at each resolution."""
    scene = make_scene("surface-luminosity-ball")
    sols = [solve(scene, "sph", n, {"form": form}) for n in resolutions]
    return {"particles": [s.meta["particles"] for s in sols],
            "paper": [s.meta["ratio_paper"] for s in sols],
            "corrected": [s.fields["luminosity_ratio"][0] for s in sols]}


def _luminosity_figure(outdir, resolutions):
    rows, series, fig = [], [], plt.figure(figsize=(5, 4))
    ax = fig.gca()
    for form in SURFACE_FORMS:
        ratios = _luminosity_ratios(form, resolutions)
        paper = [abs(1 - r) for r in ratios["paper"]]
        corrected = [abs(1 - r) for r in ratios["corrected"]]
        ax.loglog(resolutions, paper, "o-", label=f"{form}, paper's calibration")
        ax.loglog(resolutions, corrected, "s--", label=f"{form}, lattice + curvature")
        series += [(f"{form}, paper's calibration", resolutions, paper),
                   (f"{form}, lattice + curvature", resolutions, corrected)]
        for n, count, r_paper, r_corrected in zip(resolutions, ratios["particles"],
                                                   ratios["paper"], ratios["corrected"]):
            rows.append((form, n, count, f"{r_paper:.4f}", f"{r_corrected:.4f}"))
        rows.append((form, "order", "", f"{fit_order(resolutions, paper).order:.2f}",
                     f"{fit_order(resolutions, corrected).order:.2f}"))
    n = np.asarray(resolutions, float)
    ax.loglog(n, 0.6 / n, "k:", label="slope -1")
    ax.set_xlabel("particles per radius n")
    ax.set_ylabel("|L / 4 pi R^2 sigma T^4 - 1|")
    ax.legend(fontsize=7)
    path = outdir / "surface_luminosity.png"
    write_data(path, ("series", "particles per radius n", "|L / 4 pi R^2 sigma T^4 - 1|"),
               series)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path.name, rows


@stored
def _profile_runs(name, ref_method, resolutions):
    """SPH runs of scene ``name`` against ``ref_method`` at 128 cells: each run's particles,
    L2 error, energy error and wall time, and the finest run's and the reference's profiles."""
    scene = make_scene(name)
    ref = solve(scene, ref_method, 128)
    runs = []
    for n in resolutions:
        sol = solve(scene, "sph", n)
        runs.append({"dof": sol.cost.dof, "l2": errors_against(sol, reference=ref)["l2"],
                     "energy_error": sol.energy_error, "wall_s": sol.cost.wall_s})
    return {"runs": runs, "x": sol.x, "T": sol.T, "ref_x": ref.x, "ref_T": ref.T}


def _profiles(outdir, quick):
    rows, series = [], []
    fig, axes = plt.subplots(1, len(PROFILE_SCENES), figsize=(4 * len(PROFILE_SCENES), 3.4))
    for ax, (name, ref_method) in zip(axes, PROFILE_SCENES.items()):
        slab = make_scene(name).kind == "slab"
        res = ((25, 50) if quick else (25, 50, 100)) if slab else ((5, 7) if quick else (6, 8, 10))
        if quick and ref_method == "skfem-p2":
            ref_method = "skfem"  # P1 at 128 elements: O(1e-5), far below the SPH errors
        data = _profile_runs(name, ref_method, res)
        errors = []
        for n, run in zip(res, data["runs"]):
            errors.append(run["l2"])
            rows.append((name, n, run["dof"], f"{run['l2']:.3e}", f"{run['energy_error']:.1e}",
                         f"{run['wall_s']:.2f}"))
        rows.append((name, "order", "", f"{fit_order(res, errors).order:.2f}", "", ""))
        ax.plot(data["x"], data["T"], ".", ms=2, label=f"sph n={res[-1]}")
        ax.plot(data["ref_x"], data["ref_T"], "k-", lw=1, label=ref_method)
        # the panels in one file: each series named by its scene
        series += [(f"{name}: sph n={res[-1]}", data["x"], data["T"]),
                   (f"{name}: {ref_method}", data["ref_x"], data["ref_T"])]
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("x" if slab else "r")
        ax.legend(fontsize=7)
    path = outdir / "surface_profiles.png"
    write_data(path, ("series", "x or r", "T"), series)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path.name, rows


@stored
def _calibration(kernel):
    """The first-moment calibration constant C and 2/mu2 in 1, 2 and 3 dimensions."""
    return {"C": [calibration_constant(kernel, d) for d in (1, 2, 3)],
            "2/mu2": [2 / second_moment(kernel, d) for d in (1, 2, 3)]}


@stored
def _lattice_fluxes(kernel, dim, ratios, form):
    """The flat lattice surface's flux (1 is exact) at each h/spacing in ``ratios``."""
    return [lattice_flux(kernel, dim, r, form) for r in ratios]


_CONTACT_META = ("contact_particles", "false_positives_first_moment",
                 "false_positives_colour_gradient", "false_positives", "lambda_min_contact",
                 "ball_recall_eigenvalue", "ball_recall_first_moment")


@stored
def _contact(n):
    """The surface-contact run's detection counts at ``n`` (:data:`_CONTACT_META`)."""
    meta = solve(make_scene("surface-contact"), "sph", n).meta
    return {key: meta[key] for key in _CONTACT_META}


def surface_section(outdir: pathlib.Path, quick: bool) -> str:
    """Write the free-surface figures into ``outdir``; return the markdown section."""
    outdir = pathlib.Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    md = [f"## {TITLE}", "",
          "The surface term rho du/dt = -q sigma (T^4 - T_ext^4)/h with q = C |n|. "
          "C is computed by quadrature of the continuum |n|(depth) profile of a half-space "
          "so that the depth integral of q is h (first moment: C = 2/mu2; colour gradient: "
          "C = 2).", ""]
    rows = []
    for kernel in kernel_names():
        constants = _calibration(kernel)
        rows.append((kernel, *[f"{c:.5f}" for c in constants["C"]],
                     *[f"{c:.5f}" for c in constants["2/mu2"]]))
    md += ["### Calibration constants (first moment)", "",
           table(["kernel", "C 1D", "C 2D", "C 3D", "2/mu2 1D", "2/mu2 2D", "2/mu2 3D"], rows),
           ""]

    ratios = (1.2, 1.5, 1.8) if quick else (1.0, 1.1, 1.2, 1.3, 1.5, 1.8, 2.0)
    rows = []
    for kernel in kernel_names():
        for form in SURFACE_FORMS:
            for dim in (1, 2, 3):
                rows.append((kernel, form, dim, *[f"{100 * (flux - 1):+.2f}" for flux in
                                                  _lattice_fluxes(kernel, dim, ratios, form)]))
    md += ["### Flat lattice surface: flux error (%) against h/spacing", "",
           f"Defaults h/spacing: {DEFAULT_H_FACTOR}.", "",
           table(["kernel", "form", "d", *[f"h/dx={r}" for r in ratios]], rows), ""]

    name = _normals_figure(outdir, 8 if quick else 12)
    md += ["### Surface vectors on a slice of a ball (the paper's figure 3)", "",
           f"![normals]({name}) {data_link(name)}", ""]

    res = (6, 8) if quick else (6, 8, 10, 12, 16)
    name, rows = _luminosity_figure(outdir, res)
    md += ["### Uniform ball: L / (4 pi R^2 sigma T^4)", "",
           "The paper's calibration (flat, continuum) misses the curvature of the layer: "
           "a first-order bias in h/R. The corrected column divides q by the flat-lattice "
           "flux at the same h/spacing and by the continuum ball factor at h/R (R from the "
           "particles' total volume). n = 9.46 per radius is the paper's 3544 particles.", "",
           f"![luminosity]({name}) {data_link(name)}", "",
           table(["form", "n", "N", "paper ratio", "corrected ratio"], rows), ""]

    rows = []
    for kernel in kernel_names():
        for form in SURFACE_FORMS:
            rows.append((kernel, form, *[f"{_normal_angles(kernel, form, n):.1f}"
                                         for n in ((6, 10) if quick else (6, 10, 14))]))
    md += ["### Normals on a ball: median angle error (degrees), outer layer", "",
           table(["kernel", "form", *[f"n={n}" for n in ((6, 10) if quick else (6, 10, 14))]],
                  rows), ""]

    rows = []
    for n in ((12,) if quick else (12, 16)):
        meta = _contact(n)
        rows.append((n, meta["contact_particles"], meta["false_positives_first_moment"],
                     meta["false_positives_colour_gradient"],
                     meta["false_positives"], f"{meta['lambda_min_contact']:.3f}",
                     f"{100 * meta['ball_recall_eigenvalue']:.1f}",
                     f"{100 * meta['ball_recall_first_moment']:.1f}"))
    md += ["### False surface detections at a 10:1 density contact", "",
           "Periodic lattice, masses 10:1 across two planes; the paper's vectors use "
           "V = m/rho with summation density; the eigenvalue detector (Marrone et al. 2010) "
           "uses number-density volumes and lambda_min < 0.75. Recall on a ball of 10 per "
           "radius: detected / particles within one spacing of the surface.", "",
           table(["n", "particles", "FP first moment", "FP colour gradient",
                   "FP eigenvalue", "lambda_min", "ball recall eig %",
                   "ball recall first moment %"], rows), ""]

    name, rows = _profiles(outdir, quick)
    md += ["### SPH against the grid references", "",
           "Relative volume-weighted L2 error of T at t_end (reference interpolated at the "
           "particle radii), energy budget |E(t) - E(0) + int L dt| / E(0), wall time.", "",
           f"![profiles]({name}) {data_link(name)}", "",
           table(["scene", "n", "particles", "L2 error", "energy error", "wall s"], rows), "",
           f"_Section built in {time.perf_counter() - start:.1f} s._", ""]
    return "\n".join(md)
