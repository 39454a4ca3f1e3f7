"""The sampler's collision stage checks poses in order only until it has the free poses it
needs: the grasps are those of checking every pose, byte for byte."""

from __future__ import annotations

import numpy as np
import pytest

from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.sampling import antipodal
from meshgrasp.sampling.antipodal import sample_antipodal_grasps

GRIPPER = ParallelJawGripper()
FIELDS = ("poses", "widths", "contacts", "normals", "force_closure", "epsilon", "tcp_offsets")


def _sample(obj, count, seed, check_all, monkeypatch, **kwargs):
    monkeypatch.setattr(antipodal, "_CHECK_ALL", check_all)
    return sample_antipodal_grasps(obj, GRIPPER, count, rng=seed, return_stats=True,
                                   **kwargs)


@pytest.mark.parametrize(("name", "count", "seed"), [
    ("mug", 20, 0), ("box", 25, 1), ("torus", 30, 2), ("l_bracket", 7, 3)])
def test_lazy_collision_keeps_the_grasps_of_checking_every_pose(
        bundled_objects, monkeypatch, name, count, seed):
    obj = bundled_objects[name]
    lazy, lazy_stats = _sample(obj, count, seed, False, monkeypatch, batch_size=256)
    full, full_stats = _sample(obj, count, seed, True, monkeypatch, batch_size=256)
    assert len(lazy) == len(full) == count
    for field in FIELDS:
        assert getattr(lazy, field).tobytes() == getattr(full, field).tobytes(), field
    assert full_stats.collision_checked == full_stats.candidates
    # the lazy run checked fewer poses, and found at least the free poses it kept
    assert lazy_stats.collision_checked < full_stats.collision_checked
    assert lazy_stats.returned <= lazy_stats.collision_free <= lazy_stats.collision_checked
    assert lazy_stats.candidates == full_stats.candidates


def test_lazy_collision_checks_every_pose_of_a_round_that_lacks_free_poses(
        bundled_objects, monkeypatch):
    # more grasps than the first rounds hold: those rounds check every pose
    obj = bundled_objects["mug"]
    lazy, stats = _sample(obj, 20, 4, False, monkeypatch, batch_size=32)
    full, _ = _sample(obj, 20, 4, True, monkeypatch, batch_size=32)
    assert stats.rounds > 1
    for field in FIELDS:
        np.testing.assert_array_equal(getattr(lazy, field), getattr(full, field))


def test_collision_free_stops_at_the_block_that_completes_the_need(bundled_objects):
    obj = bundled_objects["box"]
    body = GRIPPER.body()
    rng = np.random.default_rng(5)
    poses = np.tile(np.eye(4), (300, 1, 1))
    poses[:, :3, 3] = rng.uniform(-0.3, 0.3, size=(300, 3))  # many far away: free
    truth = ~obj.collision.in_collision(body, poses)
    free, checked = antipodal._collision_free(obj.collision, body, poses, 5)
    assert checked < len(poses)
    np.testing.assert_array_equal(free[:checked], truth[:checked])
    assert not free[checked:].any()
    assert free.sum() >= 5
    # the first five free poses are the true first five
    np.testing.assert_array_equal(np.flatnonzero(free)[:5], np.flatnonzero(truth)[:5])
