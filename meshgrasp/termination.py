"""SIGTERM stops a run the way Ctrl-C does.

Python's default action for SIGTERM (``kill PID``) ends the process at once: no ``finally``
block, no ``atexit`` hook runs, so a process pool's workers and multiprocessing's resource
tracker are left running and the run's records are not written. Within
:func:`sigterm_raises` SIGTERM raises :class:`Terminated` in the main thread instead, a
``KeyboardInterrupt``: whatever cleans up after Ctrl-C cleans up after ``kill`` too. The
``meshgrasp`` command line holds it for the whole command (exit status 143, 128 + 15, as
a shell reports a process ended by SIGTERM); :func:`meshgrasp.dataset.executors.run_tasks` holds it
while it runs, for library users.

The command line holds :func:`command_signals` instead, which adds SIGINT to the same
rule and a watchdog for native code: Python runs a signal handler only between bytecodes,
so during one long C call (a qhull hull of tens of thousands of points, minutes) neither
Ctrl-C nor ``kill`` would do anything. The first SIGINT or SIGTERM is recorded at once (the
C-level handler writes it to :func:`signal.set_wakeup_fd`'s pipe, read by a daemon thread);
when the main thread has not started unwinding :data:`STUCK_GRACE` seconds later, the
thread writes the command's one-line message to stderr and ends the process with status
128 + signum (:func:`os._exit`: no traceback, and no output half-written by the main
thread). A pool's workers then end with their parent (:mod:`meshgrasp._lifeline`). The
watchdog needs native code that releases the GIL (qhull, numpy's large operations, fcl do);
one that holds it blocks every Python thread, and then only SIGKILL helps.

No numpy here: imported by the command line and by spawned workers before they limit
their threads.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["Terminated", "sigterm_raises", "command_signals", "exit_status", "EXIT_SIGTERM",
           "EXIT_SIGINT", "STUCK_GRACE"]

#: Seconds the main thread has, after the first SIGINT or SIGTERM, to start unwinding
#: (its handler ran) before :func:`command_signals`' watchdog ends the process.
STUCK_GRACE = 2.0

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


def exit_status(signum: int) -> int:
    """The exit status a shell reports for a process ended by ``signum``: 128 + signum."""
    return 128 + int(signum)


_ENDING = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def command_signals(message: Callable[[int], str], *,
                    grace: float = STUCK_GRACE) -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM end the command, even inside native code.

    The first SIGINT raises ``KeyboardInterrupt`` and the first SIGTERM :class:`Terminated`
    in the main thread at its next bytecode; later ones are ignored while it unwinds (the
    cleanup is not cut short; SIGKILL still ends the process). When the main thread is in
    a long native call, so that the handler has not run ``grace`` seconds after the
    signal arrived, a watchdog thread writes ``message(signum)`` and a newline to stderr
    and ends the process with :func:`exit_status` (module docstring).

    Only in the main thread, and only where SIGTERM has its default action and SIGINT
    Python's default handler (nobody else handles them): otherwise the block runs with
    :func:`sigterm_raises` alone. The previous handlers and wakeup fd are restored after.

    Parameters
    ----------
    message : callable
        ``message(signum) -> str``, the one line to print when the watchdog ends the
        process (the command line's own "interrupted" line).
    grace : float
        Seconds, > 0.
    """
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        with sigterm_raises():
            yield
        return
    handled = threading.Event()

    def on_signal(signum: int, frame: Any) -> None:
        if handled.is_set():
            return
        handled.set()
        raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt

    read_end, write_end = os.pipe()
    os.set_blocking(write_end, False)  # set_wakeup_fd's rule: a signal never blocks
    watchdog = threading.Thread(target=_watch_signals,
                                args=(read_end, handled, message, grace),
                                name="meshgrasp-signal-watchdog", daemon=True)
    old = {signum: signal.getsignal(signum) for signum in _ENDING}
    for signum in _ENDING:
        signal.signal(signum, on_signal)
    old_fd = signal.set_wakeup_fd(write_end)
    watchdog.start()
    try:
        yield
    finally:
        signal.set_wakeup_fd(old_fd)
        for signum, handler in old.items():
            signal.signal(signum, handler)
        os.close(write_end)  # the watchdog reads the end of its pipe and returns
        watchdog.join(timeout=1.0)


def _watch_signals(read_end: int, handled: threading.Event, message: Callable[[int], str],
                   grace: float) -> None:
    """The watchdog of :func:`command_signals`: reads the signal numbers the C-level
    handler writes; ends the process when the main thread has not handled the first
    SIGINT or SIGTERM in ``grace`` seconds."""
    try:
        while True:
            try:
                data = os.read(read_end, 64)
            except InterruptedError:  # pragma: no cover - PEP 475 retries; belt and braces
                continue
            if not data:
                return  # the block ended
            ending = [b for b in data if b in _ENDING]
            if not ending or handled.is_set():
                continue
            if handled.wait(grace):
                continue  # the main thread is unwinding: its cleanup goes on
            signum = ending[0]
            with contextlib.suppress(OSError):
                os.write(2, (message(signum) + "\n").encode(errors="replace"))
            os._exit(exit_status(signum))
    finally:
        os.close(read_end)
