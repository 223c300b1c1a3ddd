"""Where parallel work runs: local worker processes by default, a Dask cluster by address.

`dask_client(workers=N)` starts a `distributed.LocalCluster` of N single-threaded worker
processes on 127.0.0.1 (N = the number of cores if None) and yields a `Client` to it;
`dask_client(scheduler="tcp://host:8786")` (or the `DASK_SCHEDULER_ADDRESS` setting, Dask's
own `scheduler-address` configuration) connects to a running cluster instead, started with
Dask's commands (`dask scheduler`, `dask worker ADDRESS`). The code that submits work is the
same either way. `warm_up` installs a worker plugin that runs a function once on every
worker as it starts (e.g. to load compiled kernels), so tasks never pay for it.

Local workers never outnumber the cores (`checks.check_workers` refuses more) and die with
their parent: a local cluster's worker processes exit when the parent's end of their pipe
closes (distributed does this itself, also when the parent is killed outright), and
`die_with_parent` does the same for the processes of a `concurrent.futures` pool (as its
initializer).
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import logging
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from typing import Any

import dask
from distributed import Client, LocalCluster, WorkerPlugin

from . import checks

__all__ = ["LOCAL_WORKER_CONFIG", "dask_client", "scheduler_address", "warm_up", "WarmUp", "die_with_parent"]

#: Dask settings of a local cluster's workers: forked from a fork server (`_local_cluster`),
#: and without the statistical profiler, which samples the running task's Python stack
#: every 10 ms for the dashboard and slows Python-heavy tasks such as the gait searches
#: (the figures: docs/benchmarks.md, `bench_gait.py`).
LOCAL_WORKER_CONFIG = {
    "distributed.worker.multiprocessing-method": "forkserver",
    "distributed.worker.profile.enabled": False,
}

#: prctl(2) option: the signal a process gets when its parent dies.
_PR_SET_PDEATHSIG = 1


def scheduler_address(scheduler: str | None = None) -> str | None:
    """The cluster to use: `scheduler`, else Dask's `scheduler-address` setting (the
    `DASK_SCHEDULER_ADDRESS` environment variable), else None (a local cluster)."""
    if scheduler:
        return scheduler
    return os.environ.get("DASK_SCHEDULER_ADDRESS") or dask.config.get("scheduler-address", None) or None


@contextlib.contextmanager
def dask_client(
    workers: int | None = None,
    scheduler: str | None = None,
    *,
    timeout_s: float = 10.0,
    log: Callable[[str], None] | None = print,
) -> Iterator[Client]:
    """A `distributed.Client`, closed (and a local cluster shut down) when the block ends.

    Args:
        workers: local worker processes, one thread each (None: one per core; more than
            the cores is refused). Ignored when connecting to a scheduler.
        scheduler: a scheduler address ("tcp://host:8786"); None: `scheduler_address()`.
        timeout_s: how long to try to reach a scheduler [s].
        log: called with one line saying where the work runs (the dashboard link of a local
            cluster); None for silence.

    Raises:
        ValueError: the scheduler cannot be reached in `timeout_s`, or more local workers
            than cores or than the memory takes (one line, naming it).
    """
    address = scheduler_address(scheduler)
    if address is not None:
        try:
            client = Client(address, timeout=f"{timeout_s}s")
        except (OSError, TimeoutError) as e:
            why = " ".join(str(e).split()) or type(e).__name__
            raise ValueError(f"cannot reach the Dask scheduler {address!r} in {timeout_s:g} s: {why}") from None
        try:
            if log:
                n = len(client.scheduler_info(n_workers=-1).get("workers", {}))
                log(f"dask: scheduler {address}, {n} worker(s) now, dashboard {client.dashboard_link}")
            yield client
        finally:
            client.close()
        return
    n = checks.check_workers(workers, flag="workers")  # refused above the cores or the memory
    with (
        _quiet_cluster_logs(),
        dask.config.set(LOCAL_WORKER_CONFIG),
        _local_cluster(n) as cluster,
        Client(cluster) as client,
    ):
        if log:
            log(f"dask: local cluster, {n} worker process(es), dashboard {client.dashboard_link}")
        try:
            yield client
        except KeyboardInterrupt:
            _silence_after_interruption()
            _kill_local_workers()
            raise


def _local_cluster(n: int) -> LocalCluster:
    """A LocalCluster of n single-threaded worker processes that ignore Ctrl-C and SIGTERM: a
    terminal (or `kill -- -PGID`, or a job runner) sends them to the whole process group,
    and the parent, not each worker, ends the run (it SIGKILLs the workers, see
    `_kill_local_workers`). A worker that died of the group's SIGTERM first would have the
    scheduler log a failed broadcast before the parent's one-line report.

    The workers are forked from multiprocessing's fork server (the caller sets
    `distributed.worker.multiprocessing-method` to "forkserver"), which is started here
    with SIGINT and SIGTERM ignored, so every worker inherits them ignored while this
    process keeps its own handling throughout (a Ctrl-C while the cluster starts interrupts it). The
    fork server, and so every worker, writes its stderr to the null device: a worker's own
    log lines (the shutdown after a Ctrl-C makes them complain about the scheduler gone) are
    not shown, while an error in a task reaches the caller through its future and the
    nannies, which log a worker's death, run in this process."""
    from multiprocessing import forkserver

    from distributed.utils import get_mp_context

    get_mp_context()  # the fork server's preloads
    main = threading.current_thread() is threading.main_thread()
    previous: dict = {}
    saved, devnull = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        for stop in (signal.SIGINT, signal.SIGTERM) if main else ():
            previous[stop] = signal.signal(stop, signal.SIG_IGN)  # given back below, whatever happens
        os.dup2(devnull, 2)  # the workers' own stderr: see the docstring
        forkserver.ensure_running()
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
        for stop, handler in previous.items():
            signal.signal(stop, handler)
    try:
        # The dashboard on a free port (":0"): several clusters may share one machine.
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0")
    except KeyboardInterrupt:  # the half-started cluster is left to the process's end
        from distributed.deploy.spec import close_clusters

        atexit.unregister(close_clusters)  # it would report the half-started one with tracebacks
        _silence_after_interruption()
        raise


@contextlib.contextmanager
def _quiet_cluster_logs():
    """Keep a local cluster's routine start/stop chatter (and the missing-bokeh notice: the
    dashboard page needs `bokeh`, which the project does not require) off the terminal."""
    loggers = [
        logging.getLogger(n)
        for n in (
            "distributed",
            "distributed.scheduler",
            "distributed.nanny",
            "distributed.worker",
            "distributed.http.proxy",
        )
    ]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.ERROR)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


def _silence_after_interruption() -> None:
    """After Ctrl-C (or SIGTERM) the cluster's shutdown complains about the messages it could
    not deliver, in log records with tracebacks, also late (asyncio reports a failed future
    when it is collected); the caller reports the interruption in one line and the process
    ends, so logging is switched off for the rest of it."""
    logging.disable(logging.CRITICAL)


def _kill_local_workers() -> None:
    """After Ctrl-C (or SIGTERM): SIGKILL the local cluster's worker processes (the fork
    server's children), whose tasks' results nobody will read. They ignore Ctrl-C and may be
    deep in a compiled loop that would run for hours; a graceful close would wait for them."""
    from multiprocessing import forkserver

    import psutil

    pid = getattr(forkserver._forkserver, "_forkserver_pid", None)
    if pid is None:
        return
    with contextlib.suppress(psutil.Error):
        for worker in psutil.Process(pid).children(recursive=True):
            with contextlib.suppress(psutil.Error):
                worker.kill()


class WarmUp(WorkerPlugin):
    """Runs `fn()` once on each worker when it starts (or joins later)."""

    def __init__(self, fn: Callable[[], object], name: str):
        self.fn = fn
        self.name = name

    def setup(self, worker: Any) -> None:
        self.fn()


def warm_up(client: Client, fn: Callable[[], object], name: str) -> None:
    """Install `WarmUp(fn)` on every current and future worker of `client`'s cluster."""
    client.register_plugin(WarmUp(fn, name), name=name)


def die_with_parent(parent: int | None = None) -> None:
    """In a worker process: have Linux kill it (SIGKILL) when its parent dies, so that a parent
    killed outright (SIGKILL, OOM) leaves no orphan holding memory. Elsewhere a no-op.

    Call it first in the worker (e.g. as a `ProcessPoolExecutor` initializer, with
    `initargs=(os.getpid(),)`). parent: the parent's pid as the parent saw it; a worker
    whose parent died before the call (its parent is another process by now) exits at
    once. The signal fires when the parent's thread that started the worker ends, so start
    workers from the main thread.
    """
    if not sys.platform.startswith("linux"):
        return
    parent = os.getppid() if parent is None else parent
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the call
        os._exit(1)
