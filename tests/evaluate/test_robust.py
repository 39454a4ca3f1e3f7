"""robust_quality: a centred box grasp is robust, an edge grasp fragile, seeds reproduce."""

import numpy as np
import pytest
import trimesh

from meshgrasp.evaluate.robust import DEXNET_NOISE, PoseNoise, perturbed_poses, robust_quality
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object

# long fingers and a wide opening: the default noise (10 mm object translation) keeps the
# palm and the pads clear of this box, so only the contacts themselves are at stake
GRIPPER = ParallelJawGripper(max_width=0.12, finger_length=0.15, contact_depth=0.075,
                             tcp_offset=0.2)
BOX = (0.04, 0.1, 0.1)


@pytest.fixture(scope="module")
def box():
    return load_object(trimesh.creation.box(extents=BOX))


def _pose_at(z, *, from_above=False):
    """Base pose whose grasp centre is at (0, 0, z), closing along x, approaching along +z
    (from below) or along -z (from above: turned half a turn about x)."""
    pose = np.eye(4)
    if from_above:
        pose[1:3, 1:3] = -np.eye(2)
    pose[:3, 3] = (0.0, 0.0, z) - pose[:3, 2] * GRIPPER.tcp_offset
    return pose[None]


def test_centred_box_grasp_is_near_one_and_falls_as_noise_grows(box):
    pose = _pose_at(0.0)
    exact = robust_quality(box, GRIPPER, pose, samples=40, noise=DEXNET_NOISE.scaled(0.0),
                           rng=0)
    assert exact.force_closure[0] == 1.0 and exact.epsilon_stderr[0] == pytest.approx(0.0)
    base = robust_quality(box, GRIPPER, pose, samples=100, rng=1)
    assert base.force_closure[0] >= 0.95
    assert 0 < base.epsilon_quantile[0] <= base.epsilon_mean[0] <= exact.epsilon_mean[0]
    prev = base.force_closure[0]
    for factor in (4.0, 8.0):
        got = robust_quality(box, GRIPPER, pose, samples=100, noise=DEXNET_NOISE.scaled(factor),
                             rng=1)
        assert got.force_closure[0] < prev - 2 * got.force_closure_stderr[0]
        prev = got.force_closure[0]


def test_a_grasp_on_the_box_edge_is_fragile(box):
    # the closing line 1 mm below the top edge: nominally force closure, but half of the
    # perturbed closings pass over the box and touch nothing (approached from above, so
    # the palm stays clear)
    edge = _pose_at(BOX[2] / 2 - 0.001, from_above=True)
    nominal = robust_quality(box, GRIPPER, edge, samples=10, noise=DEXNET_NOISE.scaled(0.0),
                             rng=0)
    assert nominal.force_closure[0] == 1.0
    got = robust_quality(box, GRIPPER, np.concatenate([edge, _pose_at(0.0)]), samples=60,
                         rng=2)
    assert got.force_closure[0] < 0.75
    assert got.contact_lost[0] > 0.25
    assert got.force_closure[1] > got.force_closure[0] + 0.2


def test_same_seed_same_values_and_another_seed_differs(box):
    poses = np.concatenate([_pose_at(0.0), _pose_at(0.045)])
    a = robust_quality(box, GRIPPER, poses, samples=20, rng=7)
    b = robust_quality(box, GRIPPER, poses, samples=20, rng=7)
    c = robust_quality(box, GRIPPER, poses, samples=20, rng=8)
    for name in ("force_closure", "epsilon_mean", "epsilon_quantile", "contact_lost"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.epsilon_mean, c.epsilon_mean)


def test_force_closure_only_matches_the_full_scoring(box):
    poses = np.concatenate([_pose_at(0.0), _pose_at(0.045)])
    full = robust_quality(box, GRIPPER, poses, samples=20, rng=3)
    fast = robust_quality(box, GRIPPER, poses, samples=20, rng=3, epsilon=False)
    np.testing.assert_array_equal(full.force_closure, fast.force_closure)
    assert np.all(np.isnan(fast.epsilon_mean))


def test_object_translation_moves_the_gripper_the_other_way():
    pose = _pose_at(0.0)
    only = PoseNoise(gripper_translation=0, gripper_rotation=0, object_translation=0.01,
                     object_rotation=0, friction=0)
    moved, mu, motion = perturbed_poses(pose, tcp_offset=GRIPPER.tcp_offset,
                                        center_of_mass=np.zeros(3), friction=0.5,
                                        samples=2000, noise=only, rng=0)
    np.testing.assert_allclose(moved[..., :3, :3], np.broadcast_to(np.eye(3), (1, 2000, 3, 3)))
    shift = moved[0, :, :3, 3] - pose[0, :3, 3]
    np.testing.assert_allclose(shift, -motion[0, :, :3, 3], atol=1e-15)
    assert shift.std(axis=0) == pytest.approx([0.01] * 3, rel=0.1)
    assert np.all(mu == 0.5)


def test_object_rotation_turns_about_the_centre_of_mass():
    only = PoseNoise(gripper_translation=0, gripper_rotation=0, object_translation=0,
                     object_rotation=0.3, friction=0)
    com = np.array([0.1, -0.2, 0.05])
    _, _, motion = perturbed_poses(_pose_at(0.0), tcp_offset=0.1, center_of_mass=com,
                                   friction=0.5, samples=50, noise=only, rng=4)
    np.testing.assert_allclose(motion[0] @ np.r_[com, 1.0], np.broadcast_to(np.r_[com, 1], (50, 4)),
                               atol=1e-12)
    rot = motion[0, :, :3, :3]
    np.testing.assert_allclose(np.einsum("sji,sjk->sik", rot, rot),
                               np.broadcast_to(np.eye(3), rot.shape), atol=1e-12)


def test_bad_input_names_the_parameter(box):
    with pytest.raises(ValueError, match="samples"):
        robust_quality(box, GRIPPER, _pose_at(0.0), samples=0)
    with pytest.raises(ValueError, match="quantile"):
        robust_quality(box, GRIPPER, _pose_at(0.0), quantile=1.5)
    with pytest.raises(ValueError, match="noise.friction"):
        PoseNoise(friction=-0.1)
    with pytest.raises(ValueError, match="grasps"):
        robust_quality(box, GRIPPER, np.ones((1, 4, 4)))



def test_noise_free_samples_score_the_nominal_grasp_as_the_hull_path(box):
    # exact antipodal contacts have a zero mean wrench column; the fast pair scorer once
    # divided by its norm (a RuntimeWarning, an error here) on such batches
    from meshgrasp.gripper.jaws import close_jaws
    from meshgrasp.sampling.antipodal import default_torsion
    from meshgrasp.statics.quality import closure_and_epsilon
    from meshgrasp.statics.wrench import wrench_matrix

    poses = np.concatenate([_pose_at(BOX[2] / 2 - 0.001, from_above=True), _pose_at(0.0)])
    got = robust_quality(box, GRIPPER, poses, samples=5, noise=DEXNET_NOISE.scaled(0.0),
                         rng=0)
    c = close_jaws(box, GRIPPER, poses, pad="point")
    W = wrench_matrix(c.first_touch, c.first_normals, friction=0.5, num_edges=8,
                      torsion=default_torsion(GRIPPER, 0.5), center=box.center_of_mass,
                      characteristic_length=box.characteristic_length)
    closure, eps = closure_and_epsilon(W)
    np.testing.assert_array_equal(got.force_closure, closure.astype(float))
    np.testing.assert_allclose(got.epsilon_mean, eps, rtol=1e-9)
    np.testing.assert_allclose(got.epsilon_stderr, 0.0, atol=1e-15)


# grasp centre 75 mm above the palm's top face: at z = 0.024 the palm clears the box's
# bottom (z = -0.05) by 1 mm, so about half of the perturbed poses (10 mm object and
# 5 mm gripper translation) push it into the box while the jaws still close across it
PALM_CLEAR = 0.024
PALM_IN = 0.035  # the palm 9 mm inside the box: the open gripper always collides


def test_colliding_samples_fail_by_default_and_are_scored_or_left_out_on_request(box):
    pose = _pose_at(PALM_CLEAR)
    fail = robust_quality(box, GRIPPER, pose, samples=100, rng=5)
    score = robust_quality(box, GRIPPER, pose, samples=100, rng=5, collisions="score")
    skip = robust_quality(box, GRIPPER, pose, samples=100, rng=5, collisions="skip")
    collided = fail.collided[0]
    assert 0.25 < collided < 0.75
    np.testing.assert_array_equal(score.collided, fail.collided)  # the same draws
    np.testing.assert_array_equal(skip.collided, fail.collided)
    # the jaws close across the box whether or not the palm touches it
    assert fail.force_closure[0] == pytest.approx(1.0 - collided)
    assert fail.contact_lost[0] == pytest.approx(collided)
    assert score.force_closure[0] == 1.0 and score.contact_lost[0] == 0.0
    assert skip.force_closure[0] == 1.0
    assert fail.scored[0] == score.scored[0] == 100
    assert skip.scored[0] == round(100 * (1.0 - collided))
    assert skip.force_closure_stderr[0] == 0.0
    assert score.epsilon_mean[0] > fail.epsilon_mean[0]


def test_collision_modes_agree_where_no_sample_collides(box):
    pose = _pose_at(0.0)
    fail = robust_quality(box, GRIPPER, pose, samples=30, rng=6)
    assert fail.collided[0] == 0.0
    for mode in ("score", "skip"):
        other = robust_quality(box, GRIPPER, pose, samples=30, rng=6, collisions=mode)
        for name in ("force_closure", "force_closure_stderr", "epsilon_mean",
                     "epsilon_stderr", "epsilon_quantile", "contact_lost", "scored"):
            np.testing.assert_array_equal(getattr(other, name), getattr(fail, name))


def test_every_sample_colliding_leaves_nothing_to_score_under_skip(box):
    exact = DEXNET_NOISE.scaled(0.0)
    poses = np.concatenate([_pose_at(PALM_IN), _pose_at(0.0)])
    fail = robust_quality(box, GRIPPER, poses, samples=4, noise=exact, rng=0)
    score = robust_quality(box, GRIPPER, poses, samples=4, noise=exact, rng=0,
                           collisions="score")
    skip = robust_quality(box, GRIPPER, poses, samples=4, noise=exact, rng=0,
                          collisions="skip")
    np.testing.assert_array_equal(fail.collided, [1.0, 0.0])
    assert fail.force_closure[0] == 0.0 and fail.epsilon_mean[0] == 0.0
    assert score.force_closure[0] == 1.0 and score.epsilon_mean[0] > 0.0
    np.testing.assert_array_equal(skip.scored, [0, 4])
    for name in ("force_closure", "epsilon_mean", "epsilon_quantile", "contact_lost"):
        assert np.isnan(getattr(skip, name)[0])
        assert getattr(skip, name)[1] == getattr(fail, name)[1]


@pytest.mark.parametrize("mode", ["score", "skip"])
def test_same_seed_same_values_under_each_collision_mode(box, mode):
    poses = np.concatenate([_pose_at(PALM_CLEAR), _pose_at(0.0)])
    a = robust_quality(box, GRIPPER, poses, samples=20, rng=9, collisions=mode)
    b = robust_quality(box, GRIPPER, poses, samples=20, rng=9, collisions=mode)
    for name in ("force_closure", "epsilon_mean", "epsilon_quantile", "contact_lost",
                 "collided", "scored"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.collisions == mode


def test_an_unknown_collision_mode_is_refused(box):
    with pytest.raises(ValueError, match="collisions must be one of fail, score, skip"):
        robust_quality(box, GRIPPER, _pose_at(0.0), collisions="ignore")


def test_collision_modes_bound_each_other_on_a_real_mesh(mug):
    # a colliding sample adds 0 under "fail", 0 or 1 (its epsilon or 0) under "score" and
    # nothing under "skip"; the other samples are the same in all three
    from meshgrasp.sampling.antipodal import sample_antipodal_grasps

    gripper = ParallelJawGripper()
    grasps = sample_antipodal_grasps(mug, gripper, 10, rng=0)
    fail, score, skip = (robust_quality(mug, gripper, grasps, samples=10, rng=11,
                                        collisions=mode) for mode in ("fail", "score", "skip"))
    assert fail.collided.mean() > 0.1
    assert np.all(score.force_closure >= fail.force_closure)
    assert np.all(score.epsilon_mean >= fail.epsilon_mean - 1e-15)
    assert np.any(score.epsilon_mean > fail.epsilon_mean)  # a colliding sample scored
    np.testing.assert_array_equal(skip.scored, np.round(10 * (1 - fail.collided)))
    some = skip.scored > 0
    assert np.any(some & (skip.scored < 10))  # rows with colliding and free samples
    np.testing.assert_allclose(skip.force_closure[some] * skip.scored[some],
                               fail.force_closure[some] * 10, rtol=0, atol=1e-12)
    np.testing.assert_allclose(skip.epsilon_mean[some] * skip.scored[some],
                               fail.epsilon_mean[some] * 10, rtol=1e-12, atol=1e-15)
