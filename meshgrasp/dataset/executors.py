"""Running independent tasks on a local process pool, a Dask cluster or in this process.

:func:`run_tasks` runs one picklable function on every task behind the
``concurrent.futures`` interface and hands each task's outcome to a callback exactly once:
the function's return value, or a :class:`TaskFailure` when the task never returned one.

Executors
---------
``"process"`` (default): ``concurrent.futures.ProcessPoolExecutor`` with
``max_tasks_per_child`` tasks per worker process and ``OMP_NUM_THREADS=1`` (also OpenBLAS
and MKL) in every worker from its start, so OpenMP code (CoACD) and BLAS do not
oversubscribe the cores; an optional ``warmup`` function runs once per worker, before its
first task, so import time is not charged to a task or its timeout. A worker ends when the
process that started it does, even when that one is killed outright (``kill -9``): it runs
no task and writes no file for a run that is gone (:mod:`meshgrasp._lifeline`).

Workers start from a **forkserver** on Linux (:data:`START_METHOD`): one fresh
single-threaded server process, started once per process (:func:`start_forkserver`),
imports the modules a run names in ``preload`` once, and forks each worker (and each
replacement after ``max_tasks_per_child`` tasks or a crash) from that state in
milliseconds; a spawned worker imports them again, a second or more each. The isolation is
a spawned worker's: nothing of the run's process is inherited (no threads, no open files,
no state), a worker that dies takes only itself down. The server dies with the run's
process (the kernel's death signal, when started from the main thread), and the workers
with the server and, through their watchdog, with the run's process. The forkserver, its
preload list and its environment are Python's, one per process: a forkserver that other
code of the process started first is used as it is. Elsewhere (macOS, Windows) workers are
spawned.
``"dask"``: ``distributed.Client(scheduler).get_executor()`` (``pip install
meshgrasp[dask]``); ``scheduler`` is an address (``"tcp://host:8786"``), a ``Client`` or a
cluster object, or None for a local cluster of ``workers`` single-threaded processes.
``"serial"``: in this process, one task after the other (debugging, profiling).

A Dask cluster
--------------
Tasks run on workers that may be other machines, started in other folders: whatever a
task names (files it reads or writes) must be an absolute path on a filesystem every
worker sees at that path. The run follows the cluster: it keeps as many tasks in flight as
the connected workers have threads, polled about once a second, so a worker that joins
later gets work and a cluster that shrinks is not flooded. When no worker is connected it
says so once (a warning) and waits, with the clocks of the tasks in flight stopped, until
a worker connects again, or raises :class:`NoWorkerError` once no worker has been
connected for ``timeout`` seconds (when a timeout is set). The scheduler's address and
dashboard link are logged once (INFO); ``distributed``'s own INFO messages are silenced
while the run goes on (shown at DEBUG level, ``meshgrasp -vv``). ``on_workers`` hears the
number of connected workers whenever it changes. A local cluster's worker processes
ignore SIGINT: Ctrl-C reaches the whole process group, and this process stops the run and
closes the cluster, with no traceback and no warning from the workers or their nannies.

Crashes and timeouts
--------------------
A worker process that dies (a native abort, a segfault, the OOM killer) breaks a process
pool: the pool is recreated and the tasks that were in flight are retried one at a time in
a fresh pool, so only the task that kills its worker again fails, as ``"crashed"``. A pool
that cannot start a worker (its forkserver died, killed or out of memory, as it was asked
for one; or the pool broke between two submits) is replaced the same way, with the
forkserver started again; :class:`PoolStartError` ends the run when that happens
:data:`MAX_POOL_STARTS` times in a row (waiting a little longer after each). Dask
retries a task whose worker died on other workers itself
(``distributed.scheduler.allowed-failures``) and then raises ``KilledWorker``, also a
``"crashed"`` failure. ``timeout`` (seconds per task) is meant to be enforced inside the
task with :func:`time_limit`; as a backstop for native code that never returns to Python,
the parent gives up on a task ``max(5, timeout / 2)`` seconds after its deadline: it kills
the process pool's workers (the other tasks in flight are resubmitted) or, with Dask,
cancels the task (a running thread cannot be killed).

A task's clock starts when a worker starts running it, not when it is submitted: in a
process pool each task first posts its id and start time on a pipe the workers inherit
through the pool initializer, and the parent reads the pipe in its wait loop. A task whose
worker is still starting (spawning, importing, warming up: seconds on a loaded machine) or
is still busy has no clock running. The post is one small write to a pipe (atomic, no lock,
no feeder thread), so it reaches the parent even if native code holding the GIL follows and
even if a worker is killed at any moment. With Dask the clock starts at submission (Dask
says nothing to the client when a task starts); at most as many tasks as the connected
workers have threads are in flight, so this is only a worker's pick-up time, but a worker
that is still starting is charged to the task. While no worker is connected the clocks of
the tasks in flight stop; they start again from zero when one connects.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import functools
import itertools
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from meshgrasp._lifeline import FORKSERVER_ENV, die_with_parent
from meshgrasp._strict_json import dumps as json_dumps
from meshgrasp.dataset._dask_cluster import (
    DaskWatch,
    NoWorkerError,
    check_scheduler_address,
    dask_client,
    import_distributed,
    quiet_distributed,
)
from meshgrasp.limits import MAX_WORKERS
from meshgrasp.termination import sigterm_raises

# A worker's thread counts are set in its environment before it starts (_child_environment):
# whatever it imports first, numpy's OpenBLAS reads them.

logger = logging.getLogger(__name__)

__all__ = ["EXECUTORS", "START_METHOD", "THREAD_VARS", "TaskFailure", "TaskTimeout",
           "NoWorkerError", "PoolStartError", "check_executor", "run_tasks", "start_forkserver",
           "time_limit", "prepare_worker"]

EXECUTORS = ("process", "dask", "serial")
#: The thread-count variables every pool worker has at "1" from its start.
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

#: How the process pool starts its workers: ``"forkserver"`` on Linux, ``"spawn"``
#: elsewhere (module docstring).
START_METHOD = ("forkserver" if sys.platform.startswith("linux")
                and "forkserver" in multiprocessing.get_all_start_methods() else "spawn")

#: The module the forkserver imports first (:func:`meshgrasp._lifeline.forkserver_setup`).
_FORKSERVER_SETUP = "meshgrasp._forkserver"


def check_executor(executor: str, scheduler: Any = None) -> None:
    """Check an executor's name and its scheduler before any file is written.

    Parameters
    ----------
    executor : {"process", "dask", "serial"}
    scheduler : str, distributed.Client or None
        Only with ``"dask"``; a malformed ``tcp://`` address is refused here.

    Raises
    ------
    ValueError
        An unknown executor, a scheduler without Dask, a malformed address.
    ImportError
        ``"dask"`` without Dask distributed, with its install hint.
    """
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if scheduler is not None and executor != "dask":
        raise ValueError("scheduler is only used with executor='dask'")
    if executor == "dask":
        import_distributed()  # the install hint before the output folder is made
    check_scheduler_address(scheduler)


# One process at a time changes the environment its children start with.
_environment_lock = threading.Lock()


@contextlib.contextmanager
def _child_environment(extra: dict[str, str]) -> Iterator[None]:
    """The environment of the processes started in the block: one OpenMP/BLAS thread and
    ``extra``; this process's own is put back after (under a lock)."""
    values = {**{var: "1" for var in THREAD_VARS}, **extra}
    with _environment_lock:
        saved = {var: os.environ.get(var) for var in values}
        os.environ.update(values)
        try:
            yield
        finally:
            for var, value in saved.items():
                if value is None:
                    os.environ.pop(var, None)
                else:
                    os.environ[var] = value


def start_forkserver(preload: Sequence[str] = ()) -> bool:
    """Start the process pool's forkserver now, so its imports overlap this process's work.

    Returns at once: the server imports ``preload`` in the background, and the first
    worker asked of it waits until it has. Nothing happens where the pool spawns its
    workers (:data:`START_METHOD`) or when the server runs already (its preload list is
    fixed when it starts). :func:`run_tasks` calls it too.

    Parameters
    ----------
    preload : sequence of str
        Modules the server imports (an ``ImportError`` is ignored): what every worker
        imports anyway, e.g. ``("trimesh", "h5py")``. numpy's and OpenMP's thread counts
        are set before any of them (one each).

    Returns
    -------
    bool
        Whether the pool forks its workers from a forkserver.
    """
    if START_METHOD != "forkserver":
        return False
    from multiprocessing import forkserver, resource_tracker

    forkserver.set_forkserver_preload([_FORKSERVER_SETUP, *preload])
    # The kernel's death signal follows the thread that starts the server: asked for only
    # from the main thread, which outlives every run.
    main = threading.current_thread() is threading.main_thread()
    marker = json_dumps([os.getpid(), main, [str(p) for p in sys.path]])
    # the server's start starts the resource tracker first, and that start unblocks SIGINT
    # (CPython blocks it likewise for the tracker): started before the block. After a
    # kill -9 of this process the tracker removes the pools' semaphores, without its
    # UserWarning about them on the user's terminal.
    with _child_environment({"PYTHONWARNINGS": _quiet_tracker_warnings()}):
        resource_tracker.ensure_running()
    with _child_environment({FORKSERVER_ENV: marker}), _sigint_blocked_for_children(main):
        forkserver.ensure_running()
    return True


def _quiet_tracker_warnings() -> str:
    """``PYTHONWARNINGS`` for multiprocessing's resource tracker: this process's, and its
    warnings about what it cleans up ignored (it cleans up after a run killed outright)."""
    ours = "ignore::UserWarning:multiprocessing.resource_tracker"
    theirs = os.environ.get("PYTHONWARNINGS", "")
    return f"{theirs},{ours}" if theirs else ours


@contextlib.contextmanager
def _sigint_blocked_for_children(main: bool) -> Iterator[None]:
    """Processes started in the block (from the main thread) start with SIGINT blocked:
    the signal mask, unlike a handler, survives exec, and Python does not unblock it, so a
    Ctrl-C while the server starts Python stays pending there (no traceback of its own)
    until :func:`meshgrasp._lifeline.forkserver_setup` ignores and unblocks it.

    Only this thread's mask changes, never the process's SIGINT handler: a Ctrl-C that
    arrives meanwhile is taken by another thread of this process (the signal watchdog, a
    progress bar's monitor) or waits until the block ends, and stops the run either way.
    (Ignoring SIGINT here instead would drop it when another thread received it.)"""
    if not main:
        yield
        return
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


@dataclasses.dataclass(frozen=True)
class TaskFailure:
    """Why a task gave no result.

    Attributes
    ----------
    status : {"crashed", "timeout", "failed"}
        Its worker died (also when retried alone), it outran the backstop, or the executor
        raised (e.g. the function raised, or could not be pickled).
    error_type : str
        ``"WorkerCrash"``, ``"TimeoutError"`` or the exception's class name.
    message : str
        What happened, for people.
    """

    status: str
    error_type: str
    message: str


class PoolStartError(ChildProcessError):
    """The process pool could not start a worker :data:`MAX_POOL_STARTS` times in a
    row (its forkserver died each time it was asked for one): an ``OSError``, which the
    command line reports in one line."""


class TaskTimeout(BaseException):
    """Raised inside a task by :func:`time_limit` (a BaseException: library code that
    catches ``Exception`` must not swallow it)."""


@contextlib.contextmanager
def time_limit(seconds: float | None) -> Iterator[None]:
    """Raise :class:`TaskTimeout` in the block after ``seconds`` (SIGALRM).

    Only in the main thread of a process on a platform with ``signal.setitimer`` (process
    and serial executors); elsewhere (Dask's worker threads) and for None it does nothing.
    """
    if (seconds is None or not hasattr(signal, "setitimer")
            or threading.current_thread() is not threading.main_thread()):
        yield
        return

    def on_alarm(signum: int, frame: Any) -> None:
        raise TaskTimeout

    old_handler = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old_handler)


def prepare_worker() -> bool:
    """In a worker process (a pool's or Dask's), one OpenMP/BLAS thread unless set.

    Returns
    -------
    bool
        Whether this is a worker process (not the user's).
    """
    if multiprocessing.parent_process() is None:
        return False
    for var in THREAD_VARS:
        os.environ.setdefault(var, "1")
    return True


def _dask_task(fn: Callable[[Any], Any], task: Any) -> Any:
    """On a Dask worker: ``fn(task)``. A run stopped by Ctrl-C cancels its tasks on
    purpose, so the worker's warning about each ("Async instruction ... ended with
    CancelledError") is silenced first."""
    logging.getLogger("distributed.worker.state_machine").setLevel(logging.ERROR)
    return fn(task)


# In a pool worker: where tasks report that they start (set by the pool initializer).
_started_pipe: list[Any] = []


def _init_worker(warmup: Callable[[], Any] | None, started: Any = None,
                 parent_pid: int | None = None, method: str = "spawn") -> None:
    """Process-pool initializer: end with the run's process (``parent_pid``; started by
    ``method``), one OpenMP/BLAS thread, the start pipe, then ``warmup``."""
    if parent_pid is not None:
        run = multiprocessing.parent_process()
        if method == "forkserver" and run is not None and run.sentinel is not None:
            # forked by the server (which ends with the run's process): end with the
            # server, and with the run's process through its sentinel
            die_with_parent(os.getppid(), sentinel=run.sentinel)
        else:
            die_with_parent(parent_pid)
    # Ctrl-C reaches the whole process group: the parent stops the run and kills its
    # workers, so a worker must not print a KeyboardInterrupt traceback of its own.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for var in THREAD_VARS:
        os.environ[var] = "1"
    if started is not None:
        _started_pipe[:] = [started]
    if warmup is None:
        return
    try:
        warmup()
    except Exception:  # noqa: BLE001 - never let warm-up break the pool; tasks will tell
        logger.debug("worker warm-up failed", exc_info=True)


class _SerialExecutor(cf.Executor):
    """Runs each task at submission, in this process (no isolation)."""

    def submit(self, fn: Callable, /, *args: Any, **kwargs: Any) -> cf.Future:
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller like a pool would
            fut.set_exception(exc)
        return fut


def _run_reporting_start(task_id: int, fn: Callable[[Any], Any], task: Any) -> Any:
    """In a pool worker: post ``(task_id, time.time())`` to the parent, then ``fn(task)``.

    The arguments are unpickled (and ``fn``'s module imported) before this runs, so the
    task's clock does not include them.
    """
    for pipe in _started_pipe:
        with contextlib.suppress(OSError):  # parent gone: nobody is timing us
            pipe.send((task_id, time.time()))
    return fn(task)


class _OneThreadSpawnProcess(multiprocessing.context.SpawnProcess):
    """A spawned process that starts with one OpenMP/BLAS thread (its first imports,
    numpy's among them, run before any code of ours)."""

    @staticmethod
    def _Popen(process_obj: Any) -> Any:  # noqa: N802 - multiprocessing's name
        with _child_environment({}):
            return multiprocessing.context.SpawnProcess._Popen(process_obj)


class _OneThreadSpawnContext(multiprocessing.context.SpawnContext):
    Process = _OneThreadSpawnProcess


def _pool_context() -> Any:
    """The start method's context: the forkserver's (started with one thread by
    :func:`start_forkserver`) or spawn's."""
    if START_METHOD == "forkserver":
        return multiprocessing.get_context("forkserver")
    return _OneThreadSpawnContext()


def _process_pool(workers: int, max_tasks_per_child: int | None,
                  warmup: Callable[[], Any] | None, started: Any,
                  preload: Sequence[str] = ()) -> cf.Executor:
    # a forkserver that died (killed, out of memory) is started again, with its setup
    start_forkserver(preload)
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=_pool_context(),
                                  initializer=_init_worker,
                                  initargs=(warmup, started, os.getpid(), START_METHOD),
                                  max_tasks_per_child=max_tasks_per_child)


def _kill_pool(pool: cf.Executor) -> None:
    """Kill a process pool's workers (a hung native call ignores everything else) and
    reap them, so none outlives this process."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for proc in procs:
        with contextlib.suppress(Exception):  # already gone
            proc.kill()
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.join(timeout=5)


def _backstop_after(timeout: float) -> float:
    """Seconds after a task starts at which the parent gives up on it."""
    return timeout + max(5.0, timeout / 2)


@dataclasses.dataclass
class _Flight:
    """A task in flight: ``started`` (``time.monotonic()``) is None until it starts."""

    task: Any
    task_id: int
    isolated: bool
    submitted: float
    started: float | None = None


def _read_starts(reader: Any, flights: Sequence[_Flight]) -> None:
    """Start the clocks of the tasks whose start a worker posted on ``reader``."""
    by_id = {f.task_id: f for f in flights}
    now, wall = time.monotonic(), time.time()
    while reader.poll(0):
        task_id, posted = reader.recv()
        flight = by_id.get(task_id)  # None: finished, or from a pool killed since
        if flight is not None and flight.started is None:
            # Back-dated by the time the post waited for this loop, but never to before
            # submission (a wall clock that jumps moves a clock by no more than that).
            flight.started = max(flight.submitted, now - max(0.0, wall - posted))


#: Pools in a row that could not start a worker before the run gives up
#: (:class:`PoolStartError`).
MAX_POOL_STARTS = 5

#: Seconds waited after the k-th failed start in a row, times k: a forkserver killed a
#: moment ago may not have ended yet (it refuses connections, and is not restarted, until
#: it has).
POOL_START_BACKOFF = 0.25

#: What a process pool's submit raises when it cannot start a worker: the pool broke
#: meanwhile (a worker died), or the forkserver that forks the workers died while asked
#: for one (killed, out of memory: ``EOFError`` from its pipe).
_SPAWN_ERRORS = (cf.BrokenExecutor, EOFError, ConnectionError)

_CRASHED_ALONE = ("the worker process died while on this task (a native abort, segfault or "
                  "out of memory), also when retried alone")


def run_tasks(tasks: Sequence[Any], fn: Callable[[Any], Any], *,
              on_result: Callable[[Any, Any], None], executor: str = "process",
              workers: int = 1, scheduler: Any = None, max_tasks_per_child: int | None = None,
              timeout: float | None = None, warmup: Callable[[], Any] | None = None,
              on_workers: Callable[[int], None] | None = None,
              preload: Sequence[str] = ()) -> None:
    """Run ``fn(task)`` for every task; call ``on_result(task, outcome)`` once per task.

    Parameters
    ----------
    tasks : sequence
        Picklable task arguments, submitted in this order.
    fn : callable
        Picklable (a module-level function or a ``functools.partial`` of one) for the
        process and Dask executors.
    on_result : callable
        Called in this thread with the task and ``fn``'s return value, or a
        :class:`TaskFailure` when there is none, as outcomes arrive.
    executor : {"process", "dask", "serial"}
        Where tasks run (module docstring).
    workers : int
        Worker processes (process pool; local Dask cluster size), 1 to
        :data:`meshgrasp.limits.MAX_WORKERS` (256).
    scheduler : str, distributed.Client, cluster or None
        Dask only: the scheduler to use; None starts a local cluster.
    max_tasks_per_child : int or None
        Tasks a pool worker runs before it is replaced (process executor).
    timeout : float or None
        Seconds a task may take; the parent's backstop (module docstring). None: no limit.
    warmup : callable, optional
        Picklable; run once in every pool worker before its first task.
    on_workers : callable, optional
        Called in this thread with the number of workers: once at the start for the
        process pool (``workers``) and serial (1) executors; with Dask, whenever the
        number of connected workers changes (module docstring).
    preload : sequence of str
        Process pool: modules its forkserver imports once for all workers
        (:func:`start_forkserver`; ignored where workers are spawned, or when the server
        runs already).

    Raises
    ------
    NoWorkerError
        Dask only: no worker was connected for ``timeout`` seconds.

    Notes
    -----
    Ctrl-C (``KeyboardInterrupt``) and, called from the main thread, SIGTERM
    (:mod:`meshgrasp.termination`) stop the run: the pool's workers are killed and reaped,
    the tasks in flight get no outcome, and the exception propagates.
    """
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if (isinstance(workers, bool) or not isinstance(workers, int)
            or not 1 <= workers <= MAX_WORKERS):
        raise ValueError(f"workers must be an integer from 1 to {MAX_WORKERS}, "
                         f"got {workers!r}")
    quiet = quiet_distributed() if executor == "dask" else contextlib.nullcontext()
    with sigterm_raises(), quiet:
        if executor == "dask":
            backend = _dask_backend(scheduler, workers, timeout, on_workers)
        elif executor == "process":
            start_forkserver(preload)
            backend = _process_backend(workers, max_tasks_per_child, warmup, preload)
        else:
            backend = _Backend(make=_SerialExecutor, slots=1)
        if backend.watch is None and on_workers is not None:
            on_workers(backend.slots)
        run = _Run(tasks, fn, backend, on_result, timeout)
        stopped = True  # by Ctrl-C, SIGTERM or an error: the cluster's workers mid-task
        try:
            run.loop()
            stopped = False
        finally:
            with (quiet_distributed(logging.ERROR) if stopped and executor == "dask"
                  else contextlib.nullcontext()):
                run.close()


@dataclasses.dataclass
class _Backend:
    """One executor kind: how to make its pool, and what the run loop needs of it."""

    make: Callable[[], cf.Executor]
    slots: int  # tasks kept in flight (Dask: the watch's count, every time round)
    starts: Any = None  # process pool: the pipe on which workers post the tasks they start
    watch: DaskWatch | None = None  # Dask: follows the cluster
    killable: bool = False  # process pool: a task past its backstop is stopped by a kill
    closers: list[Any] = dataclasses.field(default_factory=list)


def _process_backend(workers: int, max_tasks_per_child: int | None,
                     warmup: Callable[[], Any] | None, preload: Sequence[str] = ()
                     ) -> _Backend:
    # One pipe for the whole run: a new pool's workers inherit it too, and posts from a
    # killed pool name tasks that are no longer in flight.
    starts, started = _pool_context().Pipe(duplex=False)
    return _Backend(make=functools.partial(_process_pool, workers, max_tasks_per_child,
                                           warmup, started, preload),
                    slots=workers, starts=starts, killable=True, closers=[started, starts])


def _dask_backend(scheduler: Any, workers: int, timeout: float | None,
                  on_workers: Callable[[int], None] | None) -> _Backend:
    client, closers = dask_client(scheduler, workers)
    return _Backend(make=client.get_executor, slots=0,
                    watch=DaskWatch(client, timeout, on_workers), closers=closers)


class _Run:
    """One run's state: tasks queued, suspects (in flight when a worker died: retried one
    by one), tasks in flight and the pool they run on."""

    def __init__(self, tasks: Sequence[Any], fn: Callable[[Any], Any], backend: _Backend,
                 on_result: Callable[[Any, Any], None], timeout: float | None) -> None:
        self.fn, self.backend, self.on_result, self.timeout = fn, backend, on_result, timeout
        self.backstop = None if timeout is None else _backstop_after(timeout)
        self.queue: deque[Any] = deque(tasks)
        self.suspects: deque[Any] = deque()
        self.inflight: dict[cf.Future, _Flight] = {}
        self.task_ids = itertools.count()
        self.pool = backend.make()
        self.failed_starts = 0  # pools in a row that could not start a worker

    def loop(self) -> None:
        """Submit, collect and police tasks until every task has its outcome."""
        slots = self.backend.slots
        while self.queue or self.suspects or self.inflight:
            if self.backend.watch is not None:
                slots = self.follow_cluster(self.backend.watch)
            if not self.fill(slots):  # the pool cannot start a worker: a new pool
                self.replace_pool(True)
                continue
            if not self.inflight:  # a cluster with no worker: wait for one
                time.sleep(0.5)
                continue
            done, _ = cf.wait(list(self.inflight), timeout=0.5,
                              return_when=cf.FIRST_COMPLETED)
            broken = self.collect(done)
            if self.backend.starts is not None:
                _read_starts(self.backend.starts, list(self.inflight.values()))
            killed = self.expire()
            if broken or killed:
                self.replace_pool(broken)

    def follow_cluster(self, watch: DaskWatch) -> int:
        """Dask: the tasks to keep in flight now; the clocks of the tasks in flight stop
        while no worker is connected and start again when one is."""
        now = time.monotonic()
        slots = watch.slots(now)
        for flight in self.inflight.values():
            if slots == 0:
                flight.started = None  # no worker to run it: its clock stops
            elif flight.started is None:
                flight.started = now
        return slots

    def submit(self, task: Any, isolated: bool) -> bool:
        """Put ``task`` in flight; False when a process pool could not start a worker for
        it (the task is back at the head of its queue)."""
        now = time.monotonic()
        task_id = next(self.task_ids)
        if self.backend.watch is not None:  # Dask: no start report, the clock runs
            fut, started_at = self.pool.submit(_dask_task, self.fn, task), now
        elif self.backend.starts is None:  # serial: the same
            fut, started_at = self.pool.submit(self.fn, task), now
        else:
            try:
                fut = self.pool.submit(_run_reporting_start, task_id, self.fn, task)
            except _SPAWN_ERRORS as exc:
                (self.suspects if isolated else self.queue).appendleft(task)
                self.failed_starts += 1
                logger.debug("the process pool could not start a worker", exc_info=True)
                if self.failed_starts >= MAX_POOL_STARTS:
                    raise PoolStartError(
                        f"the process pool could not start a worker {self.failed_starts} "
                        f"times in a row ({type(exc).__name__}: {exc}; its forkserver "
                        "died?); finished tasks are kept") from None
                time.sleep(POOL_START_BACKOFF * self.failed_starts)
                return False
            started_at = None
        self.failed_starts = 0
        self.inflight[fut] = _Flight(task, task_id, isolated, now, started_at)
        return True

    def fill(self, slots: int) -> bool:
        """A suspect runs alone; otherwise queued tasks fill the free slots. False when
        the pool could not start a worker (it must be replaced)."""
        if self.suspects:
            if not self.inflight:
                return self.submit(self.suspects.popleft(), True)
        else:
            while self.queue and len(self.inflight) < slots:
                if not self.submit(self.queue.popleft(), False):
                    return False
        return True

    def collect(self, done: set[cf.Future]) -> bool:
        """Hand out the outcomes of the ``done`` futures; whether the pool broke."""
        broken = False
        for fut in done:
            flight = self.inflight.pop(fut)
            task = flight.task
            try:
                outcome = fut.result()
            except cf.process.BrokenProcessPool:
                broken = True
                if not flight.isolated:
                    self.suspects.append(task)
                    continue
                outcome = TaskFailure("crashed", "WorkerCrash", _CRASHED_ALONE)
            except cf.CancelledError:  # cancelled outside this loop (e.g. by Dask)
                self.queue.appendleft(task)
                continue
            except Exception as exc:  # noqa: BLE001 - e.g. dask's KilledWorker
                if type(exc).__name__ == "KilledWorker":
                    outcome = TaskFailure("crashed", "WorkerCrash", str(exc) or repr(exc))
                else:
                    outcome = TaskFailure("failed", type(exc).__name__, str(exc) or repr(exc))
            self.on_result(task, outcome)
        return broken

    def expire(self) -> bool:
        """Give up on the tasks past their backstop; whether the pool must be killed."""
        killed = False
        now = time.monotonic()
        for fut, flight in list(self.inflight.items()):
            if (self.backstop is None or flight.started is None or fut.done()
                    or now - flight.started < self.backstop):
                continue  # a future done since the wait is handled next time round
            del self.inflight[fut]
            how = ("worker killed" if self.backend.killable else
                   "given up on; a running Dask task cannot be stopped")
            self.on_result(flight.task, TaskFailure(
                "timeout", "TimeoutError", f"took more than {self.timeout:g} s ({how})"))
            if self.backend.killable:
                killed = True
            else:
                fut.cancel()
        return killed

    def replace_pool(self, broken: bool) -> None:
        """A new pool for a broken or killed one. After a crash, whoever was in flight is a
        suspect and is retried alone; after a timeout kill the others are innocent."""
        others = [flight.task for flight in self.inflight.values()]
        if broken:
            self.suspects.extend(others)
        else:
            self.queue.extendleft(reversed(others))
        self.inflight.clear()
        _kill_pool(self.pool)
        self.pool = self.backend.make()

    def close(self) -> None:
        """Stop the pool (killed when tasks are still in flight) and close what the
        backend opened."""
        if self.backend.killable:
            if self.inflight:
                _kill_pool(self.pool)
            else:
                self.pool.shutdown(wait=True)
        for c in self.backend.closers:
            c.close()
