"""SIGTERM inside sigterm_raises is a KeyboardInterrupt of its own kind, and only there."""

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
