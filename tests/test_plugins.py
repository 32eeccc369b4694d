"""Third-party methods through the entry-point group ``sphverify.methods``: the worked example
``examples/heatsph`` found, listed, run, swept, reported and verified on its three scenes; a
broken entry point warned about and left out; a malformed Solution refused with its reason."""

import json
import pickle
import subprocess
import sys
import textwrap

import pytest

from sphverify.cli import main
from sphverify.methods import get_method, method_names, solve
from sphverify.methods.plugins import MethodPluginWarning, reload_plugins
from sphverify.catalogue import expectation, make_scene
from sphverify.testing import assert_in_band
from tests.entry_points import EXAMPLE, Installed, forget


@pytest.fixture
def installed(tmp_path, monkeypatch):
    site = Installed(tmp_path / "site", monkeypatch)
    yield site
    monkeypatch.undo()  # sys.path as before, then the registry without these packages
    forget({"heatsph", "bad_methods"})
    reload_plugins()


@pytest.fixture
def heatsph(installed):
    installed.add("heatsph", {"heatsph": "heatsph.sphverify_method:METHOD"}, EXAMPLE)
    return installed


def test_the_example_joins_the_scenes_it_names(heatsph):
    assert "heatsph" in method_names()
    assert get_method("heatsph").package == "heatsph"
    for name in ("bar-steady", "slab-robin", "sphere-robin"):
        assert "heatsph" in make_scene(name).methods
    assert "heatsph" not in make_scene("slab-radiative").methods  # it did not name that one
    with pytest.raises(ValueError, match="'heatsph' does not apply to scene 'slab-radiative'"):
        solve(make_scene("slab-radiative"), "heatsph", 8)


@pytest.mark.parametrize("scene", ["bar-steady", "slab-robin", "sphere-robin"])
def test_the_example_is_verified_by_its_band(heatsph, scene):
    # the band and the resolutions are the ones the package declares for the scene
    assert expectation(make_scene(scene)).band("heatsph").order == 2.0
    assert_in_band(scene, "heatsph")


def test_cases_lists_the_example_in_a_fresh_interpreter(heatsph):
    result = subprocess.run([sys.executable, "-m", "sphverify.cli", "cases"], env=heatsph.env(),
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert "method 'heatsph' from package 'heatsph': bar-steady, slab-robin, sphere-robin" \
        in result.stdout
    bar = next(line for line in result.stdout.splitlines() if line.startswith("bar-steady"))
    assert "[sph, exact, heatsph]" in bar


def test_cases_json_names_the_package(heatsph, capsys):
    assert main(["cases", "--json"]) == 0
    scenes = {s["scene"]: s for s in json.loads(capsys.readouterr().out)}
    assert scenes["slab-robin"]["method_packages"] == {"heatsph": "heatsph"}
    assert scenes["slab-radiative"]["method_packages"] == {}


def test_report_refuses_an_unknown_method_in_one_line(heatsph, capsys, tmp_path):
    assert main(["report", "--methods", "heatsph", "nope", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sphverify: error: unknown method 'nope'; known methods: ")
    assert "heatsph" in err and err.count("\n") == 1


def test_run_and_sweep_use_the_example(heatsph, capsys, tmp_path):
    assert main(["run", "bar-steady", "--method", "heatsph", "--n", "20", "--json"]) == 0
    run = json.loads(capsys.readouterr().out)
    assert run["method"] == "heatsph" and run["options"] == {"h_factor": 1.2}
    assert main(["sweep", "slab-robin", "--method", "heatsph", "--n", "10", "20", "--json",
                 "--workers", "1", "--store", str(tmp_path / "s.sqlite")]) == 0
    swept = json.loads(capsys.readouterr().out)
    assert [r["n"] for r in swept["runs"]] == [10, 20]
    assert abs(swept["order"]["l2"] - 2.0) < 0.3  # the package's band for the slab


def test_bad_option_of_the_example_is_refused(heatsph, capsys):
    assert main(["run", "slab-robin", "--method", "heatsph", "--n", "10",
                 "--option", "steps=0"]) == 2
    assert "'steps' must be at least 1, got 0" in capsys.readouterr().err


def test_report_methods_runs_only_the_example(heatsph, tmp_path):
    from sphverify.report import write_report

    readme, _ = write_report(tmp_path / "report", quick=True, workers=1,
                             methods=["heatsph"])
    text = readme.read_text()
    # one case per scene: the bar's other cases are SPH option variants
    for title in ("Bar, uniform particles, smoothed source", "slab-robin", "sphere-robin"):
        assert text.count(f"### {title}\n") == 1
    assert text.count("Method `heatsph`") == 3 and "Method `skfem`" not in text
    assert text.count("**PASS") == 3 and "**FAIL" not in text and "| FAIL" not in text
    assert "The paper's claims" not in text  # those are claims on sphverify's SPH


_BAD = '''
import numpy as np
from sphverify.methods import Method
from sphverify.solution import Cost, Solution


def _answer(scene, n, method="wrong-field", field="T", weights=1.0):
    x = (np.arange(n) + 0.5) / n
    return Solution(scene=scene.name, method=method, resolution=n, params=dict(scene.params),
                    x=x, fields={field: np.ones(n)}, weights=np.full(n, weights),
                    t=scene.t_end, cost=Cost(0.0, 0, n))


WRONG_FIELD = Method("wrong-field", lambda s, n, o: _answer(s, n, field="u"),
                     scenes=("slab-robin",))
WRONG_NAME = Method("wrong-name", lambda s, n, o: _answer(s, n, method="other"),
                    scenes=("slab-robin",))
NOT_A_SOLUTION = Method("not-a-solution", lambda s, n, o: {"T": [1.0]}, scenes=("slab-robin",))
NEGATIVE_VOLUME = Method("negative-volume",
                         lambda s, n, o: _answer(s, n, method="negative-volume", weights=-1.0),
                         scenes=("slab-robin",))
UNKNOWN_SCENE = Method("unknown-scene", lambda s, n, o: None, scenes=("no-such-scene",))
NOT_A_METHOD = 42
'''


@pytest.fixture
def bad(installed, tmp_path):
    source = tmp_path / "src"
    source.mkdir()
    (source / "bad_methods.py").write_text(textwrap.dedent(_BAD))
    targets = {name: f"bad_methods:{attr}" for name, attr in [
        ("wrong-field", "WRONG_FIELD"), ("wrong-name", "WRONG_NAME"),
        ("not-a-solution", "NOT_A_SOLUTION"), ("negative-volume", "NEGATIVE_VOLUME")]}
    with pytest.warns(MethodPluginWarning):  # bad-methods' unknown-scene and the broken ones
        installed.add("bad-methods", {**targets, "unknown-scene": "bad_methods:UNKNOWN_SCENE",
                                      "not-a-method": "bad_methods:NOT_A_METHOD"}, source)
        installed.add("broken-pkg", {"broken": "no_such_module_anywhere:METHOD"})
    return installed


@pytest.mark.parametrize("method, problem", [
    ("wrong-field", "no field 'T' (the scene's measured field); fields: ['u']"),
    ("wrong-name", "it says scene 'slab-robin', method 'other'; expected 'slab-robin', "
                   "'wrong-name'"),
    ("not-a-solution", "got dict, not a sphverify.solution.Solution"),
    ("negative-volume", "weights (the volume of each point) must be positive, min -1"),
])
def test_a_malformed_solution_is_refused_naming_method_and_fault(bad, method, problem):
    with pytest.raises(ValueError) as err:
        solve(make_scene("slab-robin"), method, 8)
    assert str(err.value) == (f"method {method!r} (from package bad-methods) returned a "
                              f"malformed Solution for scene 'slab-robin' at resolution 8: "
                              f"{problem}")


def test_a_failing_entry_point_warns_naming_package_and_error(installed):
    with pytest.warns(MethodPluginWarning) as caught:
        installed.add("broken-pkg", {"broken": "no_such_module_anywhere:METHOD"})
    (warning,) = caught
    assert str(warning.message) == (
        "sphverify: method 'broken' from package 'broken-pkg' is not registered: "
        "ModuleNotFoundError: No module named 'no_such_module_anywhere'")
    assert "broken" not in method_names()
    assert solve(make_scene("slab-robin"), "exact", 4).resolution == 4  # the others still work


def test_entry_points_that_are_no_method_or_name_no_scene_are_left_out(bad):
    with pytest.warns(MethodPluginWarning) as caught:
        reload_plugins()
    messages = sorted(str(w.message) for w in caught)
    assert any("'not-a-method' from package 'bad-methods'" in m
               and "bad_methods:NOT_A_METHOD is a int, not a sphverify.methods.Method" in m
               for m in messages)
    assert any("'unknown-scene'" in m and "unknown scenes ['no-such-scene']" in m
               for m in messages)
    assert {"wrong-field", "wrong-name"} <= set(method_names())
    assert not {"not-a-method", "unknown-scene", "broken"} & set(method_names())


_SHAPES = '''
from sphverify.methods import Method
from sphverify.expected import Band

SLAB = ("slab-robin",)
BARE_STRING = Method("bare-string", print, scenes="slab-robin")
NOT_NAMES = Method("not-names", print, scenes=("slab-robin", 3))
NOT_A_BAND = Method("not-a-band", print, scenes=SLAB, bands={"slab-robin": 2.0})
NOT_A_PAIR = Method("not-a-pair", print, scenes=SLAB, resolutions={"slab-robin": ((10, 20),)})
EMPTY = Method("empty", print, scenes=SLAB, resolutions={"slab-robin": ((10, 20), ())})
TOO_SMALL = Method("too-small", print, scenes=SLAB, resolutions={"slab-robin": ((1, 2),) * 2})
NOT_INTEGERS = Method("not-integers", print, scenes=SLAB,
                      resolutions={"slab-robin": ((10.0, 20.0),) * 2})
WELL_FORMED = Method("well-formed", print, scenes=SLAB, bands={"slab-robin": Band(2.0)},
                     resolutions={"slab-robin": ((10, 20),) * 2})
'''


@pytest.fixture
def shapes(installed, tmp_path):
    source = tmp_path / "src"
    source.mkdir()
    (source / "bad_shapes.py").write_text(textwrap.dedent(_SHAPES))
    yield installed, source
    forget({"bad_shapes"})


@pytest.mark.parametrize("method, problem", [
    ("bare-string", "Method.scenes must be a tuple or list of scene names, got the string "
                    "'slab-robin'"),
    ("not-names", "Method.scenes must be a tuple or list of scene names, got ('slab-robin', 3)"),
    ("not-a-band", "Method.bands['slab-robin'] must be a sphverify.expected.Band or a callable of "
                   "the options, got 2.0"),
    ("not-a-pair", "Method.resolutions['slab-robin'] must be a pair (full, quick) of non-empty "
                   "tuples of integers >= 2, got ((10, 20),)"),
    ("empty", "got ((10, 20), ())"),
    ("too-small", "got ((1, 2), (1, 2))"),
    ("not-integers", "got ((10.0, 20.0), (10.0, 20.0))"),
])
def test_a_malformed_method_contract_warns_and_is_left_out(shapes, method, problem):
    installed, source = shapes
    attr = method.upper().replace("-", "_")
    with pytest.warns(MethodPluginWarning) as caught:
        installed.add("bad-shapes", {method: f"bad_shapes:{attr}",
                                     "well-formed": "bad_shapes:WELL_FORMED"}, source)
    (warning,) = caught  # the well-formed one of the same package registers
    message = str(warning.message)
    assert message.startswith(f"sphverify: method {method!r} from package 'bad-shapes' is not "
                              "registered: Method.") and message.endswith(problem)
    assert method not in method_names() and "well-formed" in method_names()


def test_a_method_is_hashable_and_its_tables_read_only():
    from sphverify.methods import Method
    from sphverify.expected import Band

    bands = {"slab-robin": Band(2.0)}
    method = Method("frozen", print, scenes=["slab-robin"], bands=bands,
                    resolutions={"slab-robin": ((10, 20),) * 2})
    assert hash(method) == hash(Method("frozen", print, scenes=("slab-robin",)))
    assert method.scenes == ("slab-robin",)
    with pytest.raises(TypeError):
        method.bands["slab-robin"] = Band(1.0)
    bands["slab-robin"] = Band(1.0)  # the caller's dict was copied
    assert method.bands["slab-robin"].order == 2.0
    assert pickle.loads(pickle.dumps(method)) == method  # e.g. to a worker process
