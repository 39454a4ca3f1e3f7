"""CoACD decomposition: convex parts, determinism, the on-disk cache."""

from __future__ import annotations

import logging

import numpy as np
import pytest
import trimesh

import meshgrasp.mesh.convex_parts as dec
from meshgrasp.mesh.objects import load_object

# The fastest settings that still split the L-shape: keeps these tests to a few seconds.
FAST = {"resolution": 200, "mcts_iterations": 20, "mcts_nodes": 5,
        "preprocess_resolution": 20, "mcts_max_depth": 1}


@pytest.fixture(scope="module")
def l_shape() -> trimesh.Trimesh:
    """An L made of two bars: concave, 2 convex parts, volume 7.2e-5 m^3."""
    a = trimesh.creation.box((0.1, 0.02, 0.02))
    b = trimesh.creation.box((0.02, 0.1, 0.02))
    b.apply_translation((0.04, 0.04, 0.0))
    return load_object(trimesh.util.concatenate([a, b])).mesh


@pytest.fixture(scope="module")
def sound_cache(l_shape, tmp_path_factory):
    """The L's parts and the sound cache file they were written to: the module's one
    CoACD run (a child process, 0.3 CPU s) that the quick tests share."""
    folder = tmp_path_factory.mktemp("sound_cache")
    parts = dec.decompose(l_shape, cache_dir=folder, **FAST)
    (path,) = folder.glob("*.npz")
    return parts, path


@pytest.fixture()
def count_runs(monkeypatch):
    """Count CoACD runs (each starts a child process; still running it)."""
    calls = []
    real = dec._run_coacd

    def counting(vertices, faces, params):
        calls.append(params)
        return real(vertices, faces, params)

    monkeypatch.setattr(dec, "_run_coacd", counting)
    return calls


@pytest.fixture()
def stub_runs(monkeypatch, sound_cache):
    """Count CoACD runs, each answered with the L's parts of :func:`sound_cache` (no child
    process): for the tests of what is done with CoACD's parts, not of CoACD."""
    calls = []

    def stub(vertices, faces, params):
        calls.append(params)
        return [(p.vertices.copy(), p.faces.copy()) for p in sound_cache[0]]

    monkeypatch.setattr(dec, "_run_coacd", stub)
    return calls


def test_parts_are_convex_and_fill_the_concave_mesh(l_shape, sound_cache):
    parts = sound_cache[0]  # dec.decompose(l_shape, cache_dir=..., **FAST)
    assert len(parts) >= 2
    assert all(p.is_convex and p.is_watertight for p in parts)
    total = sum(p.volume for p in parts)
    assert total == pytest.approx(l_shape.volume, rel=0.1)
    # a point in the L's notch (inside its hull, outside the L) is in no part
    notch = np.array([[0.0, 0.03, 0.0]])
    assert l_shape.convex_hull.contains(notch)[0]
    assert not any(p.contains(notch)[0] for p in parts)


@pytest.mark.slow
def test_same_seed_same_parts(l_shape):
    one = dec.decompose(l_shape, cache_dir=False, seed=3, **FAST)
    two = dec.decompose(l_shape, cache_dir=False, seed=3, **FAST)
    assert len(one) == len(two)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a.vertices, b.vertices)
        np.testing.assert_array_equal(a.faces, b.faces)


def test_second_call_reads_the_cache_without_running_coacd(l_shape, sound_cache,
                                                           monkeypatch):
    # "much faster" is shown by the cause, not a timing: CoACD does not run at all
    first, path = sound_cache  # the first call, which ran CoACD and wrote the cache
    folder = path.parent

    def must_not_run(*args, **kwargs):
        raise AssertionError("CoACD ran although the result was cached")

    monkeypatch.setattr(dec, "_run_coacd", must_not_run)
    second = dec.decompose(l_shape, cache_dir=folder, **FAST)
    assert len(first) == len(second)
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a.vertices, b.vertices)
        np.testing.assert_array_equal(a.faces, b.faces)
    assert list(folder.iterdir()) == [path]  # written atomically, no leftovers


@pytest.mark.slow
def test_changed_parameters_or_mesh_miss_the_cache(l_shape, tmp_path, count_runs):
    dec.decompose(l_shape, cache_dir=tmp_path, **FAST)
    dec.decompose(l_shape, cache_dir=tmp_path, **FAST)
    assert len(count_runs) == 1
    dec.decompose(l_shape, cache_dir=tmp_path, **{**FAST, "threshold": 0.2})
    dec.decompose(l_shape, cache_dir=tmp_path, seed=1, **FAST)
    moved = l_shape.copy()
    moved.apply_translation((0.001, 0.0, 0.0))
    dec.decompose(moved, cache_dir=tmp_path, **FAST)
    assert len(count_runs) == 4
    assert len(list(tmp_path.glob("*.npz"))) == 4


def test_cache_key_depends_on_coacd_version(l_shape, monkeypatch):
    params = {"seed": 0}
    key = dec.cache_key(l_shape.vertices, l_shape.faces, params)
    assert key == dec.cache_key(l_shape.vertices.copy(), l_shape.faces.copy(), dict(params))
    monkeypatch.setattr(dec, "coacd_version", lambda: "999.0")
    assert dec.cache_key(l_shape.vertices, l_shape.faces, params) != key


def test_environment_variable_moves_the_cache(l_shape, tmp_path, monkeypatch, stub_runs):
    monkeypatch.setenv("MESHGRASP_CACHE_DIR", str(tmp_path / "env"))
    assert dec.default_cache_dir() == tmp_path / "env"
    dec.decompose(l_shape, **FAST)
    assert len(list((tmp_path / "env").glob("*.npz"))) == 1 and len(stub_runs) == 1
    monkeypatch.delenv("MESHGRASP_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert dec.default_cache_dir() == tmp_path / "xdg" / "meshgrasp" / "coacd"


@pytest.mark.slow
def test_damaged_cache_file_is_recomputed(l_shape, tmp_path, count_runs, caplog):
    dec.decompose(l_shape, cache_dir=tmp_path, **FAST)
    (path,) = tmp_path.glob("*.npz")
    path.write_bytes(b"not an npz")
    with caplog.at_level(logging.WARNING, logger="meshgrasp.mesh.convex_parts"):
        parts = dec.decompose(l_shape, cache_dir=tmp_path, **FAST)
    assert len(parts) >= 2 and len(count_runs) == 2
    assert any("unreadable" in r.getMessage() for r in caplog.records)


def test_load_object_decompose_uses_the_parts_and_the_cache(l_shape, sound_cache, tmp_path,
                                                           stub_runs):
    obj = load_object(l_shape, decompose=True, cache_dir=tmp_path, decompose_options=FAST)
    assert len(obj.parts) == len(sound_cache[0]) >= 2 and all(p.is_convex for p in obj.parts)
    assert stub_runs == [{**dec.DEFAULTS, **FAST, "seed": 0}]
    again = load_object(l_shape, decompose=True, cache_dir=tmp_path, decompose_options=FAST)
    assert len(again.parts) == len(obj.parts) and len(stub_runs) == 1


def test_invalid_input_raises_before_coacd(tmp_path):
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    v = box.vertices.copy()
    v[0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        dec.decompose(trimesh.Trimesh(v, box.faces, process=False), cache_dir=tmp_path)
    with pytest.raises(ValueError, match="empty"):
        dec.decompose(trimesh.Trimesh(), cache_dir=tmp_path)
    with pytest.raises(ValueError, match="threshold"):
        dec.decompose(box, cache_dir=tmp_path, threshold=-1.0)
    with pytest.raises(ValueError, match="preprocess_mode"):
        dec.decompose(box, cache_dir=tmp_path, preprocess_mode="sometimes")
    with pytest.raises(ValueError, match="mesh"):
        dec.decompose("box.obj", cache_dir=tmp_path)


# --- CoACD aborts are contained (issue 8) -------------------------------------------------

def _aborting_child(tmp_path, max_faces=-1):
    """A stand-in for the CoACD child script that really aborts (SIGABRT) when the mesh
    has more than ``max_faces`` faces, and runs the real child otherwise; with
    ``max_faces=-1`` it aborts at once, without importing numpy (0.2 s of its 0.23 s)."""
    script = tmp_path / "aborting_child.py"
    abort = ("sys.stderr.write(\"python: mesh.cpp:12: void f(): Assertion `x' failed.\\n\")\n"
             "sys.stderr.flush()\n"
             "os.abort()\n")
    if max_faces < 0:
        script.write_text("import os, sys\n" + abort)
        return script
    script.write_text(
        "import os, runpy, sys\n"
        "import numpy as np\n"
        "with np.load(os.path.join(sys.argv[1], 'input.npz')) as data:\n"
        "    faces = len(data['faces'])\n"
        f"if faces > {max_faces}:\n"
        + "".join("    " + line + "\n" for line in abort.splitlines())
        + f"runpy.run_path({str(dec._CHILD_SCRIPT)!r}, run_name='__main__')\n")
    return script


@pytest.mark.slow  # CoACD's child process (numpy and CoACD imports); quick: the stand-in below
def test_a_real_coacd_abort_is_an_error_not_the_end_of_the_process():
    """CoACD aborts (SIGABRT, a C++ assertion) on NaN vertices: in its child process."""
    box = trimesh.creation.box((0.05, 0.05, 0.05))
    vertices = box.vertices.copy()
    vertices[0] = np.nan
    with pytest.raises(dec.DecompositionError) as info:
        dec._run_coacd(vertices, box.faces, {**dec.DEFAULTS, **FAST, "seed": 0})
    message = str(info.value)
    assert message.startswith("convex decomposition failed: CoACD crashed (SIGABRT")
    assert "Assertion" in message and message.endswith("(try without --decompose)")
    assert len(message) < 400  # the assertion's file and test, not its C++ signature
    assert isinstance(info.value, ValueError)


def test_an_abort_in_the_child_reaches_load_object_as_a_value_error(tmp_path, monkeypatch):
    monkeypatch.setattr(dec, "_CHILD_SCRIPT", _aborting_child(tmp_path))
    box = trimesh.creation.box((0.05, 0.05, 0.05))
    with pytest.raises(ValueError, match=r"convex decomposition failed: CoACD crashed "
                       r"\(SIGABRT: mesh.cpp:12: Assertion `x' failed.\) "
                       r"\(try without --decompose\)"):
        load_object(box, decompose=True, cache_dir=tmp_path / "cache")
    assert not list((tmp_path / "cache").glob("*.npz"))  # no cache entry for a failure


def test_a_python_error_in_the_child_is_reported(tmp_path, monkeypatch):
    script = tmp_path / "raising_child.py"
    script.write_text("raise SystemExit('RuntimeError: CoACD did not like it')\n")
    monkeypatch.setattr(dec, "_CHILD_SCRIPT", script)
    with pytest.raises(dec.DecompositionError,
                       match="failed: CoACD raised RuntimeError: CoACD did not like it"):
        dec.decompose(trimesh.creation.box((0.05, 0.05, 0.05)), cache_dir=False)


def _jittered_bars():
    """Two overlapping bars, their corners moved by ~6e-9 m (float noise of a file)."""
    a = trimesh.creation.box((0.06, 0.02, 0.02))
    b = trimesh.creation.box((0.02, 0.06, 0.02))
    b.apply_translation((0.02, 0.02, 0.0))
    both = trimesh.util.concatenate([a, b])
    jitter = np.random.default_rng(0).normal(scale=6e-9, size=both.vertices.shape)
    return trimesh.Trimesh(both.vertices + jitter, both.faces, process=False)


def _raw_union(mesh):
    """manifold3d's union of the two bars as it comes: closed, with slivers where the
    bars' faces a hair out of line meet."""
    import manifold3d

    solids = [manifold3d.Manifold(manifold3d.Mesh64(
        vert_properties=np.ascontiguousarray(mesh.vertices[k:k + 8]),
        tri_verts=np.ascontiguousarray(mesh.faces[12 * (k // 8):12 * (k // 8) + 12] - k,
                                       dtype=np.uint64))) for k in (0, 8)]
    out = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add).to_mesh64()
    return trimesh.Trimesh(np.array(out.vert_properties[:, :3]),
                           np.array(out.tri_verts, dtype=np.int64), process=False)


@pytest.mark.slow  # CoACD in a child process that aborts
def test_a_closed_mesh_with_slivers_that_aborts_coacd_is_a_decomposition_error():
    """A valid closed mesh on which CoACD's triangle intersection asserts (SIGABRT), as
    on PyBullet's teddy2_VHACD_CHs.obj at scale 0.1 before repair removed the slivers."""
    union = _raw_union(_jittered_bars())
    assert union.is_watertight and np.isfinite(union.vertices).all() and union.volume > 0
    with pytest.raises(dec.DecompositionError,
                       match=r"^convex decomposition failed: CoACD crashed \(SIGABRT: "
                             r"intersection\.h:\d+: Assertion `d0 != d\d' failed\.\) "
                             r"\(try without --decompose\)$"):
        dec.decompose(union, cache_dir=False, **FAST)
    # load_object's repair leaves no slivers there, and CoACD decomposes the same bars
    obj = load_object(_jittered_bars(), decompose=True, cache_dir=False,
                      decompose_options=FAST)
    assert len(obj.parts) >= 2


def test_sample_reports_an_abort_with_exit_2_and_our_message(tmp_path, monkeypatch,
                                                             capsys):
    """`meshgrasp sample teddy2_VHACD_CHs.obj --scale 0.1 --decompose` died with exit 134."""
    from meshgrasp.cli import main

    monkeypatch.setattr(dec, "_CHILD_SCRIPT", _aborting_child(tmp_path))
    monkeypatch.setenv("MESHGRASP_CACHE_DIR", str(tmp_path / "cache"))
    path = tmp_path / "box.stl"
    trimesh.creation.box((0.04, 0.04, 0.04)).export(path)
    status = main(["sample", str(path), "--decompose", "--count", "2"])
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith("meshgrasp sample: error: convex decomposition failed: CoACD "
                          "crashed (SIGABRT: mesh.cpp:12: Assertion `x' failed.) "
                          "(try without --decompose)")


@pytest.mark.slow
def test_generate_records_the_abort_for_that_object_alone(tmp_path, monkeypatch):
    import json

    from meshgrasp.dataset import generate

    monkeypatch.setattr(dec, "_CHILD_SCRIPT", _aborting_child(tmp_path, max_faces=12))
    monkeypatch.setenv("MESHGRASP_CACHE_DIR", str(tmp_path / "cache"))
    objects = tmp_path / "objects"
    objects.mkdir()
    trimesh.creation.box((0.04, 0.04, 0.04)).export(objects / "box.stl")  # 12 faces: runs
    trimesh.creation.icosphere(1, radius=0.02).export(objects / "ball.stl")  # 80: aborts
    summary = generate(objects, tmp_path / "out", grasps_per_object=2, executor="serial",
                       decompose=True, decompose_options=FAST, progress=False)
    lines = (tmp_path / "out" / "failures.jsonl").read_text().splitlines()
    failures = [json.loads(line) for line in lines]
    assert [f["key"] for f in failures] == ["ball"]
    assert failures[0]["message"].startswith("convex decomposition failed: CoACD crashed "
                                             "(SIGABRT")
    assert len(summary.failures) == 1
    assert (tmp_path / "out" / "grasps" / "box.h5").is_file()


# --- a corrupt cache file is recomputed and replaced (issue 8) ----------------------------

def _corrupt_counts(d):
    d["vertex_counts"] = d["vertex_counts"] + 1  # add up to more vertices than stored


def _corrupt_count_lengths(d):
    d["face_counts"] = d["face_counts"][:-1]


def _corrupt_index_into_the_next_part(d):
    d["faces"][0, 0] = d["vertex_counts"][0]  # in range of the stack, not of its part


def _corrupt_index_out_of_range(d):
    d["faces"][-1, 2] = 10**6


def _corrupt_negative_index(d):
    d["faces"][1, 1] = -1


def _corrupt_nan_vertex(d):
    d["vertices"][3, 1] = np.nan



def _corrupt_empty_part(d):
    d["face_counts"][1] += d["face_counts"][0]  # the counts still add up
    d["face_counts"][0] = 0


def _corrupt_missing_key(d):
    del d["face_counts"]


def _corrupt_shape(d):
    d["vertices"] = d["vertices"][:, :2]


@pytest.mark.slow
@pytest.mark.parametrize("corrupt", [
    _corrupt_counts, _corrupt_count_lengths, _corrupt_index_into_the_next_part,
    _corrupt_index_out_of_range, _corrupt_negative_index, _corrupt_nan_vertex,
    _corrupt_empty_part, _corrupt_missing_key, _corrupt_shape],
    ids=lambda f: f.__name__[len("_corrupt_"):])
def test_corrupt_cache_file_is_recomputed_and_replaced(corrupt, l_shape, sound_cache,
                                                       tmp_path, count_runs, caplog):
    first, sound = sound_cache
    path = tmp_path / sound.name
    with np.load(sound) as data:
        arrays = {k: data[k].copy() for k in data.files}
    corrupt(arrays)
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    with caplog.at_level(logging.WARNING, logger="meshgrasp.mesh.convex_parts"):
        again = load_object(l_shape, decompose=True, cache_dir=tmp_path,
                            decompose_options=FAST).parts
    assert len(count_runs) == 1
    assert any("corrupt CoACD cache file" in r.getMessage() for r in caplog.records)
    assert len(again) == len(first)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a.vertices, b.vertices)
    # the file was replaced by a sound one: the next call reads it, silently
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="meshgrasp.mesh.convex_parts"):
        dec.decompose(l_shape, cache_dir=tmp_path, **FAST)
    assert len(count_runs) == 1 and not caplog.records
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary leftovers


@pytest.mark.slow
def test_a_time_limit_stops_coacd_and_its_child(tmp_path, monkeypatch):
    """In-process CoACD could not be interrupted (the alarm waited for the native call);
    in a child process the wait is, and the child is killed and reaped."""
    import os

    from meshgrasp.dataset.executors import TaskTimeout, time_limit

    script = tmp_path / "slow_child.py"
    script.write_text("import os, sys, time\n"
                      f"open({str(tmp_path / 'pid')!r}, 'w').write(str(os.getpid()))\n"
                      "time.sleep(60)\n")
    monkeypatch.setattr(dec, "_CHILD_SCRIPT", script)
    box = trimesh.creation.box((0.05, 0.05, 0.05))
    with pytest.raises(TaskTimeout), time_limit(3.0):  # the child starts well within it
        dec.decompose(box, cache_dir=False)
    pid = int((tmp_path / "pid").read_text())
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


# --- the cache under real use (audit A10) ---------------------------------------------------

def test_two_meshes_whose_bytes_run_together_have_different_keys(l_shape):
    """The key hashed the vertex bytes and then the face bytes: a mesh with one vertex
    more (the bytes of the first face, read as floats) and that face less hashed the same
    bytes, so two different meshes shared a cache entry."""
    vertices = np.asarray(l_shape.vertices, dtype="<f8")
    faces = np.asarray(l_shape.faces, dtype="<i8")
    moved = np.frombuffer(faces[0].tobytes(), dtype="<f8").reshape(1, 3)
    other_vertices, other_faces = np.vstack([vertices, moved]), faces[1:]
    joined = vertices.tobytes() + faces.tobytes()
    assert joined == other_vertices.tobytes() + other_faces.tobytes()
    params = {"seed": 0}
    assert (dec.cache_key(vertices, faces, params)
            != dec.cache_key(other_vertices, other_faces, params))


def test_a_cache_file_has_the_mode_of_a_new_file_so_a_shared_cache_is_readable(
        l_shape, tmp_path, stub_runs):
    """Cache files were made with tempfile.mkstemp (0600) and renamed: in a cache folder
    shared by a lab's users, no one but the writer could read an entry (each warned it
    'corrupt', ran CoACD again and replaced it)."""
    import os
    import stat

    old = os.umask(0o022)
    try:
        dec.decompose(l_shape, cache_dir=tmp_path, **FAST)
    finally:
        os.umask(old)
    (path,) = tmp_path.iterdir()
    assert path.suffix == ".npz" and stat.S_IMODE(path.stat().st_mode) == 0o644


def test_a_cap_on_the_parts_without_merging_is_refused_by_name(l_shape, tmp_path):
    """CoACD holds max_convex_hull only by merging: with merge=False a torus it cut into 8
    parts stayed 8 under a cap of 4, silently."""
    with pytest.raises(ValueError, match=r"max_convex_hull=32 caps the parts only with "
                                         r"merge=True .* pass max_convex_hull=-1"):
        dec.decompose(l_shape, cache_dir=tmp_path, merge=False)
    assert not list(tmp_path.iterdir())  # refused before the cache or CoACD


def test_merging_off_without_a_cap_runs(l_shape, tmp_path, stub_runs):
    dec.decompose(l_shape, cache_dir=tmp_path, merge=False, max_convex_hull=-1, **FAST)
    assert [(r["merge"], r["max_convex_hull"]) for r in stub_runs] == [(False, -1)]


@pytest.mark.slow  # two CoACD runs
def test_max_ch_vertex_caps_the_parts_vertices_only_with_decimate():
    """The documented meaning: without decimate=True CoACD ignores max_ch_vertex."""
    sphere = trimesh.creation.icosphere(3, radius=0.03)  # convex: one part, 642 vertices
    capped = dec.decompose(sphere, cache_dir=False, decimate=True, max_ch_vertex=32, **FAST)
    assert [len(p.vertices) <= 32 and p.is_convex for p in capped] == [True]
    uncapped = dec.decompose(sphere, cache_dir=False, max_ch_vertex=32, **FAST)
    assert [len(p.vertices) for p in uncapped] == [642]


def test_a_flat_mesh_is_refused_before_coacd_runs(tmp_path, monkeypatch):
    """CoACD's remeshing made a flat 5 cm square one part, a slab 1.4 mm thick that
    collision and physics then used; undecomposed, the same mesh has no parts."""
    def must_not_run(*args, **kwargs):
        raise AssertionError("CoACD ran on a flat mesh")

    monkeypatch.setattr(dec, "_run_coacd", must_not_run)
    square = trimesh.Trimesh([[0, 0, 0], [0.05, 0, 0], [0.05, 0.05, 0], [0, 0.05, 0]],
                             [[0, 1, 2], [0, 2, 3]])
    with pytest.raises(dec.DecompositionError,
                       match=r"^convex decomposition failed: the mesh is flat \(its convex "
                             r"hull has no volume\), so it has no convex parts"):
        dec.decompose(square, cache_dir=tmp_path)
    assert not list(tmp_path.iterdir())


def _running(pid):
    """Whether process ``pid`` exists and is not a zombie (a container's init may not reap
    the orphans it inherits)."""
    import pathlib

    try:
        status = pathlib.Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False
    return "\nState:\tZ" not in status


@pytest.mark.slow  # a parent Python process that imports meshgrasp and is killed
@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="/proc")
def test_the_coacd_child_ends_when_its_parent_is_killed(tmp_path):
    """A worker killed (a time limit's backstop, the OOM killer, kill -9) left its CoACD
    child running on, to its end or, hung, for ever, beside the task's retry."""
    import os
    import signal
    import subprocess
    import sys
    import time

    fake = tmp_path / "fake"  # a coacd whose run_coacd hangs, found first by the child
    fake.mkdir()
    (fake / "coacd.py").write_text(
        "import os, time\n"
        "def set_log_level(level): pass\n"
        "class Mesh:\n"
        "    def __init__(self, vertices, faces): pass\n"
        "def run_coacd(mesh, **params):\n"
        f"    open({str(tmp_path / 'pid.tmp')!r}, 'w').write(str(os.getpid()))\n"
        f"    os.replace({str(tmp_path / 'pid.tmp')!r}, {str(tmp_path / 'pid')!r})\n"
        "    time.sleep(60)\n")
    script = ("import sys\n"
              f"sys.path.insert(0, {str(fake)!r})\n"
              "import trimesh\n"
              "from meshgrasp.mesh.convex_parts import decompose\n"
              "decompose(trimesh.creation.box((0.04, 0.04, 0.04)), cache_dir=False)\n")
    # TMPDIR: the killed parent's input folder for the child stays behind, in tmp_path
    parent = subprocess.Popen([sys.executable, "-c", script], stdin=subprocess.DEVNULL,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              env={**os.environ, "TMPDIR": str(tmp_path)})
    try:
        for _ in range(300):
            if (tmp_path / "pid").exists() or parent.poll() is not None:
                break
            time.sleep(0.1)
        child = int((tmp_path / "pid").read_text())
        assert _running(child)
    finally:
        parent.send_signal(signal.SIGKILL)
        parent.wait()
    for _ in range(50):
        if not _running(child):
            break
        time.sleep(0.1)
    else:
        os.kill(child, signal.SIGKILL)
        pytest.fail("the CoACD child outlived its killed parent")
