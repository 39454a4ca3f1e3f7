"""A real Dask cluster, as a cluster user runs one: `dask scheduler` and `dask worker`
processes on 127.0.0.1 (not LocalCluster), workers started in another folder. The same
files as a process-pool run, byte for byte, with a relative output folder and a worker
killed mid-run; tasks follow the cluster as it grows; the run waits while no worker is
connected (or stops after the timeout); a worker that dies fails only its object."""

from __future__ import annotations

import functools
import json
import logging
import os
import signal
import subprocess
import sys
import threading
import time

import pytest
import trimesh

from meshgrasp import dataset
from meshgrasp.dataset import executors, objectsets
from meshgrasp.dataset._worker import _as_result, _run_object, _Task

pytestmark = pytest.mark.slow  # a real Dask cluster: seconds to start and stop

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TESTS = os.path.dirname(os.path.abspath(__file__))


def _files(out):
    return {p.name: p.read_bytes() for p in sorted((out / "grasps").glob("*.h5"))}


class Cluster:
    """A scheduler process and the worker processes started on it (each worker a nanny
    and its worker process, in a session of its own: killing the session kills both)."""

    def __init__(self, folder):
        self.folder = folder
        self.elsewhere = folder / "elsewhere"  # the workers' folder: not the test's
        self.elsewhere.mkdir()
        self.env = {**os.environ, "PYTHONPATH": os.pathsep.join([REPO, TESTS]),
                    # One retry of a task whose worker died: a worker killed mid-run costs
                    # its task nothing, a task that kills every worker it runs on fails.
                    "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1"}
        self.workers: list[subprocess.Popen] = []
        file = folder / "scheduler.json"
        self.scheduler = self._start([sys.executable, "-m", "distributed.cli.dask_scheduler",
                                      "--host", "127.0.0.1", "--port", "0",
                                      "--dashboard-address", "127.0.0.1:0",
                                      "--scheduler-file", str(file)], "scheduler")
        deadline = time.monotonic() + 60
        while not (file.exists() and file.stat().st_size):
            assert self.scheduler.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        time.sleep(0.1)  # the file is written whole, but not atomically
        self.address = json.loads(file.read_text())["address"]
        import distributed  # here: the module is slow only, the quick run collects it too

        self.client = distributed.Client(self.address, timeout=30)

    def _start(self, cmd, name):
        log = open(self.folder / f"{name}.log", "ab")
        try:
            return subprocess.Popen(cmd, cwd=self.elsewhere, env=self.env, stdout=log,
                                    stderr=log, start_new_session=True)
        finally:
            log.close()

    def start_worker(self):
        worker = self._start([sys.executable, "-m", "distributed.cli.dask_worker",
                              self.address, "--host", "127.0.0.1", "--nthreads", "1",
                              "--nworkers", "1", "--no-dashboard"],
                             f"worker{len(self.workers)}")
        self.workers.append(worker)
        return worker

    def kill(self, worker):
        os.killpg(worker.pid, signal.SIGKILL)
        worker.wait()

    def wait_for_workers(self, count, timeout=60):
        deadline = time.monotonic() + timeout
        while len(self.client.nthreads()) != count:
            assert time.monotonic() < deadline, f"not {count} workers"
            time.sleep(0.1)

    def kill_all_workers(self):
        for worker in self.workers:
            if worker.poll() is None:
                self.kill(worker)
        self.wait_for_workers(0)

    def close(self):
        for worker in self.workers:
            if worker.poll() is None:
                self.kill(worker)
        self.client.close()
        self.kill(self.scheduler)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("cluster"))
    yield c
    c.close()


@pytest.fixture
def workers(cluster):
    """The cluster, with no worker left after the test."""
    yield cluster
    cluster.kill_all_workers()


@pytest.fixture(scope="module")
def objects(tmp_path_factory):
    folder = tmp_path_factory.mktemp("objs")
    trimesh.creation.box(extents=(0.04, 0.03, 0.05)).export(folder / "box.obj")
    trimesh.creation.cylinder(radius=0.02, height=0.05, sections=12).export(folder / "cyl.obj")
    trimesh.creation.icosphere(subdivisions=1, radius=0.025).export(folder / "ball.obj")
    (folder / "nan.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
    trimesh.creation.icosphere(subdivisions=4, radius=0.03).export(folder / "zz_big.obj")
    return folder


@pytest.mark.slow
def test_a_real_cluster_writes_the_process_pool_files_with_a_relative_out_and_a_worker_killed(
        workers, objects, tmp_path, monkeypatch, caplog):
    local = dataset.generate(objects, tmp_path / "local", grasps_per_object=4, seed=3,
                             workers=1, progress=False)
    first, second = workers.start_worker(), workers.start_worker()
    workers.wait_for_workers(2)
    monkeypatch.chdir(tmp_path)  # "data" is relative here, and the workers are elsewhere

    def kill_one_mid_run():
        deadline = time.monotonic() + 120
        while not list((tmp_path / "data" / "grasps").glob("*.h5")):
            if time.monotonic() > deadline:
                return
            time.sleep(0.02)
        workers.kill(first)

    killer = threading.Thread(target=kill_one_mid_run)
    killer.start()
    with caplog.at_level(logging.INFO, logger="meshgrasp.dataset.executors"):
        summary = dataset.generate(objects, "data", grasps_per_object=4, seed=3,
                                   executor="dask", scheduler=workers.address, progress=False)
    killer.join()
    assert first.poll() is not None and second.poll() is None  # one was killed mid-run
    assert (summary.done, summary.failed) == (local.done, local.failed) == (4, 1)
    assert summary.failures[0]["key"] == "nan"
    assert _files(tmp_path / "data") == _files(tmp_path / "local")
    assert len(_files(tmp_path / "local")) == 4
    manifest = json.loads((tmp_path / "data" / "manifest.json").read_text())
    assert manifest["run"]["workers"] == 2  # the cluster's, not the workers argument's
    dashboards = [r for r in caplog.records if "dashboard http://" in r.getMessage()]
    assert len(dashboards) == 1
    assert not [r for r in caplog.records if r.name.startswith("distributed")
                and r.levelno < logging.WARNING]


def _timed(task, start):
    """A task that takes a while and says when it ran (worker clock: one machine here)."""
    began = time.time()
    time.sleep(0.4)
    return {"key": task.spec.key, "status": "done", "began": began, "ended": time.time()}


def _tasks(keys, timeout=None):
    return [_Task(spec=objectsets.ObjectSpec(key=k, file=k, scale=1.0, friction=0.5),
                  params={}, out_path="", timeout=timeout) for k in keys]


def _most_at_once(results):
    """The most tasks that ran at the same time."""
    events = sorted([(r["began"], 1) for r in results] + [(r["ended"], -1) for r in results])
    running = most = 0
    for _, step in events:
        running += step
        most = max(most, running)
    return most


@pytest.mark.slow
def test_tasks_follow_the_cluster_from_no_worker_to_two(workers, caplog):
    results = []
    heard = []

    def grow():
        deadline = time.monotonic() + 60
        while "no worker is connected" not in caplog.text and time.monotonic() < deadline:
            time.sleep(0.05)
        workers.start_worker()  # the first worker joins a run already going on
        while not results and time.monotonic() < deadline:
            time.sleep(0.05)
        workers.start_worker()  # and a second one, once the first has done some work

    grower = threading.Thread(target=grow)
    grower.start()
    with caplog.at_level(logging.INFO, logger="meshgrasp.dataset.executors"):
        executors.run_tasks(_tasks([f"t{i:02d}" for i in range(24)]),
                            functools.partial(_run_object, work=_timed),
                            on_result=lambda task, r: results.append(r), executor="dask",
                            scheduler=workers.address, on_workers=heard.append)
    grower.join()
    assert len(results) == 24 and all(r["status"] == "done" for r in results)
    assert _most_at_once(results) == 2  # the second worker got work too
    assert heard[0] == 0 and heard[-1] == 2
    assert caplog.text.count("no worker is connected") == 1
    assert "1 Dask worker connected again" in caplog.text


def test_with_no_worker_the_run_stops_after_the_timeout_in_one_line(workers, objects,
                                                                     tmp_path, capsys, caplog):
    from meshgrasp.cli import main

    t0 = time.monotonic()
    assert main(["generate", str(objects / "box.obj"), "--out", str(tmp_path / "d"),
                 "--executor", "dask", "--scheduler", workers.address, "--timeout", "1",
                 "--no-progress"]) == 2
    assert time.monotonic() - t0 < 30
    err = capsys.readouterr().err
    assert "no worker is connected to the Dask scheduler" in caplog.text
    assert err.splitlines()[-1].startswith(
        "meshgrasp generate: error: no Dask worker has been connected to ")
    assert "(--timeout 1); stopped, the finished tasks are kept" in err


def _exit_on_c(task, start):
    if task.spec.key == "c":
        os._exit(1)  # the worker process dies at once, like a native abort
    time.sleep(0.05)
    return {"key": task.spec.key, "status": "done"}


@pytest.mark.slow
def test_a_dask_worker_that_dies_fails_only_its_object(workers):
    workers.start_worker(), workers.start_worker()  # their nannies restart them
    workers.wait_for_workers(2)
    results = []
    executors.run_tasks(_tasks("abcde"), functools.partial(_run_object, work=_exit_on_c),
                        on_result=lambda task, r: results.append(_as_result(task, r)),
                        executor="dask", scheduler=workers.address)
    by_key = {r["key"]: r for r in results}
    assert len(results) == 5
    assert {k for k, r in by_key.items() if r["status"] == "done"} == set("abde")
    assert by_key["c"]["status"] == "crashed" and by_key["c"]["error_type"] == "WorkerCrash"
