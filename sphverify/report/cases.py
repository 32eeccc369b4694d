"""The report's catalogue of cases: the bar's variants (SPH options), then every other
registered scene with all its methods."""

from __future__ import annotations

from dataclasses import dataclass, field

from sphverify.catalogue import scene_names

__all__ = ["ReportCase", "BAR_CASES", "SLAB_VARIANTS", "report_cases", "GROUPS", "group_of"]

#: what the cases verify, in the summary's order: (title, scene names or prefixes)
GROUPS = (
    ("Brookshaw's operator on the bar", ("bar-",)),
    ("Heat diffusion with a radiative or Robin boundary", ("slab-", "sphere-", "lumped-")),
    ("Nonlinear heat waves", ("zeldovich-",)),
    ("The free surface term", ("surface-",)),
    ("Stellar structure", ("lane-emden", "radiative-star", "sph-star")),
)


def group_of(scene: str) -> str:
    """The summary group of a scene (``"Other"`` if none names it)."""
    for title, prefixes in GROUPS:
        if any(scene.startswith(p) for p in prefixes):
            return title
    return "Other"


@dataclass(frozen=True)
class ReportCase:
    """One section of the report: a scene with overrides, solved by some of its methods with
    the given method options."""

    key: str
    title: str
    scene: str
    overrides: dict = field(default_factory=dict)
    methods: tuple[str, ...] | None = None  # None: every method of the scene but "exact"
    meta_columns: tuple[str, ...] = ()
    note: str = ""
    options: dict = field(default_factory=dict)
    #: why this case is predicted to fail its band (a negative result), or "" if it is not
    predicted_failure: str = ""
    #: figures of the finest run's meta that must hold beside the band
    #: (:class:`sphverify.verify.star.Requirement`)
    requirements: tuple = ()


BAR_CASES = (
    ReportCase("bar-uniform", "Bar, uniform particles, smoothed source", "bar-steady"),
    ReportCase("bar-uniform-direct", "Bar, uniform particles, direct source", "bar-steady",
               options={"source": "direct"},
               predicted_failure="the lattice defect of the kernel's second moment stays",
               note="Expected to fail the band: with a direct source the lattice defect of the "
                    "kernel's second moment (rho/M - 1, 1.67% for the cubic spline at h = 1.5 "
                    "spacings) stays as an error that does not shrink at fixed h/spacing; the "
                    "smoothed source cancels it."),
    ReportCase("bar-frac", "Bar, fractional-part particles, smoothed source", "bar-steady",
               options={"placement": "frac"}),
    ReportCase("bar-frac-direct", "Bar, fractional-part particles, direct source", "bar-steady",
               options={"placement": "frac", "source": "direct"}),
    ReportCase("bar-frac-wide", "Bar, fractional-part particles, h = 3 spacings", "bar-steady",
               options={"placement": "frac", "h_factor": 3.0}),
    ReportCase("bar-jitter", "Bar, jittered lattice (30% of a spacing, seeded)", "bar-steady",
               options={"placement": "jitter"}),
    ReportCase("bar-brookshaw-marched", "Bar, Brookshaw's operator marched to steady state",
               "bar-steady",
               options={"integrator": "modified-euler"},
               meta_columns=("max_real_eigenvalue", "diverged")),
    ReportCase("bar-double-uniform", "Bar, double summation, uniform particles", "bar-steady",
               options={"operator": "double-sum"}, meta_columns=("max_real_eigenvalue", "diverged"),
               predicted_failure="the paper's negative result: the double summation",
               note="The double summation is judged by the band Brookshaw's operator meets; "
                    "its failure is the paper's negative result."),
    ReportCase("bar-double-frac", "Bar, double summation, fractional-part particles",
               "bar-steady",
               options={"operator": "double-sum", "placement": "frac"},
               meta_columns=("max_real_eigenvalue", "diverged"),
               predicted_failure="the paper's negative result: the double summation",
               note="The double summation is judged by the band Brookshaw's operator meets; "
                    "its failure is the paper's negative result."),
)


#: the best SPH variant measured on the slabs, beside each slab's default case
SLAB_VARIANTS = tuple(
    ReportCase(f"{name}-renormalised", f"{name}, SPH: renormalised operator, flux at T_s", name,
               methods=("sph",), options={"flux_at": "surface", "operator": "renormalised"},
               note="SPH's best variant on the slab: the boundary law at the extrapolated "
                    "surface temperature (the layer's over-cooling gone) and Brookshaw's "
                    "operator renormalised by its second moment (its 1D lattice sum, "
                    "k (1 - 1.23 %) at h = 1.5 spacings, gone); "
                    "docs/notes/renormalised-operator.md.")
    for name in ("slab-robin", "slab-radiative"))


def _star_case() -> ReportCase:
    """``sph-star``: the balanced star (the scene's defaults) with the options of the star
    section's balanced run (:func:`sphverify.report.star.run_options`), so that the case and
    the section share one run at the case's resolution instead of relaxing it twice."""
    from sphverify.report.star import run_options
    from sphverify.verify.star import STAR_EQUILIBRIUM

    return ReportCase("sph-star", "sph-star", "sph-star",
                      options=run_options("balanced", "equal"),
                      requirements=STAR_EQUILIBRIUM,
                      note="The balanced star (the scene's default), shared with the section "
                           "\"The radiating star\", which has the hydrostatic path's sweep "
                           "and the figures. The verdict judges the profile band, the thermal "
                           "balance and the luminosity together: the paper's star is a "
                           "radiating equilibrium figure.")


def report_cases() -> list[ReportCase]:
    """The bar's variants, then every other registered scene with all its methods."""
    cases = list(BAR_CASES)
    for name in scene_names():
        if name == "bar-steady":
            continue  # the bar has its variants above
        cases.append(_star_case() if name == "sph-star" else ReportCase(name, name, name))
        cases += [variant for variant in SLAB_VARIANTS if variant.scene == name]
    return cases
