"""The patch outline argument: the extreme points stand for the whole patch exactly when
the patch is flat with one shared normal and every patch point lies in their hull.

For a fixed contact normal the cone edges ``d_j`` are fixed and the wrench column
``[d_j ; (p - c) x d_j / rho]`` is affine in the contact point ``p``: a patch point that is a
convex combination of the extremes has columns that are the same convex combinations of
theirs, so the hull of every pad point's columns is the hull of the extremes' columns, and
epsilon is the same. With normals that differ across the patch (a curved patch, facet
normals at settled points) or points outside the extremes' hull, it is not; those are
measured in ``benchmarks/throughput.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

from meshgrasp.evaluate.poses import evaluate_poses, patch_wrenches
from meshgrasp.frames import base_poses
from meshgrasp.gripper.jaws import pad_grid
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.mesh.surface import first_hits
from meshgrasp.statics.quality import closure_and_epsilon, epsilon_quality, volume_quality
from meshgrasp.statics.wrench import wrench_matrix

GRIPPER = ParallelJawGripper()
MU = 0.5


@pytest.fixture(scope="module")
def box():
    return load_object(trimesh.creation.box(extents=(0.05, 0.06, 0.07)))


def aligned_poses(n: int, seed: int) -> np.ndarray:
    """Jaws closing along the box's x with the pads' edges along its y and z (a quarter
    turn about x at random), the grasp centre off the box centre by up to 2 cm in y and
    z: each patch is a rectangle of the pad grid clipped by the face's edges."""
    rng = np.random.default_rng(seed)
    tcp = np.tile(np.eye(4), (n, 1, 1))
    turns = rng.integers(0, 4, n) * (np.pi / 2)
    c, s = np.cos(turns), np.sin(turns)
    tcp[:, 1, 1], tcp[:, 1, 2], tcp[:, 2, 1], tcp[:, 2, 2] = c, -s, s, c
    tcp[:, 1:3, 3] = rng.uniform(-0.02, 0.02, size=(n, 2))
    return base_poses(tcp, GRIPPER.tcp_offset)


def patch_points(obj, pose: np.ndarray, patch: np.ndarray, pad="finger"):
    """Per finger: every patch point's hit, its facet's outward normal and the pad's
    inward contact normal (the closing direction): the pad rays of
    :func:`meshgrasp.gripper.jaws.close_jaws`, cast again with the public ray engine."""
    grid = pad_grid(GRIPPER, pad=pad)
    out = []
    for finger in (0, 1):
        origins = grid.points[finger][patch[finger]] @ pose[:3, :3].T + pose[:3, 3]
        direction = pose[:3, :3] @ grid.directions[finger]
        tri, ray, t, normal = first_hits(obj.mesh, origins,
                                         np.tile(direction, (len(origins), 1)))
        assert np.array_equal(np.sort(ray), np.arange(len(origins)))  # every ray hits
        order = np.argsort(ray)
        out.append((origins + t[order, None] * direction, normal[order], direction))
    return out


def in_hull(points: np.ndarray, corners: np.ndarray, tol: float = 1e-9) -> bool:
    """Every point within ``tol`` metres of conv(``corners``): a point, a segment or a
    polygon, in the corners' own affine span."""
    centre = corners.mean(axis=0)
    _, sv, vt = np.linalg.svd(corners - centre)
    basis = vt[:int((sv > tol).sum())]
    rel, crel = points - centre, corners - centre
    if np.abs(rel - (rel @ basis.T) @ basis).max() > tol:
        return False  # off the corners' point, line or plane
    p2, c2 = rel @ basis.T, crel @ basis.T
    if len(basis) <= 1:
        return bool(p2.size == 0 or (p2.min() >= c2.min() - tol
                                     and p2.max() <= c2.max() + tol))
    eq = ConvexHull(c2).equations
    return bool((p2 @ eq[:, :-1].T + eq[:, -1]).max() <= tol)


def check_outline(obj, poses: np.ndarray, hulls: int, pad="finger") -> int:
    """Check the outline conditions on every closure pose, and epsilon against every pad
    point's hull on the first ``hulls`` of them; returns the poses checked."""
    res = evaluate_poses(obj, GRIPPER, poses, friction=MU, epsilon=hulls > 0, pad=pad)
    closure = np.flatnonzero(res.force_closure)
    assert len(closure) > 0.5 * len(poses)
    for k, i in enumerate(closure):
        fingers = patch_points(obj, poses[i], res.jaws.patch[i], pad)
        assert (res.jaws.patch_corners[i] >= 2).all()  # lines or areas: hard contacts
        columns = []
        for f, (points, facet, inward) in enumerate(fingers):
            # one shared normal: the pad's, which is the flat face's (facing the finger)
            np.testing.assert_allclose(facet, np.tile(-inward, (len(facet), 1)),
                                       atol=1e-12)
            np.testing.assert_allclose(res.jaws.patch_normals[i, f],
                                       np.tile(inward, (4, 1)), atol=1e-12)
            assert in_hull(points, np.unique(res.jaws.patch_points[i, f], axis=0))
            columns.append(wrench_matrix(points, np.tile(inward, (len(points), 1)),
                                         friction=MU, num_edges=8,
                                         center=obj.center_of_mass,
                                         characteristic_length=obj.characteristic_length))
        if k < hulls:
            every = float(epsilon_quality(np.unique(np.concatenate(columns, axis=1),
                                                    axis=1)))
            assert res.epsilon[i] == pytest.approx(every, rel=1e-9)
    return len(closure)


def test_flat_patches_meet_the_outline_conditions(box):
    # one shared normal per finger and every patch point in the extremes' hull: the
    # hypotheses of the outline argument (epsilon itself: the slow tests below)
    assert check_outline(box, aligned_poses(40, seed=0), hulls=0) >= 20


@pytest.mark.slow
def test_flat_patches_extremes_give_the_epsilon_of_every_pad_point(box):
    # a 6 x 12 mm pad (3 x 5 points): a small hull of every pad point's columns
    assert check_outline(box, aligned_poses(8, seed=3), hulls=8, pad=(0.006, 0.012)) >= 4


@pytest.mark.slow
def test_flat_patches_extremes_stand_for_the_patch_on_10000_poses(box):
    # the outline conditions on every closure pose; epsilon itself against every pad
    # point's hull (about a second each) on 5 of them
    assert check_outline(box, aligned_poses(10_000, seed=1), hulls=0) > 5_000
    assert check_outline(box, aligned_poses(8, seed=2), hulls=5) >= 5


@pytest.mark.slow
@pytest.mark.parametrize(("poses", "edges"), [(10_000, 4), (300, 8)])
def test_flat_patch_epsilon_is_the_full_hulls_on_10000_poses(box, poses, edges):
    # evaluate_poses reads epsilon from hulls of growing column subsets, certified
    # (statics.quality, method="subsets"); on these flat patches the extremes' columns have
    # every pad point's hull (the outline conditions, above), so epsilon is the whole
    # patch's exactly when it is the full hull's of the extremes' columns: every closure
    # pose of 10,000 at 4 cone edges (32 columns a pose, past the subsets' 24: the same
    # certificate; the full hulls of 8 edges, 64 columns, cost 30 ms a pose, so 8 edges
    # are checked on 300)
    res = evaluate_poses(box, GRIPPER, aligned_poses(poses, seed=1), friction=MU,
                         num_edges=edges)
    held = np.flatnonzero(res.force_closure)
    assert len(held) > poses // 2 and (res.jaws.patch_corners[held] >= 2).all()
    W = patch_wrenches(res.jaws.patch_points[held], res.jaws.patch_normals[held],
                       res.jaws.patch_corners[held], friction=MU, torsion=0.0,
                       num_edges=edges, center=box.center_of_mass,
                       characteristic_length=box.characteristic_length)
    assert W.shape[2] == 8 * edges > 4 * 6  # the subsets' path, not one hull at once
    closure, every = closure_and_epsilon(W, method="hull")
    assert closure.all()
    np.testing.assert_allclose(res.epsilon[held], every, rtol=1e-9)


@pytest.mark.slow
def test_a_turned_flat_face_is_not_summarised_exactly_and_errs_low(box):
    # the pads turned 30 degrees about the closing axis, the grasp 2.5 cm out towards the
    # approach: the patch, a pad clipped by the turned face's edge, has corners the
    # diagonal extremes miss; their columns' hull is smaller than every pad point's, and
    # epsilon from the extremes at most that of every pad point (a conservative summary;
    # here the nearest facet is one both hulls share, so the two are equal)
    tcp = np.eye(4)
    a = np.radians(30.0)
    tcp[1:3, 1:3] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    tcp[:3, 3] = -0.025 * tcp[:3, 2]
    pose = base_poses(tcp[None], GRIPPER.tcp_offset)
    pad = (0.018, 0.03)
    res = evaluate_poses(box, GRIPPER, pose, friction=MU, pad=pad)
    assert res.force_closure[0]
    fingers = patch_points(box, pose[0], res.jaws.patch[0], pad)
    assert not any(in_hull(p, np.unique(res.jaws.patch_points[0, f], axis=0))
                   for f, (p, _, _) in enumerate(fingers))
    columns = np.concatenate([wrench_matrix(p, np.tile(n, (len(p), 1)), friction=MU,
                                            num_edges=8, center=box.center_of_mass,
                                            characteristic_length=box.characteristic_length)
                              for p, _, n in fingers], axis=1)
    columns = np.unique(columns, axis=1)
    assert res.epsilon[0] <= float(epsilon_quality(columns)) * (1 + 1e-12)
    extremes = patch_wrenches(res.jaws.patch_points, res.jaws.patch_normals,
                              res.jaws.patch_corners, friction=MU, torsion=0.0, num_edges=8,
                              center=box.center_of_mass,
                              characteristic_length=box.characteristic_length)[0]
    assert volume_quality(extremes) < volume_quality(columns) * (1 - 1e-6)
