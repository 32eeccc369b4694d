"""Local process pools that leave no worker behind when their owner is interrupted.

``ProcessPoolExecutor.shutdown`` waits for the running jobs, and a process ended by SIGTERM
runs no ``finally`` block at all: a sweep or report stopped from the shell left its workers
computing (a star relaxation, minutes) with nobody to receive the result. Here a pool left by
an exception — ``KeyboardInterrupt``, or the ``SystemExit`` that :func:`sigterm_exits`
turns SIGTERM into — is stopped: queued jobs cancelled, workers killed. A pool left
normally is shut down as usual, waiting for its jobs.
"""

from __future__ import annotations

import signal
import sys
import threading
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager

__all__ = ["stop_pool", "process_pool", "sigterm_exits", "worker_start", "SIGTERM_STATUS"]

#: exit status of a run ended by SIGTERM (128 + the signal's number, the shell's convention)
SIGTERM_STATUS = 128 + signal.SIGTERM


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel the queued jobs of ``pool``, kill its workers and reap them.

    SIGKILL, not SIGTERM: a worker forked from a process in :func:`sigterm_exits` inherits
    its handler and would turn SIGTERM into an exception its job loop survives; and a worker
    holds nothing to clean up (the parent stores every result)."""
    # the executor has no public handle on its workers before Python 3.14
    # (terminate_workers); its _processes maps pid -> multiprocessing.Process
    workers = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for worker in workers:
        if worker.is_alive():
            worker.kill()
    for worker in workers:
        worker.join()


def worker_start() -> None:
    """A local pool's ``initializer``: SIGTERM ends the worker (a forked worker inherits the
    handler :func:`sigterm_exits` set in its parent, under which a job would turn SIGTERM
    into an exception its worker survives), and numba runs one thread in it (the workers
    fill the cores; results do not depend on the count, the recorded cost is one thread's)."""
    if sys.platform != "win32":
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    import numba

    numba.set_num_threads(1)


@contextmanager
def process_pool(pool: ProcessPoolExecutor):
    """Own ``pool``: shut it down on a normal exit, :func:`stop_pool` it on any exception."""
    try:
        yield pool
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown()


def _raise_exit(signum, frame):
    raise SystemExit(SIGTERM_STATUS)


@contextmanager
def sigterm_exits():
    """Within the block, SIGTERM raises ``SystemExit`` (status :data:`SIGTERM_STATUS`), so
    ``finally`` blocks and :func:`process_pool` run (the default action ends the process
    without them); the former handler is restored after. Only the main thread can set
    handlers: elsewhere (and on Windows) the block runs unchanged."""
    if sys.platform == "win32" or threading.current_thread() is not threading.main_thread():
        yield
        return
    former = signal.signal(signal.SIGTERM, _raise_exit)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, former)
