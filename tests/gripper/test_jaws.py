"""Closing the jaws on meshes: collision flags, first touch, patches, and their statics."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from meshgrasp.evaluate.poses import GRASPNET_FRICTIONS, evaluate_poses
from meshgrasp.gripper.jaws import PAD_COMPLIANCE, PATCH_TOLERANCE, as_poses, close_jaws, pad_grid
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.sampling.antipodal import sample_antipodal_grasps

GRIPPER = ParallelJawGripper()
GRID = pad_grid(GRIPPER)
TIP = GRID.tip  # z of the fingertips in the gripper frame
BASE = float(GRID.uv[:, 1].min())  # z of the finger base (the palm's top face)
PAD_HALF_WIDTH = float(GRID.uv[:, 0].max())
BOX = np.array([0.05, 0.06, 0.06])  # x (closed across), y, z: metres


def translation(x: float, y: float, z: float) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def rotation_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    r = np.eye(4)
    r[1:3, 1:3] = [[c, -s], [s, c]]
    return r


@pytest.fixture(scope="module")
def box():
    return load_object(trimesh.creation.box(extents=BOX))


@pytest.fixture(scope="module")
def plate():
    return load_object(trimesh.creation.box(extents=[0.002, 0.06, 0.06]))


def box_pose(dy: float, dz: float) -> np.ndarray:
    """Gripper pose whose pad centre line (y = 0, z = mid-pad) sits at (dy, dz) on the
    box's -x/+x faces, with the palm clear of the box (finger base below its bottom)."""
    mid = (TIP + BASE) / 2
    return translation(0.0, dy, dz - mid)


# z of the pad's middle (in the box frame) for which the palm stays below the box bottom
DZ_MAX = -BOX[2] / 2 + (TIP - BASE) / 2 - 1e-4


def wedge(tan_half_angle: float, apex_z: float, height: float = 0.03,
          depth: float = 0.04) -> trimesh.Trimesh:
    """A triangular prism: apex edge along y at (x = 0, z = apex_z), widening towards +z
    with faces at half-angle atan(tan_half_angle) from the z axis."""
    half = height * tan_half_angle
    verts = []
    for y in (-depth / 2, depth / 2):
        verts += [[0.0, y, apex_z], [-half, y, apex_z + height], [half, y, apex_z + height]]
    faces = [[0, 2, 1], [3, 4, 5], [0, 1, 4], [0, 4, 3], [0, 3, 5], [0, 5, 2], [1, 2, 5],
             [1, 5, 4]]
    mesh = trimesh.Trimesh(np.array(verts), np.array(faces), process=True)
    mesh.fix_normals()
    return mesh


# ------------------------------------------------------------------------ must show
@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(dy=st.floats(-BOX[1] / 2, BOX[1] / 2), dz=st.floats(-BOX[2] / 2, DZ_MAX))
def test_pads_closing_flat_on_a_box_face_are_closure_at_any_offset(box, dy, dz):
    result = evaluate_poses(box, GRIPPER, box_pose(dy, dz))
    assert not result.collides[0] and result.contact[0]
    assert result.widths[0] == pytest.approx(BOX[0], abs=1e-9)
    assert result.force_closure[0] and result.epsilon[0] > 0
    # flat parallel faces need no friction beyond the grid's smallest coefficient
    assert result.min_friction[0] == GRASPNET_FRICTIONS[0]
    # the patch is the face's whole overlap with the pad, on both fingers
    assert (result.jaws.patch_sizes[0] >= 1).all()
    np.testing.assert_array_equal(result.jaws.patch[0, 0], result.jaws.patch[0, 1])


def test_box_face_patch_is_the_pad_overlap_with_its_four_corners(box):
    result = close_jaws(box, GRIPPER, box_pose(0.0, -0.02))
    inside = (GRID.uv[:, 1] + (-0.02 - (TIP + BASE) / 2)) >= -BOX[2] / 2
    np.testing.assert_array_equal(result.patch[0, 0], inside)
    assert (result.patch_corners[0] == 4).all()
    corners_y = np.sort(result.patch_points[0, 0, :, 1])
    np.testing.assert_allclose(corners_y, [-PAD_HALF_WIDTH] * 2 + [PAD_HALF_WIDTH] * 2)
    # a pad interior point and a flat face: the contact normal is the closing direction
    np.testing.assert_allclose(result.patch_normals[0, 0], [[1.0, 0, 0]] * 4, atol=1e-12)
    np.testing.assert_allclose(result.patch_normals[0, 1], [[-1.0, 0, 0]] * 4, atol=1e-12)


@pytest.mark.parametrize("roll_degrees", [-25.0, 10.0, 30.0])
def test_rolled_pads_on_a_box_face_are_closure(box, roll_degrees):
    # rolled about the closing axis the palm rises on one side: back off until it clears
    for dz in np.arange(DZ_MAX, -BOX[2] / 2 - (TIP - BASE) / 2, -0.002):
        mid = (TIP + BASE) / 2  # roll about the pad's centre line
        pose = (box_pose(0.0, dz) @ translation(0, 0, mid)
                @ rotation_x(math.radians(roll_degrees)) @ translation(0, 0, -mid))
        result = evaluate_poses(box, GRIPPER, pose)
        if not result.collides[0]:
            break
    assert result.contact[0] and not result.collides[0]
    assert (result.jaws.patch_corners[0] >= 3).all()
    assert result.force_closure[0] and result.min_friction[0] == GRASPNET_FRICTIONS[0]


def test_thin_plate_squeezed_flat_is_closure(plate):
    result = evaluate_poses(plate, GRIPPER, box_pose(0.005, -0.01))
    assert not result.collides[0] and result.contact[0]
    assert result.widths[0] == pytest.approx(0.002, abs=1e-9)
    assert result.force_closure[0] and result.epsilon[0] > 0
    assert result.min_friction[0] == GRASPNET_FRICTIONS[0]
    assert (result.jaws.patch_corners[0] == 4).all()


def test_a_pose_whose_open_gripper_collides_is_flagged_not_scored(box):
    # the box reaches down into the palm
    poses = np.stack([box_pose(0.0, -0.01), translation(0.0, 0.0, 0.0)])
    result = evaluate_poses(box, GRIPPER, poses)
    np.testing.assert_array_equal(result.collides, [False, True])
    assert not result.contact[1] and not result.force_closure[1]
    assert np.isnan(result.epsilon[1]) and np.isnan(result.min_friction[1])
    assert np.isnan(result.widths[1]) and result.jaws.patch_sizes[1].sum() == 0
    assert result.force_closure[0]


def test_without_the_collision_check_the_jaws_close_from_a_colliding_pose(box):
    # the palm's top face 4 cm inside the box, the pads across the box's upper 4 cm
    deep, clear = translation(0.0, 0.0, BOX[2] / 2 - BASE - 0.04), box_pose(0.0, -0.01)
    poses = np.stack([clear, deep])
    checked = close_jaws(box, GRIPPER, poses)
    unchecked = close_jaws(box, GRIPPER, poses, check_collision=False)
    np.testing.assert_array_equal(checked.collides, [False, True])
    assert not unchecked.collides.any()
    np.testing.assert_array_equal(unchecked.contact, [True, True])
    assert unchecked.widths[1] == pytest.approx(BOX[0])
    for name in ("widths", "travel", "first_touch", "first_normals", "patch_points"):
        np.testing.assert_array_equal(getattr(unchecked, name)[0], getattr(checked, name)[0])


def test_a_pose_that_closes_on_nothing_reports_no_contact(box):
    poses = np.stack([translation(0.0, 0.0, -1.0),  # the object is 1 m ahead
                      box_pose(BOX[1] / 2 + PAD_HALF_WIDTH + 0.005, -0.02)])  # beside it
    result = evaluate_poses(box, GRIPPER, poses)
    assert not result.collides.any() and not result.contact.any()
    assert not result.force_closure.any()
    assert np.isnan(result.min_friction).all() and np.isnan(result.epsilon).all()
    assert np.isnan(result.contacts).all() and (result.jaws.patch_sizes == 0).all()
    assert result.success_rates() == dict.fromkeys(GRASPNET_FRICTIONS, 0.0)


@pytest.mark.parametrize("tolerance", [PATCH_TOLERANCE, PAD_COMPLIANCE])
@pytest.mark.parametrize("tan_half", [0.3, 0.5, 0.7, 0.9, 1.1, 1.3])
def test_min_friction_of_a_wedge_is_its_half_angle_tangent_to_the_grid(tan_half, tolerance):
    # apex 15 mm below the fingertips: the fingertips touch the inclined faces first
    obj = load_object(wedge(tan_half, apex_z=TIP - 0.015))
    result = evaluate_poses(obj, GRIPPER, np.eye(4), patch_tolerance=tolerance)
    assert result.contact[0] and not result.collides[0]
    if tolerance == PATCH_TOLERANCE:  # the settled patch reaches rows above the fingertip
        assert (result.jaws.patch_sizes[0] > GRID.shape[0]).all()
    assert result.widths[0] == pytest.approx(2 * 0.015 * tan_half, abs=1e-9)
    above = [mu for mu in GRASPNET_FRICTIONS if mu > tan_half]
    assert result.min_friction[0] == (above[0] if above else math.inf)
    # the contact is the fingertip's edge on the face: the facet's normal, atan(tan_half)
    # from the closing axis
    n = result.jaws.patch_normals[0, 0, 0]
    assert math.degrees(math.acos(n[0])) == pytest.approx(math.degrees(math.atan(tan_half)))


def test_settled_patch_points_press_the_facet_they_reach():
    # a wedge: rows above the fingertip are reached only by settling; they lie on the
    # inclined face, so their normal is the face's, not the pad's
    obj = load_object(wedge(0.3, apex_z=TIP - 0.015))
    result = close_jaws(obj, GRIPPER, np.eye(4))
    tilt = np.degrees(np.arccos(np.abs(result.patch_normals[0, :, :, 0])))
    np.testing.assert_allclose(tilt, math.degrees(math.atan(0.3)), atol=1e-9)
    # the optimistic bound (the object turned flush on the pads) takes the pad's normal
    # there, and the wedge needs no friction beyond the grid's smallest coefficient
    flush = evaluate_poses(obj, GRIPPER, np.eye(4), settled_normals="pad", epsilon=False)
    assert flush.min_friction[0] == GRASPNET_FRICTIONS[0]
    assert evaluate_poses(obj, GRIPPER, np.eye(4), epsilon=False).min_friction[0] == 0.4


@pytest.mark.parametrize("axis", [(0.0, 0.0, 1.0), (0.0, 1.0, 1.0)])
def test_a_face_tilted_against_the_pads_is_closure_once_they_settle(axis):
    # a box turned 10 degrees against the pads (about the approach axis: across the
    # 21 mm pad width, 3.6 mm; about an oblique axis: pad corners first): the strict
    # first-touch patch needs more friction than 0.5, the settled default does not
    obj = load_object(trimesh.creation.box(extents=[0.05, 0.06, 0.03]))
    turn = trimesh.transformations.rotation_matrix(math.radians(10.0), axis)
    pose = np.linalg.inv(turn) @ translation(0.0, 0.0, -(TIP + BASE) / 2)
    settled = evaluate_poses(obj, GRIPPER, pose, epsilon=False)
    strict = evaluate_poses(obj, GRIPPER, pose, epsilon=False, patch_tolerance=PAD_COMPLIANCE)
    assert settled.contact[0] and not settled.collides[0]
    assert settled.force_closure[0] and not strict.force_closure[0]
    assert settled.min_friction[0] < strict.min_friction[0]


# ------------------------------------------------------------------------ consistency
@pytest.mark.slow
@pytest.mark.parametrize("name", ["box", "cylinder", "mug", "t_shape"])
def test_sampler_grasps_get_the_sampler_labels_on_its_own_closing_line(name):
    obj = load_object(f"assets/{name}.obj")
    grasps = sample_antipodal_grasps(obj, GRIPPER, 60, rng=3)
    result = evaluate_poses(obj, GRIPPER, grasps.poses, pad="point")
    assert not result.collides.any() and result.contact.all()
    # the closing line through the grasp centre finds the sampler's own contacts ...
    np.testing.assert_allclose(result.contacts, grasps.contacts, atol=1e-7)
    np.testing.assert_allclose(result.widths, grasps.widths, atol=1e-7)
    # ... and the same two soft fingers: the same verdicts and epsilons
    np.testing.assert_array_equal(result.force_closure, grasps.force_closure)
    np.testing.assert_allclose(result.epsilon, grasps.epsilon, rtol=1e-6, atol=1e-12)


@pytest.mark.slow
def test_sampler_grasps_on_a_sphere_agree_with_whole_pads():
    # pads are tangent to a sphere: the whole-pad patches are the sampler's contacts' line
    obj = load_object(trimesh.creation.icosphere(subdivisions=4, radius=0.03))
    grasps = sample_antipodal_grasps(obj, GRIPPER, 60, rng=1)
    result = evaluate_poses(obj, GRIPPER, grasps.poses)
    np.testing.assert_array_equal(result.force_closure, grasps.force_closure)


# ------------------------------------------------------------------------ invariants
@pytest.mark.slow
def test_batched_equals_one_by_one(mug):
    grasps = sample_antipodal_grasps(mug, GRIPPER, 24, rng=5)
    poses = np.concatenate([grasps.poses, [translation(0, 0, 0), translation(0, 0, -1)]])
    batch = evaluate_poses(mug, GRIPPER, poses)
    assert batch.force_closure.any() and not batch.force_closure.all()
    for i, pose in enumerate(poses):
        one = evaluate_poses(mug, GRIPPER, pose)
        for name in ("collides", "contact", "force_closure"):
            assert getattr(one, name)[0] == getattr(batch, name)[i]
        np.testing.assert_array_equal(one.min_friction, batch.min_friction[i:i + 1])
        np.testing.assert_allclose(one.epsilon, batch.epsilon[i:i + 1], rtol=1e-9)
        np.testing.assert_array_equal(one.jaws.patch[0], batch.jaws.patch[i])


@pytest.mark.slow
def test_min_friction_is_where_closure_starts(mug):
    grasps = sample_antipodal_grasps(mug, GRIPPER, 40, rng=2)
    result = evaluate_poses(mug, GRIPPER, grasps.poses, epsilon=False)
    for mu in GRASPNET_FRICTIONS:
        at = evaluate_poses(mug, GRIPPER, grasps.poses, friction=mu, epsilon=False)
        np.testing.assert_array_equal(at.force_closure, result.min_friction <= mu)


def test_patch_tolerance_zero_keeps_only_the_first_touch_ties(box):
    result = close_jaws(box, GRIPPER, box_pose(0.0, -0.02), patch_tolerance=0.0)
    # a flat face: every overlapping pad point touches at once
    assert (result.patch_sizes[0] > 1).all()
    wide = close_jaws(box, GRIPPER, box_pose(0.0, -0.02), patch_tolerance=PAD_COMPLIANCE)
    np.testing.assert_array_equal(result.patch, wide.patch)


def test_empty_batch():
    obj = load_object(trimesh.creation.box(extents=BOX))
    result = evaluate_poses(obj, GRIPPER, np.zeros((0, 4, 4)))
    assert len(result) == 0 and result.success_rates() == dict.fromkeys(GRASPNET_FRICTIONS,
                                                                         0.0)


@pytest.mark.parametrize("poses, message", [
    (np.zeros((2, 3, 3)), "poses must have shape"),
    (np.full((4, 4), np.nan), "poses must be finite"),
    (np.diag([1.0, 1.0, -1.0, 1.0]), "rigid transforms"),
    (np.diag([2.0, 1.0, 1.0, 1.0]), "rigid transforms"),
])
def test_bad_poses_are_named(box, poses, message):
    with pytest.raises(ValueError, match=message):
        evaluate_poses(box, GRIPPER, poses)


@pytest.mark.parametrize("kwargs, message", [
    ({"friction": 0.0}, "friction must be"), ({"torsion": -1.0}, "torsion must be"),
    ({"num_edges": 2}, "num_edges must be"), ({"friction_grid": []}, "friction_grid"),
    ({"pad": "palm"}, "pad must be"), ({"pad_spacing": 0.0}, "pad_spacing"),
    ({"patch_tolerance": -1e-3}, "patch_tolerance"),
    ({"settled_normals": "mesh"}, "settled_normals must be"),
])
def test_bad_parameters_are_named(box, kwargs, message):
    with pytest.raises(ValueError, match=message):
        evaluate_poses(box, GRIPPER, np.eye(4), **kwargs)


def test_as_poses_takes_one_pose():
    assert as_poses(np.eye(4)).shape == (1, 4, 4)


@pytest.mark.slow
def test_chunked_evaluation_equals_one_batch(mug, monkeypatch):
    from meshgrasp.evaluate import poses as poseeval

    grasps = sample_antipodal_grasps(mug, GRIPPER, 20, negatives=0.4, rng=6)
    whole = evaluate_poses(mug, GRIPPER, grasps.poses)
    monkeypatch.setattr(poseeval, "_CHUNK", 7)
    chunked = evaluate_poses(mug, GRIPPER, grasps.poses)
    for name in ("collides", "contact", "force_closure", "min_friction", "widths",
                 "epsilon", "contacts"):
        np.testing.assert_array_equal(getattr(chunked, name), getattr(whole, name))
    np.testing.assert_array_equal(chunked.jaws.patch, whole.jaws.patch)
    assert chunked.jaws.grid is not None and len(chunked) == len(whole) == 20


def test_a_gripper_from_meshes_closes_with_its_fingers_bounding_boxes(box):
    extents, transforms = GRIPPER.boxes()
    finger = trimesh.creation.box(extents=extents[1])
    finger.apply_translation([extents[1][0] / 2, 0.0, transforms[1, 2, 3]])
    meshed = ParallelJawGripper.from_mesh(finger, max_width=GRIPPER.max_width,
                                          tcp_offset=GRIPPER.tcp_offset)
    np.testing.assert_allclose(pad_grid(meshed).points, GRID.points, atol=1e-12)
    result = evaluate_poses(box, meshed, box_pose(0.0, -0.01))
    assert result.force_closure[0]


def _moved(obj, grasps, move):
    mesh = obj.mesh.copy()
    mesh.apply_transform(move)
    return evaluate_poses(load_object(mesh), GRIPPER, move @ grasps.poses)


@pytest.mark.slow
def test_verdicts_do_not_depend_on_where_the_object_is(mug):
    grasps = sample_antipodal_grasps(mug, GRIPPER, 30, negatives=0.3, rng=8)
    here = evaluate_poses(mug, GRIPPER, grasps.poses)
    assert here.force_closure.any() and not here.force_closure.all()
    # moved: the same contacts and the same cone edges, so the same everything
    there = _moved(mug, grasps, translation(0.3, -0.2, 0.1))
    np.testing.assert_array_equal(there.collides, here.collides)
    np.testing.assert_array_equal(there.jaws.patch, here.jaws.patch)
    np.testing.assert_array_equal(there.force_closure, here.force_closure)
    np.testing.assert_array_equal(there.min_friction, here.min_friction)
    np.testing.assert_allclose(there.epsilon, here.epsilon, rtol=1e-6, atol=1e-9)
    # turned: the same jaw geometry; the linearized cones' edges turn with their tangent
    # basis (a function of the normal, not of the frame), so the minimum friction may move
    # by the linearization's few per cent: at most one grid step
    rng = np.random.default_rng(0)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    turn = np.eye(4)
    turn[:3, :3] = q * np.sign(np.linalg.det(q))
    there = _moved(mug, grasps, turn)
    np.testing.assert_array_equal(there.collides, here.collides)
    np.testing.assert_array_equal(there.jaws.patch_sizes, here.jaws.patch_sizes)
    np.testing.assert_allclose(there.widths, here.widths, atol=1e-9)
    grid = np.array([*GRASPNET_FRICTIONS, np.inf])
    step = np.abs(np.searchsorted(grid, there.min_friction)
                  - np.searchsorted(grid, here.min_friction))
    assert step.max() <= 1


def test_a_fingertip_inside_the_object_touches_at_zero_width_whatever_the_round_off(box):
    # the +x fingertip starts inside the box, the -x one outside: both rays stop on the
    # box's -x face, at width 0 = min_width in exact arithmetic, and round-off decided
    # the contact (robust_quality's "score" samples on the cylinder asset: 1 in 10)
    rng = np.random.default_rng(0)
    half = GRIPPER.max_width / 2
    poses = []
    for x, angle in zip(rng.uniform(-half - BOX[0] / 2 + 0.003, -half + BOX[0] / 2 - 0.003, 64),
                        rng.uniform(-0.05, 0.05, 64), strict=True):
        turn = np.eye(4)
        turn[:2, :2] = [[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]]
        poses.append(turn @ translation(x, 0.0, -GRIPPER.tcp_offset))
    jaws = close_jaws(box, GRIPPER, np.stack(poses), pad="point", check_collision=False)
    assert jaws.contact.all()
    np.testing.assert_allclose(jaws.widths, 0.0, atol=1e-12)
    assert (jaws.widths >= GRIPPER.min_width).all()
