"""Method options, each declared once (sphverify/methods/options.py): the declarations are
self-consistent, an option where it does not apply is refused by name and kept out of the
run's record, and ``sphverify options`` lists every declared option."""

import json

import pytest

from sphverify.cli import main
from sphverify.methods import option_table, resolve_options
from sphverify.methods.options import Option, OptionTable
from sphverify.catalogue import make_scene, scene_names

PAIRS = [(name, method) for name in scene_names() for method in make_scene(name).methods
         if option_table(make_scene(name), method) is not None]


@pytest.mark.parametrize("scene_name, method", PAIRS)
def test_every_declared_default_is_valid_and_has_help(scene_name, method):
    # a default outside its own declared range or choices, or an option without a line of
    # help, is a declaration error: parse each default back through its declaration
    table = option_table(make_scene(scene_name), method)
    for option in table:
        assert option.help.strip(), option.name
        assert option.parse("test", option.default) == option.default, option.name


@pytest.mark.parametrize("scene_name, method", PAIRS)
def test_the_defaults_resolve_and_apply(scene_name, method):
    # the defaults of a method are a valid set-up: each option in the record applies there
    scene = make_scene(scene_name)
    table = option_table(scene, method)
    resolved = resolve_options(scene, method)
    merged = {**table.defaults(), **resolved}
    for key in resolved:
        assert table[key].applies(merged), key


@pytest.mark.parametrize("scene_name, options, refused", [
    ("sphere-robin", {"integrator": "backward-euler", "cfl": 0.2}, "cfl"),
    ("sphere-robin", {"integrator": "modified-euler", "n_steps": 10}, "n_steps"),
    ("slab-robin", {"integrator": "euler", "stages": 4}, "stages"),
    ("sphere-robin", {"placement": "lattice", "seed": 3}, "seed"),
    ("bar-steady", {"integrator": "steady", "t_march": 2.0}, "t_march"),
    ("bar-steady", {"placement": "frac", "jitter": 0.1}, "jitter"),
    ("sph-star", {"thermal": "explicit", "thermal_every": 10}, "thermal_every"),
])
def test_an_option_where_it_does_not_apply_is_refused_by_name(scene_name, options, refused):
    with pytest.raises(ValueError, match=f"{refused}.*no effect.*applies only when"):
        resolve_options(make_scene(scene_name), "sph", options)


@pytest.mark.parametrize("scene_name, options, absent", [
    ("sphere-robin", {"integrator": "backward-euler"}, {"cfl", "allow_unstable", "stages"}),
    ("sphere-robin", {"integrator": "modified-euler"}, {"steps", "time_tol", "stages"}),
    ("sphere-robin", {"placement": "lattice"}, {"seed"}),
    ("sphere-robin", {"progress": True}, {"progress"}),
    ("bar-steady", {}, {"cfl", "t_march", "jitter", "seed"}),
    ("sph-star", {"thermal": "explicit"}, {"warm_start", "thermal_every", "max_alternations",
                                           "mass_floor", "mass_knee", "progress"}),
])
def test_an_option_the_set_up_does_not_read_is_not_in_the_record(scene_name, options, absent):
    # the record is the store key: one run, one key, whatever the unread options' defaults
    resolved = resolve_options(make_scene(scene_name), "sph", options)
    assert not absent & set(resolved)


@pytest.mark.parametrize("scene_name, method, key, value", [
    ("sph-star", "sph", "eta", "inf"), ("sph-star", "sph", "eta", "nan"),
    ("sphere-robin", "sph", "h_factor", "0"), ("sphere-robin", "sph", "cfl", "-1"),
    ("slab-robin", "skfem", "nonlinear_tol", "0"), ("slab-robin", "fipy", "max_iter", "0"),
    ("sph-star", "sph", "balance_tolerance", "1"), ("sph-star", "sph", "softening", "2"),
])
def test_out_of_range_values_are_refused_at_the_door(capsys, scene_name, method, key, value):
    # refused while the options are resolved, before any particle or cell is made
    code = main(["run", scene_name, "--method", method, "--n", "500", "--option",
                 f"{key}={value}"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and key in err, err


def test_option_table_derives_defaults_validation_and_rows():
    table = OptionTable((
        Option("scheme", "a", "which scheme", choices=("a", "b")),
        Option("tol", 0.5, "a fraction", low=0.0, high=1.0, low_open=True,
               applies=lambda o: o["scheme"] == "b", when="'scheme' = 'b'"),
    ))
    assert table.defaults() == {"scheme": "a", "tol": 0.5}
    assert table.resolve("m", {"scheme": "b", "tol": "0.25"}) == {"scheme": "b", "tol": 0.25}
    with pytest.raises(ValueError, match=r"'tol' must lie in \(0, 1\]"):
        table.resolve("m", {"tol": 0})
    with pytest.raises(ValueError, match="has no option 'x'"):
        table.resolve("m", {"x": 1})
    assert [row["valid"] for row in table.rows()] == ["a | b", "(0, 1]"]


def test_option_declared_twice_is_refused():
    with pytest.raises(ValueError, match="declared twice"):
        OptionTable((Option("a", 1, "x"), Option("a", 2, "y")))


@pytest.mark.parametrize("scene_name, method", [("sphere-robin", "sph"),
                                                ("zeldovich-planar", "skfem-p2"),
                                                ("sph-star", "sph")])
def test_the_options_command_lists_every_declared_option(capsys, scene_name, method):
    assert main(["options", scene_name, "--method", method, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = out["methods"][method]
    table = option_table(make_scene(scene_name), method)
    assert [row["option"] for row in rows] == table.names()
    assert all(row["help"] and row["valid"] for row in rows)
    assert main(["options", scene_name, "--method", method]) == 0
    text = capsys.readouterr().out
    assert all(name in text for name in table.names())


def test_the_example_scene_file_runs_as_the_readme_says(capsys):
    # examples/scenes/hot-sphere.toml: sphere-robin with H = 4, t_end = 0.05
    from pathlib import Path
    example = Path(__file__).resolve().parent.parent / "examples" / "scenes" / "hot-sphere.toml"
    assert main(["run", str(example), "--method", "exact", "--n", "16", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["scene"] == "sphere-robin"
    assert (record["params"]["H"], record["params"]["t_end"]) == (4.0, 0.05)


def test_the_cooling_bar_reaches_the_march_but_not_the_record(monkeypatch):
    # progress is display-only: it reaches march_cooling and stays out of the run's options
    import sphverify.methods.sph as sph_method
    from sphverify.methods import solve

    seen = []
    march = sph_method.march_cooling

    def spy(*args, **kwargs):
        seen.append(kwargs["progress"])
        return march(*args, **kwargs)

    monkeypatch.setattr(sph_method, "march_cooling", spy)
    run = solve(make_scene("slab-robin"), "sph", 25, {"progress": True})
    assert seen == [True] and "progress" not in run.options
    solve(make_scene("slab-robin"), "sph", 25)
    assert seen == [True, False]


@pytest.mark.parametrize("method", ["fipy", "skfem"])
def test_the_grid_bar_is_display_only(method, capsys):
    # the bar counts the planned time steps on stderr; the record and the numbers are the
    # same with and without it
    import numpy as np

    from sphverify.methods import solve

    scene = make_scene("slab-robin")
    shown = solve(scene, method, 8, {"progress": True, "n_steps": 20})
    assert "time steps" in capsys.readouterr().err
    quiet = solve(scene, method, 8, {"n_steps": 20})
    assert "time steps" not in capsys.readouterr().err
    assert "progress" not in shown.options and shown.options == quiet.options
    np.testing.assert_array_equal(shown.fields["T"], quiet.fields["T"])
