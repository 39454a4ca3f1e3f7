"""Trials start at the contact width (SimOptions.start="contact") with the labels of the
full-stroke closing from fully open (start="open", the trials before issue 23)."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
import trimesh

from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.physics import batch as physics_batch
from meshgrasp.physics import simulate as physics

GRIPPER = ParallelJawGripper()
EXACT = (0.0, 0.0)
OPEN = physics.SimOptions(start="open")


@pytest.fixture(scope="module")
def box():
    """A 4 x 6 x 10 cm box."""
    return load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))


@pytest.fixture(scope="module")
def trial(box):
    return physics.make_trial(box, GRIPPER, protocol="shake", friction=0.5,
                              mass=physics.MASS, force_limit=physics.FORCE_LIMIT,
                              options=physics.SimOptions())


@pytest.mark.parametrize(("x", "yaw", "travel"), [
    (0.0, 0.0, 0.02),  # across the 4 cm sides, centred: each finger 2 cm from its side
    (0.005, 0.0, 0.015),  # 5 mm off centre: the nearer finger touches 5 mm sooner
    (0.0, np.pi / 2, 0.01),  # across the 6 cm sides: 1 cm of the 4 cm stroke
    (0.2, 0.0, 0.04),  # 20 cm aside: nothing in the way, the whole stroke
])
def test_touch_travel_is_the_closure_of_the_pose(trial, x, yaw, travel, top_down):
    assert trial.touch_travel(top_down(x=x, yaw=yaw)) == pytest.approx(travel, abs=2e-4)


def test_a_part_beside_the_fingers_path_does_not_stop_them(box, top_down):
    # A slab 0.5 mm beside the left pad (21 mm wide along y), along its whole path: near,
    # but not in the way; the finger passes it and touches the box's side at 2 cm.
    slab = trimesh.creation.box(extents=(0.025, 0.01, 0.035)).apply_translation(
        (-0.0375, 0.016, 0.0425))
    parts = (box.mesh, slab)
    obj = dataclasses.replace(load_object(trimesh.util.concatenate(parts)),
                              decomposition=parts)
    trial = physics.make_trial(obj, GRIPPER, protocol="shake", friction=0.5,
                               mass=physics.MASS, force_limit=physics.FORCE_LIMIT,
                               options=physics.SimOptions())
    pose = top_down()
    slab_geom = int(trial.scene.object_geoms[1])
    trial._place(pose)
    gap = mujoco.mj_geomDistance(trial.model, trial.data, int(trial.scene.finger_geoms[0]),
                                 slab_geom, 1.0, None)
    assert gap == pytest.approx(0.0005, abs=1e-5)
    assert trial.touch_travel(pose) == pytest.approx(0.02, abs=2e-4)


def test_a_trial_starts_2_mm_before_the_first_touch(trial, top_down):
    begin, limit = trial.closing(top_down(x=0.005))
    assert begin == pytest.approx(0.015 - physics.START_CLEARANCE, abs=2e-4)
    layout = physics_batch._Layout(trial)
    state = physics_batch._place_states(trial, layout, top_down(x=0.005)[None],
                                        np.array([begin]))[0]
    assert state[layout.fingers].tolist() == [begin, begin]
    # the most it closes for: what is left of the stroke at the closing speed, settled
    left = (GRIPPER.max_width / 2 - begin) / physics.CLOSING_SPEED + physics.CLOSE_SETTLE
    assert limit == -(-round(left / 0.004) // 5) * 5
    assert trial.closing(top_down(x=0.2))[0] == pytest.approx(0.04 - 0.002, abs=2e-4)


def test_the_open_start_closes_the_whole_stroke_from_fully_open(box, top_down):
    trial = physics.make_trial(box, GRIPPER, protocol="shake", friction=0.5,
                               mass=physics.MASS, force_limit=physics.FORCE_LIMIT,
                               options=OPEN)
    assert trial.closing(top_down()) == (0.0, 95)  # (4 cm / 0.15 m/s + 0.1 s) / 4 ms
    assert not trial.at_rest(np.zeros(trial.model.nv))


def test_closing_ends_at_rest_well_before_the_full_stroke(box, top_down, rollout_steps):
    steps = rollout_steps
    physics.simulate_grasps(box, GRIPPER, top_down(), friction=0.01, pose_noise=EXACT)
    closing = steps[:steps.index(next(s for s in steps if s > 5))]  # checks of 5 steps
    assert 0 < sum(closing) < 95 // 2


@pytest.mark.parametrize("protocol", [  # the start changes only the closing, which the
    "shake", pytest.param("six-directions", marks=pytest.mark.slow)])  # protocols share
def test_labels_of_a_fixed_set_equal_the_open_starts(box, protocol, top_down):
    # held, slipping (a weak grip high on the box), held off centre, closed on nothing
    poses = np.stack([top_down(), top_down(z=0.045), top_down(x=0.01, yaw=0.3),
                      top_down(x=0.2)])
    for friction in (1.0, 0.1):
        new = physics.simulate_grasps(box, GRIPPER, poses, protocol=protocol,
                                      friction=friction, rng=0)
        old = physics.simulate_grasps(box, GRIPPER, poses, protocol=protocol,
                                      friction=friction, rng=0, options=OPEN)
        assert new.held.tolist() == old.held.tolist()
        assert new.contacts.tolist() == old.contacts.tolist()
        np.testing.assert_allclose(new.drift, old.drift, atol=1e-3)


def test_contact_start_trials_match_the_plain_loop(box, top_down):
    poses = np.stack([top_down(), top_down(x=0.008, yaw=0.2), top_down(x=0.2)])
    args = dict(protocol="shake", friction=0.5, mass=physics.MASS,
                force_limit=physics.FORCE_LIMIT, pose_noise=physics.POSE_NOISE, rng=1,
                options=None, progress=None, decompose=True, decompose_options=None,
                cache_dir=None)
    plain = physics._simulate_grasps(box, GRIPPER, poses, fast=False, **args)
    fast = physics._simulate_grasps(box, GRIPPER, poses, fast=True, **args)
    assert fast.held.tolist() == plain.held.tolist()
    np.testing.assert_allclose(fast.time_of_loss, plain.time_of_loss, atol=1e-9)
    np.testing.assert_allclose(fast.drift, plain.drift, atol=1e-4)


@pytest.mark.parametrize(("protocol", "still"), [
    ("shake", 25), ("tug", 25), ("acronym", 25), ("six-directions", None)])
def test_the_last_stillness_of_each_protocol(protocol, still):
    # shake, tug and acronym end with 0.1 s still (25 steps of 4 ms); six-directions'
    # loads are constant from the first step: no motion before, so never cut short
    for seg in physics.make_protocol(protocol, 0.004).segments:
        tail = physics.still_tail(seg)
        assert tail == (None if still is None else len(seg) - still)


def test_a_held_trial_ends_at_rest_in_the_last_stillness(box, top_down, rollout_steps):
    steps = rollout_steps
    held = physics.simulate_grasps(box, GRIPPER, top_down(), friction=1.0, pose_noise=EXACT)
    assert held.held.tolist() == [True]
    protocol = physics.make_protocol("shake", 0.004).segments[0]
    closing = steps[:steps.index(next(s for s in steps if s > 5))]
    assert sum(steps) - sum(closing) < len(protocol)  # stopped inside the last 25 steps
    old = physics.simulate_grasps(box, GRIPPER, top_down(), friction=1.0,
                                  pose_noise=EXACT, options=OPEN)
    np.testing.assert_allclose(held.drift, old.drift, atol=5e-4)
    assert held.contacts.tolist() == old.contacts.tolist()
