"""The process pool's start: a forkserver that imports the workers' modules once (Linux),
one OpenMP/BLAS thread in every worker whichever way it starts, and the server's set-up,
which does nothing outside the server."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from meshgrasp import _lifeline
from meshgrasp.dataset import executors

linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="the forkserver and /proc are Linux's here")

# A run's process in a fresh interpreter (its environment without thread-count variables):
# each task reports its worker's OpenBLAS threads, environment, process ids and whether a
# module it never imports itself is loaded. argv: start method, preload module.
_RUN = """\
import ctypes, json, os, sys

def blas_threads():
    import numpy  # noqa: F401 - loads OpenBLAS
    with open("/proc/self/maps") as fh:
        libs = sorted({l.split()[-1] for l in fh if "openblas" in l.lower() and ".so" in l})
    for lib in libs:
        dll = ctypes.CDLL(lib)
        for name in ("openblas_get_num_threads", "scipy_openblas_get_num_threads64_",
                     "openblas_get_num_threads64_"):
            if hasattr(dll, name):
                return int(getattr(dll, name)())
    return None

def report(task):
    return {"blas": blas_threads(), "omp": os.environ.get("OMP_NUM_THREADS"),
            "pid": os.getpid(), "ppid": os.getppid(),
            "preloaded": sys.argv[2] in sys.modules if len(sys.argv) > 2 else None}

if __name__ == "__main__":
    from meshgrasp.dataset import executors
    if sys.argv[1] == "here":
        print(json.dumps([report(0)]))
        raise SystemExit
    executors.START_METHOD = sys.argv[1]
    out = {}
    executors.run_tasks([0, 1, 2], report, on_result=out.__setitem__, workers=2,
                        max_tasks_per_child=1, preload=[sys.argv[2]])
    print(json.dumps([out[k] for k in sorted(out)] + [{"run": os.getpid()}]))
"""

# Imported by nothing of meshgrasp, numpy or the test run: preloaded or not.
_PROBE = "xml.dom.minidom"


def _run(tmp_path, method: str) -> list[dict]:
    script = tmp_path / "run.py"
    script.write_text(_RUN)
    env = {k: v for k, v in os.environ.items() if k not in executors.THREAD_VARS}
    out = subprocess.run([sys.executable, str(script), method, _PROBE], env=env,
                         capture_output=True, text=True, check=True, timeout=120)
    return json.loads(out.stdout)


@pytest.mark.slow
@linux_only
@pytest.mark.parametrize("method", ["forkserver", "spawn"])
def test_every_pool_worker_has_one_blas_and_openmp_thread_from_its_start(tmp_path, method):
    if (os.cpu_count() or 1) < 2:
        pytest.skip("OpenBLAS uses one thread on one core anyway")
    here = _run(tmp_path, "here")[0]
    assert here["blas"] is not None and here["blas"] > 1  # what a worker would have
    workers = _run(tmp_path, method)[:3]
    assert [w["blas"] for w in workers] == [1, 1, 1]
    assert [w["omp"] for w in workers] == ["1", "1", "1"]


@pytest.mark.slow
@linux_only
def test_forkserver_workers_and_their_replacements_fork_from_one_preloaded_server(tmp_path):
    *workers, run = _run(tmp_path, "forkserver")
    # one task per worker (max_tasks_per_child=1): three workers, one parent, not the run
    assert len({w["pid"] for w in workers}) == 3
    servers = {w["ppid"] for w in workers}
    assert len(servers) == 1 and run["run"] not in servers
    assert all(w["preloaded"] for w in workers)
    spawned = _run(tmp_path, "spawn")
    assert not any(w["preloaded"] for w in spawned[:3])  # the probe does tell


def test_forkserver_setup_does_nothing_outside_a_server_it_was_meant_for(monkeypatch):
    handler = signal.getsignal(signal.SIGINT)
    path = list(sys.path)
    monkeypatch.delenv(_lifeline.FORKSERVER_ENV, raising=False)
    _lifeline.forkserver_setup()
    # this process's parent is not the one named: not its server
    monkeypatch.setenv(_lifeline.FORKSERVER_ENV,
                       json.dumps([os.getppid() + 1, True, ["/nowhere"]]))
    _lifeline.forkserver_setup()
    assert _lifeline.FORKSERVER_ENV not in os.environ  # read once, not passed on
    monkeypatch.setenv(_lifeline.FORKSERVER_ENV, "not json")
    _lifeline.forkserver_setup()
    assert signal.getsignal(signal.SIGINT) == handler
    assert sys.path == path


def test_the_environment_a_server_starts_with_is_put_back_after(monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    before = dict(os.environ)
    with executors._child_environment({_lifeline.FORKSERVER_ENV: "x"}):
        assert os.environ["OMP_NUM_THREADS"] == os.environ["OPENBLAS_NUM_THREADS"] == "1"
        assert os.environ[_lifeline.FORKSERVER_ENV] == "x"
    assert dict(os.environ) == before


# The run's process: one task that sleeps in native code holding the GIL (a PyDLL call:
# the worker's watchdog thread cannot run), its worker's pid printed first.
_HUNG = """\
import ctypes, os, sys

def hang(task):
    print(os.getpid(), flush=True)
    ctypes.PyDLL(None).sleep(60)

if __name__ == "__main__":
    from meshgrasp.dataset import executors
    executors.run_tasks([0], hang, on_result=print, workers=1)
"""


@pytest.mark.slow
@linux_only
def test_a_worker_hung_in_native_code_holding_the_gil_dies_with_a_sigkilled_run(tmp_path):
    """Only the kernel can end it: the run's death kills the forkserver, whose death
    kills the worker."""
    import time

    script = tmp_path / "hung.py"
    script.write_text(_HUNG)
    run = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True,
                           start_new_session=True)
    worker = None
    try:
        worker = int(run.stdout.readline())
        time.sleep(0.5)  # in the native call now
        run.kill()
        run.wait(timeout=10)
        deadline = time.monotonic() + 5.0
        while _running(worker) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _running(worker)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
        run.stdout.close()
        if worker is not None and _running(worker):
            os.kill(worker, signal.SIGKILL)  # only when the test failed


def _running(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not reaped, does not)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_the_forkserver_starts_python_with_sigint_blocked_and_this_process_keeps_its_handler():
    """A Ctrl-C while the server starts Python waits for it to ignore SIGINT: no traceback."""
    code = ("import signal; print(signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []),"
            " signal.getsignal(signal.SIGINT) == signal.SIG_IGN)")
    handler = signal.getsignal(signal.SIGINT)
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    with executors._sigint_blocked_for_children(True):
        child = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    plain = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert (child.stdout.split(), plain.stdout.split()) == (["True", "False"], ["False", "False"])
    assert signal.getsignal(signal.SIGINT) == handler
    assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == mask


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_a_ctrl_c_while_the_forkserver_starts_still_stops_the_run():
    # the signal reaches the process while its main thread blocks SIGINT: the kernel gives
    # it to another thread (here a sleeping one), whose handler must still be Python's
    # (ignoring SIGINT for the server's sake dropped it: a run went on to its end)
    # (timing cannot hide the bug: an ignored SIGINT is dropped when sent, whichever thread
    # would have taken it)
    other = threading.Thread(target=time.sleep, args=(0.2,))
    other.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            with executors._sigint_blocked_for_children(True):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)
            time.sleep(0.05)  # a signal left pending for this thread arrives at the block's end
    finally:
        other.join()


class _LockOfAShutPool:
    """Pickles as a pool's lock whose named semaphore is gone (the pool was shut down):
    unpickling runs ``multiprocessing.synchronize.SemLock.__setstate__``, which fails."""

    def __reduce__(self):
        import copyreg
        from multiprocessing import synchronize

        return (copyreg._reconstructor, (synchronize.Lock, object, None),
                (0, 1, 1, "/mp-meshgrasp-gone"))


def _start_worker(payload: bytes):
    """``multiprocessing.spawn._main`` on ``payload``, as a forked worker runs it; the
    exception it raises, as the forkserver hands it to ``sys.excepthook``."""
    import pickle
    from multiprocessing import spawn

    read, write = os.pipe()
    with os.fdopen(write, "wb") as fh:
        fh.write(payload)
    try:
        spawn._main(read, None)
    except Exception:  # noqa: BLE001 - what the forkserver's child catches
        return sys.exc_info()
    raise AssertionError(f"{pickle.loads(payload)!r} started")


@linux_only
@pytest.mark.parametrize("sent", ["the pool's lock, gone", "half of it"])
def test_a_worker_forked_after_its_pool_shut_down_ends_without_a_traceback(sent, capsys):
    import pickle

    prep = pickle.dumps({})
    payload = prep + (pickle.dumps(_LockOfAShutPool()) if "lock" in sent else b"")
    kind, exc, tb = _start_worker(payload)
    assert isinstance(exc, FileNotFoundError if "lock" in sent else EOFError)
    _lifeline._quiet_when_the_pool_is_gone(kind, exc, tb)
    assert capsys.readouterr().err == ""


def test_other_errors_in_a_forkserver_worker_keep_their_traceback(capsys):
    try:
        raise FileNotFoundError("no such mesh")  # not while starting a pool's worker
    except FileNotFoundError:
        _lifeline._quiet_when_the_pool_is_gone(*sys.exc_info())
    assert "Traceback" in capsys.readouterr().err
