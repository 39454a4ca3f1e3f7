"""SIGTERM inside sigterm_raises is a KeyboardInterrupt of its own kind, and only there;
command_signals ends the process even inside a long native call."""

import os
import signal

import pytest

from meshgrasp.termination import Terminated, sigterm_raises


def test_sigterm_raises_terminated_in_the_block_and_the_default_is_restored():
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    with pytest.raises(Terminated), sigterm_raises():
        os.kill(os.getpid(), signal.SIGTERM)
        signal.sigtimedwait([], 0)  # let the handler run (it runs between bytecodes)
    assert issubclass(Terminated, KeyboardInterrupt)  # what cleans up after Ctrl-C runs
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_someone_elses_sigterm_handler_is_left_alone():
    seen = []
    old = signal.signal(signal.SIGTERM, lambda signum, frame: seen.append(signum))
    try:
        with sigterm_raises():
            os.kill(os.getpid(), signal.SIGTERM)
            signal.sigtimedwait([], 0)
        assert seen == [signal.SIGTERM]
    finally:
        signal.signal(signal.SIGTERM, old)


# A qhull call of about ten seconds (points on a 6-sphere are all hull vertices), inside
# command_signals; "ready" is printed just before it.
_STUCK_IN_QHULL = """\
import numpy as np
from scipy.spatial import ConvexHull
from meshgrasp.termination import command_signals
points = np.random.default_rng(0).normal(size=(3000, 6))
points /= np.linalg.norm(points, axis=1, keepdims=True)
with command_signals(lambda signum: f"meshgrasp test: stopped by signal {signum}"):
    print("ready", flush=True)
    ConvexHull(points)
print("finished", flush=True)
"""


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_ends_a_long_native_call_in_seconds_with_one_line_and_128_plus_signum(signum):
    import subprocess
    import sys
    import time

    from meshgrasp.termination import STUCK_GRACE

    proc = subprocess.Popen([sys.executable, "-c", _STUCK_IN_QHULL], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline() == "ready\n"
        time.sleep(1.0)  # well inside qhull, which never returns to Python for seconds
        proc.send_signal(signum)
        sent = time.monotonic()
        out, err = proc.communicate(timeout=30)
        waited = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 128 + signum
    assert err == f"meshgrasp test: stopped by signal {int(signum)}\n"  # no traceback
    assert out == ""  # nothing after the signal
    assert waited < STUCK_GRACE + 3.0


def test_command_signals_raise_in_python_code_and_restore_the_handlers():
    from meshgrasp.termination import command_signals

    def never(signum):
        raise AssertionError("the watchdog must not speak when the main thread unwinds")

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    for signum, raised in ((signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)):
        with pytest.raises(raised) as info, command_signals(never, grace=0.05):
            assert signal.getsignal(signum) not in before  # ours in the block
            os.kill(os.getpid(), signum)
            signal.sigtimedwait([], 0)
        assert (type(info.value) is Terminated) == (signum == signal.SIGTERM)
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    assert signal.set_wakeup_fd(-1) == -1  # none left behind


def test_a_second_signal_while_unwinding_is_ignored():
    from meshgrasp.termination import command_signals

    cleaned = []
    with pytest.raises(KeyboardInterrupt) as info, command_signals(str, grace=5.0):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            signal.sigtimedwait([], 0)
        finally:  # the cleanup runs to its end
            os.kill(os.getpid(), signal.SIGTERM)
            signal.sigtimedwait([], 0)
            cleaned.append(True)
    assert type(info.value) is KeyboardInterrupt  # the first signal's, not a Terminated
    assert cleaned == [True]
