"""The report's radiating-star section (:mod:`sphverify.report.star`) from stub stars: the ODE
profile with a known perturbation, so each figure of merit has a value the perturbation
implies; one slow test builds the section for real at the quick resolution."""

import math
from concurrent.futures import Future

import numpy as np
import pytest
from scipy.integrate import quad

from sphverify.methods.star import StarNotRelaxed
from sphverify.report import star
from sphverify.report.star import start_star_study
from sphverify.report.render import html_pages, slug
from sphverify.catalogue import expectation, make_scene
from sphverify.solution import Cost, Solution
from sphverify.store import ResultStore
from sphverify.sweep import _solve_job

REFERENCE = make_scene("sph-star").exact
R = REFERENCE.radius
#: the stub star's outermost particle (the relaxed stars reach 0.59-0.74 R_ode)
R_SPH = 0.7


def _step(edges_values, r):
    """A piecewise-constant function of r/R: [(upper edge, value), ...]."""
    out = np.empty_like(r)
    lower = -np.inf
    for upper, value in edges_values:
        out[(r / R >= lower) & (r / R < upper)] = value
        lower = upper
    return out


#: the perturbations of the stub: T 2 % inside 0.3 R, 10 % beyond; rho 8 % low at the centre
#: (r < 0.1 R), 1 % to 0.45 R, 20 % high beyond (the real star's pattern, docs/notes/star-centre.md)
T_STEPS = [(0.3, 0.02), (np.inf, 0.10)]
RHO_STEPS = [(0.1, -0.08), (0.45, 0.01), (np.inf, 0.20)]


def _stub(n, delta_T, delta_rho, masses="equal", history_steps=5):
    """A stub star of 0.9 n particles evenly spaced in r out to R_SPH, with the ODE profile
    times (1 + delta); masses make m/rho the particle's shell volume 4 pi r^2 dr."""
    N = int(0.9 * n)
    dr = R_SPH * R / N
    r = (np.arange(N) + 0.5) * dr
    ode = REFERENCE.profile(r)
    T = ode["T"] * (1.0 + delta_T(r))
    rho = ode["rho"] * (1.0 + delta_rho(r))
    m = rho * 4.0 * np.pi * r**2 * dr
    t = np.linspace(0.0, 2.5, history_steps + 1)
    history = {"t": t.tolist(), "dt": np.diff(t).tolist(), "K": (1e-2 * np.exp(-4 * t)).tolist(),
               "U": [1.0] * len(t), "Omega": [-1.0] * len(t), "E": [0.0] * len(t),
               "virial": (0.1 * np.exp(-2 * t)).tolist(), "balance": [-0.05] * len(t)}
    meta = {"radius": float(r.max()), "radius_ode": R, "luminosity": 0.5 * REFERENCE.luminosity,
            "luminosity_ode": REFERENCE.luminosity, "generation": REFERENCE.luminosity,
            "particles": N, "steps": history_steps, "time": 2.5, "history": history,
            "rho": rho.tolist(), "m": m.tolist(), "K": 0.0, "Omega": -1.0, "U": 1.0,
            "virial": 0.0, "surface_particles": 10}
    return Solution(scene="sph-star", method="sph", resolution=n,
                    params=dict(make_scene("sph-star").params), x=r,
                    fields={"T": T, "rho": rho, "m": m}, weights=m / rho, t=math.inf,
                    cost=Cost(wall_s=0.01 * N, steps=history_steps, dof=N), meta=meta)


def _path(options):
    """The section's path a run's options name (sphverify.report.star.PATH_OPTIONS)."""
    return "hydrostatic" if options.get("thermal") == "explicit" else "balanced"


class _StubExecutor:
    """Runs the report's star jobs as stub stars: each requested (path, masses, n) gets
    ``make(n, masses)``; those in ``fail`` raise StarNotRelaxed as a star over budget does."""

    def __init__(self, make, fail=()):
        self.make, self.fail, self.jobs = make, set(fail), []

    def submit(self, fn, *args):
        future = Future()
        assert fn is _solve_job, fn
        name, overrides, method, n, options = args[0]
        job = (_path(options), options["masses"], n)
        self.jobs.append(job)
        if job in self.fail:
            future.set_exception(StarNotRelaxed("sph-star: relaxation did not converge by "
                                                "t = 40", {"t": [0.0, 1.0]}))
        else:
            future.set_result(_stub_solution(self.make(n, options["masses"]), options))
        return future


def _stub_solution(solution, options):
    from dataclasses import replace

    return replace(solution, options=dict(options))


def _close(n, masses):
    return _stub(n, lambda r: np.full_like(r, 1e-3), lambda r: np.full_like(r, -1e-3), masses)


def _piecewise(n, masses):
    return _stub(n, lambda r: _step(T_STEPS, r), lambda r: _step(RHO_STEPS, r), masses)


#: the orders the converging stub is built with: T ~ N^-2/3 (second order in the spacing),
#: rho ~ N^-1/3 (first order)
P_T, P_RHO = 2.0 / 3.0, 1.0 / 3.0


def _converging(n, masses):
    N = int(0.9 * n)
    return _stub(n, lambda r: np.full_like(r, 0.5 * N ** -P_T),
                 lambda r: np.full_like(r, -0.5 * N ** -P_RHO), masses)


def _data(make, quick=False, fail=(), store=None):
    executor = _StubExecutor(make, fail)
    started = star.start_star_study(quick, store, executor)
    return star.collect_star_study(started), executor


def test_the_runs_are_the_balanced_stars_the_sweep_and_the_variable_star_costliest_first():
    runs = star.star_runs(quick=False)
    assert set(runs) == ({("balanced", "equal", n) for n in star.BALANCED}
                         | {("hydrostatic", "equal", n) for n in star.RESOLUTIONS}
                         | {("hydrostatic", "variable", star.VARIABLE)})
    assert [n for *_, n in runs] == sorted((n for *_, n in runs), reverse=True)
    assert set(star.star_runs(quick=True)) == {("balanced", "equal", star.QUICK[0]),
                                               ("hydrostatic", "equal", star.QUICK[0]),
                                               ("hydrostatic", "variable", star.QUICK[0])}


def test_each_sweep_point_is_a_different_star():
    # each sweep point places exactly its count (so no two relax the same star), and the
    # headline star is the paper's 3544 particles
    from sphverify.sph.hydro.initial import stretched_ball

    counts = [len(stretched_ball(n, lambda r: r**3, 1.0)[0]) for n in star.RESOLUTIONS]
    assert counts == list(star.RESOLUTIONS) and len(set(counts)) == len(counts)
    assert star.HEADLINE == 3544


def test_fractions_and_bands_are_what_the_perturbation_implies():
    data, _ = _data(_piecewise)
    run = next(r for r in data.runs if r["masses"] == "equal" and r["n"] == star.HEADLINE
               and r["path"] == "hydrostatic")
    # T: 2 % inside 0.3 R, 10 % beyond: within 5 % from the centre to 0.3, departing there
    # with the bin median 10 % (the perturbation is exact, bins align with its steps)
    assert run["T"]["within"] == pytest.approx(0.30)
    assert run["T"]["depart_error"] == pytest.approx(0.10)
    assert run["T"]["band"] == pytest.approx((0.0, 0.30))
    # rho: 8 % low at the centre fails the first bin at once; the band is 0.1-0.45
    assert run["rho"]["within"] == 0.0 and run["rho"]["depart_error"] == pytest.approx(0.08)
    assert run["rho"]["band"] == pytest.approx((0.10, 0.45))
    assert run["radius_ratio"] == pytest.approx(R_SPH, rel=1e-3)  # outermost particle
    assert run["luminosity_ratio"] == pytest.approx(0.5) and run["balance"] == -0.05


def test_the_empty_star_beyond_its_radius_ends_the_region():
    # a profile within 0.1 % everywhere: the region ends where the particles end
    # (R_SPH = 0.7), not at R_ode; bins inside it all pass
    data, _ = _data(_close)
    run = data.runs[0]
    assert run["T"]["within"] == pytest.approx(0.70) and math.isnan(run["T"]["depart_error"])
    assert run["T"]["band"] == pytest.approx((0.0, 0.70))


def test_an_empty_bin_inside_the_star_is_passed_over():
    medians = [0.01, math.nan, 0.02, 0.09]
    assert star.within_fraction(medians, r_max=0.2, radius=1.0) == pytest.approx((0.15, 0.09))
    assert star.best_band(medians) == (0.0, 0.05)  # the empty bin breaks a band


def test_inner_half_l2_is_the_volume_integral():
    data, _ = _data(_piecewise)
    run = next(r for r in data.runs if r["masses"] == "equal" and r["n"] == star.HEADLINE
               and r["path"] == "hydrostatic")
    # the stub's m/rho is the shell volume, so the particle sum is the midpoint rule of
    # int r^2 T^2 delta^2 dr over r < R/2; quadrature of the same integral agrees to the
    # midpoint rule's error on ~640 particles (well under 0.5 %)
    T = lambda r: float(REFERENCE.profile([r])["T"][0])  # noqa: E731
    num = (0.02**2 * quad(lambda r: r**2 * T(r) ** 2, 0, 0.3 * R, limit=200)[0]
           + 0.10**2 * quad(lambda r: r**2 * T(r) ** 2, 0.3 * R, 0.5 * R, limit=200)[0])
    den = quad(lambda r: r**2 * T(r) ** 2, 0, 0.5 * R, limit=200)[0]
    assert run["T"]["l2_inner"] == pytest.approx(math.sqrt(num / den), rel=5e-3)


def test_the_rms_columns_are_the_per_particle_rms_inside_the_targets_regions():
    data, _ = _data(_piecewise)
    run = next(r for r in data.runs if r["masses"] == "equal" and r["n"] == star.HEADLINE
               and r["path"] == "hydrostatic")
    # T is 2 % high at every particle inside 0.3 R: its rms there is 2 % exactly; inside
    # R/2 the stub's particles are even in r, 3/5 of them at 2 % and 2/5 at 10 % (to one
    # particle of the ~640 counted)
    assert run["T"]["rms_inner"]["0.3"] == pytest.approx(0.02, rel=1e-12)
    assert run["T"]["rms_inner"]["0.5"] == pytest.approx(math.sqrt(0.6 * 0.02**2
                                                                   + 0.4 * 0.10**2), rel=5e-3)
    header = star._HEADER.index("rms T, rho, r < 0.3 R")
    assert star._row(run)[header] == f"2.00, {100 * run['rho']['rms_inner']['0.3']:.2f} %"


def test_order_is_the_one_the_stub_converges_with():
    data, _ = _data(_converging)
    # a uniform relative error c N^-p gives an inner-half L2 error of exactly c N^-p: the
    # fit recovers p in N and 3p in the spacing to rounding
    assert data.order["T"]["N"][0] == pytest.approx(P_T, abs=1e-9)
    assert data.order["T"]["spacing"][0] == pytest.approx(3 * P_T, abs=1e-9)
    assert data.order["rho"]["N"][0] == pytest.approx(P_RHO, abs=1e-9)
    assert data.order["rho"]["spacing"][0] == pytest.approx(1.0, abs=1e-9)
    # only the equal-mass sweep is fitted: the variable star is one resolution
    assert data.order["T"]["particles"] == [int(0.9 * n) for n in star.RESOLUTIONS]


def test_section_renders_with_an_error_row_and_references_its_figures(tmp_path):
    data, _ = _data(_piecewise, fail={("hydrostatic", "equal", min(star.RESOLUTIONS))})
    fig = tmp_path / "fig"
    text = star.render_star_section(data, fig)
    assert text.startswith(f"## {star.TITLE}\n")
    assert "**ERROR** `StarNotRelaxed: sph-star: relaxation did not converge" in text
    assert "The paper's claim" in text and "Observed order" in text
    # the figure pair and the history per path and mass law (balanced equal, hydrostatic
    # equal and variable), convergence and cost
    pngs = sorted(p.name for p in fig.glob("*.png"))
    assert len(pngs) == 11, pngs
    page = html_pages(text, tmp_path, "t")[f"sections/{slug(star.TITLE)}.html"]
    assert page.count('src="../fig/') == 11 and "base64" not in page
    # the table: a row per run, the failed one included
    rows = [line for line in text.splitlines() if line.startswith("| ") and "(" in line
            and "particles" not in line]
    assert len(rows) == len(star.star_runs(quick=False))


def test_the_data_survive_json_and_render_the_same(tmp_path):
    """The section's numbers are plain data: stored as JSON (NaN as the store writes it) and
    read back, they render the same markdown, so a re-render recomputes nothing."""
    import json
    from dataclasses import asdict

    from sphverify.store import value_json

    data, _ = _data(_piecewise)
    again = star.StarData(**json.loads(value_json(asdict(data))))
    assert (star.render_star_section(again, tmp_path / "a")
            == star.render_star_section(data, tmp_path / "b"))


def test_claim_verdict_follows_the_fractions():
    data, _ = _data(_piecewise)
    # T within 0.30, rho 0.0: both short of "about one half"
    assert (f"the claim (at least {star.CLAIM_FRACTION:.2f} R_ode from the centre) does not hold"
            in star._claim(data, "hydrostatic"))
    data, _ = _data(_close)
    assert "holds for T and rho" in star._claim(data, "balanced")


def test_a_headline_star_that_did_not_relax_gets_no_verdict():
    data, _ = _data(_piecewise, fail={("balanced", "equal", star.HEADLINE)})
    assert "did not relax (its row below): no verdict" in star._claim(data, "balanced")
    assert "did not relax" not in star._claim(data, "hydrostatic")
    assert set(data.profiles) == {"hydrostatic/equal", "hydrostatic/variable"}


def test_quick_section_has_no_order_and_says_so():
    data, executor = _data(_piecewise, quick=True)
    assert sorted(executor.jobs) == [("balanced", "equal", star.QUICK[0]),
                                     ("hydrostatic", "equal", star.QUICK[0]),
                                     ("hydrostatic", "variable", star.QUICK[0])]
    assert data.order == {} and set(data.profiles) == {"balanced/equal", "hydrostatic/equal",
                                                       "hydrostatic/variable"}
    assert "no order is fitted" in star._order_text(data)


def test_stored_runs_are_reused(tmp_path):
    store = ResultStore(tmp_path / "s.sqlite")
    _, first = _data(_piecewise, quick=True, store=store)
    data, again = _data(_piecewise, quick=True, store=store)
    assert len(first.jobs) == 3 and again.jobs == []
    assert all(run["reused"] for run in data.runs)


def _not_relaxed(_):
    from sphverify.sweep import _crossing

    err = StarNotRelaxed("sph-star: relaxation did not converge", {"t": [0.0, 0.5]})
    _crossing(err)
    raise err


def test_a_star_that_does_not_relax_crosses_the_pool_as_itself():
    """StarNotRelaxed keeps only its message in ``args``: unpickled in the parent as
    ``StarNotRelaxed(message)`` it failed, and the pool was declared broken, killing every
    other run of the report. Through the report's pool it now arrives with its history, and
    the pool keeps working."""
    from sphverify.report.build import _pool

    pool = _pool(1)
    try:
        with pytest.raises(StarNotRelaxed, match="did not converge") as err:
            pool.submit(_not_relaxed, 0).result()
        assert err.value.history == {"t": [0.0, 0.5]}
        assert pool.submit(abs, -2).result() == 2
    finally:
        pool.shutdown()


@pytest.mark.slow
def test_quick_section_builds_for_real(tmp_path):
    """Both paths and mass laws at the quick resolution, relaxed in-process (a few minutes): the section
    renders with its figures, no run raised, and the figures of merit are physical."""
    started = star.start_star_study(True, None, None)
    data = star.collect_star_study(started)
    assert not [r for r in data.runs if "error" in r], data.runs
    text = star.render_star_section(data, tmp_path / "fig")
    # rho, T and history per path and law
    assert len(list((tmp_path / "fig").glob("*.png"))) == 9
    assert "**ERROR**" not in text
    for run in data.runs:
        # the relaxed star is smaller than the ODE star (its envelope is unresolved)
        assert 0.3 < run["radius_ratio"] < 1.2
    runs = {(run["path"], run["masses"]): run for run in data.runs}
    equal, variable = runs["hydrostatic", "equal"], runs["hydrostatic", "variable"]
    # the balanced star radiates what it generates (its stop), and more of the ODE's
    # luminosity than the hydrostatic path's Brookshaw surface term
    balanced = runs["balanced", "equal"]
    assert abs(balanced["balance"]) < 0.01
    assert balanced["luminosity_ratio"] > equal["luminosity_ratio"]
    # the paper's claim (Brookshaw 1994, equal masses): T and rho within about 5 % over about
    # one half of the radius. A relative error within 5 % at every particle inside R/2 bounds
    # the volume-weighted relative L2 there by 5 %. (Measured at 500 particles: T 3.2 %,
    # rho 4.8 %.)
    assert equal["T"]["l2_inner"] < 0.05 and equal["rho"]["l2_inner"] < 0.05
    # the paper claims no inner half for variable masses: m ~ rho makes h nearly uniform, so
    # at the same particle count the core is coarser (larger h there: a larger smoothing
    # error of the inner density) and the envelope finer (the star reaches further out)
    # than with equal masses (docs/notes/star-masses.md). Measured at 500 particles: inner rho
    # 15.4 % against 4.8 %, radius 0.67 against 0.53 R_ode
    assert variable["rho"]["l2_inner"] > equal["rho"]["l2_inner"]
    assert variable["radius_ratio"] > equal["radius_ratio"]


class _Recording:
    """An executor that only records what it is given (the futures never complete)."""

    def __init__(self):
        self.jobs = []

    def submit(self, fn, *args):
        self.jobs.append((fn, args))
        return Future()


def test_the_sweep_case_and_the_section_share_their_run():
    """The report's sph-star case runs the section's balanced star, so the report's executor
    (which runs equal jobs once) relaxes the star at the case's resolution once."""
    from sphverify.report.build import _Shared
    from sphverify.report.case_section import start_case
    from sphverify.report.cases import report_cases

    case = next(c for c in report_cases() if c.scene == "sph-star")
    recording = _Recording()
    shared = _Shared(recording)
    start_case(case, False, None, shared)
    start_star_study(False, None, shared)
    shared.close()
    asked = [args[0][3] for fn, args in recording.jobs
             if args[0][4]["masses"] == "equal" and _path(args[0][4]) == "balanced"]
    assert sorted(asked) == sorted(star.BALANCED)  # the case's n = 1000 among them, once
    assert len(recording.jobs) == len(star.star_runs(quick=False))


@pytest.mark.parametrize("radius, width", [(0.0, 0.05), (1.0, 0.0), (1.0, 1.5)])
def test_bad_bins_are_refused(radius, width):
    with pytest.raises(ValueError, match=rf"radius={radius!r}, width={width!r}"):
        star.bin_medians([0.1], [1.0], [1.0], radius, width)


def test_no_particle_in_the_inner_half_is_an_error_not_nan():
    with pytest.raises(ValueError, match="no particle inside half the radius 1.0"):
        star.inner_l2([0.7, 0.8], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0], 1.0)


def test_the_scenes_band_judges_t_inside_half_the_radius():
    """The record's l2_inner is T's relative L2 error over the particles inside R/2 alone:
    a star 3 % hot inside R/2 and 30 % hot beyond has l2_inner 0.03 (exact for a uniform
    relative error), passes the 5 % band, and fails it at 6 % inside."""
    from sphverify.sweep import record_of
    from sphverify.verify import check_band

    scene = make_scene("sph-star")
    band = expectation(scene).band("sph")
    assert band.norm == "l2_inner" and scene.inner_radius == pytest.approx(0.5 * R)
    for inside, passes in ((0.03, True), (0.06, False)):
        sol = _stub(1000, lambda r, a=inside: _step([(0.5, a), (np.inf, 0.3)], r),
                    lambda r: 0.0 * r)
        errors = record_of(sol, scene)["errors"]
        assert errors["l2_inner"] == pytest.approx(inside, rel=1e-9)
        assert errors["l2"] > 2 * inside   # the envelope's 30 % is outside the band's norm
        assert check_band(band, [sol.resolution], [errors[band.norm]]).passed is passes


def test_an_inner_radius_with_no_point_inside_is_refused():
    from sphverify.verify import errors_against

    sol = _stub(100, lambda r: 0.0 * r, lambda r: 0.0 * r)
    with pytest.raises(ValueError, match="inner radius 1e-06"):
        errors_against(sol, exact=REFERENCE, inner=1e-6)


@pytest.mark.parametrize("radius", [0.0, -1.0, float("nan"), float("inf")])
def test_a_scene_refuses_a_bad_inner_radius(radius):
    from dataclasses import replace

    with pytest.raises(ValueError, match=rf"inner_radius.*{radius!r}"):
        replace(make_scene("sph-star"), inner_radius=radius)


def test_a_band_on_an_inner_norm_needs_an_inner_radius():
    from dataclasses import replace

    from sphverify.expected import expectation_of

    with pytest.raises(ValueError, match="'l2_inner', which needs an inner_radius"):
        expectation_of(replace(make_scene("sph-star"), inner_radius=None))
