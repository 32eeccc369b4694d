"""Bad stores, non-finite numbers and command-line shapes met at the door: each ends in one
line naming what to change and exit 2 (a store before any run is computed), a non-finite
number is JSON null with its reason beside it, and norms do not overflow."""

import json
import math
import os
import sqlite3
import subprocess
import sys

import numpy as np
import pytest

import sphverify.sweep
from sphverify.cli import main
from sphverify.store import ResultStore, StoreError, jsonable

EXACT = ["sweep", "slab-robin", "--method", "exact", "--workers", "1", "--n", "8", "16"]


def strict(text: str):
    """JSON that must hold no NaN or Infinity (Python's json reads them unless told not to)."""
    def refuse(name):
        raise AssertionError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("sphverify: error: ") and err.count("\n") == 1, err
    return err


@pytest.fixture
def no_runs(monkeypatch):
    """Fail the test if a run is computed."""
    def refuse(*args, **kwargs):
        raise AssertionError("a run was computed before the store was checked")
    monkeypatch.setattr(sphverify.sweep, "_solve_job", refuse)
    monkeypatch.setattr(sphverify.sweep, "solve", refuse)


# -- stores -----------------------------------------------------------------------------------

def test_a_corrupt_store_is_refused_before_computing_and_left_untouched(tmp_path, capsys,
                                                                        no_runs):
    path = tmp_path / "s.sqlite"
    content = b"this is no sqlite file\n" * 200
    path.write_bytes(content)
    assert main(EXACT + ["--store", str(path)]) == 2
    err = one_line_error(capsys)
    assert str(path) in err and "not a sphverify results store" in err and "--store" in err
    assert path.read_bytes() == content


def test_a_directory_as_store_is_refused(tmp_path, capsys, no_runs):
    assert main(EXACT + ["--store", str(tmp_path)]) == 2
    err = one_line_error(capsys)
    assert f"store {tmp_path} is a directory" in err
    assert list(tmp_path.iterdir()) == []  # nothing created inside it


def _readonly_connect(self):
    return sqlite3.connect(f"file:{self.path}?mode=ro", uri=True, timeout=60)


def test_a_readonly_store_is_refused_before_computing(tmp_path, capsys, monkeypatch):
    path = tmp_path / "s.sqlite"
    assert main(EXACT + ["--store", str(path), "--json"]) == 0  # a valid store with two rows
    capsys.readouterr()
    # SQLite's own read-only mode: what a read-only file gives a user who is not root (the
    # tests may run as root, whom file permissions do not stop)
    monkeypatch.setattr(ResultStore, "_connect", _readonly_connect)
    calls = []
    monkeypatch.setattr(sphverify.sweep, "_solve_job", lambda job: calls.append(job))
    # n = 32 is not stored: it would be computed, then lost on the write
    assert main(EXACT + ["--n", "8", "16", "32", "--store", str(path)]) == 2
    err = one_line_error(capsys)
    assert f"store {path} is read-only" in err and "writable" in err
    assert calls == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes read-only files")
def test_a_readonly_file_is_refused_before_computing(tmp_path, capsys, no_runs):
    path = tmp_path / "s.sqlite"
    ResultStore(path)
    path.chmod(0o444)
    assert main(EXACT + ["--store", str(path)]) == 2
    assert "read-only" in one_line_error(capsys)


def test_a_bad_json_row_names_the_store(tmp_path, capsys):
    path = tmp_path / "s.sqlite"
    assert main(EXACT + ["--store", str(path), "--json"]) == 0
    capsys.readouterr()
    with sqlite3.connect(path) as db:
        db.execute("UPDATE run_records SET record = '{not json' WHERE resolution = 16")
    assert main(EXACT + ["--store", str(path)]) == 2
    err = one_line_error(capsys)
    assert f"store {path}" in err and "not valid JSON" in err and "delete that row" in err


# -- non-finite numbers -----------------------------------------------------------------------

def test_jsonable_makes_non_finite_numbers_null_with_their_reason():
    record = {"errors": {"l1": 0.5, "l2": math.nan, "linf": math.inf},
              "profile": {"T": np.array([1.0, -np.inf, 2.0])}, "t": np.float64(1.0)}
    clean = jsonable(record)
    assert clean["errors"] == {"l1": 0.5, "l2": None, "linf": None}
    assert clean["profile"]["T"] == [1.0, None, 2.0]
    assert clean["nonfinite"] == {"errors.l2": "nan", "errors.linf": "inf",
                                  "profile.T": "1 of 3 entries non-finite (-inf)"}
    strict(json.dumps(clean, allow_nan=False))
    assert "nonfinite" not in jsonable({"errors": {"l2": 1.0}})  # no note when all are finite


def test_a_stored_nan_survives_a_rerun(tmp_path, capsys, monkeypatch):
    # the issue's failure: a stored L2 of NaN made every rerun exit 2 ("Unknown format code
    # 'e' for object of type 'str'")
    real = sphverify.sweep.errors_against

    def nan_l2(*args, **kwargs):
        return {**real(*args, **kwargs), "l2": math.nan}

    monkeypatch.setattr(sphverify.sweep, "errors_against", nan_l2)
    path = tmp_path / "s.sqlite"
    for reused in (False, True):
        assert main(EXACT + ["--store", str(path)]) == 0
        table = capsys.readouterr().out.splitlines()
        assert table[1].split()[2] == "nan" and table[2].split()[2] == "nan"  # the L2 column
        assert main(EXACT + ["--store", str(path), "--json"]) == 0
        result = strict(capsys.readouterr().out)
        for run in result["runs"]:
            assert run["reused"] is True  # stored by the table's sweep above
            assert run["errors"]["l2"] is None and run["nonfinite"] == {"errors.l2": "nan"}
            assert isinstance(run["errors"]["l1"], float)
        # no order through a NaN error (nor through the exact method's zero errors in L1
        # and Linf): null, named in the sweep's note
        assert result["order"] == {"l1": None, "l2": None, "linf": None}
        assert result["nonfinite"] == {f"{key}.{norm}": "nan" for key in ("order", "order_stderr")
                                       for norm in ("l1", "l2", "linf")}
    with sqlite3.connect(path) as db:
        for (text,) in db.execute("SELECT record FROM run_records"):
            strict(text)


# -- a huge source ------------------------------------------------------------------------

def test_a_huge_source_gives_finite_errors_and_a_rerun_that_reads_them(tmp_path, capsys):
    # the reproduction: S = 1e300 made L2 overflow to NaN, stored as "nan", and the
    # second sweep exited 2. The bar is linear in S: its relative errors are those at S = 1.
    path = tmp_path / "s.sqlite"
    bar = ["sweep", "bar-steady", "--method", "sph", "--workers", "1", "--n", "25", "50",
           "--json"]
    runs = {}
    for reused, source in ((False, "1e300"), (True, "1e300"), (False, "1")):
        assert main(bar + ["--set", f"S={source}", "--store", str(path)]) == 0
        result = strict(capsys.readouterr().out)
        assert [run["reused"] for run in result["runs"]] == [reused, reused]
        runs[source] = result["runs"]
    for huge, plain in zip(runs["1e300"], runs["1"]):
        for norm in ("l1", "l2", "linf"):
            # the same solve scaled by 1e300: the same relative error to rounding of the
            # solver's arithmetic (a linear solve's relative rounding, far below 1e-9)
            assert huge["errors"][norm] == pytest.approx(plain["errors"][norm], rel=1e-9)


# -- command-line shapes ----------------------------------------------------------------------

@pytest.mark.parametrize("value", ["0", "-1", "two"])
@pytest.mark.parametrize("command", [EXACT, ["report", "--quick"]])
def test_workers_below_one_are_refused(command, value, capsys, tmp_path, no_runs):
    with pytest.raises(SystemExit) as stop:
        main(command + ["--workers", value, "--store", str(tmp_path / "s.sqlite")])
    assert stop.value.code == 2
    err = one_line_error(capsys)
    assert "argument --workers" in err
    assert (f"got {value!r}" if value == "two" else f"at least 1 (1 runs in this process), "
            f"got {value}") in err


@pytest.mark.parametrize("text, problem", [
    ('scene = "slab-robin"\nparams = 5\n', "the key 'params' must be a table"),
    ('scene = ["slab-robin"]\n', "the key 'scene' must be one scene name"),
    ('scene = "slab-robin"\n[params]\nL = [1, 2]\n', "parameter 'L' in [params]"),
])
def test_toml_shapes_are_refused_naming_key_and_file(text, problem, capsys, tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(text)
    assert main(["run", str(path), "--method", "exact", "--n", "8"]) == 2
    err = one_line_error(capsys)
    assert problem in err and str(path) in err


def test_json_into_a_closed_pipe_exits_quietly():
    # `sphverify run ... --json | head -c 100`: the reader has gone before the writer writes
    read, write = os.pipe()
    os.close(read)
    try:
        result = subprocess.run([sys.executable, "-m", "sphverify.cli", "run", "slab-robin",
                                 "--method", "exact", "--n", "8", "--json"], stdout=write,
                                stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write)
    assert result.stderr == ""  # no "Broken pipe", no "Exception ignored" at exit
    assert result.returncode == 141  # 128 + SIGPIPE: what a shell reports for such a writer


# -- a reference computed on the fly ----------------------------------------------------------

def test_a_computed_reference_is_announced_and_recorded(capsys, monkeypatch):
    # the full cost (skfem-p2 at n = 256, about a minute) is cut to n = 16: the announcement
    # and the record are the same
    monkeypatch.setattr(sphverify.sweep, "reference_resolution", lambda scene, quick=False: 16)
    assert main(["run", "slab-radiative", "--method", "skfem", "--n", "8", "--set",
                 "t_end=0.05", "--json"]) == 0
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert len(lines) == 2
    assert lines[0] == ("sphverify: no pinned reference for slab-radiative at these "
                        "parameters: computing skfem-p2 at n=16 (a fine run: expect tens of "
                        "seconds or more)")
    assert lines[1].startswith("sphverify: reference skfem-p2 n=16 computed in ")
    record = strict(out)
    assert record["reference"]["source"] == "computed"
    assert record["reference"]["method"] == "skfem-p2" and record["reference"]["n"] == 16
    assert lines[1].endswith(f"{record['reference']['wall_s']:.1f} s")


def test_a_sweep_announces_a_reference_computed_beside_it(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(sphverify.sweep, "reference_resolution", lambda scene, quick=False: 16)
    assert main(["sweep", "slab-radiative", "--method", "skfem", "--n", "8", "16", "--set",
                 "t_end=0.05", "--store", str(tmp_path / "s.sqlite"), "--json"]) == 0
    out, err = capsys.readouterr()
    assert ("sphverify: no pinned reference for slab-radiative at these parameters: "
            "computing skfem-p2 at n=16 beside the sweep") in err
    assert all(run["reference"]["source"] == "computed" for run in strict(out)["runs"])
    # the pinned file serves the scene's own parameters: nothing to announce
    assert main(["sweep", "slab-radiative", "--method", "skfem", "--n", "8", "16", "--store",
                 str(tmp_path / "s.sqlite"), "--json"]) == 0
    assert "no pinned reference" not in capsys.readouterr().err


def test_a_pinned_reference_is_recorded_and_not_announced(capsys):
    assert main(["run", "slab-radiative", "--method", "skfem", "--n", "8", "--json"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert strict(out)["reference"] == {"source": "pinned", "file": "pinned-slab-radiative.json",
                                        "method": "skfem-p2", "n": 512}
