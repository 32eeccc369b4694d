"""The report header's git commit: ``+modified`` when tracked files differ from HEAD, except
the report's own outputs under ``reports/``; ``"unknown"`` outside a checkout."""

import subprocess

import pytest

from sphverify.store import git_commit


def git(checkout, *argv) -> str:
    return subprocess.run(["git", "-C", str(checkout), "-c", "user.name=t", "-c",
                           "user.email=t@t", *argv], check=True, capture_output=True,
                          text=True).stdout.strip()


@pytest.fixture
def checkout(tmp_path):
    """A one-commit repository with a package file, a tracked report and a file whose name
    starts like the report's folder (``reports.md``, not inside it)."""
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "code.py").write_text("x = 1\n")
    (tmp_path / "reports.md").write_text("notes\n")
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "README.md").write_text("old report\n")
    git(tmp_path, "init", "-q")
    git(tmp_path, "add", ".")
    git(tmp_path, "-c", "commit.gpgsign=false", "commit", "-q", "-m", "first")
    return tmp_path


def test_a_clean_checkout_is_its_commit(checkout):
    assert git_commit(checkout / "pkg") == git(checkout, "rev-parse", "HEAD")


def test_a_regenerated_report_leaves_the_checkout_clean(checkout):
    (checkout / "reports" / "README.md").write_text("new report\n")
    assert git_commit(checkout / "pkg") == git(checkout, "rev-parse", "HEAD")


@pytest.mark.parametrize("changed", ["pkg/code.py", "reports.md"])
def test_a_changed_tracked_file_outside_reports_is_modified(checkout, changed):
    (checkout / changed).write_text("changed\n")
    assert git_commit(checkout / "pkg") == git(checkout, "rev-parse", "HEAD") + "+modified"


def test_outside_a_checkout_it_is_unknown(tmp_path, monkeypatch):
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path.parent))
    assert git_commit(tmp_path) == "unknown"

