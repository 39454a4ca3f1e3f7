"""Datasets over object sets: objects, seeds, parallel identical output, resume, failures,
crashes, timeouts, load and Parquet export."""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import os
import re
import signal
import stat
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
import trimesh

from meshgrasp import dataset
from meshgrasp.dataset import executors, objectsets
from meshgrasp.dataset._worker import _as_result, _run_object, _Task
from meshgrasp.formats.graspfile import read_grasp_file

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
GOOD = ("box", "cylinder", "sphere")
GRASPS = 4  # per object: small, the point is the plumbing


def _write_objects(folder):
    folder.mkdir()
    trimesh.creation.box(extents=(0.04, 0.03, 0.05)).export(folder / "box.obj")
    trimesh.creation.cylinder(radius=0.02, height=0.05, sections=12).export(folder /
                                                                           "cylinder.obj")
    trimesh.creation.icosphere(subdivisions=1, radius=0.025).export(folder / "sphere.stl")
    # Broken objects: NaN vertices, and an empty file.
    (folder / "nan.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nv 0 0 1\n"
                                    "f 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n")
    (folder / "empty.obj").write_text("")
    return folder


def _files(out):
    return {p.name: p.read_bytes() for p in sorted((out / "grasps").glob("*.h5"))}


@pytest.fixture(scope="module")
def objects(tmp_path_factory):
    return _write_objects(tmp_path_factory.mktemp("objs") / "objects")


@pytest.fixture(scope="module")
def reference(objects, tmp_path_factory):
    """One worker process over good and broken objects."""
    out = tmp_path_factory.mktemp("ref") / "data"
    summary = dataset.generate(objects, out, grasps_per_object=GRASPS, workers=1, seed=7,
                               progress=False)
    return out, summary


# ------------------------------------------------------------------------------ objects
def test_folders_globs_and_manifests_resolve_with_per_object_scale_and_friction(tmp_path,
                                                                                objects):
    by_folder = objectsets.resolve_objects(objects, scale=0.5, friction=0.3)
    assert [s.key for s in by_folder] == ["box", "cylinder", "empty", "nan", "sphere"]
    assert {s.scale for s in by_folder} == {0.5} and {s.friction for s in by_folder} == {0.3}
    by_glob = objectsets.resolve_objects(str(objects / "*.obj"))
    assert [s.key for s in by_glob] == ["box", "cylinder", "empty", "nan"]
    (tmp_path / "m.json").write_text(json.dumps(
        [str(objects / "box.obj"), {"file": str(objects / "sphere.stl"), "scale": 2,
                                    "friction": 0.9, "key": "ball"}]))
    (tmp_path / "m.csv").write_text(f"file,scale,friction\n{objects / 'box.obj'},,\n"
                                    f"{objects / 'sphere.stl'},2,0.9\n")
    (tmp_path / "m.txt").write_text(f"# objects\n{objects / 'box.obj'}\n\n")
    js = {s.key: s for s in objectsets.resolve_objects(tmp_path / "m.json", scale=3)}
    assert (js["box"].scale, js["box"].friction) == (3, 0.5)
    assert (js["ball"].scale, js["ball"].friction) == (2, 0.9)
    cs = {s.key: s for s in objectsets.resolve_objects(tmp_path / "m.csv")}
    assert (cs["box"].scale, cs["sphere"].scale, cs["sphere"].friction) == (1, 2, 0.9)
    assert [s.key for s in objectsets.resolve_objects(tmp_path / "m.txt")] == ["box"]


def test_bad_object_arguments_raise_clear_errors(tmp_path, objects):
    with pytest.raises(FileNotFoundError, match="no such file"):
        objectsets.resolve_objects(tmp_path / "missing.obj")
    with pytest.raises(ValueError, match="matches no mesh"):
        objectsets.resolve_objects(str(tmp_path / "*.obj"))
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "box.obj").write_text("")
    with pytest.raises(ValueError, match="share the key 'box'"):
        objectsets.resolve_objects([objects / "box.obj", tmp_path / "other" / "box.obj"])
    (tmp_path / "bad.csv").write_text("path\nx.obj\n")
    with pytest.raises(ValueError, match="'file' column"):
        objectsets.resolve_objects(tmp_path / "bad.csv")
    with pytest.raises(ValueError, match="scale must be finite and > 0"):
        objectsets.resolve_objects(objects, scale=0)


def test_a_manifest_entry_whose_file_is_missing_fails_alone(tmp_path, objects, caplog):
    manifest = tmp_path / "m.csv"
    manifest.write_text(f"file,scale\n{objects / 'box.obj'},\n{tmp_path / 'gone.obj'},\n"
                        f"{objects / 'sphere.stl'},\n")
    summary = dataset.generate(manifest, tmp_path / "d", grasps_per_object=2,
                               executor="serial", progress=False)
    assert (summary.done, summary.failed) == (2, 1)
    assert f"m.csv row 3: no such file: {tmp_path / 'gone.obj'}" in caplog.text
    (failure,) = map(json.loads, (tmp_path / "d" / "failures.jsonl").read_text().splitlines())
    assert (failure["key"], failure["error_type"]) == ("gone", "FileNotFoundError")
    assert sorted(_files(tmp_path / "d")) == ["box.h5", "sphere.h5"]


@pytest.mark.parametrize("name, text, where", [
    ("m.json", '["a.obj", {"scale": 2}]', "m.json entry 2 has no 'file'"),
    ("m.csv", "file,scale\na.obj,1\nb.obj,-1\n", "m.csv row 3: scale must be"),
    ("m.txt", "# objects\n\na.obj\nb.obj\n", "m.txt line 4: no such file"),
])
def test_manifest_entries_are_numbered_as_a_person_counts(tmp_path, caplog, name, text,
                                                          where):
    (tmp_path / name).write_text(text)
    try:
        objectsets.resolve_objects(tmp_path / name)
    except ValueError as exc:
        assert where in str(exc)
    else:
        assert where in caplog.text


def test_object_seeds_depend_on_seed_and_key_only():
    a = np.random.default_rng(dataset.object_seed(3, "mug")).random(4)
    np.testing.assert_array_equal(a, np.random.default_rng(dataset.object_seed(3, "mug")).random(4))
    assert not np.array_equal(a, np.random.default_rng(dataset.object_seed(3, "cup")).random(4))
    assert not np.array_equal(a, np.random.default_rng(dataset.object_seed(4, "mug")).random(4))


# --------------------------------------------------------------------------- generation
@pytest.mark.slow
def test_broken_objects_land_in_failures_while_the_rest_complete(reference):
    out, summary = reference
    assert summary.done == len(GOOD) and summary.failed == 2
    assert sorted(_files(out)) == ["box.h5", "cylinder.h5", "sphere.h5"]
    failures = [json.loads(ln) for ln in (out / "failures.jsonl").read_text().splitlines()]
    assert sorted(f["key"] for f in failures) == ["empty", "nan"]
    assert all(f["status"] == "failed" and f["error_type"] and f["message"] for f in failures)
    manifest = json.loads((out / "manifest.json").read_text())
    status = {e["key"]: e["status"] for e in manifest["objects"]}
    assert status == {"box": "done", "cylinder": "done", "sphere": "done", "empty": "failed",
                      "nan": "failed"}
    assert manifest["seed"] == 7 and manifest["params"]["grasps_per_object"] == GRASPS
    assert "numpy" in manifest["versions"] and "h5py" in manifest["versions"]


@pytest.mark.slow
def test_files_read_back_with_h5py_in_acronyms_layout(reference, objects):
    out, _ = reference
    with h5py.File(out / "grasps" / "box.h5", "r") as f:
        n = f["grasps/transforms"].shape[0]
        assert n >= 1 and f["grasps/transforms"].shape == (n, 4, 4)
        assert f["grasps/qualities/force_closure"].shape == (n,)
        assert f["grasps/qualities/epsilon"].shape == (n,)
        assert f["grasps/widths"].shape == (n,) and f["grasps/contacts"].shape == (n, 2, 3)
        # relative to the mesh root (the folder the objects were found under)
        assert f["object/file"][()].decode() == "box.obj"
        manifest = json.loads((out / "manifest.json").read_text())
        assert manifest["mesh_root"] == str(objects.resolve())
        assert manifest["object_in_gripper"] == "analytic:force_closure"
        assert f["object/scale"][()] == 1.0
        assert f["object/friction"][()] == 0.5
        assert f["gripper/type"][()].decode() == "ParallelJawGripper"


@pytest.mark.slow
def test_two_workers_write_identical_files(reference, objects, tmp_path):
    out, _ = reference
    summary = dataset.generate(objects, tmp_path / "d2", grasps_per_object=GRASPS, workers=2,
                               seed=7, progress=False)
    assert summary.done == len(GOOD)
    assert _files(tmp_path / "d2") == _files(out)


@pytest.mark.slow
def test_resume_skips_finished_objects_and_retries_failed_ones(reference, tmp_path, objects):
    out = tmp_path / "d"
    first = dataset.generate([objects / "box.obj", objects / "empty.obj"], out,
                             grasps_per_object=GRASPS, seed=7, executor="serial",
                             progress=False)
    assert (first.done, first.failed) == (1, 1)
    box = (out / "grasps" / "box.h5").stat().st_mtime_ns
    again = dataset.generate(objects, out, grasps_per_object=GRASPS, seed=7, executor="serial",
                             progress=False)
    assert (again.skipped, again.done, again.failed) == (1, 2, 2)
    assert (out / "grasps" / "box.h5").stat().st_mtime_ns == box
    assert _files(out) == _files(reference[0])


@pytest.mark.slow
def test_killed_run_resumes_to_the_same_result(reference, objects, tmp_path):
    out = tmp_path / "killed"
    # A last object (keys run in order) big enough to be in flight when the first is done.
    trimesh.creation.icosphere(subdivisions=5, radius=0.03).export(tmp_path / "zz_big.obj")
    cmd = [sys.executable, "-m", "meshgrasp", "generate", str(objects), str(tmp_path /
           "zz_big.obj"), "--out", str(out), "--grasps-per-object", str(GRASPS), "--seed", "7",
           "--workers", "1", "--no-progress", "--mesh-root", str(objects)]
    proc = subprocess.Popen(cmd, cwd=REPO, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not (out / "grasps" / "box.h5").exists():
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the run and its worker processes
        proc.wait()
    assert not (out / "grasps" / "zz_big.h5").exists()
    summary = dataset.generate([objects, tmp_path / "zz_big.obj"], out,
                               grasps_per_object=GRASPS, seed=7, executor="serial",
                               progress=False, mesh_root=objects)
    assert summary.skipped >= 1 and summary.skipped + summary.done == len(GOOD) + 1
    files = _files(out)
    assert "zz_big.h5" in files
    del files["zz_big.h5"]
    assert files == _files(reference[0])
    assert not list((out / "grasps").glob(".*"))


def _children(pid):
    """Pids of the live processes whose parent is ``pid`` (from /proc)."""
    found = []
    for name in os.listdir("/proc"):
        if name.isdigit() and _alive(int(name)):
            with open(f"/proc/{name}/stat") as fh:
                if int(fh.read().rsplit(")", 1)[1].split()[1]) == pid:
                    found.append(int(name))
    return found


def _alive(pid):
    """Whether ``pid`` runs (a zombie, dead but not reaped, does not)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads /proc")
@pytest.mark.parametrize("how, status, said", [
    ("kill", 143, "terminated (SIGTERM)"),  # kill PID: SIGTERM to the main process only
    ("ctrl-c", 130, "interrupted"),  # a terminal's Ctrl-C: SIGINT to the process group
])
def test_sigterm_stops_the_run_like_ctrl_c_and_leaves_no_process_behind(reference, objects,
                                                                         tmp_path, how,
                                                                         status, said):
    out = tmp_path / "termed"
    trimesh.creation.icosphere(subdivisions=5, radius=0.03).export(tmp_path / "zz_big.obj")
    cmd = [sys.executable, "-m", "meshgrasp", "generate", str(objects), str(tmp_path /
           "zz_big.obj"), "--out", str(out), "--grasps-per-object", str(GRASPS), "--seed", "7",
           "--workers", "2", "--no-progress", "--mesh-root", str(objects)]
    # Files, not pipes: a process left behind would hold a pipe open.
    with open(tmp_path / "stderr", "w") as err:
        proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=err,
                                start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while not (out / "grasps" / "box.h5").exists():
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.01)
        children = _children(proc.pid)  # pool workers and the resource tracker
        assert children
        grandchildren = [g for c in children for g in _children(c)]
        finished = {p.name: p.read_bytes() for p in (out / "grasps").glob("*.h5")}
        if how == "kill":
            proc.send_signal(signal.SIGTERM)
        else:
            os.killpg(proc.pid, signal.SIGINT)
        assert proc.wait(timeout=30) == status
        deadline = time.monotonic() + 10
        while any(map(_alive, children + grandchildren)) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not [p for p in children + grandchildren if _alive(p)]
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    stderr = (tmp_path / "stderr").read_text()
    assert f"{said}; run the same command again to resume" in stderr, stderr
    assert "leaked" not in stderr and "Traceback" not in stderr, stderr
    assert not (out / ".lock").exists()
    for name, data in finished.items():  # nothing finished is lost
        assert (out / "grasps" / name).read_bytes() == data
    summary = dataset.generate([objects, tmp_path / "zz_big.obj"], out,
                               grasps_per_object=GRASPS, seed=7, executor="serial",
                               progress=False, mesh_root=objects)
    assert summary.skipped >= len(finished)
    files = _files(out)
    del files["zz_big.h5"]
    assert files == _files(reference[0])


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads /proc")
def test_ctrl_c_while_a_pool_worker_warms_up_prints_no_traceback_of_its_own(tmp_path):
    code = ("import functools, time\nfrom meshgrasp.dataset import executors\ntry:\n"
            "    executors.run_tasks([1], abs, on_result=print, workers=1,\n"
            "                        warmup=functools.partial(time.sleep, 60))\n"
            "except KeyboardInterrupt:\n    print('stopped')\n")
    with open(tmp_path / "stderr", "w") as err:
        proc = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, stderr=err,
                                stdout=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while not _children(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(3)  # the worker is in its warm-up now (spawned, imported, initialising)
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does
        out, _ = proc.communicate(timeout=30)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert out.strip() == "stopped"
    assert "Traceback" not in (tmp_path / "stderr").read_text()


def test_resume_with_other_parameters_is_refused_unless_overwrite(tmp_path, objects):
    out = tmp_path / "d"
    dataset.generate(objects / "box.obj", out, grasps_per_object=2, executor="serial",
                     progress=False)
    with pytest.raises(ValueError, match="grasps_per_object: 2 -> 3"):
        dataset.generate(objects / "box.obj", out, grasps_per_object=3, executor="serial",
                         progress=False)
    with pytest.raises(ValueError, match="friction"):
        dataset.generate(objects / "box.obj", out, grasps_per_object=2, friction=0.3,
                         executor="serial", progress=False)
    summary = dataset.generate(objects / "box.obj", out, grasps_per_object=3, overwrite=True,
                               executor="serial", progress=False)
    assert summary.done == 1
    assert read_grasp_file(out / "grasps" / "box.h5").params["grasps_per_object"] == 3


def test_a_folder_in_use_is_refused_and_a_stale_lock_taken_over(tmp_path, objects):
    out = tmp_path / "d"
    out.mkdir()
    (out / ".lock").write_text(str(os.getpid()))  # alive: this process, an older lock
    with pytest.raises(ValueError, match="in use by another meshgrasp run"):
        dataset.generate(objects / "box.obj", out, grasps_per_object=2, executor="serial",
                         progress=False)
    (out / ".lock").write_text(f"{os.getpid()}\nsimulate")  # `meshgrasp simulate` holds it
    with pytest.raises(ValueError, match="in use by another simulate run"):
        dataset.generate(objects / "box.obj", out, grasps_per_object=2, executor="serial",
                         progress=False)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / ".lock").write_text(str(dead.pid))
    summary = dataset.generate(objects / "box.obj", out, grasps_per_object=2,
                               executor="serial", progress=False)
    assert summary.done == 1 and not (out / ".lock").exists()


def test_contact_set_sampler_writes_contact_sets(tmp_path, objects):
    out = tmp_path / "c"
    summary = dataset.generate(objects / "box.obj", out, grasps_per_object=3,
                               sampler="contacts", executor="serial", progress=False)
    assert summary.done == 1 and summary.grasps == 3
    g = read_grasp_file(out / "grasps" / "box.h5").grasps
    assert g.contacts.shape == (3, 3, 3)


def test_progress_bar_on_stderr_shows_objects_done_grasps_per_second_and_eta(tmp_path, objects,
                                                                             capsys):
    dataset.generate([objects / "box.obj", objects / "sphere.stl"], tmp_path / "p",
                     grasps_per_object=2, executor="serial", progress=True)
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.replace("\r", "\n").splitlines()
    # Objects done of all, [elapsed<ETA, rate, grasps/s]: " 2/2 [00:00<00:00, 3.1obj/s, 9 ..."
    # (intermediate states are drawn at most every 0.1 s: only the last one is certain).
    # tqdm writes a rate under 1 obj/s (a loaded machine) as its inverse, "1.50s/obj".
    bar = re.compile(r" 2/2 \[\d+:\d+<\d+:\d+, +[\d.]+(obj/s|s/obj), \d+ grasps/s, 0 failed\]")
    assert any(map(bar.search, lines)), captured.err


# ------------------------------------------------------------- crashes and timeouts
def _tasks(keys, timeout=None):
    return [_Task(spec=objectsets.ObjectSpec(key=k, file=k, scale=1.0, friction=0.5),
                  params={}, out_path="", timeout=timeout) for k in keys]


def _crash_on_c(task, start):
    if task.spec.key == "c":
        os.abort()  # what CoACD does on bad input: SIGABRT kills the worker
    time.sleep(0.05)
    return {"key": task.spec.key, "status": "done"}


def _sleep_forever(task, start):
    if task.spec.key == "slow":
        time.sleep(60)
    return {"key": task.spec.key, "status": "done"}


def _sleep_deaf(task, start):
    if task.spec.key == "slow":
        signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGALRM])  # like a hung native call
        time.sleep(60)
    return {"key": task.spec.key, "status": "done"}


def _killed_once(task, start):
    marker = f"{task.out_path}.{task.spec.key}"
    if task.spec.key == "b" and not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)  # a worker killed from outside, once
    return {"key": task.spec.key, "status": "done"}


def _collect(tasks, fn, workers=2):
    """Run ``fn`` as the objects' work on a process pool: {key: result}, result count."""
    results = []
    executors.run_tasks(tasks, functools.partial(_run_object, work=fn),
                        on_result=lambda task, r: results.append(_as_result(task, r)),
                        executor="process", workers=workers, timeout=tasks[0].timeout)
    return {r["key"]: r for r in results}, len(results)


@pytest.mark.slow
def test_a_worker_that_dies_fails_only_its_object():
    results, count = _collect(_tasks("abcdef"), _crash_on_c)
    assert count == 6
    assert {k for k, r in results.items() if r["status"] == "done"} == set("abdef")
    assert results["c"]["status"] == "crashed" and results["c"]["error_type"] == "WorkerCrash"


@pytest.mark.slow
def test_objects_in_flight_when_a_worker_is_killed_are_retried(tmp_path):
    tasks = [dataclasses.replace(t, out_path=str(tmp_path / "m")) for t in _tasks("abcd")]
    results, count = _collect(tasks, _killed_once)
    assert count == 4 and all(r["status"] == "done" for r in results.values())
    assert (tmp_path / "m.b").exists()  # it did die once


@pytest.mark.slow
def test_timeout_in_python_code_stops_the_object_not_the_run():
    t0 = time.monotonic()
    results, _ = _collect(_tasks(["a", "slow", "b"], timeout=1.0), _sleep_forever)
    assert time.monotonic() - t0 < 30
    assert results["slow"]["status"] == "timeout"
    assert results["a"]["status"] == results["b"]["status"] == "done"


@pytest.mark.slow
def test_timeout_backstop_kills_a_worker_deaf_to_signals():
    results, _ = _collect(_tasks(["slow", "a", "b", "c"], timeout=0.5), _sleep_deaf)
    assert results["slow"]["status"] == "timeout"
    assert "killed" in results["slow"]["message"]
    assert all(results[k]["status"] == "done" for k in "abc")


@pytest.mark.slow
def test_a_slow_worker_start_does_not_time_out_innocent_tasks():
    # A task's clock starts when a worker starts it: workers that take longer to start
    # (spawn, imports, warm-up: seconds on a loaded machine) than the parent's backstop
    # for a 0.5 s timeout are no reason to fail instant tasks. Stdlib functions as the
    # work and warm-up: no test-module imports in the workers.
    slow_start = executors._backstop_after(0.5) + 0.5
    outcomes = {}
    t0 = time.monotonic()
    executors.run_tasks([1, -2, 3], abs, on_result=outcomes.__setitem__, executor="process",
                        workers=2, timeout=0.5,
                        warmup=functools.partial(time.sleep, slow_start))
    assert time.monotonic() - t0 > slow_start  # the tasks did wait for their workers
    assert outcomes == {1: 1, -2: 2, 3: 3}


# ---------------------------------------------------------------------- load, export
@pytest.mark.slow
def test_load_and_parquet_export_round_trip_every_grasp(reference, tmp_path):
    import pyarrow.parquet as pq

    out, _ = reference
    table = dataset.load(out)
    path = dataset.export_parquet(out, tmp_path / "all.parquet")
    pt = pq.read_table(path).to_pydict()
    expected = {key: read_grasp_file(out / "grasps" / f"{key}.h5").grasps for key in GOOD}
    assert len(table["epsilon"]) == len(pt["epsilon"]) == sum(map(len, expected.values()))
    rows = 0
    for key, g in expected.items():
        sel = np.flatnonzero(table["object"] == key)
        np.testing.assert_array_equal(table["pose"][sel], g.poses)
        np.testing.assert_array_equal(table["grasp"][sel], np.arange(len(g)))
        psel = [i for i, o in enumerate(pt["object"]) if o == key]
        np.testing.assert_array_equal(np.array([pt["pose"][i] for i in psel]),
                                      g.poses.reshape(len(g), 16))
        np.testing.assert_array_equal(np.array([pt["contacts"][i] for i in psel]),
                                      g.contacts.reshape(len(g), 6))
        np.testing.assert_array_equal([pt["epsilon"][i] for i in psel], g.epsilon)
        np.testing.assert_array_equal([pt["force_closure"][i] for i in psel], g.force_closure)
        np.testing.assert_array_equal([pt["width"][i] for i in psel], g.widths)
        rows += len(psel)
    assert rows == len(pt["epsilon"])


@pytest.mark.slow  # both commands end to end
def test_cli_generate_and_export(tmp_path, objects, capsys):
    """(The quick run keeps the generate command's summary and exit status in
    test_an_object_without_grasps_..., and the export command in tests/dataset/test_exports.py's
    test_cli_export_writes_every_format_and_needs_one.)"""
    from meshgrasp.cli import main

    out = tmp_path / "cli"
    status = main(["generate", str(objects / "box.obj"), str(objects / "nan.obj"), "--out",
                   str(out), "--grasps-per-object", "2", "--executor", "serial",
                   "--no-progress"])
    assert status == 1  # one object failed
    text = capsys.readouterr().out
    assert "generated               1" in text and "failed                  1" in text
    assert main(["export", str(out), "--parquet", str(tmp_path / "g.parquet")]) == 0
    assert "grasps to" in capsys.readouterr().out


# ---------------------------------------------------------- parameters, modes, summaries
@pytest.mark.parametrize("kwargs, message", [
    ({"friction": 0}, "friction must be finite and > 0, got 0"),
    ({"friction": -1.0}, "friction must be finite and > 0, got -1.0"),
    ({"sampler": "contacts", "friction": -1.0}, "friction must be finite and >= 0, got -1.0"),
    ({"sampler": "contacts", "friction": 0, "contacts": 6},
     "contacts must be >= 7 for frictionless contacts"),
    ({"sampler": "contacts", "contacts": 2},
     r"contacts must be >= 3 for point contacts with friction"),
    ({"grasps_per_object": 0}, "grasps_per_object must be >= 1, got 0"),
    ({"workers": 0}, "workers must be >= 1, got 0"),
    ({"scale": 0.0}, "scale must be finite and > 0, got 0.0"),
    ({"sampler_options": {"num_edges": 2}}, "num_edges must be >= 3, got 2"),
    ({"sampler_options": {"nope": 1}}, "sampler_options: 'nope' not accepted"),
    ({"sampler_options": {"count": 3}}, "sampler_options: 'count' not accepted"),
])
def test_bad_parameters_are_refused_before_any_work(tmp_path, objects, kwargs, message):
    out = tmp_path / "d"
    with pytest.raises(ValueError, match=f"^{message}"):
        dataset.generate(objects / "box.obj", out, executor="serial", progress=False,
                         **kwargs)
    assert not out.exists()  # nothing written, nothing sampled


def test_frictionless_contact_sets_with_seven_contacts_are_accepted(tmp_path, objects):
    # The contacts sampler's own rule: friction 0 is a frictionless fixture of >= 7 contacts.
    summary = dataset.generate(objects / "nan.obj", tmp_path / "d", sampler="contacts",
                               friction=0.0, contacts=7, executor="serial",
                               progress=False)
    assert summary.failed == 1  # at load (NaN vertices): the parameters were accepted
    assert "friction" not in summary.failures[0]["message"]


def test_a_manifest_friction_the_sampler_refuses_stops_the_run_naming_the_object(tmp_path,
                                                                                 objects):
    manifest = tmp_path / "m.json"
    manifest.write_text(json.dumps([str(objects / "box.obj"),
                                    {"file": str(objects / "sphere.stl"), "friction": 0}]))
    with pytest.raises(ValueError, match=r"^objects: sphere \(.*sphere.stl\): friction must "
                                         r"be finite and > 0, got 0.0$"):
        dataset.generate(manifest, tmp_path / "d", executor="serial", progress=False)
    assert not (tmp_path / "d").exists()


def test_resolve_objects_names_a_bad_default_once():
    with pytest.raises(ValueError, match=r"^friction must be finite and >= 0, got -1$"):
        objectsets.resolve_objects([], friction=-1)
    with pytest.raises(ValueError, match=r"^scale must be finite and > 0, got 0$"):
        objectsets.resolve_objects([], scale=0)


@pytest.fixture
def umask_027():
    old = os.umask(0o027)
    yield 0o640  # the mode of a new file under this umask
    os.umask(old)


def test_outputs_have_the_mode_of_a_new_file(tmp_path, objects, umask_027):
    out = tmp_path / "d"
    dataset.generate([objects / "box.obj", objects / "nan.obj"], out, grasps_per_object=2,
                     executor="serial", progress=False)
    parquet = dataset.export_parquet(out, tmp_path / "all.parquet")
    for path in (out / "manifest.json", out / "failures.jsonl", out / "grasps" / "box.h5",
                 parquet):
        assert stat.S_IMODE(path.stat().st_mode) == umask_027, path


def _empty_dataset(tmp_path, objects, **kwargs):
    """A dataset whose finished object has no grasps: a box too big for the gripper."""
    big = tmp_path / "big.obj"
    trimesh.creation.box(extents=(0.3, 0.3, 0.3)).export(big)
    out = tmp_path / "empty"
    summary = dataset.generate([big, objects / "nan.obj"], out, grasps_per_object=1,
                               executor="serial", progress=False, **kwargs)
    assert (summary.done, summary.no_grasps, summary.grasps) == (0, 1, 0)
    return out


def test_an_object_without_grasps_is_finished_with_a_status_of_its_own(tmp_path, objects,
                                                                      capsys):
    from meshgrasp.cli import main

    out = _empty_dataset(tmp_path, objects)
    status = {e["key"]: e["status"] for e in
              json.loads((out / "manifest.json").read_text())["objects"]}
    assert status == {"big": "no_grasps", "nan": "failed"}
    again = dataset.generate([tmp_path / "big.obj", objects / "box.obj"], out,
                             grasps_per_object=1, executor="serial", progress=False)
    assert (again.skipped, again.done, again.no_grasps) == (1, 1, 0)  # big resumed as is
    status = {e["key"]: e["status"] for e in
              json.loads((out / "manifest.json").read_text())["objects"]}
    assert status["big"] == "no_grasps" and status["box"] == "done"
    assert main(["generate", str(tmp_path / "big.obj"), "--out", str(tmp_path / "cli"),
                 "--grasps-per-object", "1", "--executor", "serial", "--no-progress"]) == 3
    captured = capsys.readouterr()
    assert _row(captured.out, "no grasps") == "1" and _row(captured.out, "generated") == "0"
    # the summary says why: the object's size hint
    assert any(line.startswith("  no grasps: big: mesh big is 0.3 m across") and
               "wider than the gripper's 0.08 m opening" in line
               for line in captured.out.splitlines())
    assert "no object of the set has any grasp" in captured.err


def test_export_of_a_dataset_without_grasps_writes_the_columns_and_no_rows(
        tmp_path, objects, capsys):
    import pyarrow.parquet as pq

    some = tmp_path / "some"
    dataset.generate(objects / "box.obj", some, grasps_per_object=GRASPS, seed=7,
                     executor="serial", progress=False)
    full = pq.read_schema(dataset.export_parquet(some, tmp_path / "full.parquet"))
    out = _empty_dataset(tmp_path, objects)
    table = dataset.load(out)
    assert table["pose"].shape == (0, 4, 4) and table["contacts"].shape == (0, 2, 3)
    from meshgrasp.cli import main

    assert main(["export", str(out), "--parquet", str(tmp_path / "e.parquet")]) == 0
    assert capsys.readouterr().out.startswith("wrote 0 grasps to ")
    empty = pq.read_table(tmp_path / "e.parquet")
    assert empty.num_rows == 0 and empty.schema.equals(full)


def test_a_dataset_with_no_finished_object_loads_and_exports_empty(tmp_path, objects):
    import pyarrow.parquet as pq

    out = tmp_path / "failed"
    dataset.generate(objects / "nan.obj", out, sampler="contacts", contacts=4,
                     executor="serial", progress=False)
    table = dataset.load(out)
    assert table["contacts"].shape == (0, 4, 3) and "pose" not in table
    schema = pq.read_schema(dataset.export_parquet(out, tmp_path / "f.parquet"))
    assert schema.field("contacts").type.list_size == 12 and "pose" not in schema.names


def _summary(**fields):
    base = dict(out_dir=None, objects=3, done=0, skipped=3, failed=0, timeouts=0, crashed=0,
                grasps=0, force_closure=0, seconds=0.2, stage_seconds={}, failures=())
    return dataset.DatasetSummary(**{**base, **fields})


def _row(table, name):
    return next(m[1] for ln in table.splitlines() if (m := re.match(rf"{name}  +(.*)$", ln)))


def test_summary_says_n_a_for_rates_of_a_run_with_nothing_to_rate():
    resumed = _summary(dataset_grasps=40, dataset_force_closure=30).table()
    assert _row(resumed, "force closure").startswith("n/a")
    assert _row(resumed, "grasps per second").startswith("n/a")
    assert _row(resumed, "dataset grasps").startswith("40")
    assert _row(resumed, "dataset force closure") == "75.0%"
    ran = _summary(done=2, skipped=0, grasps=8, force_closure=6, seconds=2.0).table()
    assert _row(ran, "force closure") == "75.0%" and _row(ran, "grasps per second") == "4.0"
    assert "dataset grasps" not in ran


def test_summary_shows_the_physics_held_share_only_when_the_physics_check_ran():
    ran = _summary(done=2, skipped=0, grasps=8, force_closure=6, held=2, seconds=2.0).table()
    assert _row(ran, "physics held") == "25.0%"
    assert "physics held" not in _summary(done=2, skipped=0, grasps=8, seconds=2.0).table()


def test_a_resumed_run_with_nothing_left_reports_the_dataset_not_zeros(tmp_path, objects):
    out = tmp_path / "d"
    first = dataset.generate(objects / "box.obj", out, grasps_per_object=3, executor="serial",
                             progress=False)
    again = dataset.generate(objects / "box.obj", out, grasps_per_object=3, executor="serial",
                             progress=False)
    assert (again.done, again.skipped, again.grasps) == (0, 1, 0)
    assert (again.dataset_grasps, again.dataset_force_closure) == (first.grasps,
                                                                  first.force_closure)
    text = again.table()
    assert _row(text, "force closure").startswith("n/a")
    assert _row(text, "grasps per second").startswith("n/a")


def test_the_lock_names_the_command_that_holds_the_folder(tmp_path):
    from meshgrasp.dataset.folder import folder_lock

    with folder_lock(tmp_path, "simulate"):
        assert (tmp_path / ".lock").read_text() == f"{os.getpid()}\nsimulate"
        with pytest.raises(ValueError, match="another simulate run"), folder_lock(tmp_path):
            pass
    assert not (tmp_path / ".lock").exists()
