"""A worker process ends when its parent does (private; used by the process pool's
initializer in :mod:`meshgrasp.dataset.executors`).

A process pool's workers are separate processes: when the parent is killed outright
(``kill -9``, the OOM killer) nothing tells them, and they would go on running tasks and
writing files for a run that no longer exists, holding multiprocessing's resource tracker
open too (it exits once every process that shares its pipe is gone). Two ways out, both
armed by :func:`die_with_parent`:

- Linux: ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` through ctypes
  (:func:`kernel_death_signal`): the kernel kills the worker the moment its parent ends,
  even inside native code that never returns to Python.
- Everywhere (and on Linux too, should the kernel's signal come from a thread that is
  not the one that ends): a daemon thread polls ``os.getppid()`` every
  :data:`POLL_SECONDS` and exits the process with status 1 once the parent it was started
  by is no longer its parent (a process whose parent ends is re-parented), or once a
  ``sentinel`` given to it is readable (multiprocessing's sentinel of the process that
  asked for this one, when that is not its parent: a forkserver's workers).

A process pool that forks its workers from a forkserver (Linux) adds a link: the workers'
parent is the server, not the run's process. The server is started with
:data:`FORKSERVER_ENV` in its environment and imports :mod:`meshgrasp._forkserver` first,
which runs :func:`forkserver_setup`: the kernel kills the server when the run's process
ends, and the kernel kills the workers when the server ends; each worker's watchdog also
watches the run's process itself (multiprocessing's sentinel of it).

No numpy here: imported by spawned workers and the forkserver before they limit their
threads.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import sys
import threading
import time
import types

logger = logging.getLogger("meshgrasp.dataset.executors")

__all__ = ["POLL_SECONDS", "FORKSERVER_ENV", "die_with_parent",
           "kernel_death_signal", "forkserver_setup"]

#: Seconds between two looks at the parent by the portable watchdog thread.
POLL_SECONDS = 0.5

#: The environment variable that makes a forkserver this run's: JSON ``[pid, death signal
#: wanted, sys.path]`` of the process that started it (:func:`forkserver_setup`).
FORKSERVER_ENV = "MESHGRASP_FORKSERVER_PARENT"

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def kernel_death_signal() -> bool:
    """Linux: ask the kernel to SIGKILL this process when its parent ends (when the thread
    that started it ends); whether it took. No thread is started."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return int(libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)) == 0
    except (OSError, AttributeError):  # no libc prctl: the watchdog thread still works
        return False


def _watch(parent_pid: int, sentinel: int | None) -> None:
    from multiprocessing.connection import wait

    while True:
        if os.getppid() != parent_pid:
            logger.debug("the parent process %d is gone: this worker exits", parent_pid)
            os._exit(1)  # no cleanup: nobody is waiting for this worker's results
        if sentinel is None:
            time.sleep(POLL_SECONDS)
        elif wait([sentinel], timeout=POLL_SECONDS):
            logger.debug("the process that started this worker is gone: it exits")
            os._exit(1)


def die_with_parent(parent_pid: int, *, sentinel: int | None = None) -> None:
    """End this process when the process ``parent_pid`` (its parent) ends.

    Parameters
    ----------
    parent_pid : int
        The parent's process id, as the parent saw it (``os.getpid()`` there) when it
        started this process: if it has already gone by now, this process exits at once.
    sentinel : int, optional
        A file descriptor that becomes readable when another process ends (for a
        forkserver's worker, ``multiprocessing.parent_process().sentinel``: the process that
        asked the server for it): this process ends with that one too (the watchdog
        thread; the kernel's signal follows the parent only).
    """
    kernel_death_signal()
    if os.getppid() != parent_pid:  # the parent ended before the kernel was asked
        os._exit(1)
    with contextlib.suppress(RuntimeError):  # interpreter shutting down: nothing to watch
        threading.Thread(target=_watch, args=(parent_pid, sentinel),
                         name="meshgrasp-lifeline", daemon=True).start()


def _pool_gone(exc: BaseException) -> bool:
    """Whether ``exc`` is a worker's failure to take over the pool that asked for it: the
    pool's semaphore no longer exists (``FileNotFoundError`` rebuilding it: the pool was
    shut down, by a Ctrl-C say, while the worker was being forked) or the process that
    asked for the worker went away while handing it over (``EOFError``), both raised while
    the worker unpickles what it was sent (``multiprocessing.spawn._main``)."""
    if not isinstance(exc, (FileNotFoundError, EOFError)):
        return False
    tb = exc.__traceback__
    while tb is not None:
        code = tb.tb_frame.f_code
        if code.co_name == "_main" and code.co_filename.endswith(
                os.path.join("multiprocessing", "spawn.py")):
            return True
        tb = tb.tb_next
    return False


def _quiet_when_the_pool_is_gone(kind: type[BaseException], exc: BaseException,
                                 tb: types.TracebackType | None) -> None:
    """The forkserver's (and so its workers') ``sys.excepthook``: a worker that starts
    after its pool was shut down (:func:`_pool_gone`) has nothing to do and ends without
    a traceback (the run that stopped prints its one line); any other error is printed as
    ever."""
    if _pool_gone(exc):
        logger.debug("a worker started after its pool was shut down: it exits (%s)", exc)
        return
    sys.__excepthook__(kind, exc, tb)


def forkserver_setup() -> None:
    """In a forkserver started with :data:`FORKSERVER_ENV`, before it preloads anything.

    Does nothing where the variable is absent or names a process other than this one's
    parent (anywhere but the server). In the server: the starting process's ``sys.path``
    (Python 3.11's forkserver does not take it), a ``meshgrasp`` found elsewhere on the
    way here dropped, so that the modules preloaded next are the ones that process would
    import; SIGINT ignored, as the server itself does
    later, so its workers start with it ignored (Ctrl-C reaches the whole process group:
    the run's process stops the run); a worker forked after its pool was shut down
    (a Ctrl-C while the pool starts) ends without a traceback
    (:func:`_quiet_when_the_pool_is_gone`); and, when asked, the kernel's SIGKILL when
    that process ends. No thread: the server forks its workers from one thread.
    """
    import json

    raw = os.environ.pop(FORKSERVER_ENV, None)
    if raw is None:
        return
    try:
        parent, die, path = json.loads(raw)
    except (ValueError, TypeError):
        return
    if parent != os.getppid():
        return
    here = getattr(sys.modules.get("meshgrasp"), "__file__", None)
    sys.path[:] = [str(p) for p in path]
    import importlib.util

    spec = importlib.util.find_spec("meshgrasp")
    if spec is not None and spec.origin != here:  # another meshgrasp than the run's
        for name in [m for m in sys.modules if m == "meshgrasp" or m.startswith("meshgrasp.")]:
            del sys.modules[name]
    sys.excepthook = _quiet_when_the_pool_is_gone
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # the run's process started this server with SIGINT blocked (a Ctrl-C meanwhile is
    # pending here): ignored now, so unblocking drops it
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    if die:
        kernel_death_signal()
        if os.getppid() != parent:  # it ended before the kernel was asked
            os._exit(1)
