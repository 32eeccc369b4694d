"""The SPH radiating star (scene ``sph-star``): bad input, the CLI, and the relaxed star
against the radiative-star ODE (Brookshaw 1994, figures 4 and 5)."""

import json

import numpy as np
import pytest

from sphverify.cli import main
from sphverify.methods import solve
from sphverify.methods.star import StarNotRelaxed
from sphverify.catalogue import make_scene


@pytest.mark.parametrize("M", [0.0, -1.0])
def test_non_positive_mass_is_refused(M):
    with pytest.raises(ValueError, match=rf"M must be positive.*{M!r}"):
        make_scene("sph-star", {"M": M})


def test_unknown_law_parameter_is_refused():
    with pytest.raises(ValueError, match="opacity_law"):
        make_scene("sph-star", {"opacity_law": "thomson"})


@pytest.mark.parametrize("key, value", [("masses", "heavy"), ("gravity", "fmm")])
def test_unknown_option_is_refused(key, value):
    with pytest.raises(ValueError, match=rf"{key}.*{value}"):
        solve(make_scene("sph-star"), "sph", 500, {key: value})


@pytest.mark.parametrize("floor", [0.0, -0.5])
def test_non_positive_particle_masses_are_refused(floor):
    # variable masses follow rho down to mass_floor: a floor <= 0 gives massless particles
    with pytest.raises(ValueError, match=rf"mass_floor.*{floor!r}"):
        solve(make_scene("sph-star"), "sph", 500, {"masses": "variable", "mass_floor": floor})


@pytest.mark.parametrize("key, value", [("eta", 0.0), ("eta", -1.2), ("mass_knee", 0.0),
                                        ("mass_knee", 1.5)])
def test_out_of_range_resolution_options_are_refused(key, value):
    # eta <= 0 has no smoothing length; a knee above rho_c or at 0 has no equal-mass core
    with pytest.raises(ValueError, match=rf"{key}.*{value!r}"):
        solve(make_scene("sph-star"), "sph", 500, {"masses": "variable", key: value})


def _ode_ball(n, **kwargs):
    from sphverify.sph.hydro import stretched_ball
    ref = make_scene("sph-star").exact
    density = lambda r: float(ref.profile([r])["rho"][0])
    x, m = stretched_ball(n, lambda r: 0.0 if r <= 0 else float(ref.profile([r])["m"][0]),
                          ref.radius, density=density, seed=0, samples=400, **kwargs)
    r = np.linalg.norm(x, axis=1)
    return r, m, ref.profile(r)["rho"] / float(ref.profile([0.0])["rho"][0]), ref


def test_knee_keeps_equal_masses_in_the_core_and_rho_below_it():
    knee, floor = 0.3, 0.05
    r, m, rho, ref = _ode_ball(500, floor=floor, knee=knee)
    # the masses add up to the star's
    assert m.sum() == pytest.approx(ref.params["M"], rel=1e-12)
    mu = m / m.max()
    # above the knee every particle has the core's (largest) mass; a grid sample of 400
    # interpolates the law, so a particle within one sample of the knee may differ: keep 2%
    core = rho > 1.02 * knee
    assert core.sum() > 20 and np.allclose(mu[core], 1.0, rtol=1e-12)
    # between the knee and floor * knee the mass follows rho (2% for the interpolation)
    middle = (rho < 0.98 * knee) & (rho > 1.02 * floor * knee)
    assert middle.sum() > 20
    assert np.allclose(mu[middle], rho[middle] / knee, rtol=0.02)
    assert mu.min() == pytest.approx(floor, rel=1e-9)


def test_knee_one_is_mass_proportional_to_rho_from_the_centre():
    # knee = 1 is the law without a knee: m / m_max = max(rho / rho_c, floor)
    r, m, rho, _ = _ode_ball(500, floor=0.05, knee=1.0)
    r0, m0, _, _ = _ode_ball(500, floor=0.05)
    assert np.array_equal(m, m0) and np.array_equal(r, r0)
    inside = rho > 0.06
    assert np.allclose((m / m.max())[inside], rho[inside] / rho.max(), rtol=0.05)


def test_radiation_pressure_is_refused():
    with pytest.raises(ValueError, match="a_rad"):
        solve(make_scene("sph-star", {"a_rad": 0.1}), "sph", 500)


def test_a_budget_too_small_ends_with_the_history():
    with pytest.raises(StarNotRelaxed, match="did not converge") as err:
        solve(make_scene("sph-star"), "sph", 500, {"max_steps": 3})
    assert len(err.value.history["balance"]) == 4      # the start and three steps
    assert np.all(np.isfinite(err.value.history["K"]))


def test_cli_not_relaxed_is_one_line_and_exit_2(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)      # a store, if one were written, would land here
    code = main(["run", "sph-star", "--method", "sph", "--n", "500", "--option",
                 "max_steps=2"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "did not converge" in err
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("choice, setting, key, value", [
    ("thermal", "explicit", "warm_start", "false"), ("thermal", "explicit", "thermal_every", "10"),
    ("thermal", "explicit", "max_alternations", "5"), ("thermal", "split", "thermal_speedup", "2"),
    ("masses", "equal", "mass_floor", "0.1"), ("masses", "equal", "mass_knee", "0.5")])
def test_cli_refuses_an_option_its_thermal_path_ignores(capsys, tmp_path, monkeypatch, choice,
                                                          setting, key, value):
    # explicit never pauses nor solves; split's march has no thermal term and f F = 0 is the
    # equilibrium of F = 0; equal masses have no floor nor knee: the option would be stored
    # with the run and change nothing, so the run is refused before any particle is placed,
    # in one line naming both options
    monkeypatch.chdir(tmp_path)
    code = main(["run", "sph-star", "--method", "sph", "--n", "500", "--option",
                 f"{choice}={setting}", "--option", f"{key}={value}"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert key in err and repr(choice) in err and repr(setting) in err, err
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("options", [
    {"thermal": "solve", "warm_start": True, "thermal_speedup": 2.0},
    {"thermal": "implicit", "thermal_speedup": 2.0}, {"thermal": "split", "warm_start": True},
    {"thermal": "explicit", "thermal_speedup": 2.0}])
def test_options_a_path_reads_are_accepted(options):
    # the same options where they act (solves to warm-start; thermal terms to speed up), or
    # at their defaults, pass the check; one at its default where the path does not read it
    # is left out of the run's record (and store key)
    from sphverify.methods import resolve_options
    from sphverify.methods.star import STAR_TABLE
    resolved = resolve_options(make_scene("sph-star"), "sph", options)
    for key, value in options.items():
        if STAR_TABLE[key].applies({**STAR_TABLE.defaults(), **options}):
            assert resolved[key] == value
        else:
            assert key not in resolved and value == STAR_TABLE[key].default


def test_cli_thermal_runaway_is_one_line_exit_2_and_stores_nothing(capsys, tmp_path,
                                                                   monkeypatch):
    # nu = 20: eps ~ T^20, so a 1% excess in T raises the generation by 22% and the star has
    # no stable thermal balance on the explicit path; thermal_speedup 1000 (Kelvin-Helmholtz
    # time / 1000) makes the runaway happen within the first steps (the default nu = 4 with
    # the same speedup does not run away). The run must end with the runaway named, not with
    # T^20 overflowing into inf or NaN. (nu = 40 runs away too, but its ODE takes ~25 s.)
    monkeypatch.chdir(tmp_path)
    store = tmp_path / "store.json"
    code = main(["sweep", "sph-star", "--method", "sph", "--n", "200", "--set", "nu=20",
                 "--option", "thermal=explicit", "--option", "thermal_speedup=1000",
                 "--workers", "1", "--store", str(store), "--json"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "thermal runaway" in err and "nu = 20" in err and "Traceback" not in err
    from sphverify.store import ResultStore
    assert not store.exists() or ResultStore(store).count() == 0      # nothing stored
    assert {path.name for path in tmp_path.iterdir()} <= {"store.json"}


def test_runaway_guard_names_the_particle_and_refuses_nan():
    from sphverify.methods.star import StarLaws
    scene = make_scene("sph-star")
    laws = StarLaws(scene.params, scene.exact.eps0)
    laws.T_limit = 10.0
    # a finite T at or below the limit comes back as it is (the limit itself is not a runaway)
    T = np.array([1.0, 2.0, 10.0])
    checked = laws.check_temperature(T)
    assert checked.dtype == float and np.array_equal(checked, T)
    assert np.array_equal(laws.check_temperature([3, 4]), [3.0, 4.0])
    for bad in (11.0, np.nan, np.inf):
        with pytest.raises(StarNotRelaxed, match=r"thermal runaway.*particle 1"):
            laws.check_temperature(np.array([1.0, bad, 3.0]))


#: the slow run: 1000 particles, equal masses, the defaults: the balanced star (split path,
#: grey surface layer; 35 s on 2 shared cores)
SLOW_RUN = ["run", "sph-star", "--method", "sph", "--n", "1000", "--json"]


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    """The CLI's run object of the relaxed 1000-particle star (docs/notes/star-balance.md: 1950 steps)."""
    import contextlib
    import io
    import os
    out, cwd = io.StringIO(), os.getcwd()
    os.chdir(tmp_path_factory.mktemp("star"))
    try:
        with contextlib.redirect_stdout(out):
            assert main(SLOW_RUN) == 0
    finally:
        os.chdir(cwd)
    return json.loads(out.getvalue())


@pytest.mark.slow
def test_cli_run_prints_the_run_object(record):
    assert record["scene"] == "sph-star" and record["method"] == "sph"
    n = len(record["profile"]["x"])
    assert len(record["profile"]["T"]) == n == len(record["meta"]["rho"]) == len(record["meta"]["m"])
    assert record["meta"]["steps"] == record["steps"] > 0


@pytest.mark.slow
def test_the_stored_star_is_the_balanced_one(record):
    # int eps dm recomputed from the stored particles (m, rho, T) and the scene's law
    # eps0 rho^lam T^nu: the record holds the state the balance was tested on (a state the
    # march reached, not one solved for after the stop), and that state's luminosity is within
    # the 1% balance of its generation. (K/|Omega| and the virial ratio are not checked here:
    # the record holds no velocities, and a relaxation that misses them raises StarNotRelaxed,
    # tested by test_a_budget_too_small_ends_with_the_history.)
    meta, scene = record["meta"], make_scene("sph-star")
    m, rho, T = (np.asarray(a) for a in (meta["m"], meta["rho"], record["profile"]["T"]))
    lam, nu = scene.params["lam"], scene.params["nu"]
    generation = float(np.sum(m * scene.exact.eps0 * rho**lam * T**nu))
    assert meta["generation"] == pytest.approx(generation, rel=1e-10)
    assert abs(meta["luminosity"] / generation - 1.0) < 0.01
    assert meta["thermal"] == "split"      # the scene's default path, which solves


@pytest.mark.slow
def test_every_thermal_solve_balanced_its_frozen_star(record):
    solves = record["meta"]["thermal_solves"]
    assert solves, "1% is not reached by the explicit terms alone (docs/notes/star-balance.md)"
    # each solve stops at its residual sum m|F| / int eps dm (a solve that does not reach
    # 1e-8 raises); the conduction's pair fluxes cancel in sum m F = int eps dm - L, so the
    # solved state's |L / int eps dm - 1| is at most that residual: a non-conservative
    # operator, or a balance measured on another state than the one solved, breaks this
    assert all(abs(s["balance_after"]) <= s["residual"] * (1 + 1e-6) + 1e-14 for s in solves), \
        [(s["balance_after"], s["residual"]) for s in solves]


@pytest.mark.slow
def test_profile_figures_of_merit_are_in_meta(record):
    meta = record["meta"]
    for key in ("within_5pct", "depart_radius", "l2_inner", "rms_inner"):
        assert set(meta[key]) == {"T", "rho"}
    assert all(set(meta["rms_inner"][f]) == {"0.3", "0.5"} for f in ("T", "rho"))
    R = record["meta"]["radius_ode"]
    assert all(0 <= meta["depart_radius"][f] <= R for f in ("T", "rho"))
    # the detector's false positives deeper than 2h: 2 of 82 radiating particles measured on
    # the former 909-particle cut of this request (docs/star-section.md, "Resolutions");
    # the bound says most radiating particles are at the surface
    assert 0 <= meta["interior_surface_particles"] <= 0.25 * meta["surface_particles"]


#: the paper's claim as a norm: within 5 % inside R/2 (Brookshaw 1994, equal masses) bounds
#: the volume-weighted relative L2 there by 5 %. The balanced default star at 1000 particles
#: measures T 5.39 %, rho 4.28 % (docs/notes/star-balance.md): T misses it, shown as the
#: negative result it is (strict: a fix that meets it must say so here)
ERROR_BOUND = {"T": 0.05, "rho": 0.05}


@pytest.mark.slow
@pytest.mark.parametrize("field", [
    pytest.param("T", marks=pytest.mark.xfail(strict=True, reason="the balanced star's core "
                                              "is cool (issue 23): T 5.4 % inside R/2")),
    "rho"])
def test_relaxed_star_inner_half_against_the_ode(record, field):
    ref = make_scene("sph-star").exact
    x = np.asarray(record["profile"]["x"])
    values = np.asarray(record["profile"]["T"] if field == "T" else record["meta"]["rho"])
    w = np.asarray(record["meta"]["m"]) / np.asarray(record["meta"]["rho"])
    inner = x < 0.5 * ref.radius          # where the paper models the star with equal masses
    ode = ref.profile(x[inner])[field]
    err = float(np.sqrt(np.sum(w[inner] * (values[inner] - ode) ** 2) /
                        np.sum(w[inner] * ode ** 2)))
    assert err < ERROR_BOUND[field], err


@pytest.mark.slow
def test_the_centre_deficit_shrinks_with_the_smoothing_length():
    # the relaxed centre is low in rho by a smoothing-length error of the condensed core
    # (docs/notes/star-centre.md): h ~ eta, so an error ~ h^2 falls by at least
    # (1.0/1.2)^2 = 0.69 from eta 1.2 to 1.0 (measured 12.9% -> 4.4% at 515 particles, 12.3%
    # -> 5.8% at 909, on the report's hydrostatic path with the softening h; ~12 s each)
    options = {"thermal": "explicit", "balance_tolerance": 0.99, "softening": 1.0,
               "surface_flux": "local", "kinetic_fraction": 1e-4, "virial_tolerance": 0.01}
    centre = {}
    for eta in (1.2, 1.0):
        meta = solve(make_scene("sph-star"), "sph", 500, {**options, "eta": eta}).meta
        centre[eta] = meta["profile_median"]["rho"][0]      # first 0.05 R bin
    assert 0 < centre[1.0] < (1.0 / 1.2) ** 2 * centre[1.2], centre



@pytest.mark.slow
def test_the_papers_star_follows_the_ode_over_about_half_the_radius():
    # Brookshaw (1994): with constant masses the 3544-particle SPH star matches the structure
    # equations within about 5 % over about one half of the radius. The claim as the report
    # judges it (sphverify.report.star.CLAIM_FRACTION: one half, 0.50 R_ode),
    # on the report's path: hydrostatic stop at the ODE's temperature, eta = 0.95 (3544
    # particles, about 2 minutes on one core; measured rho within 5 % to 0.50 R in three glass
    # seeds, the 0.45-0.50 R bin at 3.6-4.1 %, docs/star-section.md)
    from sphverify.report.star import CLAIM_FRACTION, OPTIONS
    meta = solve(make_scene("sph-star"), "sph", 3544, dict(OPTIONS)).meta
    assert meta["particles"] == 3544
    for field in ("T", "rho"):
        assert meta["within_5pct"][field] >= CLAIM_FRACTION, (field, meta["within_5pct"])

@pytest.mark.slow
def test_the_time_scale_split_stops_balanced_on_the_marched_state():
    # thermal = split: the march carries no thermal term, T is the frozen equilibrium after
    # each solve; the stop is tested at a pause on the state the march reached (L evaluated
    # there), so the stored balance is that state's, within the 1% tolerance (515
    # particles: 3300 steps, 131 solves, balance +0.008, about 50 s of CPU, docs/notes/star-balance.md; the
    # envelope is not stationary there: R_sph 1.76 R_ode, outer particles lifted off)
    meta = solve(make_scene("sph-star"), "sph", 500,
                 {"thermal": "split", "eta": 1.0, "warm_start": True, "surface_flux": "local",
                  "softening": 1.0, "kinetic_fraction": 1e-4, "virial_tolerance": 0.01}).meta
    assert meta["thermal"] == "split" and meta["thermal_path"].startswith("time-scale split")
    assert abs(meta["luminosity"] / meta["generation"] - 1.0) < 0.01
    assert meta["K"] / abs(meta["Omega"]) < 1e-4 and abs(meta["virial"]) < 0.01
    balance = np.asarray(meta["history"]["balance"], dtype=float)
    every = 25
    assert balance[-1] == pytest.approx(meta["luminosity"] / meta["generation"] - 1.0)
    # not measured before the first solve (the pause at step 25), then at every pause
    pause = np.arange(len(balance)) % every == 0
    assert np.isnan(balance[:every + 1]).all()
    assert np.isfinite(balance[2 * every:][pause[2 * every:]]).all()
    assert np.isnan(balance[every + 1:][~pause[every + 1:]]).all()
    # every solve balanced its frozen star; the last one came before the stop's march, and a
    # pause where the balance held solved nothing (sphverify/sph/hydro/relax.py)
    assert all(abs(s["balance_after"]) <= 1e-8 for s in meta["thermal_solves"])
    assert meta["steps"] % every == 0
    assert meta["steps"] >= every * (len(meta["thermal_solves"]) + 1)


# -- the thermal equilibrium of frozen particles (sphverify.sph.hydro.thermal) ----------------

@pytest.fixture(scope="module")
def frozen_star():
    """A 300-particle SPH star at its initial state (ODE T on a stretched glass, densities
    from the smoothing iteration), frozen: the particles the steady solve works on."""
    from sphverify.methods.star import StarLaws
    from sphverify.sph.hydro import adapt_smoothing, stretched_ball
    scene = make_scene("sph-star")
    ref, p = scene.exact, scene.params
    x, m = stretched_ball(300, lambda r: 0.0 if r <= 0 else float(ref.profile([r])["m"][0]),
                          ref.radius, seed=0, samples=400)
    sol = adapt_smoothing(x, m, np.full(len(x), 0.2))
    T0 = ref(np.linalg.norm(x, axis=1))
    T0 = np.maximum(T0, 1e-3 * T0.max())
    laws = StarLaws(p, ref.eps0)
    c_v = p["gas_constant"] / ((5.0 / 3.0 - 1.0) * p["mu"])
    return x, m, sol.rho, sol.h, T0, c_v, laws, laws.frozen(x, m, sol.rho, sol.h)


def _dt0(star):
    x, m, rho, h, T0, c_v, laws, frozen = star
    return 10.0 * float(np.min(0.1 * h**2 * rho * c_v / laws.conductivity(T0, rho)))


def test_frozen_operator_is_the_moving_particles_conduction(frozen_star):
    from sphverify.sph.conduction import conduction_rate
    from sphverify.sph.hydro.thermal import FrozenThermal
    x, m, rho, h, T0, c_v, laws, frozen = frozen_star
    system = FrozenThermal(x, m, rho, h, c_v, frozen)
    expected = conduction_rate(x, m, rho, h, T0, laws.conductivity(T0, rho))
    # the same pairs and weights summed in another order: round-off only
    assert np.max(np.abs(system.heating(T0) - expected)) < 1e-12 * np.max(np.abs(expected))


def test_frozen_energy_sum_is_generation_minus_luminosity(frozen_star):
    # sum_i m_i F_i = int eps dm - L at ANY T: the pair term is antisymmetric (m_i c_ij = m_j
    # c_ji), so it cancels in the mass-weighted sum to round-off
    from sphverify.sph.hydro.thermal import FrozenThermal
    x, m, rho, h, T0, c_v, laws, frozen = frozen_star
    system = FrozenThermal(x, m, rho, h, c_v, frozen)
    T = T0 * (1.0 + 0.3 * np.sin(7.0 * x[:, 0]))
    total = float(np.dot(m, system.residual(T)))
    generated = float(np.dot(m, laws.generation(rho, T)))
    radiated = float(np.dot(m / rho, frozen.cooling(T)))
    scale = float(np.dot(m, np.abs(system.heating(T))))
    assert abs(total - (generated - radiated)) < 1e-12 * scale


def test_thermal_steady_state_radiates_what_it_generates(frozen_star):
    from sphverify.sph.hydro.thermal import thermal_equilibrium
    x, m, rho, h, T0, c_v, laws, frozen = frozen_star
    tol = 1e-8
    eq = thermal_equilibrium(x, m, rho, h, T0, c_v, frozen, dt0=_dt0(frozen_star), tol=tol)
    # L and int eps dm computed here from the laws, not taken from the solver: at the steady
    # state sum m|F| <= tol int eps dm bounds |L / int eps dm - 1| by tol (module doc)
    generated = float(np.dot(m, laws.generation(rho, eq.T)))
    radiated = float(np.dot(m / rho, frozen.cooling(eq.T)))
    assert eq.residual <= tol
    assert abs(radiated / generated - 1.0) <= tol
    assert np.all(eq.T > 0) and np.all(np.isfinite(eq.T))
    # the steady state is a zero of the rate: one more pseudo-step changes nothing
    assert np.max(np.abs(eq.T - thermal_equilibrium(x, m, rho, h, eq.T, c_v, frozen,
                                                    dt0=1.0, tol=tol).T)) <= 1e-6 * eq.T.max()


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan])
def test_thermal_solve_refuses_a_non_positive_temperature(frozen_star, bad):
    from sphverify.sph.hydro.thermal import ThermalNotConverged, thermal_equilibrium
    x, m, rho, h, T0, c_v, laws, frozen = frozen_star
    T = T0.copy()
    T[5] = bad
    with pytest.raises(ThermalNotConverged, match="positive and finite"):
        thermal_equilibrium(x, m, rho, h, T, c_v, frozen, dt0=_dt0(frozen_star))


def test_thermal_solve_out_of_budget_raises_with_its_history(frozen_star):
    from sphverify.sph.hydro.thermal import ThermalNotConverged, thermal_equilibrium
    x, m, rho, h, T0, c_v, laws, frozen = frozen_star
    # two pseudo-steps from the ODE T cannot reach a 1e-8 residual (about seven are needed)
    with pytest.raises(ThermalNotConverged, match="did not converge") as err:
        thermal_equilibrium(x, m, rho, h, T0, c_v, frozen, dt0=_dt0(frozen_star), max_steps=2)
    history = err.value.history
    assert len(history["dt"]) == 2 and np.all(np.isfinite(history["residual"]))


def test_thermal_solve_from_far_off_ends_converged_or_with_its_error(frozen_star):
    # a first pseudo-step of 1e8 (Newton's method from the start) from a tenth of the ODE T:
    # iterates with T <= 0 must cut the step, not reach the laws (which refuse T < 0)
    from sphverify.sph.hydro.thermal import ThermalNotConverged, thermal_equilibrium
    x, m, rho, h, T0, c_v, laws, frozen = frozen_star
    try:
        eq = thermal_equilibrium(x, m, rho, h, 0.1 * T0, c_v, frozen, dt0=1e8)
    except ThermalNotConverged as err:
        assert "did not converge" in str(err)
    else:
        assert abs(eq.balance) <= 1e-8 and np.all(eq.T > 0)
        assert np.any(~eq.history["accepted"])      # some step was cut on the way


# -- profile errors by radius (the report's figures of merit) ---------------------------------

def _profile(ref, r, T_factor, rho_factor):
    from types import SimpleNamespace
    ode = ref.profile(r)
    return SimpleNamespace(x=r, fields={"T": ode["T"] * T_factor, "rho": ode["rho"] * rho_factor},
                           weights=np.full(len(r), 1.0 / len(r)))


def test_profile_errors_of_the_ode_itself_are_zero_over_the_whole_radius():
    from sphverify.methods.star import profile_errors
    ref = make_scene("sph-star").exact
    r = (np.arange(400) + 0.5) / 400 * ref.radius
    errors = profile_errors(_profile(ref, r, 1.0, 1.0), ref)
    assert errors["within_5pct"] == {"T": 1.0, "rho": 1.0}
    assert errors["l2_inner"]["T"] < 1e-14 and errors["l2_inner"]["rho"] < 1e-14


def test_profile_errors_depart_at_the_first_bin_beyond_five_percent():
    from sphverify.methods.star import profile_errors
    ref = make_scene("sph-star").exact
    R = ref.radius
    r = (np.arange(400) + 0.5) / 400 * R
    # T 3% low inside 0.6 R and 10% high outside; rho 4% high everywhere
    T_factor = np.where(r < 0.6 * R, 0.97, 1.10)
    errors = profile_errors(_profile(ref, r, T_factor, 1.04), ref)
    assert errors["depart_radius"]["T"] == pytest.approx(0.6 * R)
    assert errors["within_5pct"] == pytest.approx({"T": 0.6, "rho": 1.0})
    assert errors["l2_inner"]["T"] == pytest.approx(0.03, rel=1e-9)   # a uniform 3% inside R/2
    # an empty shell (0.30-0.35 R) inside the star holds no estimate: it is passed over, and
    # T departs where it did, rho not at all (sphverify/verify/profile.py)
    keep = (r < 0.3 * R) | (r >= 0.35 * R)
    errors = profile_errors(_profile(ref, r[keep], T_factor[keep], 1.04), ref)
    assert errors["depart_radius"] == pytest.approx({"T": 0.6 * R, "rho": R})
    assert np.isnan(errors["median"]["T"][6]) and np.isnan(errors["median"]["rho"][6])


@pytest.mark.parametrize("inner", [0.6, 0.4])
def test_profile_errors_refuse_a_star_with_no_particle_inside_the_inner_radii(inner):
    # the inner-half L2 and the rms inside 0.3 R are relative over their regions: with no
    # particle inside 0.3 R the rms has no denominator (0/0), so the star is refused by name
    # before any figure is measured, instead of reported as NaN
    from sphverify.methods.star import profile_errors
    ref = make_scene("sph-star").exact
    r = np.linspace(inner, 0.9, 20) * ref.radius
    with pytest.raises(ValueError, match="no particle inside 0.3 of the ODE radius"):
        profile_errors(_profile(ref, r, 1.0, 1.0), ref)


@pytest.mark.parametrize("value", [0.0, -0.5, 1.5, float("nan"), float("inf")])
def test_softening_option_out_of_range_is_refused(value):
    # the softening length is softening * h: none at 0 or below, none at nan or inf; above 1
    # the softening's support 2 f h leaves the pair list (r < 2 max h) its grad-h term sums on
    with pytest.raises(ValueError, match=rf"softening.*{value!r}"):
        solve(make_scene("sph-star"), "sph", 500, {"softening": value})


def test_softening_option_reaches_the_gravity(monkeypatch):
    # the option is the softening factor of the relaxation's SelfGravity (sum, tree and
    # grad-h term alike, tests/test_hydro_gravity.py); one placement of 500 particles (~5 s)
    from sphverify.methods import star as star_method

    seen = []

    def capture(particles, physics, *args):
        seen.append(physics.gravity)
        raise StarNotRelaxed("captured", {})

    monkeypatch.setattr(star_method, "relax_star", capture)
    with pytest.raises(StarNotRelaxed, match="captured"):
        solve(make_scene("sph-star"), "sph", 500, {"softening": 0.5})
    assert seen[0].softening == 0.5


def test_backward_euler_step_conserves_the_energy_sum(frozen_star):
    # T - dt F(T)/c_v = T0 summed with the masses: c_v sum m (T - T0) = dt sum m F(T)
    # = dt (int eps dm - L) at the new T (the pair term cancels, module doc): the implicit
    # step neither makes nor loses heat beyond generation and radiation. dt: 100 explicit
    # diffusion limits, beyond the explicit stability; Newton to 1e-10 of max T bounds the sum
    from sphverify.sph.hydro.thermal import FrozenThermal, backward_euler
    x, m, rho, h, T0, c_v, laws, frozen = frozen_star
    system = FrozenThermal(x, m, rho, h, c_v, frozen)
    dt = 10.0 * _dt0(frozen_star)
    T, iterations = backward_euler(system, T0, dt)
    assert iterations > 0 and np.all(T > 0)
    change = c_v * float(np.dot(m, T - T0))
    source = dt * (system.generated(T) - system.luminosity(T))
    scale = c_v * float(np.dot(m, np.abs(T - T0)))
    assert abs(change - source) < 1e-6 * scale, (change, source)


def test_backward_euler_with_a_long_step_lands_on_the_equilibrium(frozen_star):
    # as dt -> infinity the backward-Euler step is Newton's method on F = 0: started 1 % off
    # the steady solution (seeded noise) one long step lands back on it; the bounds are the
    # steady solve's residual (1e-8) and the T it implies (a Newton solve to 1e-10 of max T)
    from sphverify.sph.hydro.thermal import FrozenThermal, backward_euler, thermal_equilibrium
    x, m, rho, h, T0, c_v, laws, frozen = frozen_star
    eq = thermal_equilibrium(x, m, rho, h, T0, c_v, frozen, dt0=_dt0(frozen_star), tol=1e-8)
    system = FrozenThermal(x, m, rho, h, c_v, frozen)
    start = eq.T * (1.0 + 0.01 * np.random.default_rng(3).standard_normal(len(m)))
    assert system.relative_residual(start) > 1e-3          # the start is off the equilibrium
    T, _ = backward_euler(system, start, 1e6 * _dt0(frozen_star))
    assert system.relative_residual(T) < 1e-6
    assert np.max(np.abs(T / eq.T - 1.0)) < 1e-5


@pytest.mark.parametrize("path", ["split", "implicit"])
def test_new_thermal_paths_end_in_budget_with_the_history(path):
    # the same budget error as the default path: a run cut short names it, never returns
    with pytest.raises(StarNotRelaxed, match="did not converge") as err:
        solve(make_scene("sph-star"), "sph", 500, {"thermal": path, "max_steps": 55})
    history = err.value.history
    assert len(history["K"]) == 56 and np.all(np.isfinite(history["K"]))
    assert len(history["thermal_solves"]) >= 1        # the pause at step 25 solved
    balance = np.asarray(history["balance"], dtype=float)
    # not measured before the first solve (a path that solves stops only after one)
    assert np.isnan(balance[:26]).all()
    if path == "split":       # then measured at the pauses only: NaN (not measured) elsewhere
        assert np.isfinite(balance[50]) and np.isnan(balance[26:50]).all()
    else:
        assert np.all(np.isfinite(balance[26:]))


def test_a_failing_implicit_thermal_step_is_named_and_keeps_the_march(monkeypatch):
    # a backward-Euler step that cannot converge ends the run as an implicit step's failure
    # (not as a steady solve's), with the history of the march up to it
    from sphverify.sph.hydro import star as star_library   # the implicit path's step
    from sphverify.sph.hydro.thermal import ThermalNotConverged
    calls = []

    def failing(system, T0, dt):
        calls.append(dt)
        if len(calls) == 3:
            raise ThermalNotConverged("backward-Euler step did not converge", {})
        return T0, 1

    monkeypatch.setattr(star_library, "backward_euler", failing)
    with pytest.raises(StarNotRelaxed, match="implicit thermal step 3") as err:
        solve(make_scene("sph-star"), "sph", 500, {"thermal": "implicit", "max_steps": 30})
    assert len(err.value.history["K"]) == 3 and "thermal_solves" in err.value.history


def test_a_split_run_over_budget_names_its_last_measured_balance():
    # the balance is measured at the pauses only (NaN between): the message gives the last
    # pause's, never 'nan'
    with pytest.raises(StarNotRelaxed, match=r"balance -?\d\.\d\de[+-]\d\d") as err:
        solve(make_scene("sph-star"), "sph", 500, {"thermal": "split", "max_steps": 55})
    assert "nan" not in str(err.value)


def test_the_photosphere_flux_makes_the_detected_layer_radiate_like_a_photosphere():
    # a uniform ball at T = 1: with surface_flux = photosphere the detected particles' loss
    # sums to sigma 4 pi r_s^2 (r_s^2 their V q/h-weighted mean r^2) to round-off, the same in
    # the march's cooling and in the frozen solve's laws; r_s lies in the outer layer (within
    # 2 h of the radius), and Brookshaw's local term (the same particles) differs from it
    from sphverify.methods.star import StarLaws, photosphere_factor
    from sphverify.sph.glass import glass_ball
    from sphverify.sph.hydro import adapt_smoothing
    scene = make_scene("sph-star")
    x, spacing = glass_ball(8)
    m = np.full(len(x), spacing**3)
    sol = adapt_smoothing(x, m, np.full(len(x), 1.2 * spacing), eta=1.0)
    T = np.ones(len(x))
    local = StarLaws(scene.params, scene.exact.eps0)
    photo = StarLaws(scene.params, scene.exact.eps0, photosphere=True)
    local_loss = local.cooling(x, m, sol.rho, sol.h, T)
    loss = photo.cooling(x, m, sol.rho, sol.h, T)
    sigma, volume = scene.params["sigma"], m / sol.rho
    radiating = local_loss > 0
    assert radiating.sum() > 50 and np.array_equal(loss > 0, radiating)
    power = volume * local_loss / sigma                       # V q / h on the layer
    r2 = np.sum((x - x.mean(axis=0)) ** 2, axis=1)            # equal masses: the mean
    r_s = np.sqrt(np.dot(power, r2) / power.sum())
    assert photo.luminosity == pytest.approx(sigma * 4 * np.pi * r_s**2, rel=1e-12)
    assert 1.0 - 2.0 * sol.h.max() < r_s < 1.0
    assert abs(local.luminosity / photo.luminosity - 1.0) > 1e-3
    frozen = photo.frozen(x, m, sol.rho, sol.h)
    assert float(np.dot(volume, frozen.cooling(T))) == pytest.approx(photo.luminosity,
                                                                     rel=1e-12)
    assert photosphere_factor(x, m, np.zeros(len(x))) == 1.0  # nothing radiates: unchanged


def test_an_unknown_surface_flux_is_refused():
    with pytest.raises(ValueError, match=r"surface_flux.*'global'"):
        solve(make_scene("sph-star"), "sph", 500, {"surface_flux": "global"})


@pytest.mark.slow
def test_the_photosphere_flux_keeps_the_balanced_layer_at_its_effective_temperature():
    # the balanced star (split, 515 particles): with the local term the radiating layer's
    # median T climbs to 1.2-1.4 T_eff and lifts off (docs/notes/star-balance.md); with the photosphere
    # flux it radiates L at its own T: median T/T_eff within 10 % of 1 (measured 0.97-0.99
    # at 909 particles; T_eff from sigma T_eff^4 = L/(4 pi r^2), r the layer's median radius),
    # in balance within 1 %, the outermost particle inside the ODE radius (no lift-off)
    scene = make_scene("sph-star")
    sol = solve(scene, "sph", 500, {"eta": 1.0, "thermal": "split", "warm_start": True,
                                    "surface_flux": "photosphere"})
    meta = sol.meta
    assert abs(meta["luminosity"] / meta["generation"] - 1.0) < 0.01
    assert meta["radius"] < meta["radius_ode"]
    assert 0.9 < meta["radiating_T_over_T_eff"] < 1.1
