"""A pool left by an interruption leaves no worker running (sphverify/pools.py)."""

import os
import signal
import subprocess
import sys
import time
from concurrent.futures import CancelledError, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import pytest

from sphverify.pools import SIGTERM_STATUS, process_pool, sigterm_exits, stop_pool

linux = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")


def _alive(pid: int) -> bool:
    """Running (a zombie, dead but not yet reaped by its parent, does not count)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (FileNotFoundError, ProcessLookupError):
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    out, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.add(child)
            todo.append(child)
    return out


@linux
def test_stop_pool_kills_a_worker_in_a_long_job_and_cancels_the_queue():
    pool = ProcessPoolExecutor(max_workers=1)
    running = pool.submit(time.sleep, 60)
    queued = pool.submit(time.sleep, 60)
    pids = set(pool._processes)
    time.sleep(0.5)   # let the first job start
    start = time.perf_counter()
    stop_pool(pool)
    # a minute's job is gone in well under the minute: the worker was killed, not awaited
    assert time.perf_counter() - start < 10
    assert pids and not any(_alive(pid) for pid in pids)
    # a job still queued never runs: cancelled, or (already handed to the worker's call
    # queue, which holds one job beyond the running one) failed with the broken pool
    with pytest.raises((CancelledError, BrokenProcessPool)):
        queued.result(timeout=10)
    with pytest.raises(BrokenProcessPool):
        running.result(timeout=10)


def test_process_pool_waits_for_its_jobs_on_a_normal_exit():
    with process_pool(ProcessPoolExecutor(max_workers=1)) as pool:
        job = pool.submit(pow, 3, 4)
    assert job.result() == 81


@linux
def test_process_pool_stops_its_workers_when_the_block_raises():
    with pytest.raises(KeyboardInterrupt):
        with process_pool(ProcessPoolExecutor(max_workers=1)) as pool:
            pool.submit(time.sleep, 60)
            pids = set(pool._processes)
            raise KeyboardInterrupt
    assert pids and not any(_alive(pid) for pid in pids)


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_sigterm_exits_raises_systemexit_and_restores_the_former_handler():
    former = signal.getsignal(signal.SIGTERM)
    with pytest.raises(SystemExit) as stop:
        with sigterm_exits():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)   # the handler raises before this ends
    assert stop.value.code == SIGTERM_STATUS
    assert signal.getsignal(signal.SIGTERM) is former


@linux
def test_a_report_stopped_by_sigterm_leaves_no_worker_behind(tmp_path):
    """The report's pool (forkserver workers, grandchildren of the command) goes with it."""
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    command = [sys.executable, "-m", "sphverify.cli", "report", "--quick", "--workers", "2",
               "--out", str(tmp_path / "reports"), "--store", str(tmp_path / "s.sqlite")]
    proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    try:
        workers: set[int] = set()
        deadline = time.time() + 120
        while len(workers) < 3 and time.time() < deadline:   # forkserver + 2 workers
            time.sleep(0.5)
            workers = _descendants(proc.pid)
            assert proc.poll() is None, proc.stderr.read()
        assert len(workers) >= 3, f"the pool did not start: {workers}"
        time.sleep(3)   # let the workers take jobs
        workers = _descendants(proc.pid)
        proc.send_signal(signal.SIGTERM)
        status = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert status == SIGTERM_STATUS
    deadline = time.time() + 15   # the forkserver ends when its parent's pipe closes
    while any(_alive(pid) for pid in workers) and time.time() < deadline:
        time.sleep(0.2)
    survivors = [pid for pid in workers if _alive(pid)]
    for pid in survivors:   # a failing run leaves nothing behind either
        os.kill(pid, signal.SIGKILL)
    assert not survivors, survivors


def _worker_threads():
    import numba

    return {key: os.environ.get(key) for key in ("OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS")}, \
        numba.get_num_threads()


def test_the_reports_workers_run_one_thread_each():
    """Two workers fill the two cores: numba's parallel loops and BLAS get one thread each
    there (results do not depend on it; the recorded cost is one thread's)."""
    from sphverify.report.build import _pool

    pool = _pool(1)
    try:
        env, threads = pool.submit(_worker_threads).result(timeout=120)
    finally:
        pool.shutdown()
    assert env == {"OPENBLAS_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"} and threads == 1


def _signal_self_and_report():
    import numba

    threads = numba.get_num_threads()
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(30)          # only reached if SIGTERM did not end the worker
    return threads


@linux
def test_a_forked_sweep_worker_dies_on_sigterm_inside_the_cli_handler():
    """Inside sigterm_exits, a forked worker inherits the handler; worker_start restores the
    default, so SIGTERM ends the worker (the pool breaks, as when a worker is killed)."""
    from sphverify.pools import worker_start

    with sigterm_exits():
        pool = ProcessPoolExecutor(max_workers=1, initializer=worker_start)
        try:
            job = pool.submit(_signal_self_and_report)
            with pytest.raises(BrokenProcessPool):
                job.result(timeout=60)
        finally:
            stop_pool(pool)


def test_a_sweep_worker_runs_one_numba_thread():
    from sphverify.pools import worker_start

    with process_pool(ProcessPoolExecutor(max_workers=1, initializer=worker_start)) as pool:
        env, threads = pool.submit(_worker_threads).result(timeout=60)
    assert threads == 1
