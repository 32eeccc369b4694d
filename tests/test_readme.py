"""Every ``sphverify`` command in the README runs as written.

The commands are the lines of the README's code blocks (fenced, or indented as in "Set up")
that start with ``sphverify `` (and the ``sphverify`` part of a ``... && sphverify ...``
line). Each runs as
the console script would, ``python -m sphverify.cli``, from the repository root (the README's
paths, ``examples/scenes/hot-sphere.toml``, are relative to it) and must exit with status 0. A
command that reads or writes the results store gets a temporary ``--store``, so the
repository's ``results/`` is never touched. Commands in a block whose fence is marked
``slow`` (```` ```sh slow ````, the report: minutes), and the ones outside ``sh`` blocks
(Set up's ``pip install ... && sphverify report``), are parsed by the command's own parser
only: their subcommand and flags exist, nothing runs. The quick ones take about 10 s together.
"""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from sphverify.cli import _parser

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

#: the subcommands that read or write the results store (``--store``, ``--no-store``)
_STORED = {"sweep", "report"}


def _commands(text: str):
    """(command, runs) for every ``sphverify`` command in the code blocks of ``text``:
    ``runs`` when it is in a fenced ``sh`` block not marked slow."""
    found = []
    fence = None  # the info string of the open fenced block, None outside one
    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("```"):
            fence = stripped[3:].split() if fence is None else None
            continue
        if fence is None and not line.startswith("    "):
            continue  # prose: only code blocks, fenced or indented, hold commands
        for part in stripped.split("&&"):
            part = part.strip()
            if part.startswith("sphverify "):
                runs = fence is not None and fence[:1] == ["sh"] and "slow" not in fence[1:]
                found.append((part, runs))
    return found


COMMANDS = _commands(README.read_text())
QUICK = [c for c, runs in COMMANDS if runs]
PARSED = [c for c, runs in COMMANDS if not runs]


def _argv(command: str) -> list[str]:
    words = shlex.split(command, comments=True)
    assert words[0] == "sphverify"
    return words[1:]


def test_the_readme_has_a_quick_start_and_a_slow_report():
    assert len(QUICK) >= 5, QUICK
    subcommands = {_argv(c)[0] for c in QUICK}
    assert {"cases", "run", "sweep", "options"} <= subcommands
    assert any(_argv(c)[:2] == ["report", "--quick"] for c in PARSED), PARSED


@pytest.mark.parametrize("command", QUICK)
def test_a_quick_start_command_runs_as_written(command, tmp_path):
    argv = _argv(command)
    if argv[0] in _STORED and "--store" not in argv and "--no-store" not in argv:
        argv += ["--store", str(tmp_path / "store.sqlite")]
    result = subprocess.run([sys.executable, "-m", "sphverify.cli", *argv], cwd=ROOT,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, f"{command}\n{result.stdout[-2000:]}{result.stderr[-2000:]}"
    assert result.stdout.strip(), command  # each prints what the README shows


@pytest.mark.parametrize("command", PARSED)
def test_a_slow_command_parses(command):
    args = _parser().parse_args(_argv(command))  # a bad flag or subcommand exits with 2
    assert callable(args.func)


def test_the_full_test_command_is_the_ci_one():
    # .ci/run runs exactly the README's full test command (the section "Set up")
    line = 'pip install -e ".[test]" && pytest --runslow'
    readme = README.read_text()
    setup = readme.split("## Set up", 1)[1].split("\n## ", 1)[0]
    assert line in setup
    assert re.search(r"^" + re.escape(line) + r"$", (ROOT / ".ci" / "run").read_text(), re.M)
