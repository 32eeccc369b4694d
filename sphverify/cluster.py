"""Runs on a Dask cluster: a ``concurrent.futures.Executor`` backed by a dask.distributed client.

``sphverify sweep ... --scheduler ADDRESS`` (and ``report``) submit every run to the cluster's
workers through :func:`cluster_executor`; ``ADDRESS`` is a scheduler address
(``tcp://host:8786``) or ``local``, which starts a ``LocalCluster`` on this machine. Workers
only solve and return the Solution: the client measures each run and writes the results store,
so the store needs no shared file system and sees one writer.

A run that raises on a worker raises the same exception from its future in the client, naming
the run as the process pool's does; the runs finished before it are stored. A worker that dies
has its runs moved to another worker by the scheduler; when the workers that died running
one run outnumber the scheduler's ``distributed.scheduler.allowed-failures`` (default 3, so
on the fourth death) the client raises dask's ``KilledWorker`` for it.
"""

from __future__ import annotations

from concurrent.futures import BrokenExecutor
from contextlib import contextmanager

__all__ = ["CONNECT_TIMEOUT", "cluster_executor", "WorkerLost", "worker_lost"]

#: seconds to wait for a scheduler before giving up with a one-line error
CONNECT_TIMEOUT = 10.0


@contextmanager
def cluster_executor(address: str, *, workers: int = 2, timeout: float = CONNECT_TIMEOUT):
    """Yield an executor running on the Dask scheduler at ``address`` (``"local"``: a new
    LocalCluster of ``workers`` single-threaded worker processes); closed on exit.

    Raises ``ValueError`` (one line) when dask.distributed is not installed or the scheduler
    does not answer within ``timeout`` seconds.
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ValueError("--scheduler needs dask.distributed: pip install -e \".[cluster]\"") \
            from None
    cluster = None
    if address == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        target = cluster
    else:
        target = address
    try:
        client = Client(target, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as err:
        if cluster is not None:
            cluster.close()
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ValueError(f"cannot reach the Dask scheduler at {address!r} within "
                         f"{timeout:g} s: {reason}") from None
    try:
        yield client.get_executor(pure=False)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


class WorkerLost(RuntimeError):
    """A run whose worker died while running it (a process pool's worker, or a Dask worker
    killed as often as the scheduler's ``allowed-failures`` allows): one line naming it."""


def worker_lost(err: BaseException, scene: str, method: str, n: int) -> WorkerLost | None:
    """The one-line error of a run lost with its worker, or None for any other error."""
    where = f"run {scene} {method} n={n}"
    if type(err).__name__ == "KilledWorker":  # dask.distributed's, imported only with dask
        tries = getattr(err, "allowed_failures", None)
        worker = getattr(getattr(err, "last_worker", None), "address", "?")
        times = f"{tries + 1} times" if isinstance(tries, int) else "repeatedly"
        return WorkerLost(f"{where} failed: the Dask workers running it died {times} "
                          f"(KilledWorker; the last was {worker})")
    if isinstance(err, BrokenExecutor):
        return WorkerLost(f"{where} failed: a worker process died running it "
                          f"({type(err).__name__})")
    return None
