"""meshgrasp.scene.files: Contact-GraspNet's scene_contacts archive, read with the calls
its loader makes, and our HDF5 file, read back."""

from __future__ import annotations

import glob
import os
import pathlib

import numpy as np
import pytest
import trimesh

from meshgrasp import ParallelJawGripper
from meshgrasp.scene.camera import Camera, Intrinsics, look_at, opengl_pose
from meshgrasp.scene.files import (
    mesh_centre,
    read_scene_h5,
    write_scene_contacts,
    write_scene_h5,
    write_view_npz,
)
from meshgrasp.scene.grasps import ObjectGrasps, filter_scene_grasps
from meshgrasp.scene.layout import arrange_scene
from meshgrasp.scene.render import FIRST_OBJECT_ID, SUPPORT_ID, RenderScene, render_view

GRIPPER = ParallelJawGripper()
ASSETS = pathlib.Path(__file__).resolve().parents[2] / "assets"


@pytest.fixture(scope="module")
def written(tmp_path_factory, scene_objects):
    folder = tmp_path_factory.mktemp("scenes")
    items = [scene_objects[k] for k in ("mug", "box", "t_shape")]
    grasps = [ObjectGrasps.sample(it.obj, GRIPPER, 12, rng=i) for i, it in enumerate(items)]
    scene = arrange_scene(items, 3, rng=4)
    kept = filter_scene_grasps(scene, items, grasps, GRIPPER)
    files = [f"{items[i].key}.obj" for i in scene.objects]
    meshes = [scene.support.mesh()] + [items[i].obj.mesh for i in scene.objects]
    render = RenderScene(meshes, [SUPPORT_ID] + [FIRST_OBJECT_ID + i for i in range(3)],
                         np.concatenate([np.eye(4)[None], scene.transforms]))
    view = render_view(render, Camera(look_at([0.6, 0.2, 1.0], [0, 0, 0.3]),
                                      Intrinsics.from_fov(160, 120)))
    (folder / "scene_contacts").mkdir()
    centres = np.stack([mesh_centre(ASSETS / f, 1.0) for f in files])
    npz = write_scene_contacts(folder / "scene_contacts" / "000000.npz", scene, files,
                               [1.0] * 3, kept, [view], centres=centres)
    visible = np.zeros((1, len(kept), 2), dtype=bool)
    visible[0, ::3, 0] = True
    h5 = write_scene_h5(folder / "000000.h5", scene, files, [1.0] * 3, kept, views=[view],
                        visible=visible, gripper=GRIPPER.to_dict(), params={"seed": 4},
                        mesh_root=folder)
    return folder, npz, h5, scene, kept, view, items


def test_scene_contacts_load_with_the_calls_of_contact_graspnets_loader(written):
    folder, _, _, scene, kept, _, _ = written
    # contact_graspnet/data.py: load_scene_contacts(dataset_folder, scene_contacts_path=...)
    scene_contact_paths = sorted(glob.glob(os.path.join(str(folder), "scene_contacts", "*")))
    assert len(scene_contact_paths) == 1
    npz = np.load(scene_contact_paths[0], allow_pickle=False)
    c = {"scene_contact_points": npz["scene_contact_points"],
         "obj_paths": npz["obj_paths"],
         "obj_transforms": npz["obj_transforms"],
         "obj_scales": npz["obj_scales"],
         "grasp_transforms": npz["grasp_transforms"]}
    # tf_train_ops.py: load_contact_grasps
    contact_directions_01 = c["scene_contact_points"][:, 0, :] - c["scene_contact_points"][:, 1, :]
    all_contact_points = c["scene_contact_points"].reshape(-1, 3)
    all_grasp_transform = c["grasp_transforms"].reshape(-1, 4, 4)
    all_approach_directions = all_grasp_transform[:, :3, 2]
    assert len(all_contact_points) == 2 * len(kept) > 0
    assert np.allclose(np.linalg.norm(contact_directions_01, axis=1), kept.widths, atol=2e-3)
    assert np.allclose(np.linalg.norm(all_approach_directions, axis=1), 1.0)
    # data.py: PointCloudReader.get_scene_batch and SceneRenderer.change_scene
    obj_paths = [os.path.join("ROOT", p) for p in c["obj_paths"]]
    assert obj_paths == [os.path.join("ROOT", f"{k}.obj") for k in scene.keys]
    for p, t, s in zip(obj_paths, c["obj_transforms"], c["obj_scales"], strict=True):
        assert isinstance(p, str) and t.shape == (4, 4) and float(s) == 1.0
    # tools/create_table_top_scenes.py writes obj_grasp_idcs: each object's end
    assert npz["obj_grasp_idcs"].tolist() == kept.ends.tolist()
    assert npz["obj_grasp_idcs"][-1] == len(kept)


def test_contact_graspnets_renderer_places_the_meshes_where_the_contacts_and_depth_are(
        written):
    # contact_graspnet/scene_renderer.py: SceneRenderer._load_object loads the mesh,
    # rescales it and subtracts its vertex mean; change_scene poses it at obj_transforms
    folder, npz_path, _, _, kept, view, _ = written
    npz = np.load(npz_path, allow_pickle=False)
    placed = []
    for p, t, s in zip(npz["obj_paths"], npz["obj_transforms"], npz["obj_scales"],
                       strict=True):
        mesh = trimesh.load(os.path.join(str(ASSETS), str(p)))
        mesh.apply_scale(float(s))
        mesh.vertices -= np.mean(mesh.vertices, 0)
        placed.append(mesh.apply_transform(t))
    contacts = npz["scene_contact_points"].reshape(-1, 3)
    off = np.min([np.abs(trimesh.proximity.signed_distance(m, contacts)) for m in placed], 0)
    assert len(contacts) and off.max() < 1e-6
    # data.py depth2pc of the view, to the world with center_pc_convert_cam's axes
    depth, K = view.depth.astype(np.float64), npz["K"]
    y, x = np.where(depth > 0)
    z = depth[y, x]
    pc = np.stack([(x - K[0, 2]) * z / K[0, 0], (y - K[1, 2]) * z / K[1, 1], z], axis=1)
    cam = npz["camera_poses"][0].copy()
    cam[:3, 1:3] *= -1
    world = pc @ cam[:3, :3].T + cam[:3, 3]
    ids = np.asarray(view.segmentation)[y, x]
    for i, mesh in enumerate(placed):
        seen = world[ids == FIRST_OBJECT_ID + i]
        assert len(seen) > 10
        assert np.abs(trimesh.proximity.signed_distance(mesh, seen)).max() < 1e-5


def test_the_archive_holds_the_scene_exactly(written):
    _, npz_path, _, scene, kept, view, _ = written
    npz = np.load(npz_path, allow_pickle=False)
    # Contact-GraspNet's obj_transforms: world-from-(mesh minus its vertex mean)
    centres = np.stack([trimesh.load(ASSETS / str(p)).vertices.mean(axis=0)
                        for p in npz["obj_paths"]])
    assert np.abs(centres).max() > 0.01   # the mug and the T are not centred on their origin
    np.testing.assert_array_equal(npz["obj_transforms"][:, :3, :3],
                                  scene.transforms[:, :3, :3])
    moved = scene.transforms[:, :3, 3] + np.einsum("nij,nj->ni", scene.transforms[:, :3, :3],
                                                   centres)
    np.testing.assert_allclose(npz["obj_transforms"][:, :3, 3], moved, atol=1e-12)
    assert np.array_equal(npz["grasp_transforms"], kept.poses)
    assert np.array_equal(npz["scene_contact_points"], kept.contacts)
    assert np.array_equal(npz["camera_poses"][0], opengl_pose(view.camera.pose))
    assert np.array_equal(npz["K"], view.camera.intrinsics.matrix)


def test_our_hdf5_file_reads_back(written):
    _, _, h5, scene, kept, view, items = written
    back = read_scene_h5(h5)
    assert back.scene.keys == scene.keys
    assert np.array_equal(back.scene.transforms, scene.transforms)
    assert back.scene.support == scene.support
    assert np.array_equal(back.grasps.poses, kept.poses)
    assert np.array_equal(back.grasps.success, kept.success)
    for reason, counts in kept.removed.items():
        assert np.array_equal(back.grasps.removed[reason], counts)
    assert np.array_equal(back.views[0].depth, view.depth)
    assert np.array_equal(back.views[0].segmentation, view.segmentation)
    assert np.array_equal(back.views[0].camera.pose, view.camera.pose)
    assert back.views[0].camera.intrinsics == view.camera.intrinsics
    assert back.visible[0, ::3, 0].all() and not back.visible[0, 1::3].any()
    assert back.gripper == GRIPPER.to_dict() and back.params == {"seed": 4}
    assert back.mesh_root == h5.parent  # where the files' obj paths are relative to
    assert np.array_equal(back.views[0].points(), view.points())  # pc_cam, bit for bit


def test_a_file_that_is_not_a_scene_is_refused_by_name(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such file"):
        read_scene_h5(tmp_path / "missing.h5")
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not hdf5")
    with pytest.raises(ValueError, match="bad.h5"):
        read_scene_h5(bad)
    import h5py

    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = 1
    with pytest.raises(ValueError, match="not a scene file"):
        read_scene_h5(other)


def test_visible_must_match_the_views_and_grasps(written, tmp_path):
    _, _, _, scene, kept, view, _ = written
    with pytest.raises(ValueError, match="visible"):
        write_scene_h5(tmp_path / "x.h5", scene, ["a"] * 3, [1.0] * 3, kept, views=[view],
                       visible=np.zeros((2, 1, 2), dtype=bool))
    assert not (tmp_path / "x.h5").exists()


def test_a_view_file_loads_with_the_calls_of_contact_graspnets_inference(written, tmp_path):
    _, _, _, scene, _, view, _ = written
    path = write_view_npz(tmp_path / "000000_00.npz", view)
    # contact_graspnet/data.py: load_available_input_data(p)
    data = np.load(str(path), allow_pickle=True)
    keys = data.files
    assert "depth" in keys and "K" in keys and "segmap" in keys
    depth = data["depth"]
    cam_K = data["K"].reshape(3, 3)
    segmap = data["segmap"]
    # its depth2pc: the pixels with depth > 0, back-projected through K
    mask = np.where(depth > 0)
    x, y, z = mask[1], mask[0], depth[mask[0], mask[1]]
    pc = np.vstack(((x - cam_K[0, 2]) * z / cam_K[0, 0],
                    (y - cam_K[1, 2]) * z / cam_K[1, 1], z)).T
    assert np.allclose(pc, data["pc_cam"], atol=1e-6)
    # its labels: object i is i + 1, table and background 0
    assert set(np.unique(segmap).tolist()) <= set(range(len(scene) + 1))
    objects = view.segmentation >= FIRST_OBJECT_ID
    assert np.array_equal(segmap[objects], view.segmentation[objects] - 1)
    assert not segmap[~objects].any()
    assert np.array_equal(data["camera_pose"], opengl_pose(view.camera.pose))
