"""Property-based tests of the command line: scenes x methods x ``--set`` parameters x
``--option`` options, drawn inside and outside their ranges.

Every outcome of ``sphverify run`` (and of ``sphverify sweep --no-store``) is one of two:

- exit 0, and the printed JSON (``--json``) is strict JSON whose numbers are all finite; a
  ``null`` where a number belongs is allowed only when the record's ``"nonfinite"`` note names
  that field (it says why);
- exit 2, with exactly one line ``sphverify: error: ...`` on stderr (after any announcement
  lines ``sphverify: ...``; a warning line is not allowed), and nothing on stdout.

Never a traceback (exit 1, an uncaught exception) and never a hang: each example runs under a
hard timer as well as hypothesis' deadline.

The runs are kept cheap: small resolutions, and only the (scene, method) pairs whose single run
takes about a second at n <= 20 (:data:`CHEAP`) are drawn with inputs that may be valid. The other
pairs (the fipy methods, the P2 and grid references of the spheres and Zel'dovich waves, the
radiative star's shooting, the sph-star relaxation) are drawn only with at least one input that is
certainly invalid, and must refuse it before any work (:data:`REFUSAL_SECONDS`). A scene measured
against a pinned reference (:data:`PINNED`) is run at its default parameters only: other
parameters compute a fine reference on the fly, which is not cheap.

The default suite runs the ``cli-quick`` hypothesis profile (tests/conftest.py); ``--runslow``
adds the ``cli-slow`` one (2000 examples, a few minutes). Both are derandomized, so a failure reproduces.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphverify.cli import main
from sphverify.methods import get_method, option_table
from sphverify.scene import SCENES
from sphverify.catalogue import make_scene, scene_names

#: seconds after which an example is stopped and counted a hang (hypothesis' deadline is 60 s)
HANG_SECONDS = 90.0
#: a cheap pair stays cheap up to this many time steps (a grid step costs about 3 ms at the
#: resolutions drawn); a valid step count above it is tested on refusals only, like a costly
#: pair, since its cost and not its validity would decide the outcome
CHEAP_STEPS = 5000
#: an input refused "up front" must be refused within this (the machine may be loaded)
REFUSAL_SECONDS = 20.0

#: (scene, method) -> the largest resolution drawn where a valid run is cheap (about a second)
CHEAP = {
    ("bar-steady", "sph"): 20, ("bar-steady", "exact"): 20,
    ("lane-emden", "ode"): 12,
    ("lumped-cooling", "exact"): 20,
    ("slab-robin", "exact"): 20, ("slab-robin", "sph"): 20, ("slab-robin", "skfem"): 20,
    ("slab-robin", "skfem-p2"): 8,
    ("slab-radiative", "sph"): 20, ("slab-radiative", "skfem"): 16,
    ("sphere-robin", "exact"): 20, ("sphere-robin", "sph"): 8, ("sphere-robin", "skfem"): 16,
    ("sphere-radiative", "sph"): 8, ("sphere-radiative", "skfem"): 8,
    ("sphere-kramers", "sph"): 8,
    ("surface-contact", "sph"): 8,
    ("surface-flux-slab", "sph"): 20,
    ("surface-luminosity-ball", "sph"): 10,
    ("zeldovich-planar", "exact"): 20, ("zeldovich-spherical", "exact"): 20,
}
#: scenes measured against a pinned reference file: valid only at their defaults (cheaply)
PINNED = ("slab-radiative", "sphere-radiative", "sphere-kramers")

SCENE_NAMES = scene_names()
BAD_SCENES = ["no-such-scene", "Slab-Robin", "slab_robin", " ", "missing-file.toml"]
BAD_METHODS = ["no-such-method", "SPH", "fipy2", ""]
ALL_METHODS = sorted({m for name in SCENE_NAMES for m in make_scene(name).methods})
BAD_FLOAT_TEXT = ["abc", "", "1,5", "0x", "nan", "inf", "-inf", "1e400"]


def _fmt(value) -> str:
    return value if isinstance(value, str) else repr(value)


# -- values ----------------------------------------------------------------------------------

def _number_value(default, low=None, high=None, low_open=False, high_open=False):
    """``(text, certainly_invalid)`` strategies for a number option or parameter: valid
    perturbations of the default, the ends of its range and beyond, and the extremes."""
    is_int = isinstance(default, int)
    candidates = []
    if is_int:
        top = high if high is not None else max(4, 4 * default)
        bottom = low if low is not None else min(-4, -4 * abs(default))
        candidates += [st.integers(bottom, top).map(lambda v: (str(v), False))] * 3
        candidates.append(st.sampled_from([0, -1, 1, 10**6]).map(lambda v: (str(v), False)))
        bad = ["abc", "1.5", "nan", "1e300", ""]
        if low is not None:
            bad.append(str(low - 1))
        if high is not None:
            bad.append(str(high + 1))
        candidates.append(st.sampled_from(bad).map(lambda v: (v, True)))
        return st.one_of(candidates)
    scale = abs(default) if default else 1.0
    candidates += [st.floats(0.5, 2.0).map(lambda f: (repr(default * f if default
                                                           else f - 1.0), False))] * 3
    candidates.append(st.sampled_from([0.0, -scale, 1e300, 1e-300, -1e300, 1e6 * scale,
                                       1e-6 * scale]).map(lambda v: (repr(v), False)))
    bad = ["abc", "", "1,5", "nan", "inf", "-inf", "1e400"] if math.isfinite(default) \
        else ["abc", "", "1,5", "nan"]
    for end, is_open, step in ((low, low_open, -1.0), (high, high_open, 1.0)):
        if end is None:
            continue
        bad.append(repr(end + step * max(1.0, abs(end))))
        if is_open:
            bad.append(repr(float(end)))
        else:
            candidates.append(st.just((repr(float(end)), False)))
    candidates.append(st.sampled_from(bad).map(lambda v: (v, True)))
    return st.one_of(candidates)


def _param_value(default):
    if isinstance(default, bool):
        return st.sampled_from([("true", False), ("false", False), ("maybe", True)])
    if isinstance(default, (int, float)):
        return _number_value(default)
    return st.sampled_from([(default, False), ("abc", False), ("", False), ("1", False)])


def _option_value(option):
    if option.choices:
        choose = st.sampled_from(option.choices).map(lambda v: (str(v), False))
        return st.one_of(choose, choose, choose,
                         st.sampled_from(["bogus", "", "1"]).map(lambda v: (v, True)))
    if isinstance(option.default, bool):
        return st.sampled_from([("true", False), ("false", False), ("maybe", True)])
    if isinstance(option.default, (int, float)):
        return _number_value(option.default, option.low, option.high, option.low_open,
                             option.high_open)
    return st.sampled_from([(option.default, False), ("abc", False), ("", False),
                            ("0.5", False), ("-1", False), ("nan", False)])


# -- command lines -----------------------------------------------------------------------------

@st.composite
def command_lines(draw):
    """``(argv, refusal_only)``: a ``run`` (or ``sweep --no-store``) command line, and whether
    it must be refused before any work (a pair outside :data:`CHEAP` or a bad name)."""
    pick = draw(st.integers(0, 9))  # mostly a cheap pair; some other pairs and bad names
    if pick >= 3:
        scene, method = draw(st.sampled_from(sorted(CHEAP)))
    else:
        scene = draw(st.sampled_from(BAD_SCENES if pick == 0 else SCENE_NAMES))
        methods = list(make_scene(scene).methods) if scene in SCENES else ALL_METHODS
        method = draw(st.sampled_from(methods) if pick >= 2 else
                      st.sampled_from(BAD_METHODS + ALL_METHODS))
    known = scene in SCENES
    valid_method = known and method in make_scene(scene).methods
    cheap = valid_method and (scene, method) in CHEAP
    invalid = []  # what certainly makes the command invalid

    sets = []
    if known:
        defaults = SCENES[scene].defaults
        keys = draw(st.lists(st.sampled_from(sorted(defaults)), max_size=2, unique=True))
        for key in keys:
            text, bad = draw(_param_value(defaults[key]))
            if scene in PINNED and not bad:
                continue  # a non-default valid parameter computes a fine reference
            sets.append(f"{key}={text}")
            if bad:
                invalid.append("set")
        if draw(st.integers(0, 9)) == 0:
            sets.append(draw(st.sampled_from(["no_such=1", "=1", "T0", "k==1"])))
            invalid.append("set")

    options = []
    if valid_method:
        table = option_table(make_scene(scene), method)
        declared = list(table) if table is not None else []
        names = [o.name for o in declared] or sorted(get_method(method).defaults(
            make_scene(scene)))
        chosen = draw(st.lists(st.sampled_from(names), max_size=2, unique=True)) \
            if names else []
        for name in chosen:
            if table is not None:
                text, bad = draw(_option_value(table[name]))
            else:
                default = get_method(method).defaults(make_scene(scene))[name]
                text, bad = draw(_param_value(default))
            options.append(f"{name}={text}")
            if bad:
                invalid.append("option")
            elif name.startswith("n_steps") and text.isdigit() and int(text) > CHEAP_STEPS:
                cheap = False  # valid, but a cost: 1e5 implicit steps take minutes
        if draw(st.integers(0, 9)) == 0:
            options.append(draw(st.sampled_from(["no_such=1", "kernel", "=x"])))
            invalid.append("option")

    if known and not valid_method:
        sets = [pair for pair in sets if "=" not in pair or pair.startswith("=")]
        # a parameter can add a method (lane-emden at n = 0 has a closed form, so "exact"):
        # the method's refusal is certain only at the scene's own parameters
    top = CHEAP.get((scene, method), 20)
    n = str(draw(st.integers(2, top))) if draw(st.integers(0, 7)) else \
        draw(st.sampled_from(["1", "0", "-3", "abc", "2.5", ""]))
    if n in ("1", "0", "-3", "abc", "2.5", ""):
        invalid.append("n")

    refusal_only = not cheap
    if refusal_only and valid_method and not invalid:
        # a costly pair: only its refusals are tested, so make the input certainly invalid
        fix = draw(st.sampled_from(["n", "set", "option"]))
        if fix == "n":
            n = draw(st.sampled_from(["1", "0", "abc"]))
        elif fix == "set":
            numeric = [k for k, v in SCENES[scene].defaults.items() if not isinstance(v, str)]
            sets.append(f"{numeric[0]}=abc" if numeric else "no_such=1")
        else:
            options.append("no_such_option=1")

    sweep = draw(st.integers(0, 7)) == 0
    argv = ["sweep" if sweep else "run", scene, "--method", method, "--n", n]
    if sweep and n not in ("", "abc") and n.lstrip("-").isdigit() and int(n) >= 2:
        argv.append(str(int(n) + 1))  # two resolutions, the second as cheap as the first
    for pair in sets:
        argv += ["--set", pair]
    for pair in options:
        argv += ["--option", pair]
    if sweep:
        argv += ["--no-store", "--workers", "1"]
    argv.append("--json")
    return argv, refusal_only


# -- the property ------------------------------------------------------------------------------

class Hang(BaseException):
    """The example ran past :data:`HANG_SECONDS` (a BaseException: the CLI must not catch it)."""


@contextlib.contextmanager
def _hard_timeout(seconds: float):
    def stop(signum, frame):
        raise Hang(f"still running after {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, stop)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def run_cli(argv: list[str]) -> tuple[object, str, str, float]:
    """``(status, stdout, stderr, seconds)`` of ``sphverify ARGV`` in this process, under the
    command's own floating-point settings (numpy's defaults, not the suite's ``raise``).
    ``status`` is the exit status, or the exception that escaped."""
    out, err = io.StringIO(), io.StringIO()
    start = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
            np.errstate(all="warn", under="ignore"), warnings.catch_warnings(), \
            _hard_timeout(HANG_SECONDS):
        # warnings shown on stderr as the command shows them (Python's default filters), not
        # collected by pytest
        warnings.simplefilter("default")
        for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning,
                         ResourceWarning):
            warnings.simplefilter("ignore", category)
        warnings.showwarning = _show_warning
        try:
            status = main(argv)
        except SystemExit as exit_:
            status = exit_.code
        except Hang as hang:
            status = hang
        except BaseException as escaped:  # noqa: BLE001 - the property is that none escapes
            status = escaped
    return status, out.getvalue(), err.getvalue(), time.perf_counter() - start


def _show_warning(message, category, filename, lineno, file=None, line=None):
    sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def _reject_constant(name):
    raise ValueError(f"non-strict JSON constant {name}")


def _nulls(value, path, note, found):
    """Collect ``(path, note)`` of every null in ``value``; ``note`` is the ``nonfinite`` note of
    the nearest enclosing record (paths are relative to it)."""
    if isinstance(value, dict):
        if isinstance(value.get("nonfinite"), dict):
            note, path = value["nonfinite"], ""
        for key, item in value.items():
            if key != "nonfinite":
                _nulls(item, f"{path}.{key}" if path else key, note, found)
    elif isinstance(value, list):
        for item in value:
            if item is None:
                found.append((path, note))  # an entry of a list: the note names the list
            elif isinstance(item, dict):
                _nulls(item, "", {}, found)  # a record in a list (a sweep's runs): its own note
            else:
                _nulls(item, path, note, found)
    elif value is None:
        found.append((path, note))


#: fields that are null by meaning, not by a non-finite number (and a method's free-form
#: ``meta``, such as a time-error estimate a fixed-step run has not got)
_ABSENT = {"luminosity", "t", "energy_error", "reference.file", "reference.wall_s"}


def outcome_problem(argv, status, out: str, err: str) -> str | None:
    """What is wrong with the outcome of ``sphverify ARGV``, or None when it is allowed."""
    if isinstance(status, Hang):
        return f"hang: {status}"
    if isinstance(status, BaseException):
        return f"uncaught {type(status).__name__}: {status}"
    if "Traceback" in err or "Traceback" in out:
        return f"traceback (status {status}): {err.strip().splitlines()[-1:]}"
    if status == 0:
        try:
            data = json.loads(out, parse_constant=_reject_constant)
        except ValueError as bad:
            return f"exit 0 without strict JSON on stdout ({bad}): {out[:200]!r}"
        found = []
        _nulls(data, "", {}, found)
        for path, note in found:
            if path not in note and path not in _ABSENT and not path.startswith("meta."):
                return f"exit 0 with null at {path!r} not named in the nonfinite note {note}"
        if "sphverify: error:" in err:
            return f"exit 0 with an error line on stderr: {err.strip()[-300:]!r}"
        return None
    if status == 2:
        lines = err.strip().splitlines()
        errors = [line for line in lines if line.startswith("sphverify: error:")]
        if len(errors) != 1 or lines[-1] != errors[0]:
            return f"exit 2 without exactly one final error line: {lines!r}"
        if any(not line.startswith("sphverify: ") for line in lines):
            return f"exit 2 with other stderr lines: {lines!r}"
        if out.strip():
            return f"exit 2 with stdout {out[:200]!r}"
        return None
    return f"exit {status!r}: {err.strip()[-300:]!r}"


def check(argv, refusal_only: bool) -> None:
    status, out, err, seconds = run_cli(argv)
    problem = outcome_problem(argv, status, out, err)
    if problem is None and refusal_only:
        if status != 2:
            problem = f"an input that is certainly invalid was accepted (exit {status})"
        elif seconds > REFUSAL_SECONDS:
            problem = f"refused only after {seconds:.1f} s, not before the work"
    assert problem is None, f"sphverify {' '.join(map(_quote, argv))}: {problem}"


def _quote(word: str) -> str:
    return word if word and all(c.isalnum() or c in "-_.=+:" for c in word) else repr(word)


@settings(settings.get_profile("cli-quick"))
@given(command_lines())
def test_cli_outcomes_quick(case):
    check(*case)


@pytest.mark.slow
@settings(settings.get_profile("cli-slow"))
@given(command_lines())
def test_cli_outcomes_slow(case):
    check(*case)


# -- a few as real processes -------------------------------------------------------------------

@pytest.mark.parametrize("argv", [
    ["run", "no-such-scene", "--method", "sph", "--n", "8", "--json"],
    ["run", "slab-robin", "--method", "exact", "--n", "8", "--set", "k=abc", "--json"],
    ["run", "slab-robin", "--method", "sph", "--n", "8", "--option", "cfl=nan", "--json"],
    ["run", "sph-star", "--method", "sph", "--n", "1", "--json"],
    ["run", "slab-robin", "--method", "exact", "--n", "6", "--json"],
    ["sweep", "bar-steady", "--method", "exact", "--n", "4", "8", "--no-store", "--workers",
     "1", "--json"],
])
def test_cli_outcomes_as_processes(argv):
    done = subprocess.run([sys.executable, "-m", "sphverify.cli", *argv], capture_output=True,
                          text=True, timeout=HANG_SECONDS)
    problem = outcome_problem(argv, done.returncode, done.stdout, done.stderr)
    assert problem is None, f"sphverify {' '.join(argv)}: {problem}"


def _limit_memory():
    import resource

    limit = 3 * 2**30  # the address space of a process with the numerical libraries loaded
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


@pytest.mark.skipif(sys.platform != "linux", reason="RLIMIT_AS as Linux counts it")
@pytest.mark.parametrize("method", ["exact", "skfem", "sph"])
def test_cli_resolution_beyond_memory_is_one_line(method):
    # a resolution no machine holds, in a process limited to 3 GiB: one line, exit 2
    argv = ["run", "slab-robin", "--method", method, "--n", str(10**9), "--json"]
    done = subprocess.run([sys.executable, "-m", "sphverify.cli", *argv], capture_output=True,
                          text=True, timeout=HANG_SECONDS, preexec_fn=_limit_memory)
    problem = outcome_problem(argv, done.returncode, done.stdout, done.stderr)
    assert problem is None, f"sphverify {' '.join(argv)}: {problem}"
