"""No command destroys its inputs, and every write is atomic, strict and honest.

- No command writes over one of its inputs, over a dataset's own files, over anything that
  is not a regular file or a new path, or twice to one file; each is refused up front in
  one line naming the option, and nothing changes (checksums before and after).
- Unwritable places (``/proc``, ``/sys``, where ``os.access`` says yes to root) are
  refused before any work.
- A full disk (a writer patched to fail with ENOSPC, and a real 64 KiB tmpfs where this
  runs as root and may mount one) is one line, no traceback, and no partial or temporary
  file left behind.
- The path printed is the path written.
- Every JSON text written or printed is strict: a parser that refuses NaN reads it.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from meshgrasp.cli import main

pytestmark = pytest.mark.usefixtures("one_parser")  # one parser for every main() call

LINUX = sys.platform.startswith("linux")


# --------------------------------------------------------------------------- helpers
def _strict_loads(text: str):
    def refuse(constant):
        raise ValueError(f"not strict JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def _snapshot(folder: pathlib.Path) -> dict[str, str]:
    """Every file below ``folder`` (hidden ones too) and its checksum."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.fixture
def no_pose_work(monkeypatch):
    """Reading poses fails the test: ``evaluate --out`` must be checked first."""
    import meshgrasp.formats.posefiles

    def refuse(*args, **kwargs):
        raise AssertionError("read the poses before checking --out")

    monkeypatch.setattr(meshgrasp.formats.posefiles, "read_poses", refuse)


@pytest.fixture
def full_disk(monkeypatch):
    """Every atomic write fails as on a full disk, after its bytes went to the temporary
    file (the flush to disk reports ENOSPC, as delayed allocation does)."""
    def fsync(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("meshgrasp._files.os.fsync", fsync)


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A folder with a box mesh, a copy of it named for a clash, and a grasp file."""
    root = tmp_path_factory.mktemp("outputs")
    box = trimesh.creation.box(extents=[0.05, 0.04, 0.1])
    box.export(root / "box.obj")
    assert main(["sample", str(root / "box.obj"), "--count", "4", "--out",
                 str(root / "box.h5")]) == 0
    return root


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """A two-object dataset whose first object is keyed ``manifest``."""
    root = tmp_path_factory.mktemp("dataset")
    meshes = root / "meshes"
    meshes.mkdir()
    box = trimesh.creation.box(extents=[0.05, 0.04, 0.1])
    box.export(meshes / "manifest.obj")
    box.export(meshes / "box.obj")
    assert main(["generate", str(meshes), "--out", str(root / "ds"), "--executor", "serial",
                 "--no-progress", "--grasps-per-object", "4"]) == 0
    assert (root / "ds" / "grasps" / "manifest.h5").is_file()
    return root / "ds"


# ------------------------------------------------------------ outputs over inputs
@pytest.mark.parametrize("target", ["manifest.json", "grasps/box.h5"])
def test_export_parquet_over_a_dataset_file_is_refused_and_changes_nothing(
        dataset, capsys, target):
    before = _snapshot(dataset)
    assert main(["export", str(dataset), "--parquet", str(dataset / target)]) == 2
    assert _one_line(capsys) == (f"meshgrasp export: error: --parquet: cannot write "
                                 f"{dataset / target}: it is one of the dataset {dataset}'s "
                                 "own files\n")
    assert _snapshot(dataset) == before


def test_export_graspgen_into_the_dataset_never_replaces_its_manifest(dataset, capsys):
    before = _snapshot(dataset)
    # the object keyed "manifest" would be written to DS/manifest.json
    assert main(["export", str(dataset), "--graspgen", str(dataset)]) == 2
    assert "--graspgen: cannot write " + str(dataset / "manifest.json") in _one_line(capsys)
    assert main(["export", str(dataset), "--graspnet", str(dataset / "grasps")]) == 2
    assert "it is the dataset" in _one_line(capsys)
    assert _snapshot(dataset) == before


@pytest.mark.parametrize("command", ["sample", "evaluate"])
def test_no_command_writes_over_a_dataset_file_it_was_not_given(work, dataset, capsys,
                                                               command, no_sampling,
                                                               no_pose_work):
    before = _snapshot(dataset)
    head = (["sample", str(work / "box.obj")] if command == "sample"
            else ["evaluate", "--poses", str(work / "box.h5")])
    for target in (dataset / "grasps" / "box.h5", dataset / "manifest.json"):
        assert main([*head, "--out", str(target)]) == 2
        assert _one_line(capsys).endswith(f"it is one of the dataset {dataset}'s own files\n")
    assert _snapshot(dataset) == before


def test_export_beside_the_dataset_files_still_works(dataset, capsys, tmp_path):
    out = tmp_path / "g.parquet"
    before = _snapshot(dataset)
    assert main(["export", str(dataset), "--parquet", str(out), "--graspnet",
                 str(tmp_path / "gn")]) == 0
    assert out.is_file() and (tmp_path / "gn" / "manifest.npy").is_file()
    assert _snapshot(dataset) == before
    capsys.readouterr()


def test_sample_refuses_two_outputs_naming_one_file(work, tmp_path, capsys, no_sampling):
    same = tmp_path / "o" / "same.h5"
    assert main(["sample", str(work / "box.obj"), "--out", str(same), "--rrd",
                 str(same)]) == 2
    assert _one_line(capsys) == (f"meshgrasp sample: error: --rrd: cannot write {same}; "
                                 "--out is the same file (give each output its own file)\n")
    assert not (tmp_path / "o").exists()


def test_sample_refuses_to_write_over_its_mesh_or_gripper_file(work, tmp_path, capsys,
                                                               no_sampling):
    mesh = tmp_path / "copy.obj"
    mesh.write_bytes((work / "box.obj").read_bytes())
    gripper = tmp_path / "gripper.json"
    gripper.write_text('{"max_width": 0.08}')
    before = _snapshot(tmp_path)
    assert main(["sample", str(mesh), "--out", str(mesh)]) == 2
    assert _one_line(capsys) == (f"meshgrasp sample: error: --out: cannot write {mesh}: it "
                                 "is the input MESH (no command writes over its inputs)\n")
    # another spelling of the same file
    other = tmp_path / "." / "gripper.json"
    assert main(["sample", str(mesh), "--gripper", str(gripper), "--rrd", str(other)]) == 2
    assert "--rrd: cannot write" in _one_line(capsys)
    assert _snapshot(tmp_path) == before


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_sample_refuses_a_fifo_or_a_device_before_sampling(work, tmp_path, capsys,
                                                           no_sampling):
    fifo = tmp_path / "pipe.h5"
    os.mkfifo(fifo)
    targets = [fifo] + ([pathlib.Path("/dev/full")] if os.path.exists("/dev/full") else [])
    for target in targets:
        assert main(["sample", str(work / "box.obj"), "--out", str(target)]) == 2
        assert _one_line(capsys) == (f"meshgrasp sample: error: --out: cannot write "
                                     f"{target}: it exists and is not a regular file (a "
                                     "device, FIFO or socket)\n")
    assert not fifo.is_file()  # still the FIFO
    if os.path.exists("/dev/full"):
        assert pathlib.Path("/dev/full").is_char_device()


def test_the_atomic_writer_refuses_what_is_not_a_regular_file(tmp_path):
    from meshgrasp._files import write_bytes

    with pytest.raises(IsADirectoryError, match="it is a folder"):
        write_bytes(tmp_path, b"x")
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "pipe")
        with pytest.raises(OSError, match="not a regular file"):
            write_bytes(tmp_path / "pipe", b"x")
    assert sorted(p.name for p in tmp_path.iterdir()) == (["pipe"] if hasattr(os, "mkfifo")
                                                          else [])


# ------------------------------------------------------------- the path printed
def test_evaluate_out_writes_the_name_it_prints(work, tmp_path, capsys):
    out = tmp_path / "o" / "ev.txt"
    assert main(["evaluate", "--poses", str(work / "box.h5"), "--mesh",
                 str(work / "box.obj"), "--no-epsilon", "--out", str(out)]) == 0
    assert f"wrote         {out}\n" in capsys.readouterr().out
    assert sorted(p.name for p in out.parent.iterdir()) == ["ev.txt"]  # no ev.txt.npz
    with np.load(out) as data:
        assert len(data["force_closure"]) == 4


def test_evaluate_out_refuses_a_folder_and_its_inputs_before_the_work(work, tmp_path,
                                                                     capsys, no_pose_work):
    before = _snapshot(work)
    for target, why in ((tmp_path, "it is a folder; give a file name"),
                        (work / "box.h5", "it is the input --poses (no command writes "
                                          "over its inputs)"),
                        (work / "box.obj", "it is the input --mesh (no command writes "
                                           "over its inputs)")):
        assert main(["evaluate", "--poses", str(work / "box.h5"), "--mesh",
                     str(work / "box.obj"), "--out", str(target)]) == 2
        assert _one_line(capsys) == (f"meshgrasp evaluate: error: --out: cannot write "
                                     f"{target}: {why}\n")
    assert _snapshot(work) == before
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------- unwritable places
@pytest.mark.skipif(not (LINUX and os.path.isdir("/proc/self")), reason="Linux /proc")
def test_proc_is_refused_before_any_work(work, capsys, no_sampling, no_pose_work):
    mesh = str(work / "box.obj")
    for argv in (["sample", mesh, "--out", "/proc/x.h5"],
                 ["sample", mesh, "--rrd", "/proc/x.rrd"],
                 ["evaluate", "--poses", str(work / "box.h5"), "--out", "/proc/x.npz"]):
        assert main(argv) == 2
        line = _one_line(capsys)
        assert re.fullmatch(rf"meshgrasp \w+: error: {argv[-2]}: cannot write {argv[-1]}: "
                            r"the folder /proc is not writable \(creating a file in it "
                            r"fails: .+\)\n", line), line


@pytest.mark.skipif(not (LINUX and os.path.isdir("/proc/self")), reason="Linux /proc")
def test_generate_refuses_proc_in_one_line(work, capsys):
    assert main(["generate", str(work / "box.obj"), "--out", "/proc/ds", "--executor",
                 "serial", "--no-progress"]) == 2
    assert _one_line(capsys).startswith("meshgrasp generate: error: --out: cannot write in "
                                        "/proc/ds: the folder /proc is not writable")


@pytest.mark.skipif(not (LINUX and os.path.isdir("/sys/kernel")), reason="Linux /sys")
def test_sys_is_refused_in_one_line(work, capsys):
    assert main(["generate", str(work / "box.obj"), "--out", "/sys/ds", "--executor",
                 "serial", "--no-progress"]) == 2
    assert "cannot write in /sys/ds: the folder /sys is not writable" in _one_line(capsys)


def test_the_writability_probe_leaves_nothing_behind(tmp_path):
    from meshgrasp.outputs import check_output_file, check_output_folder

    check_output_file("out", tmp_path / "x.h5")
    check_output_folder("out", tmp_path / "new" / "ds")
    assert list(tmp_path.iterdir()) == []


def test_an_uncreatable_file_is_refused_even_where_access_says_yes(tmp_path, monkeypatch):
    """As root, os.access says yes to /proc; the probe's real create is what answers."""
    import meshgrasp.outputs as outputs

    real_open = os.open

    def open_refusing_probes(path, *args, **kwargs):
        if ".meshgrasp-probe-" in str(path):
            raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT))
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr(outputs.os, "open", open_refusing_probes)
    with pytest.raises(ValueError, match=r"^out: cannot write .*x\.h5: the folder .* is not "
                                         r"writable \(creating a file in it fails: No such"):
        outputs.check_output_file("out", tmp_path / "x.h5")


# ------------------------------------------------------------------- a full disk
@pytest.mark.parametrize("option, name", [("--out", "a.h5"), ("--out", "a.npz"),
                                          ("--rrd", "a.rrd")])
def test_sample_on_a_full_disk_is_one_line_and_leaves_nothing(work, tmp_path, capsys,
                                                              full_disk, option, name):
    target = tmp_path / name
    assert main(["sample", str(work / "box.obj"), "--count", "3", option,
                 str(target)]) == 2
    assert _one_line(capsys) == (f"meshgrasp sample: error: cannot write {target}: No space "
                                 "left on device\n")
    assert list(tmp_path.iterdir()) == []


def test_evaluate_and_view_on_a_full_disk_leave_nothing(work, tmp_path, capsys, full_disk,
                                                        monkeypatch):
    out = tmp_path / "ev.npz"
    assert main(["evaluate", "--poses", str(work / "box.h5"), "--mesh",
                 str(work / "box.obj"), "--no-epsilon", "--out", str(out)]) == 2
    assert _one_line(capsys) == (f"meshgrasp evaluate: error: cannot write {out}: No space "
                                 "left on device\n")
    from meshgrasp import viz

    monkeypatch.setattr(viz, "has_display", lambda: False)
    save = tmp_path / "v.rrd"
    assert main(["view", str(work / "box.h5"), "--mesh", str(work / "box.obj"), "--save",
                 str(save)]) == 2
    assert _one_line(capsys) == (f"meshgrasp view: error: cannot write {save}: No space "
                                 "left on device\n")
    assert list(tmp_path.iterdir()) == []


def test_generate_and_export_on_a_full_disk_leave_no_partial_file(work, dataset, tmp_path,
                                                                  capsys, full_disk):
    out = tmp_path / "ds"
    assert main(["generate", str(work / "box.obj"), "--out", str(out), "--executor",
                 "serial", "--no-progress", "--grasps-per-object", "3"]) == 1
    captured = capsys.readouterr()
    assert "No space left on device" in captured.out
    assert "Traceback" not in captured.err and "Exception ignored" not in captured.err
    assert list((out / "grasps").iterdir()) == []  # no grasp file, no temporary
    assert not [p for p in out.rglob(".*") if p.is_file()]
    before = _snapshot(dataset)
    for option in ("--parquet", "--graspgen"):
        target = tmp_path / ("g.parquet" if option == "--parquet" else "gg")
        assert main(["export", str(dataset), option, str(target)]) == 2
        assert "No space left on device" in _one_line(capsys)
        assert not target.exists() or list(target.iterdir()) == []
    assert _snapshot(dataset) == before


def test_a_failed_grasp_file_edit_leaves_the_file_as_it_was(work, tmp_path, full_disk):
    from meshgrasp.dataset.metric_columns import write_metric_columns

    path = tmp_path / "box.h5"
    path.write_bytes((work / "box.h5").read_bytes())
    before = _snapshot(tmp_path)
    with pytest.raises(OSError, match="No space left on device"):
        write_metric_columns(path, {"robust_probability": np.zeros(4)}, {"robust": {}})
    assert _snapshot(tmp_path) == before


@contextlib.contextmanager
def _tiny_tmpfs(folder: pathlib.Path):
    folder.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs",
                              str(folder)], capture_output=True)
    if mounted.returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


@pytest.mark.slow  # two sampling subprocesses
@pytest.mark.skipif(not LINUX or os.geteuid() != 0, reason="mounting a tmpfs needs root")
def test_a_real_full_tmpfs_is_one_line_and_leaves_only_what_was_there(work, tmp_path):
    with _tiny_tmpfs(tmp_path / "small") as small:
        (small / "filler").write_bytes(b"\0" * 40_000)  # about 24 KiB left
        for option, name in (("--out", "a.h5"), ("--rrd", "a.rrd")):
            done = subprocess.run([sys.executable, "-m", "meshgrasp", "sample",
                                   str(work / "box.obj"), option, str(small / name)],
                                  capture_output=True, text=True, timeout=300)
            assert done.returncode == 2, done.stderr
            assert done.stderr == (f"meshgrasp sample: error: cannot write {small / name}: "
                                   "No space left on device\n")
            assert sorted(p.name for p in small.iterdir()) == ["filler"]


# ------------------------------------------------------------------ strict JSON
def test_strict_json_writes_null_for_nan_and_infinities():
    from meshgrasp._strict_json import dumps

    text = dumps({"a": float("nan"), "b": [np.float64("inf"), np.float32(1.5)],
                  "c": np.array([1.0, np.nan]), "d": (np.int64(2), np.bool_(True))})
    assert _strict_loads(text) == {"a": None, "b": [None, 1.5], "c": [1.0, None],
                                   "d": [2, True]}


def test_evaluate_poses_json_is_strict_where_a_rate_has_no_grasps(work, tmp_path, capsys):
    import h5py

    with h5py.File(work / "box.h5") as f:
        poses = f["grasps/transforms"][()]
    pose_file = tmp_path / "p.npz"  # every label positive: no negatives to rate
    np.savez(pose_file, poses=poses, labels=np.ones(len(poses), bool))
    assert main(["evaluate", "--poses", str(pose_file), "--mesh", str(work / "box.obj"),
                 "--no-epsilon", "--json"]) == 0
    out = _strict_loads(capsys.readouterr().out)
    assert out["labels"]["closure_of_negatives"] is None


def test_sample_and_evaluate_json_are_strict(work, capsys):
    assert main(["sample", str(work / "box.obj"), "--count", "2", "--json"]) == 0
    assert _strict_loads(capsys.readouterr().out)["counts"]["returned"] >= 0
    assert main(["evaluate", "--json"]) == 0
    assert _strict_loads(capsys.readouterr().out)["force_closure"] in (True, False)


def test_stored_params_are_strict_json(tmp_path):
    from meshgrasp import ParallelJawGripper, load_object
    from meshgrasp.formats.graspfile import read_params, write_grasp_file
    from meshgrasp.grasps import Grasps

    box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    path = write_grasp_file(tmp_path / "b.h5", Grasps.empty(), obj=box,
                            gripper=ParallelJawGripper(), params={"x": float("nan")})
    assert read_params(path)[0] == {"x": None}


def test_no_module_calls_json_dump_but_the_strict_writer():
    package = pathlib.Path(__file__).resolve().parent.parent / "meshgrasp"
    call = re.compile(r"\bjson\.dumps?\(")
    texts = {p: p.read_text() for p in sorted(package.rglob("*.py"))
             if p.name != "_strict_json.py"}
    offenders = [f"{p.relative_to(package)}:{i}" for p, text in texts.items()
                 if call.search(text)  # the lines of only the files that have one
                 for i, line in enumerate(text.splitlines(), 1) if call.search(line)]
    assert offenders == []
