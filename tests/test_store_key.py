"""The store key holds everything that shapes a result: a change of the package's code, of a
plugin method's code, of the pinned reference file a run reads, of the reference a run is
measured against (a preview's quick one or a full sweep's), or of a numerical library's version
makes the rerun recompute (``"reused": false``); the same inputs reuse the stored row."""

import json
import textwrap

import pytest

import sphverify.pinned
import sphverify.store
import sphverify.sweep
from sphverify.catalogue import make_scene
from sphverify.cli import main
from sphverify.methods.plugins import plugin_source_files, reload_plugins
from sphverify.store import ResultStore, run_inputs, software_versions
from sphverify.sweep import SharedReference, planned_reference, reference_for, start_sweep
from tests.entry_points import Installed, forget


def sweep_json(capsys, store, *argv) -> dict:
    assert main(["sweep", *argv, "--json", "--workers", "1", "--store", str(store)]) == 0
    return json.loads(capsys.readouterr().out)


def reused(result: dict) -> list[bool]:
    return [run["reused"] for run in result["runs"]]


EXACT = ("slab-robin", "--method", "exact", "--n", "8", "16")  # a closed form: fast


def test_the_same_inputs_reuse_the_stored_rows(capsys, tmp_path):
    store = tmp_path / "s.sqlite"
    assert reused(sweep_json(capsys, store, *EXACT)) == [False, False]
    assert reused(sweep_json(capsys, store, *EXACT)) == [True, True]


@pytest.mark.parametrize("library", ["numpy", "scipy", "fipy", "scikit-fem", "numba", "python"])
def test_a_library_version_change_recomputes(library, capsys, tmp_path, monkeypatch):
    store = tmp_path / "s.sqlite"
    sweep_json(capsys, store, *EXACT)
    other = {**software_versions(), library: "0.0.0-other"}
    monkeypatch.setattr(sphverify.store, "software_versions", lambda: other)
    assert reused(sweep_json(capsys, store, *EXACT)) == [False, False]
    assert reused(sweep_json(capsys, store, *EXACT)) == [True, True]  # stored under the new key


def test_a_code_change_recomputes(capsys, tmp_path, monkeypatch):
    store = tmp_path / "s.sqlite"
    sweep_json(capsys, store, *EXACT)
    monkeypatch.setattr(sphverify.store, "code_fingerprint", lambda: "0123456789abcdef")
    assert reused(sweep_json(capsys, store, *EXACT)) == [False, False]


def test_a_changed_pinned_reference_recomputes(capsys, tmp_path, monkeypatch):
    # the reproduction: with the pinned slab-radiative T scaled by 1.01 the fipy run
    # at n = 8 reused the stored row (L2 4.40e-4); measured afresh it is 9.60e-3
    store = tmp_path / "s.sqlite"
    original = sphverify.pinned.pinned_path("slab-radiative")
    data = json.loads(original.read_text())
    copy = tmp_path / "pinned-slab-radiative.json"
    copy.write_text(original.read_text())
    monkeypatch.setattr(sphverify.pinned, "pinned_path",
                        lambda name: copy if name == "slab-radiative" else original)
    argv = ("slab-radiative", "--method", "fipy", "--n", "8")
    first = sweep_json(capsys, store, *argv)
    assert reused(first) == [False]
    assert first["runs"][0]["reference"]["source"] == "pinned"
    data["profile"]["T"] = [1.01 * T for T in data["profile"]["T"]]
    copy.write_text(json.dumps(data))
    second = sweep_json(capsys, store, *argv)
    assert reused(second) == [False]
    l2_before, l2_after = first["runs"][0]["errors"]["l2"], second["runs"][0]["errors"]["l2"]
    # a 1 % shift of the reference dominates the run's own 4.4e-4 error: the new row measures
    # the new reference (the values of the issue, to the 2 digits it gives)
    assert l2_before == pytest.approx(4.40e-4, rel=0.01)
    assert l2_after == pytest.approx(9.60e-3, rel=0.01)


def test_only_the_scenes_own_reference_file_enters_its_key():
    # a scene with a closed form reads no pinned file; one with a reference reads its own
    assert run_inputs("slab-robin", "exact")["reference_file"] == "none"
    radiative = run_inputs("slab-radiative", "fipy")["reference_file"]
    assert radiative not in ("none", run_inputs("sphere-radiative", "fipy")["reference_file"])


_ADAPTER = '''
import numpy as np
from sphverify.methods import Method
from sphverify.solution import Cost, Solution
from keyed_method import helper


def _solve(scene, n, options):
    x = (np.arange(n) + 0.5) / n * scene.params["L"]
    T = scene.exact(x, scene.t_end) + helper.OFFSET
    return Solution(scene=scene.name, method="keyed", resolution=n, params=dict(scene.params),
                    x=x, fields={"T": T}, weights=np.full(n, 1.0 / n), t=scene.t_end,
                    cost=Cost(0.0, 0, n))


METHOD = Method("keyed", _solve, scenes=("slab-robin",))
'''


@pytest.fixture
def keyed(tmp_path, monkeypatch):
    source = tmp_path / "src"
    package = source / "keyed_method"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "adapter.py").write_text(textwrap.dedent(_ADAPTER))
    (package / "helper.py").write_text("OFFSET = 0.0\n")
    site = Installed(tmp_path / "site", monkeypatch)
    site.add("keyed-method", {"keyed": "keyed_method.adapter:METHOD"}, source)
    yield package
    monkeypatch.undo()
    forget({"keyed_method"})
    reload_plugins()


def test_a_plugin_code_change_recomputes(keyed, capsys, tmp_path):
    store = tmp_path / "s.sqlite"
    argv = ("slab-robin", "--method", "keyed", "--n", "8")
    assert {p.name for p in plugin_source_files("keyed")} == {"__init__.py", "adapter.py",
                                                              "helper.py"}
    first = sweep_json(capsys, store, *argv)
    assert reused(first) == [False] and reused(sweep_json(capsys, store, *argv)) == [True]
    # a change in a module the entry point does not name, but its solver imports
    (keyed / "helper.py").write_text("OFFSET = 0.01\n")
    forget({"keyed_method"})
    reload_plugins()
    second = sweep_json(capsys, store, *argv)
    assert reused(second) == [False]
    # the new code's result, not the stored one: the offset is a visible error
    assert second["runs"][0]["errors"]["linf"] > 10 * first["runs"][0]["errors"]["linf"]


# -- the reference a run is measured against ---------------------------------------------------

#: slab-radiative at parameters no pinned file holds: its reference is computed, at 128 for a
#: quick preview and 256 for a full sweep (``planned_reference``); t_end cut to keep runs short
UNPINNED = {"T_ext": 0.2, "t_end": 0.05}
UNPINNED_ARGV = ("slab-radiative", "--method", "skfem", "--n", "4", "8",
                 "--set", "T_ext=0.2", "--set", "t_end=0.05")


def small_references(monkeypatch):
    """The computed references at 8 (quick) and 16 (full) in place of 128 and 256: another
    resolution each, as there, at a fraction of the cost."""
    monkeypatch.setattr(sphverify.sweep, "reference_resolution",
                        lambda scene, quick=False: 8 if quick else 16)


def report_sweep(store, name, overrides, quick, method="skfem", resolutions=(4, 8)) -> dict:
    """A sweep as a report section submits it: against the scene's SharedReference, a
    preview's quick one or the full report's."""
    reference = SharedReference(None, name, overrides, quick)
    return start_sweep(name, method, resolutions, overrides, store=ResultStore(store),
                       reference=reference).result().as_json()


def full_command(capsys, store) -> dict:
    """The reproduce command, ``sphverify sweep``: against the full sweep's reference."""
    return sweep_json(capsys, store, *UNPINNED_ARGV)


def test_a_computed_quick_reference_is_planned_coarser_than_the_full_one():
    # the case the key must tell apart, at the resolutions the report uses
    scene = make_scene("slab-radiative", UNPINNED)
    quick, full = planned_reference(scene, quick=True), planned_reference(scene)
    assert quick["source"] == full["source"] == "computed"
    assert quick["n"] < full["n"]


def test_a_preview_against_a_computed_quick_reference_is_not_served_to_a_full_sweep(
        capsys, tmp_path, monkeypatch):
    small_references(monkeypatch)
    store = tmp_path / "s.sqlite"
    preview = report_sweep(store, "slab-radiative", UNPINNED, quick=True)
    assert reused(preview) == [False, False]
    assert {run["reference"]["n"] for run in preview["runs"]} == {8}
    assert reused(report_sweep(store, "slab-radiative", UNPINNED, quick=True)) == [True, True]
    # the same scene, parameters, method and resolutions, against the full reference: the
    # reproduce command and the full report compute their own runs, and share them
    command = full_command(capsys, store)
    assert reused(command) == [False, False]
    assert {run["reference"]["n"] for run in command["runs"]} == {16}
    assert reused(report_sweep(store, "slab-radiative", UNPINNED, quick=False)) == [True, True]
    assert reused(full_command(capsys, store)) == [True, True]


def test_a_full_sweep_is_not_served_to_a_preview_against_a_computed_quick_reference(
        capsys, tmp_path, monkeypatch):
    small_references(monkeypatch)
    store = tmp_path / "s.sqlite"
    assert reused(full_command(capsys, store)) == [False, False]
    preview = report_sweep(store, "slab-radiative", UNPINNED, quick=True)
    assert reused(preview) == [False, False]
    assert {run["reference"]["n"] for run in preview["runs"]} == {8}
    assert reused(report_sweep(store, "slab-radiative", UNPINNED, quick=True)) == [True, True]


def test_a_reference_solution_passed_in_keys_its_runs_by_itself(tmp_path, monkeypatch):
    # a reference run given to the sweep is what its runs are measured against: the same run
    # as a preview's SharedReference computes shares its rows, the full sweep's does not
    small_references(monkeypatch)
    store = tmp_path / "s.sqlite"
    scene = make_scene("slab-radiative", UNPINNED)
    given = start_sweep("slab-radiative", "skfem", [4], UNPINNED, store=ResultStore(store),
                        reference=reference_for(scene, quick=True)).result().as_json()
    assert reused(given) == [False] and given["runs"][0]["reference"]["n"] == 8
    assert reused(report_sweep(store, "slab-radiative", UNPINNED, True, resolutions=[4])) == [True]
    assert reused(report_sweep(store, "slab-radiative", UNPINNED, False, resolutions=[4])) == \
        [False]


@pytest.mark.parametrize("name", ["slab-radiative", "sphere-radiative", "sphere-kramers"])
def test_a_pinned_reference_serving_quick_and_full_shares_their_runs(name, tmp_path):
    # the pinned file (512 elements) is finer than both reference resolutions: a preview and a
    # full sweep are measured against the same file, so one's rows serve the other
    scene = make_scene(name)
    quick, full = planned_reference(scene, quick=True), planned_reference(scene)
    assert quick == full and full["source"] == "pinned"
    store = tmp_path / "s.sqlite"
    preview = report_sweep(store, name, {}, quick=True)
    assert reused(preview) == [False, False]
    assert all(run["reference"] == full for run in preview["runs"])
    assert reused(report_sweep(store, name, {}, quick=False)) == [True, True]
