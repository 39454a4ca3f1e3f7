"""The batched physics path (mujoco.rollout) against the plain per-step loop."""

from __future__ import annotations

import mujoco  # noqa: F401  (the physics extra; CI installs it)
import numpy as np
import pytest
import trimesh

from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.physics import batch as physics_batch
from meshgrasp.physics import simulate as physics

GRIPPER = ParallelJawGripper()
EXACT = (0.0, 0.0)


@pytest.fixture(scope="module")
def box():
    """A 4 x 6 x 10 cm box."""
    return load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))


def _run(obj, poses, fast, **kw):
    args = dict(protocol="shake", friction=0.5, mass=physics.MASS,
                force_limit=physics.FORCE_LIMIT, pose_noise=EXACT, rng=0, options=None,
                progress=None, decompose=True, decompose_options=None, cache_dir=None)
    args.update(kw)
    return physics._simulate_grasps(obj, GRIPPER, poses, fast=fast, **args)


def test_the_installed_mujoco_has_rollout_with_controls():
    assert physics_batch.available()


@pytest.mark.parametrize("protocol", [  # six pushes a trial: the longest protocol, 0.2 s
    "shake", pytest.param("six-directions", marks=pytest.mark.slow), "acronym"])
def test_batched_trials_match_the_plain_loop_held_slipped_and_empty(box, protocol, top_down):
    # held (friction 1), slipped (friction 0.01 below), closed on nothing (20 cm aside)
    poses = np.stack([top_down(), top_down(z=0.045), top_down(x=0.2)])
    for friction in (1.0, 0.01):
        plain = _run(box, poses, False, protocol=protocol, friction=friction)
        fast = _run(box, poses, True, protocol=protocol, friction=friction)
        assert fast.held.tolist() == plain.held.tolist()
        assert fast.contacts.tolist() == plain.contacts.tolist()
        np.testing.assert_allclose(fast.time_of_loss, plain.time_of_loss, atol=1e-9)
        np.testing.assert_allclose(fast.drift, plain.drift, atol=1e-4)
        np.testing.assert_allclose(fast.rotation, plain.rotation, atol=1e-3)
    if protocol != "acronym":  # (acronym's floating box feels no weight: it stays)
        assert plain.held.tolist() == [False, False, False]  # friction 0.01: all lost
    assert (plain.contacts[2] == 0).all()


def test_trials_on_two_threads_give_the_outcomes_of_one(box, top_down):
    poses = np.stack([top_down(), top_down(z=0.045), top_down(x=0.2), top_down(z=0.02)])
    one = physics.simulate_grasps(box, GRIPPER, poses, friction=0.3, rng=4)
    two = physics.simulate_grasps(box, GRIPPER, poses, friction=0.3, rng=4, threads=2)
    for name in ("held", "drift", "rotation", "time_of_loss", "contacts"):
        np.testing.assert_array_equal(getattr(two, name), getattr(one, name))


@pytest.mark.parametrize("threads", [0, 1.5, True, "2"])
def test_bad_thread_counts_are_named(box, threads, top_down):
    with pytest.raises(ValueError, match="threads must be an int >= 1"):
        physics.simulate_grasps(box, GRIPPER, top_down(), threads=threads)


def test_a_slipping_grasp_stops_at_its_loss_not_at_the_protocol_end(box, top_down, rollout_steps):
    steps = rollout_steps
    lost = _run(box, top_down()[None], True, friction=0.01)
    assert lost.held.tolist() == [False]
    protocol = physics.make_protocol("shake", 0.004)
    close = -(-int(round(0.367 / 0.004)) // 5) * 5
    assert sum(steps) < close + len(protocol.segments[0]) // 2


def test_batches_and_progress_cover_every_grasp(box, monkeypatch, top_down):
    monkeypatch.setattr(physics_batch, "BATCH", 2)
    seen = []
    poses = np.stack([top_down(), top_down(z=0.045), top_down(x=0.2)])
    r = physics.simulate_grasps(box, GRIPPER, poses, friction=1.0, pose_noise=EXACT,
                                rng=0, progress=seen.append)
    assert seen == [2, 3]
    assert r.held.tolist() == [True, True, False]


def test_without_rollout_the_plain_loop_gives_the_labels(box, monkeypatch, top_down):
    monkeypatch.setattr(physics_batch, "available", lambda: False)
    monkeypatch.setattr(physics_batch, "run_batched", None)  # would fail if called
    r = physics.simulate_grasps(box, GRIPPER, top_down(), friction=1.0, pose_noise=EXACT,
                                rng=0)
    assert r.held.tolist() == [True]


def _trial(obj):
    return physics.make_trial(obj, GRIPPER, protocol="shake", friction=0.5,
                              mass=physics.MASS, force_limit=physics.FORCE_LIMIT,
                              options=physics.SimOptions())


def test_batch_placement_writes_the_states_placing_one_by_one_gives(box, top_down):
    trial = _trial(box)
    layout = physics_batch._Layout(trial)
    rng = np.random.default_rng(3)
    hands = np.stack([top_down(x=x, z=z) for x, z in rng.uniform(-0.01, 0.04, (5, 2))])
    hands = physics._noisy_poses(hands, (0.002, 0.1), rng)  # arbitrary rotations too
    one_by_one = np.empty((len(hands), layout.nstate))
    for i, hand in enumerate(hands):
        trial._place(hand)
        mujoco.mj_getState(trial.model, trial.data, one_by_one[i], layout.state_spec)
    assert np.array_equal(physics_batch._place_states(trial, layout, hands), one_by_one)


def test_finger_contact_counts_match_a_count_of_mujocos_contact_list(box, top_down):
    trial = _trial(box)
    layout = physics_batch._Layout(trial)
    hands = np.stack([top_down(), top_down(x=0.2)])  # on the box, and 20 cm aside
    roller = physics_batch._Roller(trial, layout)
    traj = roller(physics_batch._place_states(trial, layout, hands),
                  physics_batch._still(layout, hands, 60))
    seen = []
    for state in traj[:, -1]:
        counts = physics_batch._contacts_at(trial, layout, state).tolist()
        mujoco.mj_setState(trial.model, trial.data, state, layout.state_spec)
        mujoco.mj_forward(trial.model, trial.data)
        d, s = trial.data, trial.scene
        parts = set(s.object_geoms.tolist())
        pairs = [{int(d.contact.geom1[k]), int(d.contact.geom2[k])} for k in range(d.ncon)]
        expected = [sum(1 for pair in pairs if int(f) in pair and pair - {int(f)} <= parts)
                    for f in s.finger_geoms]
        assert counts == expected
        seen.append(counts)
    assert min(seen[0]) > 0 and seen[1] == [0, 0]
