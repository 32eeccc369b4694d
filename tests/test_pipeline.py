"""Scenes, the store, sweeps and the command line, end to end."""

import dataclasses
import json
import math
import subprocess
import sys

import pytest

from sphverify.cli import main
from sphverify.methods import METHODS, Method, method_names, resolve_options, solve
from sphverify.catalogue import load_scene, make_scene, scene_names
from sphverify.store import ResultStore
from sphverify.sweep import sweep


def test_every_scene_builds_with_its_defaults():
    names = scene_names()
    assert "bar-steady" in names
    for name in names:
        scene = make_scene(name)
        assert scene.methods and all(m in method_names() for m in scene.methods)


def test_toml_scene(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text('scene = "sphere-robin"\n[params]\nH = 4\nt_end = 0.05\n')
    scene = load_scene(path)
    assert scene.params["H"] == 4.0 and scene.params["t_end"] == 0.05


@pytest.mark.parametrize("overrides,message", [
    ({"nope": 1}, "no parameter 'nope'"),
    ({"S": "big"}, "expects float"),
    ({"S": math.nan}, "finite"),
])
def test_bad_overrides_are_named(overrides, message):
    with pytest.raises(ValueError, match=message):
        make_scene("bar-steady", overrides)


@pytest.mark.parametrize("options,message", [
    ({"nope": 1}, "no option 'nope'"),
    ({"h_factor": "wide"}, "expects float"),
    ({"seed": 1.5}, "expects int"),
])
def test_bad_options_are_named(options, message):
    with pytest.raises(ValueError, match=message):
        resolve_options(make_scene("bar-steady"), "sph", options)


def test_scene_parameters_and_method_options_stay_apart():
    # a scene states physics; SPH options are the method's and absent from every scene
    for name in scene_names():
        assert not {"kernel", "h_factor", "integrator"} & set(make_scene(name).params), name


def test_unknown_names():
    with pytest.raises(ValueError, match="unknown scene 'bar'"):
        make_scene("bar")
    with pytest.raises(ValueError, match="unknown method 'fdm'"):
        solve(make_scene("bar-steady"), "fdm", 10)


def test_sweep_stores_and_reuses(tmp_path, monkeypatch):
    store = ResultStore(tmp_path / "runs.sqlite")
    first = sweep("bar-steady", "sph", [25, 50], store=store, progress=False)
    assert store.count() == 2
    frac = sweep("bar-steady", "sph", [25], options={"placement": "frac"}, store=store,
                 progress=False)
    assert store.count() == 3  # other options, another run
    assert frac.runs[0]["options"]["placement"] == "frac"

    def refuse(*args):
        raise AssertionError("a stored run was recomputed")

    monkeypatch.setitem(METHODS, "sph", dataclasses.replace(METHODS["sph"], solve=refuse))
    again = sweep("bar-steady", "sph", [25, 50], store=store, progress=False)
    assert [r["errors"] for r in again.runs] == [r["errors"] for r in first.runs]


def test_cli_run_json(capsys):
    assert main(["run", "bar-steady", "--method", "sph", "--n", "50", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["scene"] == "bar-steady" and out["n"] == 50
    assert set(out["errors"]) == {"l1", "l2", "linf"}
    assert out["params"] == {"S": 1.0}
    assert out["options"]["placement"] == "uniform" and out["options"]["integrator"] == "steady"
    assert len(out["profile"]["x"]) == len(out["profile"]["T"]) == 50
    assert out["wall_s"] > 0


def test_cli_sweep_json(capsys):
    assert main(["sweep", "bar-steady", "--n", "25", "50", "100", "--no-store", "--json",
                 "--workers", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["runs"]) == 3
    assert abs(out["order"]["l2"] - 2.0) < 0.2  # uniform particles, smoothed source


@pytest.mark.parametrize("args,message", [
    (["run", "nosuch", "--n", "10"], "unknown scene 'nosuch'"),
    (["run", "bar-steady", "--n", "10", "--set", "S=abc"], "expects float"),
    (["run", "bar-steady", "--n", "10", "--option", "h_factor=abc"], "expects float"),
    (["run", "bar-steady", "--n", "10", "--option", "kernel=quartic"], "kernel"),
    (["run", "bar-steady", "--n", "10", "--set", "kernel=cubic"], "no parameter 'kernel'"),
    (["run", "bar-steady", "--n", "10", "--set", "oops"], "key=value"),
    (["run", "bar-steady", "--n", "1"], "resolution"),
    (["run", "bar-steady", "--method", "fipy", "--n", "10"], "does not apply"),
    # refused before any allocation, with the particles and bytes it would need
    (["run", "sphere-robin", "--n", "1000"], "4.19e+09 particles"),
    (["run", "surface-luminosity-ball", "--n", "1000"], "GiB"),
])
def test_cli_bad_input_is_one_line(capsys, args, message):
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err


def test_console_script_exits_non_zero_without_traceback():
    result = subprocess.run([sys.executable, "-m", "sphverify.cli", "run", "bar-steady",
                             "--n", "10", "--option", "kernel=quartic"],
                            capture_output=True, text=True)
    assert result.returncode == 2
    assert "kernel" in result.stderr and "Traceback" not in result.stderr
