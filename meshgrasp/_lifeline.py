"""A worker process ends when its parent does (private; used by the process pool's
initializer in :mod:`meshgrasp.dataset.executors`).

A process pool's workers are separate processes: when the parent is killed outright
(``kill -9``, the OOM killer) nothing tells them, and they would go on running tasks and
writing files for a run that no longer exists, holding multiprocessing's resource tracker
open too (it exits once every process that shares its pipe is gone). Two ways out, both
armed by :func:`die_with_parent`:

- Linux: ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` through ctypes: the kernel kills the worker
  the moment its parent ends, even inside native code that never returns to Python.
- Everywhere (and on Linux too, should the kernel's signal come from a thread that is
  not the one that ends): a daemon thread polls ``os.getppid()`` every
  :data:`POLL_SECONDS` and exits the process with status 1 once the parent it was started
  by is no longer its parent (a process whose parent ends is re-parented).

No numpy here: imported by spawned workers before they limit their threads.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import sys
import threading
import time

logger = logging.getLogger("meshgrasp.dataset.executors")

__all__ = ["POLL_SECONDS", "die_with_parent"]

#: Seconds between two looks at the parent by the portable watchdog thread.
POLL_SECONDS = 0.5

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _kernel_death_signal() -> bool:
    """Linux: ask the kernel to SIGKILL this process when its parent ends; whether it
    took."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return int(libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)) == 0
    except (OSError, AttributeError):  # no libc prctl: the watchdog thread still works
        return False


def _watch(parent_pid: int) -> None:
    while True:
        if os.getppid() != parent_pid:
            logger.debug("the parent process %d is gone: this worker exits", parent_pid)
            os._exit(1)  # no cleanup: nobody is waiting for this worker's results
        time.sleep(POLL_SECONDS)


def die_with_parent(parent_pid: int) -> None:
    """End this process when the process ``parent_pid`` (its parent) ends.

    Parameters
    ----------
    parent_pid : int
        The parent's process id, as the parent saw it (``os.getpid()`` there) when it
        started this process: if it has already gone by now, this process exits at once.
    """
    _kernel_death_signal()
    if os.getppid() != parent_pid:  # the parent ended before the kernel was asked
        os._exit(1)
    with contextlib.suppress(RuntimeError):  # interpreter shutting down: nothing to watch
        threading.Thread(target=_watch, args=(parent_pid,), name="meshgrasp-lifeline",
                         daemon=True).start()
