"""Physics on convex parts, never silently on the hull; ACRONYM files; corrupt files.

A ring (an annulus, 128 triangles: CoACD takes about a second, and the cache of each
test's own folder makes the later entry points read the parts back) is the concave object;
the quick tests answer CoACD with the convex hulls of the ring's two halves.
ACRONYM-layout files are written here with h5py the way ACRONYM's files are laid out
(``grasps/transforms``, ``grasps/qualities/flex/*``, ``object/file``, ``object/scale``,
``object/friction``, ``gripper/type``).
"""

from __future__ import annotations

import json
import logging

import h5py
import numpy as np
import pytest
import trimesh

from meshgrasp.dataset import GenerateOptions
from meshgrasp.dataset.physics_labels import LABEL, grasp_file_layout, write_physics_labels
from meshgrasp.mesh.objects import load_object
from meshgrasp.physics import simulate as physics
from meshgrasp.physics.simulate import PhysicsResults, hull_fill, simulation_object

FLEX = "grasps/qualities/flex"


def _ring() -> trimesh.Trimesh:
    return trimesh.creation.annulus(r_min=0.02, r_max=0.03, height=0.03, sections=16)


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    """The test's own CoACD cache, as the default folder (inherited by any child process)."""
    folder = tmp_path / "coacd-cache"
    monkeypatch.setenv("MESHGRASP_CACHE_DIR", str(folder))
    return folder


def _count_coacd(monkeypatch, real: bool) -> list:
    """Count CoACD's runs: the real one (a child process, about 1 CPU s on the ring) or,
    with ``real`` False, a stand-in whose parts are the convex hulls of the mesh's two
    halves (x <= 0 and x >= 0)."""
    import meshgrasp.mesh.convex_parts as decompose

    calls = []
    run_coacd = decompose._run_coacd

    def counted(vertices, faces, params):
        calls.append(params)
        if real:
            return run_coacd(vertices, faces, params)
        halves = (vertices[:, 0] <= 0.0, vertices[:, 0] >= 0.0)
        return [(h.vertices, h.faces) for h in map(trimesh.convex.convex_hull,
                                                    (vertices[s] for s in halves))]

    monkeypatch.setattr(decompose, "_run_coacd", counted)
    return calls


@pytest.fixture(params=[pytest.param("real", marks=pytest.mark.slow), "stand-in"])
def coacd_runs(request, monkeypatch):
    """CoACD's runs, counted: the real CoACD (slow) and the stand-in of
    :func:`_count_coacd`."""
    return _count_coacd(monkeypatch, real=request.param == "real")


def _acronym_file(path, transforms, *, mesh="meshes/box.obj", flex=None):
    """An ACRONYM-layout grasp file: FleX labels, no meshgrasp group or attribute."""
    n = len(transforms)
    flex = np.arange(n) % 2 if flex is None else flex
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w") as f:
        f["grasps/transforms"] = transforms
        f[f"{FLEX}/object_in_gripper"] = np.asarray(flex, dtype=np.int64)
        f[f"{FLEX}/object_motion_during_shaking_linear"] = np.linspace(0, 1, n)
        f["object/file"] = mesh.encode()
        f["object/scale"] = 1.0
        f["object/friction"] = 1.0
        f["object/mass"] = 0.1
        f["gripper/type"] = b"panda"
        f["gripper/configuration"] = np.array([0.04])
    return flex


def _flex_columns(path):
    with h5py.File(path, "r") as f:
        return {name: (f[FLEX][name][()], dict(f[FLEX][name].attrs)) for name in f[FLEX]}


# ---------------------------------------------------------------- no simulation needed
def test_hull_fill_is_one_for_convex_meshes_and_the_volume_ratio_otherwise():
    assert hull_fill(load_object(trimesh.creation.box(extents=(0.04, 0.05, 0.06)))) \
        == pytest.approx(1.0)
    can = trimesh.creation.cylinder(radius=0.02, height=0.08, sections=24)
    assert hull_fill(load_object(can)) >= physics.CONVEX_FILL
    assert hull_fill(load_object(_ring())) == pytest.approx(5 / 9)


def test_a_convex_object_collides_as_itself_and_is_not_decomposed(monkeypatch):
    import meshgrasp.mesh.convex_parts

    def never(*args, **kwargs):
        raise AssertionError("CoACD ran on a convex mesh")

    monkeypatch.setattr(meshgrasp.mesh.convex_parts, "decompose", never)
    box = load_object(trimesh.creation.box(extents=(0.04, 0.05, 0.06)))
    assert simulation_object(box) is box
    assert simulation_object(box, decompose=False) is box


def test_a_concave_object_gets_coacd_parts_from_the_cache_by_default(cache, coacd_runs):
    ring = load_object(_ring())
    parts = simulation_object(ring).parts
    assert len(parts) > 1 and all(p.is_convex for p in parts)
    assert len(list(cache.glob("*.npz"))) == 1  # cached: the next entry point reads it
    again = simulation_object(load_object(_ring())).parts
    assert [p.vertices.tolist() for p in again] == [p.vertices.tolist() for p in parts]
    assert len(coacd_runs) == 1


def test_opting_out_gives_the_hull_and_warns_with_the_fill(cache, monkeypatch, caplog):
    coacd_runs = _count_coacd(monkeypatch, real=False)
    ring = load_object(_ring(), decompose=True)
    assert len(coacd_runs) == 1 and len(ring.parts) == 2
    with caplog.at_level(logging.WARNING, logger="meshgrasp.physics.simulate"):
        hull = simulation_object(ring, decompose=False)
    assert hull.decomposition is None and len(hull.parts) == 1
    assert "fills 56% of its convex hull" in caplog.text


def test_an_open_mesh_opting_out_is_warned_that_its_fill_is_unknown(caplog):
    cup = trimesh.creation.annulus(r_min=0.02, r_max=0.03, height=0.03, sections=16)
    cup.update_faces(np.arange(len(cup.faces)) != 0)  # one hole: open
    with caplog.at_level(logging.WARNING):
        obj = load_object(cup)
        assert hull_fill(obj) is None
        simulation_object(obj, decompose=False)
    assert "is open" in caplog.text


def test_bad_decomposition_arguments_are_named():
    box = load_object(trimesh.creation.box(extents=(0.04, 0.05, 0.06)))
    with pytest.raises(ValueError, match="decompose must be True or False"):
        simulation_object(box, decompose="no")
    with pytest.raises(ValueError, match="decompose_options must be a dict"):
        simulation_object(box, decompose_options=[1])


def test_a_coacd_failure_suggests_the_hull(monkeypatch):
    import meshgrasp.mesh.convex_parts

    def failing(*args, **kwargs):
        raise meshgrasp.mesh.convex_parts.DecompositionError("convex decomposition failed: abort")

    monkeypatch.setattr(meshgrasp.mesh.convex_parts, "decompose", failing)
    with pytest.raises(ValueError, match=r"object mesh: convex decomposition failed.*--hull"):
        simulation_object(load_object(_ring()))


def test_writing_labels_into_an_acronym_file_keeps_every_flex_column(tmp_path):
    path = tmp_path / "grasps" / "box.h5"
    _acronym_file(path, np.tile(np.eye(4), (4, 1, 1)))
    before = _flex_columns(path)
    assert grasp_file_layout(path) == "acronym"
    held = np.array([True, True, False, True])
    results = PhysicsResults(held=held, drift=np.zeros(4), rotation=np.zeros(4),
                             time_of_loss=np.full(4, np.nan),
                             contacts=np.ones((4, 2), dtype=np.int64), protocol="shake")
    write_physics_labels(path, results, {"protocol": "shake"})
    after = _flex_columns(path)
    assert after.keys() == before.keys()
    for name, (values, attrs) in before.items():
        np.testing.assert_array_equal(after[name][0], values)
        assert after[name][1] == attrs == {}  # FleX's: no source attribute added
    with h5py.File(path, "r") as f:
        np.testing.assert_array_equal(f["grasps/qualities/physics_held"][()], held)


def test_a_meshgrasp_file_whose_label_has_no_source_gets_ours(tmp_path):
    from meshgrasp.formats.graspfile import write_grasp_file
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.sampling.antipodal import sample_antipodal_grasps

    box = load_object(trimesh.creation.box(extents=(0.04, 0.05, 0.06)))
    gripper = ParallelJawGripper()
    grasps = sample_antipodal_grasps(box, gripper, 3, rng=0)
    path = tmp_path / "box.h5"
    write_grasp_file(path, grasps, obj=box, gripper=gripper)
    with h5py.File(path, "r+") as f:  # as files written before labels had a source
        del f[LABEL].attrs["source"]
    assert grasp_file_layout(path) == "meshgrasp"
    held = np.array([False, True, False])
    results = PhysicsResults(held=held, drift=np.zeros(3), rotation=np.zeros(3),
                             time_of_loss=np.full(3, np.nan),
                             contacts=np.ones((3, 2), dtype=np.int64), protocol="tug")
    write_physics_labels(path, results, {"protocol": "tug"})
    with h5py.File(path, "r") as f:
        np.testing.assert_array_equal(f[LABEL][()], held.astype(np.int64))
        assert f[LABEL].attrs["source"] == "mujoco:tug"


def test_a_file_of_neither_layout_or_not_hdf5_is_refused_by_name(tmp_path):
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"\x89HDF not really")
    with pytest.raises(ValueError, match=r"junk\.h5 is not a readable HDF5 file"):
        grasp_file_layout(junk)
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["grasps/transforms"] = np.tile(np.eye(4), (2, 1, 1))
    with pytest.raises(ValueError, match=r"other\.h5 is neither a meshgrasp nor an ACRONYM"):
        grasp_file_layout(other)


def test_hull_options_without_a_simulation_are_refused(tmp_path, capsys):
    from meshgrasp.cli import main

    with pytest.raises(ValueError, match="physics_hull.*--hull needs --physics"):
        GenerateOptions(physics_hull=True)
    trimesh.creation.box(extents=(0.04, 0.05, 0.06)).export(tmp_path / "box.obj")
    assert main(["view", str(tmp_path / "box.obj"), "--hull",
                 "--save", str(tmp_path / "x.rrd")]) == 2
    assert "--hull is about the simulation: give --replay" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:  # simulate: one or the other
        main(["simulate", str(tmp_path), "--decompose", "--hull"])
    assert exit_.value.code == 2
    assert "--hull: not allowed with argument --decompose" in capsys.readouterr().err


# ---------------------------------------------------------------- MuJoCo trials
@pytest.fixture()
def geoms(monkeypatch):
    """The number of object geoms of every scene compiled (convex parts it collides as)."""
    import meshgrasp.physics.simulate

    seen: list[int] = []
    build = meshgrasp.physics.simulate.build_scene

    def spy(obj, *args, **kwargs):
        scene = build(obj, *args, **kwargs)
        seen.append(len(scene.object_geoms))
        return scene

    monkeypatch.setattr(meshgrasp.physics.simulate, "build_scene", spy)
    return seen


@pytest.mark.slow  # MuJoCo trials through four entry points
def test_one_concave_object_gets_the_same_labels_through_every_entry_point(
        tmp_path, monkeypatch, geoms, caplog):
    from meshgrasp.cli import main
    from meshgrasp.dataset import generate, object_seed
    from meshgrasp.dataset.physics_labels import read_physics_labels
    from meshgrasp.formats.graspfile import read_grasp_file
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

    cache = tmp_path / "coacd-cache"
    monkeypatch.setenv("MESHGRASP_CACHE_DIR", str(cache))
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    _ring().export(meshes / "ring.obj")
    common = {"grasps_per_object": 4, "executor": "serial", "progress": False, "seed": 5}
    # 1. generate --physics (the object is not decomposed for sampling)
    generate([meshes], tmp_path / "a", physics="shake", **common)
    labelled, params = read_physics_labels(tmp_path / "a" / "grasps" / "ring.h5")
    parts = len(simulation_object(load_object(meshes / "ring.obj")).parts)
    assert parts > 1 and geoms == [parts]
    assert params["collision"] == "convex parts"
    # 2. meshgrasp simulate on the same dataset made without --physics
    generate([meshes], tmp_path / "b", **common)
    grasp_file = tmp_path / "b" / "grasps" / "ring.h5"
    assert main(["simulate", str(tmp_path / "b"), "--seed", "5"]) == 0
    simulated, params_b = read_physics_labels(grasp_file)
    assert params_b == params and geoms == [parts, parts]
    assert main(["simulate", str(tmp_path / "b"), "--seed", "5", "--decompose"]) == 0
    assert geoms == [parts, parts]  # --decompose is the default: the labels are current
    # 3. the library
    content = read_grasp_file(grasp_file)
    api = physics.simulate_grasps(load_object(meshes / "ring.obj"), ParallelJawGripper(),
                                  content.grasps, rng=object_seed(5, "ring"))
    for results in (simulated, api):
        for column in ("held", "drift", "rotation", "time_of_loss", "contacts"):
            np.testing.assert_array_equal(getattr(results, column), getattr(labelled, column))
    # 4. view --replay: the same parts (its trial is the exact pose, without noise)
    assert main(["view", str(grasp_file), "--replay", "0",
                 "--save", str(tmp_path / "r.rrd")]) == 0
    assert geoms[-1] == parts
    exact = physics.simulate_grasps(load_object(meshes / "ring.obj"), ParallelJawGripper(),
                                    content.grasps.poses[:1], pose_noise=(0, 0))
    replayed, _ = physics.replay_grasp(load_object(meshes / "ring.obj"),
                                       ParallelJawGripper(), content.grasps.poses[0])
    assert replayed.held[0] == exact.held[0]
    assert len(list(cache.glob("*.npz"))) == 1  # one decomposition, read back by the rest
    # opting out: the hull, a warning with the fill, labels that say so
    with caplog.at_level(logging.WARNING, logger="meshgrasp.physics.simulate"):
        assert main(["simulate", str(grasp_file), "--hull", "--seed", "5"]) == 0
    assert geoms[-1] == 1
    assert "fills 56% of its convex hull" in caplog.text
    assert read_physics_labels(grasp_file)[1]["collision"] == "hull"
    assert main(["view", str(grasp_file), "--replay", "0", "--hull",
                 "--save", str(tmp_path / "h.rrd")]) == 0
    assert geoms[-1] == 1
    generate([meshes], tmp_path / "c", physics="shake", physics_hull=True, **common)
    assert geoms[-1] == 1
    on_hull = read_physics_labels(tmp_path / "c" / "grasps" / "ring.h5")
    assert on_hull[1] == read_physics_labels(grasp_file)[1]  # as simulate --hull made them
    np.testing.assert_array_equal(on_hull[0].held, read_physics_labels(grasp_file)[0].held)


@pytest.mark.slow  # MuJoCo trials
def test_simulate_labels_an_acronym_file_beside_its_flex_labels(tmp_path, capsys):
    from meshgrasp.cli import main
    from meshgrasp.dataset.physics_labels import read_physics_labels
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.sampling.antipodal import sample_antipodal_grasps

    root = tmp_path / "acronym"
    (root / "meshes").mkdir(parents=True)
    box = trimesh.creation.box(extents=(0.04, 0.05, 0.06))
    box.export(root / "meshes" / "box.obj")
    grasps = sample_antipodal_grasps(load_object(box), ParallelJawGripper(), 3, rng=0)
    path = root / "grasps" / "box.h5"
    flex = _acronym_file(path, grasps.poses, flex=np.array([0, 0, 0]))
    before = _flex_columns(path)
    assert main(["simulate", str(root / "grasps"), "--mesh-root", str(root)]) == 0
    assert "1 simulated, 0 skipped, 0 failed" in capsys.readouterr().out
    after = _flex_columns(path)
    assert after.keys() == before.keys()
    for name, (values, attrs) in before.items():  # FleX's labels, untouched
        np.testing.assert_array_equal(after[name][0], values)
        assert after[name][1] == attrs
    with h5py.File(path, "r") as f:  # what ACRONYM's loader reads: still FleX's
        np.testing.assert_array_equal(f[LABEL][()], flex)
        assert "meta" not in f and "source" not in f[LABEL].attrs
    results, params = read_physics_labels(path)
    assert results.held.all()  # a box squeezed across its faces with friction 1
    assert params["friction"] == 1.0 and params["key"] == "box"  # ACRONYM's object/friction
    assert params["mass"] == 0.1  # and its object/mass
    assert main(["simulate", str(path), "--mesh-root", str(root)]) == 0
    assert "0 simulated, 1 skipped" in capsys.readouterr().out  # resumes
    # labels made before the object's frame sat at its centre of mass are made again
    with h5py.File(path, "r+") as f:
        old = json.loads(f["grasps/qualities"].attrs["physics_params"])
        del old["object_frame"]
        f["grasps/qualities"].attrs["physics_params"] = json.dumps(old)
    assert main(["simulate", str(path), "--mesh-root", str(root)]) == 0
    assert "1 simulated, 0 skipped" in capsys.readouterr().out
    assert read_physics_labels(path)[1]["object_frame"] == "centre of mass"


@pytest.mark.slow  # MuJoCo trials
def test_a_corrupt_file_in_a_dataset_fails_alone_and_by_name(tmp_path, capsys):
    from meshgrasp.cli import main
    from meshgrasp.dataset import generate
    from meshgrasp.dataset.physics_labels import read_physics_labels

    meshes = tmp_path / "meshes"
    meshes.mkdir()
    trimesh.creation.box(extents=(0.04, 0.05, 0.06)).export(meshes / "box.obj")
    trimesh.creation.box(extents=(0.04, 0.04, 0.04)).export(meshes / "cube.obj")
    out = tmp_path / "data"
    generate([meshes], out, grasps_per_object=2, executor="serial", progress=False)
    corrupt = out / "grasps" / "cube.h5"
    corrupt.write_bytes(b"not an HDF5 file at all")
    assert main(["simulate", str(out)]) == 1
    captured = capsys.readouterr()
    assert "1 simulated, 0 skipped, 1 failed" in captured.out
    assert f"{corrupt} is not a readable HDF5 file" in captured.err
    assert "Traceback" not in captured.err
    assert read_physics_labels(out / "grasps" / "box.h5") is not None
    manifest = json.loads((out / "manifest.json").read_text())
    by_key = {e["key"]: e for e in manifest["objects"]}
    assert by_key["box"]["object_in_gripper"] == "mujoco:shake"
    assert "num_held" not in by_key["cube"]
