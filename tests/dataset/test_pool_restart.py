"""A process pool that cannot start a worker (its forkserver died while asked for one, or
the pool broke between two submits) is replaced: the run goes on, no task is lost; a pool
that never starts one ends the run with one clear error."""

from __future__ import annotations

import concurrent.futures as cf
import subprocess
import sys
import textwrap
from concurrent.futures.process import BrokenProcessPool

import pytest

from meshgrasp.dataset import executors


class _NoStarts:
    """A start pipe on which no worker posts (the tasks' clocks never run)."""

    def poll(self, timeout=0):
        return False


def _pools(failing: int, error: BaseException):
    """A pool maker: the first ``failing`` pools raise ``error`` on submit, as a pool does
    whose forkserver died; the others run each task at once in this process."""
    made = []

    class Pool(cf.Executor):
        def __init__(self):
            made.append(self)
            self.fails = len(made) <= failing

        def submit(self, fn, /, *args, **kwargs):
            if self.fails:
                raise error
            fut = cf.Future()
            fut.set_result(fn(*args, **kwargs))
            return fut

    return Pool, made


@pytest.fixture(autouse=True)
def _no_backoff(monkeypatch):
    monkeypatch.setattr(executors, "POOL_START_BACKOFF", 0.0)


def _run(pool, tasks):
    backend = executors._Backend(make=pool, slots=2, starts=_NoStarts(), killable=True)
    outcomes = {}
    executors._Run(tasks, abs, backend, outcomes.__setitem__, None).loop()
    return outcomes


@pytest.mark.parametrize("error", [EOFError("unexpected EOF"),
                                   BrokenProcessPool("a worker died")])
def test_a_pool_that_cannot_start_a_worker_is_replaced_and_no_task_is_lost(error):
    pool, made = _pools(executors.MAX_POOL_STARTS - 1, error)
    assert _run(pool, [1, -2, 3, -4]) == {1: 1, -2: 2, 3: 3, -4: 4}
    assert len(made) == executors.MAX_POOL_STARTS  # one new pool per failed start


def test_a_pool_that_never_starts_a_worker_ends_the_run_in_one_clear_error():
    pool, made = _pools(10 ** 6, EOFError("unexpected EOF"))
    with pytest.raises(executors.PoolStartError, match=rf"could not start a worker "
                       rf"{executors.MAX_POOL_STARTS} times in a row \(EOFError: unexpected EOF"):
        _run(pool, [1, 2])
    assert isinstance(executors.PoolStartError("x"), OSError)  # the CLI's one line, status 2


# The forkserver takes 3 s to preload; it is killed while the first worker waits for it.
_KILLED_SERVER = """\
import pathlib, sys, threading, time, os, signal
sys.path.insert(0, {folder!r})
from multiprocessing import forkserver
from meshgrasp.dataset.executors import run_tasks

def kill_server():
    while forkserver._forkserver._forkserver_pid is None:
        time.sleep(0.05)
    time.sleep(1.0)
    os.kill(forkserver._forkserver._forkserver_pid, signal.SIGKILL)

threading.Thread(target=kill_server, daemon=True).start()
out = {{}}
run_tasks([1, -2, 3], abs, on_result=out.__setitem__, workers=2, executor="process",
          preload=["slow_preload"])
print(sorted(out.items()))
"""


@pytest.mark.slow
@pytest.mark.skipif(executors.START_METHOD != "forkserver", reason="Linux's forkserver")
def test_a_forkserver_killed_while_it_starts_is_started_again(tmp_path):
    (tmp_path / "slow_preload.py").write_text("import time\ntime.sleep(3)\n")
    script = textwrap.dedent(_KILLED_SERVER.format(folder=str(tmp_path)))
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[(-2, 2), (1, 1), (3, 3)]"
    assert "Traceback" not in done.stderr
