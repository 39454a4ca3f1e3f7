"""The Dask side of :func:`meshgrasp.dataset.executors.run_tasks` (private): the client, the
cluster watch and ``distributed``'s log level; the behaviour is described in
:mod:`meshgrasp.dataset.executors`.

``distributed`` is imported only inside these functions (an optional dependency,
``pip install 'meshgrasp[dask]'``). Messages go to the ``meshgrasp.dataset.executors`` logger,
the one the executor's users (``meshgrasp generate``) set a level for.
"""

from __future__ import annotations

import contextlib
import logging
import math
from collections.abc import Callable, Iterator
from typing import Any

logger = logging.getLogger("meshgrasp.dataset.executors")

__all__ = ["NoWorkerError", "DaskWatch", "dask_client", "check_scheduler_address",
           "import_distributed", "quiet_distributed"]


class NoWorkerError(ConnectionError):
    """No Dask worker was connected to the scheduler for longer than the run's timeout
    (public as :class:`meshgrasp.dataset.executors.NoWorkerError`)."""


def check_scheduler_address(scheduler: Any) -> None:
    """Refuse a scheduler address without a port (``"bogus"``, ``"tcp://host"``) before
    the run starts: ``distributed.Client`` refuses it only when it connects, after the
    dataset folder is made. Only TCP and TLS addresses (a bare ``host:port`` is TCP) are
    looked at; a Client, a cluster or another protocol's address is left to Dask, as is
    everything without ``distributed`` installed (the run says how to install it)."""
    if not isinstance(scheduler, str):
        return
    try:
        from distributed.comm import get_address_host_port, parse_address
    except ImportError:  # pragma: no cover - depends on the environment
        return
    if parse_address(scheduler)[0] not in ("tcp", "tls"):
        return
    try:
        get_address_host_port(scheduler)
    except ValueError as exc:
        raise ValueError(f"scheduler: {exc} (give tcp://HOST:PORT)") from None


def import_distributed() -> Any:
    """``import distributed`` with an install hint when it is missing (ImportError)."""
    try:
        import distributed
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("executor='dask' needs Dask distributed: "
                          "pip install 'meshgrasp[dask]'") from exc
    return distributed


def dask_client(scheduler: Any, workers: int) -> tuple[Any, list[Any]]:
    """A distributed Client for ``scheduler`` and what to close afterwards."""
    distributed = import_distributed()
    if isinstance(scheduler, distributed.Client):
        return scheduler, []
    if scheduler is None:
        client, cluster = _local_cluster(distributed, workers)
        return client, [client, cluster]
    try:
        client = distributed.Client(scheduler)
    except OSError as exc:  # Dask's "Timed out trying to connect to ..." names no option
        raise OSError(f"scheduler: could not connect to the Dask scheduler at {scheduler} "
                      f"({exc}); is one running there? Start it with `dask scheduler` and "
                      "its workers with `dask worker ADDRESS`, or leave the scheduler "
                      "out for a local cluster") from None
    return client, [client]


def _local_cluster(distributed: Any, workers: int) -> tuple[Any, Any]:
    """A local cluster of ``workers`` single-threaded processes and its client, whose
    worker processes ignore SIGINT.

    Ctrl-C reaches the whole process group: this process stops the run and closes the
    cluster, so a worker must not also stop on its own, with KeyboardInterrupt and
    CancelledError tracebacks from its event loop. An ignored signal stays ignored across
    exec (and Python then installs no KeyboardInterrupt handler, nor does asyncio's
    runner), so SIGINT is ignored here while the worker processes are spawned: the
    cluster starts in a helper thread, and this (main) thread restores its handler as soon
    as the ``workers`` processes exist, long before they have imported and connected. A
    Ctrl-C after that stops the start (the cluster is closed again); one in the moment of
    spawning is lost. Off the main thread the cluster starts as is.
    """
    import multiprocessing
    import signal
    import threading
    import time

    def start() -> tuple[Any, Any]:
        # The scheduler always serves HTTP: on a random port, not 8787 (maybe taken).
        cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                           processes=True, dashboard_address=":0")
        try:
            return distributed.Client(cluster), cluster
        except BaseException:
            cluster.close()
            raise

    if threading.current_thread() is not threading.main_thread():
        return start()
    result: list[Any] = []

    def run() -> None:
        try:
            result.append(start())
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread
            result.append(exc)

    before = {p.pid for p in multiprocessing.active_children()}
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    starter = threading.Thread(target=run, name="meshgrasp-dask-start", daemon=True)
    try:
        starter.start()
        while starter.is_alive() and len(
                {p.pid for p in multiprocessing.active_children()} - before) < workers:
            time.sleep(0.01)
    finally:
        signal.signal(signal.SIGINT, previous)
    try:
        while starter.is_alive():
            starter.join(0.1)
    except BaseException:  # Ctrl-C while the workers connect: close what was started
        starter.join()
        if result and not isinstance(result[0], BaseException):
            for item in result[0]:
                with contextlib.suppress(Exception):
                    item.close()
        raise
    if isinstance(result[0], BaseException):
        raise result[0]
    return result[0]


@contextlib.contextmanager
def quiet_distributed(level: int = logging.WARNING) -> Iterator[None]:
    """``distributed``'s messages below ``level`` (INFO: dozens per local cluster)
    silenced in the block, unless the root logger is at DEBUG; its level is restored
    afterwards. ``logging.ERROR`` while a run stopped by Ctrl-C closes its cluster: the
    workers are stopped mid-task on purpose, and their nannies' warnings about it
    ("still alive after 4.0 seconds, killing") are no news."""
    with contextlib.suppress(ImportError):
        import distributed  # noqa: F401 - its import sets its loggers' levels: first
    log = logging.getLogger("distributed")
    if logging.getLogger().getEffectiveLevel() <= logging.DEBUG:
        yield
        return
    old = log.level
    log.setLevel(max(old, level))
    try:
        yield
    finally:
        log.setLevel(old)


class DaskWatch:
    """Follows a Dask cluster: the threads of its connected workers (how many tasks to keep
    in flight), said once when the last worker goes and when one is back."""

    POLL = 1.0  # seconds between polls of the scheduler

    def __init__(self, client: Any, timeout: float | None,
                 on_workers: Callable[[int], None] | None) -> None:
        self.client, self.timeout, self.on_workers = client, timeout, on_workers
        self.address = getattr(client.scheduler, "address", "?")
        self.workers: int | None = None
        self.threads = 0
        self.polled = -math.inf
        self.alone_since: float | None = None
        dashboard = None
        with contextlib.suppress(Exception):  # no dashboard (bokeh missing, disabled)
            dashboard = client.dashboard_link
        logger.info("Dask scheduler %s%s", self.address,
                    f", dashboard {dashboard}" if dashboard else "")

    def slots(self, now: float) -> int:
        """Tasks to keep in flight now (0 while no worker is connected)."""
        if now - self.polled >= self.POLL:
            self.polled = now
            nthreads = self.client.nthreads()
            self._seen(len(nthreads), sum(nthreads.values()), now)
        if (self.workers == 0 and self.timeout is not None and self.alone_since is not None
                and now - self.alone_since > self.timeout):
            raise NoWorkerError(
                f"no Dask worker has been connected to {self.address} for "
                f"{now - self.alone_since:.0f} s (timeout={self.timeout:g}); stopped, the "
                "finished tasks are kept")
        return self.threads

    def _seen(self, workers: int, threads: int, now: float) -> None:
        previous, self.workers, self.threads = self.workers, workers, threads
        if workers == previous:
            return
        if workers == 0:
            self.alone_since = now
            logger.warning("no worker is connected to the Dask scheduler at %s; waiting for "
                           "one%s", self.address,
                           "" if self.timeout is None else
                           f" (at most {self.timeout:g} s, the timeout)")
        elif previous == 0:
            self.alone_since = None
            logger.warning("%d Dask worker%s connected again; going on", workers,
                           "s" if workers > 1 else "")
        else:
            logger.info("Dask cluster: %d worker%s, %d threads", workers,
                        "s" if workers > 1 else "", threads)
        if self.on_workers is not None:
            self.on_workers(workers)
