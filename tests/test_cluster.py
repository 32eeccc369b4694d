"""Sweeps on a Dask cluster: a real scheduler and two real workers started as separate
processes on localhost (``dask scheduler`` / ``dask worker``), the runs giving the same records
as in-process ones and stored by the client; an unreachable scheduler is a one-line error
within the connection timeout.

Slow (marked): starting a scheduler and its workers takes seconds. Skipped only where
dask.distributed is not installed (it is in the test extra, so CI runs these).
"""

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed "
                                  "(pip install -e '.[cluster]')")

from sphverify.cli import main  # noqa: E402
from sphverify.cluster import cluster_executor  # noqa: E402
from tests.entry_points import ROOT  # noqa: E402

pytestmark = pytest.mark.slow


@contextlib.contextmanager
def _start_cluster(where, env, *, group=False):
    """A scheduler and a ``dask worker`` running two single-threaded workers, each its own
    process, started in ``where`` with the environment ``env``; yields the scheduler's address
    once both workers have joined. ``group``: the workers start in their own process group
    (with their nanny) and are all killed at the end, so that none restarted by the nanny is
    left; otherwise they are terminated."""
    info = where / "scheduler.json"
    common = ["--scheduler-file", str(info), "--no-dashboard"]
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                               "--host", "127.0.0.1", "--port", "0", *common], env=env,
                              cwd=where, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not info.exists():
            assert time.monotonic() < deadline, "the scheduler wrote no scheduler file"
            time.sleep(0.1)
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", "--nworkers", "2",
             "--nthreads", "1", *common], env=env, cwd=where, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL, start_new_session=group))
        address = json.loads(info.read_text())["address"]
        with distributed.Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        if group and len(procs) > 1:  # the workers' whole group: nanny and workers
            os.killpg(procs[1].pid, signal.SIGKILL)
            procs[0].terminate()
        else:
            for proc in reversed(procs):
                proc.terminate()
        for proc in procs:
            proc.wait(timeout=30)


def _environment(*paths, **extra):
    """The test's environment with ``paths`` (the repository first) ahead of PYTHONPATH."""
    old = os.environ.get("PYTHONPATH")
    path = [str(ROOT), *map(str, paths)] + ([old] if old else [])
    return {**os.environ, "PYTHONPATH": os.pathsep.join(path), **extra}


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """The address of a scheduler with two single-threaded workers, each its own process."""
    where = tmp_path_factory.mktemp("dask")
    with _start_cluster(where, _environment()) as address:
        yield address


def _sweep(capsys, *args):
    assert main(["sweep", "slab-robin", "--method", "skfem", "--n", "8", "16", "32", "--json",
                 *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_cluster_sweep_gives_the_in_process_records_and_the_client_stores_them(
        scheduler, capsys, tmp_path):
    store = tmp_path / "runs.sqlite"
    local = _sweep(capsys, "--workers", "1", "--no-store")
    first = _sweep(capsys, "--scheduler", scheduler, "--store", str(store))
    again = _sweep(capsys, "--scheduler", scheduler, "--store", str(store))
    assert [r["reused"] for r in first["runs"]] == [False] * 3
    assert [r["reused"] for r in again["runs"]] == [True] * 3  # the client stored all three
    for a, b in zip(local["runs"], first["runs"]):
        # the same deterministic solve on another process: the same numbers to the bit
        assert (a["n"], a["errors"], a["profile"]) == (b["n"], b["errors"], b["profile"])
    assert first["order"] == local["order"]


def test_an_unreachable_scheduler_is_one_line_within_the_timeout():
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    start = time.monotonic()
    with pytest.raises(ValueError) as err:
        with cluster_executor(f"tcp://127.0.0.1:{port}", timeout=2.0):
            pass
    elapsed = time.monotonic() - start
    assert elapsed < 2.0 + 4.0  # the timeout, and a margin for the client's start-up
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(f"cannot reach the Dask scheduler at 'tcp://127.0.0.1:{port}' "
                              "within 2 s")


def test_the_command_reports_an_unreachable_scheduler_in_one_line(capsys):
    # the command's timeout is sphverify.cluster.CONNECT_TIMEOUT (10 s)
    assert main(["sweep", "slab-robin", "--method", "exact", "--n", "8", "--no-store",
                 "--scheduler", "tcp://127.0.0.1:1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("sphverify: error: cannot reach the Dask scheduler at "
                          "'tcp://127.0.0.1:1' within 10 s") and "\n" not in err


def test_scheduler_local_starts_a_local_cluster(capsys):
    local = _sweep(capsys, "--workers", "1", "--no-store")
    on_cluster = _sweep(capsys, "--scheduler", "local", "--workers", "1", "--no-store")
    assert [r["errors"] for r in on_cluster["runs"]] == [r["errors"] for r in local["runs"]]


def test_the_report_runs_on_the_cluster(scheduler, tmp_path):
    from sphverify.report import write_report
    from sphverify.report.cases import ReportCase

    case = ReportCase("slab-robin", "slab-robin", "slab-robin", methods=("skfem",))
    with cluster_executor(scheduler) as executor:
        readme, _ = write_report(tmp_path / "report", cases=[case], sphere_study=False,
                                 methods=["skfem"], executor=executor)
    text = readme.read_text()
    # P1 Galerkin is second order: the scene's band 2 +- 0.2 holds on the full sweep (8..64)
    row = next(line for line in text.splitlines() if line.startswith("| slab-robin | skfem | 64 |"))
    assert "| order 2 ± 0.2" in row and row.endswith("| PASS |")


_DYING = '''
import os, signal, time
from sphverify.methods import Method
from sphverify.methods.exact import sample_points
from sphverify.solution import Cost, Solution

def solve(scene, n, options):
    log = os.path.join(os.environ["DYING_DIR"], "started.log")
    with open(log) if os.path.exists(log) else open(os.devnull) as f:
        tries = sum(line.split()[0] == str(n) for line in f)
    with open(log, "a") as f:
        f.write(f"{n} {os.getpid()}\\n")
    if n == 8 and tries == 0:
        time.sleep(120)  # killed here by the test; its second attempt does not wait
    if n == 9:
        os.kill(os.getpid(), signal.SIGKILL)  # every worker that runs it dies
    x, w = sample_points(scene, n)
    return Solution(scene=scene.name, method="dying", resolution=n, params=dict(scene.params),
                    x=x, fields={"T": scene.exact(x, scene.t_end) * (1 + 1.0 / n**2)},
                    weights=w, t=scene.t_end, cost=Cost(0.0, 0, n))

METHOD = Method("dying", solve, scenes=("slab-robin",))
'''


@pytest.fixture(scope="module")
def dying_cluster(tmp_path_factory):
    """A scheduler (allowed-failures 1: a run may kill one worker, not two) and two
    single-threaded workers under a nanny, which restarts a worker that dies, with the method
    ``dying`` installed: its run n = 8 waits on its first attempt (to be killed), n = 9 kills
    every worker that runs it. Yields (address, environment, started log)."""
    import textwrap

    from tests.entry_points import write_distribution

    where = tmp_path_factory.mktemp("dying")
    (where / "src").mkdir()
    (where / "src" / "dying.py").write_text(textwrap.dedent(_DYING))
    write_distribution(where / "site", "dying", {"dying": "dying:METHOD"})
    # worker-saturation 1.0: a single-threaded worker holds one run at a time (at the default
    # 1.1 it holds two, and a run queued on the worker that n = 9 kills is counted with it:
    # two such deaths made KilledWorker name n = 4 instead of n = 9)
    env = _environment(where / "site", where / "src", DYING_DIR=str(where),
                       DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="1",
                       DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION="1.0")
    with _start_cluster(where, env, group=True) as address:
        yield address, env, where / "started.log"


def _started(log):
    """(n, pid) of every attempt so far."""
    if not log.exists():
        return []
    return [tuple(map(int, line.split())) for line in log.read_text().splitlines() if line]


def _stored(store):
    """The store's integrity check and its records (each parsed: a partial row would not)."""
    import sqlite3

    with sqlite3.connect(store) as db:
        check = db.execute("PRAGMA integrity_check").fetchone()[0]
        records = [json.loads(r) for (r,) in db.execute("SELECT record FROM run_records")]
    return check, records


def _sweep_command(address, store, resolutions):
    return [sys.executable, "-m", "sphverify.cli", "sweep", "slab-robin", "--method", "dying",
            "--n", *map(str, resolutions), "--scheduler", address, "--store", str(store),
            "--json"]


def test_a_worker_killed_during_a_run_has_the_run_moved_and_the_sweep_completes(
        dying_cluster, tmp_path):
    """SIGKILL of the worker process running n = 8: the scheduler moves the run to another
    worker, the sweep ends with every run, and the store holds each once, uncorrupted."""
    address, env, log = dying_cluster
    store = tmp_path / "runs.sqlite"
    child = subprocess.Popen(_sweep_command(address, store, range(2, 9)), env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not any(n == 8 for n, _ in _started(log)):
            assert child.poll() is None, child.stderr.read()
            assert time.monotonic() < deadline, "run 8 never started"
            time.sleep(0.05)
        pid = next(pid for n, pid in _started(log) if n == 8)
        time.sleep(0.5)  # well inside its 120 s wait
        os.kill(pid, signal.SIGKILL)
        out, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 0, err
    runs = json.loads(out)["runs"]
    assert [r["n"] for r in runs] == list(range(2, 9))
    attempts = [p for n, p in _started(log) if n == 8]
    assert len(attempts) == 2 and attempts[1] != pid  # run again, by another worker process
    check, records = _stored(store)
    assert check == "ok" and sorted(r["n"] for r in records) == list(range(2, 9))
    for record in records:  # the method's error, 1/n^2 relative: whole records
        assert record["errors"]["l2"] == pytest.approx(1.0 / record["n"] ** 2, rel=1e-9)


def test_a_run_that_kills_every_worker_is_a_one_line_error_naming_it(dying_cluster, tmp_path):
    """n = 9 kills each worker that runs it: after allowed-failures (1) the scheduler gives
    up (KilledWorker); the command prints one line naming the run and exits 2, and the store
    holds only whole rows of runs that finished."""
    address, env, log = dying_cluster
    store = tmp_path / "runs.sqlite"
    done = subprocess.run(_sweep_command(address, store, [2, 3, 4, 9]), env=env,
                          capture_output=True, text=True, timeout=180)
    assert done.returncode == 2, done.stderr
    # the last line is the command's; dask's client logs its own warnings above it
    line = done.stderr.strip().splitlines()[-1]
    assert sum(text.startswith("sphverify") for text in done.stderr.splitlines()) == 1
    assert line.startswith("sphverify: error: run slab-robin dying n=9 failed: the Dask "
                           "workers running it died 2 times (KilledWorker")
    assert sum(n == 9 for n, _ in _started(log)) == 2
    check, records = _stored(store)
    assert check == "ok" and {r["n"] for r in records} <= {2, 3, 4}
    for record in records:
        assert record["errors"]["l2"] == pytest.approx(1.0 / record["n"] ** 2, rel=1e-9)
