"""Energy budget, lumped limit, fipy-skfem agreement within the GCI, and bad parameters."""

import math

import numpy as np
import pytest

from sphverify.cases.diffusion import biot_number
from sphverify.methods import resolve_options
from sphverify.catalogue import make_scene
from sphverify.verify import errors_against, richardson
from tests.test_grid_helpers import run

SLOW = pytest.mark.slow


DIFFUSION_SCENES = ("slab-robin", "sphere-robin", "slab-radiative", "sphere-radiative",
                    "sphere-kramers", "zeldovich-planar", "zeldovich-spherical",
                    "lumped-cooling")
BUDGET = [pytest.param(s, m, scheme, marks=SLOW if (m.startswith("fipy") and
                                                    s.startswith("zeldovich")) else ())
          for s in DIFFUSION_SCENES for m in ("fipy", "skfem", "skfem-p2")
          for scheme in ("backward-euler", "crank-nicolson")]
# the three-stage SDIRK on the scenes that use it, a nonlinear boundary and a T-dependent k
BUDGET += [pytest.param(s, m, "sdirk3", marks=SLOW if m == "fipy" else ())
           for s in ("slab-robin", "sphere-radiative", "sphere-kramers")
           for m in ("fipy", "skfem", "skfem-p2") if (s, m) != ("sphere-kramers", "fipy")]


@pytest.mark.parametrize("scene_name,method,scheme", BUDGET)
def test_energy_budget_closes(scene_name, method, scheme):
    """E(t) - E(0) + int L dt vanishes: the conduction operators are conservative and the
    luminosity is integrated with the scheme's own weights (the stages' b_j); what is left is
    the nonlinear tolerance 1e-10 on the update, times the few steps, far below the 1e-8
    asked."""
    solution = run(scene_name, method, 16, time_scheme=scheme, n_steps=10)
    assert solution.energy_error < 1e-8


@pytest.mark.parametrize("method", ["skfem", pytest.param("fipy", marks=SLOW)])
def test_lumped_limit_error_scales_with_biot(method):
    """The grid solution approaches the lumped law with an error O(Bi): the internal
    temperature drop is q R/(k) ~ Bi T (Incropera & DeWitt, section 5.2). Slope 1 +- 0.1."""
    biots, errors = [], []
    for k in (100.0, 200.0, 400.0):
        scene = make_scene("lumped-cooling", {"k": k})
        solution = run("lumped-cooling", method, 8, k=k, n_steps=100)
        lumped = scene.exact(solution.x, scene.t_end)
        biots.append(biot_number(scene.params))
        errors.append(errors_against(solution, exact=lambda x, t: lumped)["l2"])
    slope = np.polyfit(np.log(biots), np.log(errors), 1)[0]
    assert abs(slope - 1.0) < 0.1, (slope, errors)
    # the error is a fraction of Bi, the bound the scene states
    assert errors[0] < biots[0]


AGREEMENT = [pytest.param(s, marks=SLOW if s != "sphere-radiative" else ())
             for s in ("slab-radiative", "sphere-radiative", "sphere-kramers")]


@pytest.mark.parametrize("scene_name", AGREEMENT)
def test_fipy_and_skfem_agree_within_gci(scene_name):
    """Luminosity at t_end from fipy and skfem (P1) on 32, 64, 128 cells with the same 40
    Crank-Nicolson steps (Roache's three-grid study, safety factor 1.25): each method converges at least at
    its design order 2 in the asymptotic range (GCI ratio within 5% of 1), so its GCI means what
    it says, and the fine values differ by less than the sum of their GCIs (the bands
    overlap)."""
    values = {}
    for method in ("fipy", "skfem"):
        coarse, medium, fine = (run(scene_name, method, n, n_steps=40,
                                    time_scheme="crank-nicolson",
                                    time_grading=1.0).luminosity[1][-1]
                                for n in (32, 64, 128))
        study = richardson(fine, medium, coarse, 2.0)
        # second order or better: P1's nodal boundary value superconverges (measured 2.9 on
        # the slab); 0.3 below 2 leaves room for the time error at 40 steps
        assert study.order > 1.7 and abs(study.asymptotic - 1.0) < 0.05, (method, study)
        values[method] = (fine, study.gci_fine)
    (f_fipy, gci_fipy), (f_skfem, gci_skfem) = values["fipy"], values["skfem"]
    difference = abs(f_fipy - f_skfem) / abs(f_skfem)
    assert difference <= gci_fipy + gci_skfem, (difference, gci_fipy, gci_skfem)


BAD = [("slab-robin", "k", 0.0), ("slab-robin", "k", -1.0), ("sphere-robin", "T0", -1.0),
       ("zeldovich-planar", "n", -1.0), ("sphere-radiative", "R", 0.0),
       ("slab-radiative", "L", -1.0),
       ("sphere-robin", "H", -0.5), ("lumped-cooling", "t_end", 0.0),
       ("sphere-kramers", "kappa0", 0.0),
       ("zeldovich-spherical", "t0", 0.0), ("slab-radiative", "T_ext", math.nan),
       ("sphere-radiative", "sigma", -1.0), ("zeldovich-planar", "Q", 100.0)]


@pytest.mark.parametrize("scene_name,key,value", BAD)
def test_bad_parameters_raise_naming_the_value(scene_name, key, value):
    # the message names the parameter (or, for a front beyond the domain, the front)
    with pytest.raises(ValueError, match=key if key != "Q" else "front"):
        make_scene(scene_name, {key: value})


BAD_OPTIONS = [("slab-robin", "skfem", "n_steps", -1), ("slab-robin", "fipy", "n_steps", 1.5),
               ("zeldovich-planar", "skfem-p2", "n_steps", -3),
               ("slab-robin", "skfem", "time_grading", 0.5),
               ("sphere-robin", "fipy", "time_grading", math.inf),
               ("slab-robin", "skfem-p2", "time_scheme", "euler")]


@pytest.mark.parametrize("scene_name,method,key,value", BAD_OPTIONS)
def test_bad_time_options_raise_naming_the_value(scene_name, method, key, value):
    with pytest.raises(ValueError, match=f"{key}.*{value}"):
        resolve_options(make_scene(scene_name), method, {key: value})


def test_time_settings_are_method_options_not_scene_parameters():
    """The scene states physics: its parameters hold no time step; each grid method's options
    hold them, with the defaults of the scene's kind, and the step count a method does not
    hold them, with the defaults of the scene's kind; P2's step count has its own default
    (its O(h^3) error needs finer steps)."""
    settings = {"time_scheme", "time_grading", "n_steps", "nonlinear_tol", "max_iter"}
    for name in ("slab-robin", "sphere-kramers", "zeldovich-planar", "lumped-cooling"):
        scene = make_scene(name)
        assert not settings & set(scene.params)
        assert set(resolve_options(scene, "fipy")) == settings
    # the lumped sphere is a sphere, but keeps its fixed Crank-Nicolson steps
    assert resolve_options(make_scene("lumped-cooling"), "skfem")["n_steps"] == 200
    assert resolve_options(make_scene("sphere-robin"), "skfem")["n_steps"] == 0
    p1 = resolve_options(make_scene("zeldovich-planar"), "skfem")
    p2 = resolve_options(make_scene("zeldovich-planar"), "skfem-p2")
    assert (p1["n_steps"], p2["n_steps"]) == (100, 400)


def test_the_command_routes_a_time_setting_given_as_a_parameter_to_the_method(capsys):
    """``--set n_steps=12`` on a grid method is the method's option (a scene parameter before
    the time settings became options): the run records it there, and takes those steps."""
    import json

    from sphverify.cli import main

    assert main(["run", "slab-robin", "--method", "skfem", "--n", "8", "--set", "n_steps=12",
                 "--set", "H=3", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["options"]["n_steps"] == 12 and record["meta"]["n_steps"] == 12
    assert record["params"]["H"] == 3.0 and "n_steps" not in record["params"]
    assert main(["run", "slab-robin", "--method", "skfem", "--n", "8", "--set",
                 "steps=12"]) == 2  # neither a parameter nor an option: one line naming it
    assert "steps" in capsys.readouterr().err
