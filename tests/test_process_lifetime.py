"""Processes end with the run: a process pool's workers (and multiprocessing's resource
tracker) do not outlive a parent killed with SIGKILL."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import psutil  # the test extra
import pytest

# The parent runs two tasks that would sleep for a minute each on a pool of two workers.
_PARENT = """\
import time
from meshgrasp.dataset.executors import run_tasks
run_tasks([60.0, 60.0], time.sleep, on_result=print, workers=2, executor="process")
"""


def _descendants_when_running(proc, count: int, wait: float = 60.0) -> list:
    """The descendants of ``proc`` once there are ``count`` and both workers are in a
    task (their initializers have run)."""
    deadline = time.monotonic() + wait
    while time.monotonic() < deadline:
        kids = proc.children(recursive=True)
        if len(kids) >= count:
            time.sleep(2.0)  # the initializers run before the tasks start sleeping
            return proc.children(recursive=True)
        time.sleep(0.1)
    raise AssertionError(f"the pool did not start {count} processes in {wait:g} s")


def _alive(processes: list) -> list:
    alive = []
    for p in processes:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                alive.append(p)
        except psutil.NoSuchProcess:
            pass
    return alive


@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_pool_workers_and_resource_tracker_end_within_5_s_of_a_sigkilled_parent():
    parent = subprocess.Popen([sys.executable, "-c", _PARENT], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    kids: list = []
    try:
        kids = _descendants_when_running(psutil.Process(parent.pid), 3)  # 2 + tracker
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=10)
        deadline = time.monotonic() + 5.0
        while _alive(kids) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = _alive(kids)
        assert not left, [p.cmdline() for p in left]
    finally:
        if parent.poll() is None:
            parent.kill()
        for p in _alive(kids):  # only when the test failed: leave nothing behind
            p.kill()


# Two tasks that would sleep for half a minute on a local Dask cluster of two workers.
_DASK_PARENT = """\
import time
from meshgrasp.dataset.executors import run_tasks
try:
    run_tasks([30.0, 30.0], time.sleep, on_result=print, workers=2, executor="dask")
except KeyboardInterrupt:
    print("stopped", flush=True)
"""


@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("when", ["starting", "running"])
def test_ctrl_c_to_a_local_dask_run_prints_no_traceback_anywhere(tmp_path, when):
    import os

    with open(tmp_path / "stderr", "w") as err:
        parent = subprocess.Popen([sys.executable, "-c", _DASK_PARENT], stderr=err,
                                  stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        proc = psutil.Process(parent.pid)
        deadline = time.monotonic() + 60
        while (len([p for p in proc.children(recursive=True) if "spawn_main" in
                    " ".join(p.cmdline())]) < 2 and time.monotonic() < deadline):
            time.sleep(0.05)
        # "starting": the worker processes exist and are still importing and connecting;
        # "running": they are in their tasks
        time.sleep(0.5 if when == "starting" else 8.0)
        os.killpg(parent.pid, signal.SIGINT)  # what a terminal's Ctrl-C does
        out, _ = parent.communicate(timeout=60)
    finally:
        if parent.poll() is None:
            os.killpg(parent.pid, signal.SIGKILL)
    stderr = (tmp_path / "stderr").read_text()
    assert out.strip() == "stopped"
    for word in ("Traceback", "KeyboardInterrupt", "CancelledError"):
        assert word not in stderr, stderr


@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_a_sigkilled_run_leaves_no_resource_tracker_warning_on_the_terminal():
    # the tracker cleans up the pool's semaphores after a kill -9; its UserWarning about
    # them ("There appear to be 6 leaked semaphore objects") is noise on the user's terminal
    parent = subprocess.Popen([sys.executable, "-c", _PARENT], stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True)
    try:
        _descendants_when_running(psutil.Process(parent.pid), 3)
        parent.send_signal(signal.SIGKILL)
        err = parent.communicate(timeout=30)[1]  # the end: every holder of stderr is gone
    finally:
        if parent.poll() is None:
            parent.kill()
    assert "leaked" not in err and "Traceback" not in err, err
