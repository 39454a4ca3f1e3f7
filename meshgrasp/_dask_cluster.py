"""The Dask side of :func:`meshgrasp.executors.run_tasks` (private): the client, the
cluster watch and ``distributed``'s log level; the behaviour is described in
:mod:`meshgrasp.executors`.

``distributed`` is imported only inside these functions (an optional dependency,
``pip install 'meshgrasp[dask]'``). Messages go to the ``meshgrasp.executors`` logger,
the one the executor's users (``meshgrasp generate``) set a level for.
"""

from __future__ import annotations

import contextlib
import logging
import math
from collections.abc import Callable, Iterator
from typing import Any

logger = logging.getLogger("meshgrasp.executors")

__all__ = ["NoWorkerError", "DaskWatch", "dask_client", "quiet_distributed"]


class NoWorkerError(ConnectionError):
    """No Dask worker was connected to the scheduler for longer than the run's timeout
    (public as :class:`meshgrasp.executors.NoWorkerError`)."""


def dask_client(scheduler: Any, workers: int) -> tuple[Any, list[Any]]:
    """A distributed Client for ``scheduler`` and what to close afterwards."""
    try:
        import distributed
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("executor='dask' needs Dask distributed: "
                          "pip install 'meshgrasp[dask]'") from exc
    if isinstance(scheduler, distributed.Client):
        return scheduler, []
    if scheduler is None:
        # The scheduler always serves HTTP: on a random port, not 8787 (maybe taken).
        cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                           processes=True, dashboard_address=":0")
        client = distributed.Client(cluster)
        return client, [client, cluster]
    client = distributed.Client(scheduler)
    return client, [client]


@contextlib.contextmanager
def quiet_distributed() -> Iterator[None]:
    """``distributed``'s INFO messages (dozens per local cluster) silenced in the block,
    unless the root logger is at DEBUG; its level is restored afterwards."""
    with contextlib.suppress(ImportError):
        import distributed  # noqa: F401 - its import sets its loggers' levels: first
    log = logging.getLogger("distributed")
    if logging.getLogger().getEffectiveLevel() <= logging.DEBUG:
        yield
        return
    old = log.level
    log.setLevel(max(old, logging.WARNING))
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
