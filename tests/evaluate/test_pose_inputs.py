"""evaluate_poses and close_jaws as a script calls them: a Grasps for its poses (as
simulate_grasps takes one), a path or None where the object or gripper goes, a string for a
bool, a number for the friction grid (audit A8: a Grasps failed in numpy with 'would exceed
the maximum number of dimension of 64', the others with AttributeError or TypeError naming
no parameter, and epsilon='no' computed epsilon)."""

import numpy as np
import pytest
import trimesh

from meshgrasp import (
    ParallelJawGripper,
    close_jaws,
    evaluate_poses,
    load_object,
    sample_antipodal_grasps,
)


@pytest.fixture(scope="module")
def setup():
    box = load_object(trimesh.creation.box(extents=(0.05, 0.04, 0.1)))
    gripper = ParallelJawGripper()
    return box, gripper, sample_antipodal_grasps(box, gripper, 3, rng=0)


def test_a_grasps_container_is_evaluated_as_its_poses(setup):
    box, gripper, grasps = setup
    by_container = evaluate_poses(box, gripper, grasps)
    by_poses = evaluate_poses(box, gripper, grasps.poses)
    assert np.array_equal(by_container.poses, by_poses.poses)
    assert np.array_equal(by_container.force_closure, by_poses.force_closure)
    assert np.array_equal(by_container.epsilon, by_poses.epsilon)
    assert np.array_equal(close_jaws(box, gripper, grasps).widths,
                          close_jaws(box, gripper, grasps.poses).widths)


@pytest.mark.parametrize("call", [evaluate_poses, close_jaws])
def test_an_object_or_gripper_that_is_not_one_is_refused_by_name(setup, call):
    box, gripper, grasps = setup
    with pytest.raises(ValueError, match="obj must be a GraspObject"):
        call("box.obj", gripper, grasps.poses)
    with pytest.raises(ValueError, match="gripper must be a ParallelJawGripper, got NoneType"):
        call(box, None, grasps.poses)


def test_a_container_without_poses_is_refused_as_not_an_array(setup):
    box, gripper, _ = setup
    with pytest.raises(ValueError, match=r"poses must be a numeric \(n, 4, 4\) array, got dict"):
        evaluate_poses(box, gripper, {"poses": np.eye(4)})


def test_epsilon_must_be_a_bool(setup):
    box, gripper, grasps = setup
    with pytest.raises(ValueError, match="epsilon must be True or False, got 'no'"):
        evaluate_poses(box, gripper, grasps.poses, epsilon="no")


def test_a_single_friction_coefficient_for_the_grid_is_refused_by_name(setup):
    box, gripper, grasps = setup
    with pytest.raises(ValueError, match="friction_grid must be a sequence of coefficients"):
        evaluate_poses(box, gripper, grasps.poses, friction_grid=0.5)


def test_perturbed_poses_refuses_a_seed_numpy_cannot_take_by_name():
    from meshgrasp.evaluate import perturbed_poses

    with pytest.raises(ValueError, match="rng must be None, an int seed >= 0 or a numpy"):
        perturbed_poses(np.eye(4), tcp_offset=0.1, center_of_mass=np.zeros(3),
                        friction=0.5, samples=2, rng=0.5)


def test_robust_quality_refuses_a_wrong_object_gripper_or_epsilon_by_name(setup):
    from meshgrasp.evaluate import robust_quality

    box, gripper, grasps = setup
    with pytest.raises(ValueError, match="obj must be a GraspObject"):
        robust_quality("box.obj", gripper, grasps, samples=2, rng=0)
    with pytest.raises(ValueError, match="gripper must be a ParallelJawGripper, got NoneType"):
        robust_quality(box, None, grasps, samples=2, rng=0)
    with pytest.raises(ValueError, match="epsilon must be True or False, got 'no'"):
        robust_quality(box, gripper, grasps, samples=2, epsilon="no", rng=0)
