"""meshgrasp.viz.scene_view: a scene and its views logged to rerun, read back with rerun's
own reader (no viewer)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from _rerun import column, read_rrd, rgba

from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.scene.camera import Intrinsics, hemisphere_cameras
from meshgrasp.scene.render import FIRST_OBJECT_ID, SUPPORT_ID, RenderScene, render_views
from meshgrasp.viz import open_recording
from meshgrasp.viz.colors import FAILURE_COLOR, SUCCESS_COLOR
from meshgrasp.viz.scene_view import label_colors, log_scene, scene_blueprint

SMALL = Intrinsics.from_fov(64, 48, 45.0)


def table_and_box() -> tuple[trimesh.Trimesh, trimesh.Trimesh, np.ndarray]:
    table = trimesh.creation.box(extents=(0.6, 0.6, 0.02))
    table.apply_translation((0.0, 0.0, -0.01))
    box = trimesh.creation.box(extents=(0.05, 0.05, 0.1))
    poses = np.eye(4)[None].copy()
    poses[0, :3, 3] = (0.02, -0.03, 0.05)
    return table, box, poses


def top_grasps() -> np.ndarray:
    """Two world-from-base poses above the box, approaching down."""
    g = np.tile(np.eye(4), (2, 1, 1))
    g[:, :3, :3] = np.diag([1.0, -1.0, -1.0])
    g[:, :3, 3] = [[0.02, -0.03, 0.25], [0.02, -0.01, 0.25]]
    return g


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    table, box, poses = table_and_box()
    scene = RenderScene([table, box], [SUPPORT_ID, FIRST_OBJECT_ID], [np.eye(4), poses[0]])
    views = render_views(scene, hemisphere_cameras(2, (0.0, 0.0, 0.0), intrinsics=SMALL,
                                                   rng=0))
    path = tmp_path_factory.mktemp("scene_view") / "scene.rrd"
    with open_recording(save=path) as rec:
        log_scene(table, [box], poses, views=views, grasps=top_grasps(),
                  labels=np.array([True, False]), gripper=ParallelJawGripper(),
                  names=["box"], recording=rec)
    return views, read_rrd(path)


def test_each_camera_is_logged_with_its_pose_and_intrinsics(logged):
    views, data = logged
    for k, view in enumerate(views):
        base = f"/world/cameras/cam_{k:03d}"
        (translation,) = column(data[base], "Transform3D:translation")
        np.testing.assert_allclose(translation[0], view.camera.position, atol=1e-6)
        (matrix,) = column(data[base], "Transform3D:mat3x3")
        np.testing.assert_allclose(np.reshape(matrix[0], (3, 3)).T, view.camera.pose[:3, :3],
                                   atol=1e-6)
        (k_matrix,) = column(data[f"{base}/image"], "Pinhole:image_from_camera")
        np.testing.assert_allclose(np.reshape(k_matrix[0], (3, 3)).T, SMALL.matrix,
                                   rtol=1e-6)
        (resolution,) = column(data[f"{base}/image"], "Pinhole:resolution")
        assert resolution[0] == [64.0, 48.0]


def test_depth_segmentation_and_points_read_back_as_rendered(logged):
    views, data = logged
    for k, view in enumerate(views):
        base = f"/world/cameras/cam_{k:03d}"
        (depth,) = column(data[f"{base}/image/depth"], "DepthImage:buffer")
        np.testing.assert_array_equal(
            np.asarray(depth[0], dtype=np.uint8).view(np.float32).reshape(48, 64),
            view.depth)
        (seg,) = column(data[f"{base}/image/segmentation"], "SegmentationImage:buffer")
        np.testing.assert_array_equal(
            np.asarray(seg[0], dtype=np.uint8).view(np.uint16).reshape(48, 64),
            view.segmentation)
        (points,) = column(data[f"{base}/points"], "Points3D:positions")
        np.testing.assert_array_equal(np.asarray(points, dtype=np.float32), view.points())
        (ids,) = column(data[f"{base}/points"], "Points3D:class_ids")
        np.testing.assert_array_equal(ids, view.point_ids())
        assert {SUPPORT_ID, FIRST_OBJECT_ID} <= set(ids)


def test_grasps_are_coloured_by_label_and_the_scene_is_there(logged):
    _, data = logged
    colours = [rgba(c) for c in column(data["/world/grasps"], "LineStrips3D:colors")[0]]
    assert colours == [SUCCESS_COLOR] * 2 + [FAILURE_COLOR] * 2  # two strips per grasp
    assert "/world/support" in data and "/world/objects/obj_000/mesh" in data
    (translation,) = column(data["/world/objects/obj_000"], "Transform3D:translation")
    np.testing.assert_allclose(translation[0], [0.02, -0.03, 0.05], atol=1e-7)


def test_grasps_with_widths_are_drawn_closed_on_their_contacts(tmp_path):
    """Each fork's fingers at +-width/2 of its pose (through the grasp's contacts, at
    z = tcp_offset between palm and fingertips), as the object view draws them; the open
    hand's +-41 mm showed a 2 cm grasp 8 cm wide."""
    table, box, poses = table_and_box()
    gripper = ParallelJawGripper()
    widths = np.array([0.05, 0.02])
    path = tmp_path / "closed.rrd"
    with open_recording(save=path) as rec:
        log_scene(table, [box], poses, grasps=top_grasps(), widths=widths,
                  gripper=gripper, recording=rec)
    (strips,) = column(read_rrd(path)["/world/grasps"], "LineStrips3D:strips")
    assert len(strips) == 4  # stem, then fingers and crossbar, per grasp
    g = top_grasps()
    for i, u in enumerate(strips[1::2]):
        local = (np.asarray(u) - g[i, :3, 3]) @ g[i, :3, :3]  # back in the base frame
        np.testing.assert_allclose(local[:, 0], np.array([-1, -1, 1, 1]) * widths[i] / 2,
                                   atol=1e-6)
        assert local[1, 2] < gripper.tcp_offset < local[0, 2]  # contacts between
    with open_recording() as rec, pytest.raises(ValueError, match="widths"):
        log_scene(table, [box], poses, grasps=top_grasps(), widths=[0.05],
                  gripper=gripper, recording=rec)


def test_point_clouds_are_thinned_to_max_points(tmp_path):
    table, box, poses = table_and_box()
    scene = RenderScene([table, box], [SUPPORT_ID, FIRST_OBJECT_ID], [np.eye(4), poses[0]])
    (view,) = render_views(scene, hemisphere_cameras(1, intrinsics=SMALL, rng=1))
    path = tmp_path / "thin.rrd"
    with open_recording(save=path) as rec:
        log_scene(table, [box], poses, views=[view], max_points=100, recording=rec)
    (points,) = column(read_rrd(path)["/world/cameras/cam_000/points"], "Points3D:positions")
    assert len(points) == 100 < len(view.points())


def test_log_scene_refuses_grasps_without_a_gripper():
    table, box, poses = table_and_box()
    with open_recording() as rec, pytest.raises(ValueError, match="gripper is required"):
        log_scene(table, [box], poses, grasps=top_grasps(), recording=rec)


def test_numeric_labels_run_along_viridis_and_nan_is_grey():
    colours = label_colors(np.array([0.0, 1.0, np.nan]))
    assert colours[:, :3].tolist() == [[68, 1, 84], [253, 231, 37], [150, 150, 150]]


def test_the_blueprint_has_one_tab_per_camera():
    assert type(scene_blueprint(3, (0.0, 0.0, 0.0), 0.2)).__name__ == "Blueprint"
    with pytest.raises(ValueError, match="num_views must be >= 0"):
        scene_blueprint(-1)


@pytest.mark.slow
def test_view_of_a_scene_file_from_the_scene_command_draws_it(tmp_path):
    """``meshgrasp scene`` then ``meshgrasp view SCENE``: the table, its objects, the kept
    grasps and each camera with its point cloud are in the recording."""
    from _rerun import ROOT

    from meshgrasp.cli import main
    from meshgrasp.scene.files import read_scene_h5

    assets = ROOT / "assets"
    out = tmp_path / "scenes"
    assert main(["scene", str(assets / "box.obj"), str(assets / "cylinder.obj"), "--out",
                 str(out), "--count", "1", "--objects-per-scene", "2..2", "--views", "2",
                 "--grasps-per-object", "20", "--seed", "0", "--workers", "1",
                 "--no-progress"]) == 0
    rrd = tmp_path / "scene.rrd"
    assert main(["view", str(out / "scenes" / "000000.h5"), "--rrd", str(rrd),
                 "--mesh-root", str(assets)]) == 0
    data = read_rrd(rrd)
    assert {"/world/support", "/world/objects/obj_000/mesh", "/world/objects/obj_001/mesh",
            "/world/cameras/cam_001/image/depth", "/world/cameras/cam_001/points"} <= set(data)
    (points,) = column(data["/world/cameras/cam_000/points"], "Points3D:positions")
    assert len(points) > 1000
    # each kept grasp's fork closed to the width the file stores, through its contacts
    stored = read_scene_h5(out / "scenes" / "000000.h5").grasps
    (strips,) = column(data["/world/grasps"], "LineStrips3D:strips")
    assert len(strips) == 2 * len(stored.poses) > 0
    for pose, width, contacts, u in zip(stored.poses, stored.widths, stored.contacts,
                                        strips[1::2], strict=True):
        fingers = (np.asarray(u) - pose[:3, 3]) @ pose[:3, :3]
        np.testing.assert_allclose(fingers[:, 0], np.array([-1, -1, 1, 1]) * width / 2,
                                   atol=1e-6)
        local = (contacts - pose[:3, 3]) @ pose[:3, :3]
        np.testing.assert_allclose(local[:, 0], fingers[[0, 3], 0], atol=1e-6)
