"""The sampler makes only the poses it checks, and reads face normals from one
computation per mesh: the same floats as making every pose, and every normal, per call."""

from __future__ import annotations

import math

import numpy as np
import pytest

from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh import surface
from meshgrasp.sampling import antipodal

GRIPPER = ParallelJawGripper()


def _pairs(obj, seed):
    gen = np.random.default_rng(seed)
    p1, n1, _ = surface.sample_surface(obj.mesh, 300, gen)
    dirs = surface.cone_directions(n1, math.atan(0.5), 4, gen)
    roll = gen.random(300) * (2.0 * math.pi)
    offset = 1e-5 * float(obj.characteristic_length)
    hits = surface.cast_exit_rays(obj.mesh, np.repeat(p1 + offset * n1, 4, axis=0),
                                  dirs.reshape(-1, 3), 2.0 * offset)
    return antipodal._antipodal_pairs(p1, n1, roll, hits, GRIPPER, 0.5, 4)


@pytest.mark.parametrize("name", ["mug", "torus"])
def test_pose_maker_fills_the_poses_of_making_them_all(bundled_objects, name):
    pairs = _pairs(bundled_objects[name], 1)
    every = antipodal._approach_poses(pairs, 8, GRIPPER.tcp_offset)
    assert len(every) > 200
    poses = np.full_like(every, np.nan)
    make = antipodal._pose_maker(pairs, 8, GRIPPER.tcp_offset, poses)
    # blocks that start and end inside a pair's approaches, one pose, the rest
    for start, stop in [(0, 13), (13, 14), (14, 14), (14, 101), (101, len(every))]:
        make(start, stop)
        assert poses[start:stop].tobytes() == every[start:stop].tobytes()
        assert np.isnan(poses[stop:]).all()


def test_collision_free_with_made_poses_is_collision_free_of_every_pose(bundled_objects):
    obj = bundled_objects["mug"]
    pairs = _pairs(obj, 2)
    every = antipodal._approach_poses(pairs, 8, GRIPPER.tcp_offset)
    poses = np.full_like(every, np.nan)
    make = antipodal._pose_maker(pairs, 8, GRIPPER.tcp_offset, poses)
    body = GRIPPER.body()
    free, checked = antipodal._collision_free(obj.collision, body, poses, 10, make)
    truth = ~obj.collision.in_collision(body, every)
    assert checked == np.flatnonzero(truth)[9] + 1  # the 10th free pose ends the check
    assert free[:checked].tolist() == truth[:checked].tolist()
    assert not free[checked:].any()
    assert poses[:checked].tobytes() == every[:checked].tobytes()


@pytest.mark.parametrize("name", ["mug", "l_bracket"])
def test_face_normals_from_the_mesh_cache_are_the_normals_of_each_call(
        bundled_objects, name):
    mesh = bundled_objects[name].mesh.copy()
    faces = np.random.default_rng(0).integers(0, len(mesh.faces), 4 * len(mesh.faces))
    direct = surface._face_normals(mesh, faces)
    assert surface._normals_of(mesh, faces).tobytes() == direct.tobytes()  # makes the cache
    assert id(mesh) in surface._NORMALS
    few = faces[:3]
    assert surface._normals_of(mesh, few).tobytes() == direct[:3].tobytes()  # from it


def test_face_normals_cache_follows_the_mesh_content(bundled_objects):
    mesh = bundled_objects["mug"].mesh.copy()
    faces = np.arange(len(mesh.faces))
    before = surface._normals_of(mesh, faces)
    mesh.vertices = mesh.vertices * np.array([1.0, 2.0, 3.0])  # the normals turn
    after = surface._normals_of(mesh, faces)
    assert after.tobytes() == surface._face_normals(mesh, faces).tobytes()
    assert not np.array_equal(before, after)
