"""meshgrasp.scene.camera: intrinsics, look-at poses, cameras on a hemisphere, projection
and back-projection, and the Contact-GraspNet camera_pose convention."""

from __future__ import annotations

import math

import numpy as np
import pytest

from meshgrasp.scene.camera import (
    REALSENSE_D435,
    Camera,
    Intrinsics,
    depth_to_points,
    hemisphere_cameras,
    look_at,
    opengl_pose,
    project,
    world_to_camera,
)

# Contact-GraspNet's scene_renderer.py, intrinsics="realsense"
CGN_REALSENSE_K = np.array([[616.36529541, 0.0, 310.25881958],
                            [0.0, 616.20294189, 236.59980774], [0.0, 0.0, 1.0]])


def test_default_intrinsics_are_contact_graspnets_realsense_with_the_d435_colour_fov():
    assert REALSENSE_D435.shape == (480, 640)
    np.testing.assert_array_equal(REALSENSE_D435.matrix, CGN_REALSENSE_K)
    horizontal, vertical = REALSENSE_D435.fov
    assert vertical == pytest.approx(42.5, abs=0.1)  # the datasheet's 69.4 x 42.5 (+-3)
    assert horizontal == pytest.approx(54.9, abs=0.05)


def test_intrinsics_from_fov_centre_the_principal_point_and_keep_the_fov():
    k = Intrinsics.from_fov(320, 240, vertical_fov=60.0)
    assert (k.cx, k.cy) == (159.5, 119.5)
    assert k.fx == k.fy
    assert k.fov[1] == pytest.approx(60.0)


@pytest.mark.parametrize("kwargs, match", [
    ({"width": 0}, "width must be >= 1"),
    ({"height": 2.5}, "height must be an integer"),
    ({"fx": -1.0}, "fx must be finite and > 0"),
    ({"cy": float("nan")}, "cy must be a finite number"),
])
def test_bad_intrinsics_are_refused_by_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Intrinsics(**kwargs)


def test_look_at_points_z_at_the_target_with_an_upright_right_handed_frame():
    eye, target = np.array([0.6, -0.4, 0.7]), np.array([0.05, 0.02, 0.0])
    pose = look_at(eye, target)
    r = pose[:3, :3]
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(r[:, 2], (target - eye) / np.linalg.norm(target - eye))
    assert r[2, 0] == pytest.approx(0.0, abs=1e-12)  # image x is horizontal
    assert r[2, 1] < 0  # image down points down
    np.testing.assert_array_equal(pose[:3, 3], eye)


def test_look_at_straight_down_still_gives_a_rotation():
    pose = look_at([0.0, 0.0, 1.0], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(pose[:3, 2], [0.0, 0.0, -1.0])
    assert np.linalg.det(pose[:3, :3]) == pytest.approx(1.0)


def test_look_at_refuses_an_eye_on_the_target():
    with pytest.raises(ValueError, match="eye and target must differ"):
        look_at([0.1, 0.0, 0.0], [0.1, 0.0, 0.0])


def test_hemisphere_cameras_look_at_the_target_within_the_ranges_from_a_seed():
    target = np.array([0.1, -0.05, 0.0])
    cams = hemisphere_cameras(20, target, distance=(0.8, 1.2), elevation=(30.0, 70.0),
                              rng=3)
    again = hemisphere_cameras(20, target, distance=(0.8, 1.2), elevation=(30.0, 70.0),
                               rng=3)
    other = hemisphere_cameras(20, target, distance=(0.8, 1.2), elevation=(30.0, 70.0),
                               rng=4)
    assert all(np.array_equal(a.pose, b.pose) for a, b in zip(cams, again, strict=True))
    assert not np.array_equal(cams[0].pose, other[0].pose)
    for cam in cams:
        offset = cam.position - target
        distance = np.linalg.norm(offset)
        assert 0.8 <= distance <= 1.2
        assert 30.0 - 1e-9 <= math.degrees(math.asin(offset[2] / distance)) <= 70.0 + 1e-9
        u, v = project(world_to_camera(target, cam.pose), cam.intrinsics)
        assert (u, v) == pytest.approx((cam.intrinsics.cx, cam.intrinsics.cy))


@pytest.mark.parametrize("kwargs, match", [
    ({"elevation": (0.0, 45.0)}, r"elevation must lie in \(0, 90\]"),
    ({"elevation": (60.0, 30.0)}, "low <= high"),
    ({"distance": (-1.0, 1.0)}, "distance must be > 0"),
])
def test_hemisphere_cameras_refuse_bad_ranges(kwargs, match):
    with pytest.raises(ValueError, match=match):
        hemisphere_cameras(2, **kwargs)


def test_camera_refuses_a_pose_that_is_not_rigid():
    with pytest.raises(ValueError, match="pose must be rigid transforms"):
        Camera(np.diag([2.0, 2.0, 2.0, 1.0]))


def test_opengl_pose_is_contact_graspnets_camera_pose():
    """A point in front of the camera is at negative z, and above the image centre at
    positive y, in Contact-GraspNet's (OpenGL) camera frame; and its training code's
    conversion (negate y and z columns, invert) gives back our camera-from-world."""
    pose = look_at([0.5, 0.3, 0.8], [0.0, 0.0, 0.0])
    gl = opengl_pose(pose)
    ahead = pose @ np.array([0.0, -0.1, 1.0, 1.0])  # 1 m ahead, 0.1 m above the centre
    local = np.linalg.inv(gl) @ ahead
    assert local[2] == pytest.approx(-1.0) and local[1] == pytest.approx(0.1)
    converted = gl.copy()
    converted[:3, 1] *= -1
    converted[:3, 2] *= -1
    np.testing.assert_allclose(np.linalg.inv(converted), np.linalg.inv(pose), atol=1e-12)
    np.testing.assert_allclose(opengl_pose(gl), pose, atol=0)


def test_depth_to_points_projects_back_onto_its_pixels_and_depths():
    k = Intrinsics.from_fov(8, 6, 50.0)
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.5, 2.0, k.shape).astype(np.float32)
    depth[1, 2] = 0.0  # no hit
    points, pixels = depth_to_points(depth, k)
    assert points.dtype == np.float32 and len(points) == depth.size - 1
    assert 1 * 8 + 2 not in pixels
    uv = project(points, k)
    np.testing.assert_allclose(uv[:, 0], pixels % 8, atol=1e-4)
    np.testing.assert_allclose(uv[:, 1], pixels // 8, atol=1e-4)
    np.testing.assert_array_equal(points[:, 2], depth.reshape(-1)[pixels])


def test_depth_to_points_refuses_an_image_of_another_size():
    with pytest.raises(ValueError, match=r"depth must have shape \(480, 640\)"):
        depth_to_points(np.zeros((48, 64)), REALSENSE_D435)
