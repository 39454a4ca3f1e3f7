"""SIGTERM stops a run the way Ctrl-C does.

Python's default action for SIGTERM (``kill PID``) ends the process at once: no ``finally``
block, no ``atexit`` hook runs, so a process pool's workers and multiprocessing's resource
tracker are left running and the run's records are not written. Within
:func:`sigterm_raises` SIGTERM raises :class:`Terminated` in the main thread instead, a
``KeyboardInterrupt``: whatever cleans up after Ctrl-C cleans up after ``kill`` too. The
``meshgrasp`` command line holds it for the whole command (exit status 143, 128 + 15, as
a shell reports a process ended by SIGTERM); :func:`meshgrasp.executors.run_tasks` holds it
while it runs, for library users.

No numpy here: imported by the command line and by spawned workers before they limit
their threads.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from typing import Any

__all__ = ["Terminated", "sigterm_raises", "EXIT_SIGTERM", "EXIT_SIGINT"]

EXIT_SIGINT = 130  # 128 + SIGINT: what a shell reports for a process ended by Ctrl-C
EXIT_SIGTERM = 143  # 128 + SIGTERM


class Terminated(KeyboardInterrupt):
    """Raised in the main thread by SIGTERM inside :func:`sigterm_raises`."""


@contextlib.contextmanager
def sigterm_raises() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` in the main thread.

    Only when called in the main thread and SIGTERM has its default action (nobody else
    handles it); otherwise the block runs unchanged. Further SIGTERMs while the first one
    unwinds are ignored, so that the cleanup it starts is not cut short (SIGKILL still
    ends the process). The previous action is restored when the block ends.
    """
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL):
        yield
        return
    terminated = [False]

    def on_sigterm(signum: int, frame: Any) -> None:
        if terminated[0]:
            return
        terminated[0] = True
        raise Terminated

    signal.signal(signal.SIGTERM, on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
