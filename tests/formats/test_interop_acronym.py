"""Our grasp files read the way ACRONYM's own tools read theirs.

The readers below do what ACRONYM's ``acronym_tools`` (github.com/NVlabs/acronym) do, written
here from its documented behaviour: ``load_grasps`` takes ``grasps/transforms`` and
``grasps/qualities/flex/object_in_gripper``; ``load_mesh`` joins ``mesh_root_dir`` with
``object/file`` (bytes, UTF-8), loads it with trimesh and applies ``object/scale``. Its
``create_gripper_marker`` draws the Franka hand's fingers as segments at x = +-0.041 from
z = 0.066 to 0.1122 m in the gripper's base frame.
"""

from __future__ import annotations

import json
import os
import pathlib
import shutil

import h5py
import numpy as np
import pytest
import trimesh

from meshgrasp import dataset
from meshgrasp.mesh.collision import body_from_boxes

ROOT = pathlib.Path(__file__).resolve().parents[2]
ASSETS = ROOT / "assets"
GRASPS = 20

# ACRONYM's marker (published numbers): finger segments at x = +-0.041, z in [0.066, 0.1122]
MARKER_X = 0.041
MARKER_Z = (0.066, 0.1122)
MARKER_RADIUS = 0.002


def acronym_load_grasps(filename: str) -> tuple[np.ndarray, np.ndarray]:
    with h5py.File(filename, "r") as data:
        return (np.array(data["grasps/transforms"]),
                np.array(data["grasps/qualities/flex/object_in_gripper"]))


def acronym_load_mesh(filename: str, mesh_root_dir: str) -> trimesh.Trimesh:
    with h5py.File(filename, "r") as data:
        mesh_fname = data["object/file"][()].decode("utf-8")
        mesh_scale = data["object/scale"][()]
    mesh = trimesh.load(os.path.join(mesh_root_dir, mesh_fname))
    return mesh.apply_scale(mesh_scale)


def franka_boxes() -> tuple[np.ndarray, np.ndarray]:
    """The Franka hand at its 80 mm opening as boxes in its base frame, from the bounding
    boxes of the pieces of ACRONYM's franka_gripper_collision_mesh.stl (measured)."""
    lo = np.array([[0.04, -0.0105, 0.0585], [-0.0664, -0.0105, 0.0585],
                   [-0.1004, -0.0316, -0.0259]])
    hi = np.array([[0.0664, 0.0105, 0.1122], [-0.04, 0.0105, 0.1122],
                   [0.104, 0.0316, 0.066]])
    transforms = np.tile(np.eye(4), (3, 1, 1))
    transforms[:, :3, 3] = (lo + hi) / 2
    return hi - lo, transforms


@pytest.fixture(scope="module")
def moved(tmp_path_factory):
    """A dataset generated beside its meshes, then moved with them to another folder."""
    first = tmp_path_factory.mktemp("made")
    meshes = first / "meshes"
    (meshes / "kitchen").mkdir(parents=True)
    shutil.copy(ASSETS / "mug.obj", meshes / "kitchen" / "mug.obj")
    shutil.copy(ASSETS / "box.obj", meshes / "box.obj")
    summary = dataset.generate(meshes, first / "data", grasps_per_object=GRASPS, seed=3,
                               executor="serial", progress=False, density=150.0)
    assert summary.done == 2 and not summary.failures
    second = tmp_path_factory.mktemp("moved") / "copy"
    shutil.copytree(first, second)
    shutil.rmtree(first)
    return second


def test_acronym_load_grasps_reads_transforms_and_the_success_label(moved):
    path = moved / "data" / "grasps" / "kitchen__mug.h5"
    transforms, success = acronym_load_grasps(str(path))
    assert transforms.shape == (GRASPS, 4, 4) and success.shape == (GRASPS,)
    assert success.dtype == np.int64 and set(np.unique(success)) <= {0, 1}
    with h5py.File(path, "r") as f:
        flex = f["grasps/qualities/flex/object_in_gripper"]
        assert flex.attrs["source"] == "analytic:force_closure"
        np.testing.assert_array_equal(success, f["grasps/qualities/force_closure"][()])
    manifest = json.loads((moved / "data" / "manifest.json").read_text())
    assert manifest["object_in_gripper"] == "analytic:force_closure"


def test_acronym_load_mesh_finds_the_moved_mesh_under_the_new_root(moved):
    for key, rel in (("kitchen__mug", "kitchen/mug.obj"), ("box", "box.obj")):
        path = moved / "data" / "grasps" / f"{key}.h5"
        with h5py.File(path, "r") as f:
            assert f["object/file"][()].decode("utf-8") == rel
        mesh = acronym_load_mesh(str(path), mesh_root_dir=str(moved / "meshes"))
        np.testing.assert_allclose(mesh.vertices,
                                   trimesh.load(ASSETS / pathlib.Path(rel).name).vertices)
    manifest = json.loads((moved / "data" / "manifest.json").read_text())
    assert manifest["mesh_root_relative"] == "../meshes"
    assert dataset.mesh_roots(moved / "data") == [(moved / "meshes").resolve()]


def test_mass_volume_density_and_inertia_are_stored_as_acronym_names_them(moved):
    mug = trimesh.load(ASSETS / "mug.obj")
    with h5py.File(moved / "data" / "grasps" / "kitchen__mug.h5", "r") as f:
        assert f["object/density"][()] == 150.0
        assert f["object/volume"][()] == pytest.approx(mug.volume)
        assert f["object/mass"][()] == pytest.approx(150.0 * mug.volume)
        inertia = f["object/inertia"][()]
    assert inertia.shape == (3, 3)
    np.testing.assert_allclose(inertia, 150.0 * mug.moment_inertia, rtol=1e-9)
    np.testing.assert_allclose(inertia, inertia.T)
    assert np.all(np.linalg.eigvalsh(inertia) > 0)


def test_the_moved_dataset_loads_and_views(moved, tmp_path):
    from meshgrasp.cli import main

    table = dataset.load(moved / "data")
    assert len(table["epsilon"]) == 2 * GRASPS
    rrd = tmp_path / "moved.rrd"
    assert main(["view", str(moved / "data"), "--object", "kitchen/mug", "--save",
                 str(rrd)]) == 0
    assert rrd.stat().st_size > 0


def _contacts_in_base_frames(path: pathlib.Path) -> tuple[np.ndarray, np.ndarray, float]:
    with h5py.File(path, "r") as f:
        poses = f["grasps/transforms"][()]
        contacts = f["grasps/contacts"][()]
        tcp = float(f["gripper/tcp_offset"][()])
    inv = np.linalg.inv(poses)
    local = np.einsum("nij,nkj->nki", inv[:, :3, :3], contacts) + inv[:, None, :3, 3]
    return poses, local, tcp


@pytest.mark.parametrize("key", ["kitchen__mug", "box"])
def test_acronyms_marker_at_each_stored_pose_has_both_contacts_between_its_fingers(moved,
                                                                                   key):
    _, local, tcp = _contacts_in_base_frames(moved / "data" / "grasps" / f"{key}.h5")
    assert tcp == pytest.approx(0.1034)
    x, y, z = local[..., 0], local[..., 1], local[..., 2]
    # contact 0 on the -x side, contact 1 on the +x side, both inside the finger lines
    assert np.all(x[:, 0] < 0) and np.all(x[:, 1] > 0)
    assert np.all(np.abs(x) < MARKER_X - MARKER_RADIUS)
    assert np.all(np.abs(y) < MARKER_RADIUS)
    assert np.all((z > MARKER_Z[0]) & (z < MARKER_Z[1]))
    np.testing.assert_allclose(z, tcp, atol=1e-9)


@pytest.mark.parametrize("key", ["kitchen__mug", "box"])
def test_a_franka_hand_at_each_stored_pose_misses_the_object(moved, key):
    from meshgrasp.mesh.objects import load_object

    path = moved / "data" / "grasps" / f"{key}.h5"
    poses, _, _ = _contacts_in_base_frames(path)
    obj = load_object(acronym_load_mesh(str(path), mesh_root_dir=str(moved / "meshes")))
    hand = body_from_boxes(*franka_boxes())
    assert not obj.collision.in_collision(hand, poses).any()
    # and the same hand at the old, centred frame (no tcp offset) hits it nearly always
    centred = poses.copy()
    centred[:, :3, 3] += 0.1034 * poses[:, :3, 2]
    assert obj.collision.in_collision(hand, centred).mean() > 0.9


def test_the_default_fork_marker_is_acronyms_franka_marker():
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper, fork_marker

    seg = fork_marker(ParallelJawGripper())
    np.testing.assert_allclose(seg[0], [[0, 0, 0], [0, 0, MARKER_Z[0]]], atol=1e-12)
    np.testing.assert_allclose(seg[1], [[-MARKER_X, 0, MARKER_Z[0]], [MARKER_X, 0, MARKER_Z[0]]],
                               atol=1e-12)
    for k, sign in ((2, -1), (3, 1)):
        np.testing.assert_allclose(seg[k], [[sign * MARKER_X, 0, MARKER_Z[0]],
                                            [sign * MARKER_X, 0, MARKER_Z[1]]], atol=1e-12)


def test_fork_markers_are_logged_at_the_poses(tmp_path):
    import rerun as rr
    from scipy.spatial.transform import Rotation

    from meshgrasp import viz
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

    poses = np.tile(np.eye(4), (3, 1, 1))
    poses[:, :3, :3] = Rotation.random(3, random_state=1).as_matrix()
    poses[:, :3, 3] = [[0, 0, 0], [0.1, 0, 0], [0, 0.2, 0.1]]
    with viz.open_recording(save=tmp_path / "m.rrd") as rec:
        viz.log_fork_markers(poses, ParallelJawGripper(), colors=np.full((3, 4), 200),
                             recording=rec)
    store = rr.chunk.RrdReader(tmp_path / "m.rrd").stream().collect()
    strips = [s for chunk in store.stream() if chunk.entity_path == "/world/markers"
              for s in chunk.to_record_batch().column("LineStrips3D:strips").to_pylist()[0]]
    assert len(strips) == 6
    for i in range(3):
        stem, fork = np.asarray(strips[2 * i]), np.asarray(strips[2 * i + 1])
        np.testing.assert_allclose(stem[0], poses[i, :3, 3], atol=1e-6)
        tip = poses[i] @ [MARKER_X, 0, MARKER_Z[1], 1]
        np.testing.assert_allclose(fork[-1], tip[:3], atol=1e-6)
