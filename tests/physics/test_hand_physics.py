"""Physics labels against physics worked out by hand (audit A7): a pinch at the centre of
mass holds while the friction 2 mu F exceeds the load and slips when it falls short, an
offset grasp turns out once the weight's torque passes what the pads' friction can
resist, the label does not depend on where the object sits, and a gripper that starts
inside the object is never held (meshgrasp[physics])."""

from __future__ import annotations

import mujoco  # noqa: F401  (the physics extra; CI installs it)
import numpy as np
import pytest
import trimesh

from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.physics.simulate import START_OVERLAP, replay_grasp, simulate_grasps

GRIPPER = ParallelJawGripper()
EXACT = (0.0, 0.0)  # no pose noise
G = 9.81
F = 70.0  # N per finger: the default force limit, what MuJoCo's pads push with at rest


@pytest.fixture(scope="module")
def cube():
    """A 4 x 6 x 4 cm box: the jaws close on its 4 cm sides, at its centre of mass."""
    return load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.04)))


@pytest.fixture(scope="module")
def wide():
    """A 10 x 6 x 4 cm box: 10 cm across the 8 cm opening."""
    return load_object(trimesh.creation.box(extents=(0.10, 0.06, 0.04)))


@pytest.mark.parametrize("case", ["fingers inside", "palm inside"])
def test_a_gripper_that_starts_inside_the_object_is_lost_at_the_start(cube, wide, top_down,
                                                                      case):
    # fingers 10 mm into a box wider than the opening; or the palm 3 cm into the box's
    # bottom while the fingers reach its lowest centimetre: MuJoCo pushed both apart
    # into a firm grasp, and both read held
    obj, pose = (wide, top_down(z=0.0)) if case == "fingers inside" else (
        cube, top_down(z=-0.047))
    across = top_down(z=0.0, yaw=np.pi / 2)  # across the 6 cm sides: a grasp, in the batch
    fast = simulate_grasps(obj, GRIPPER, np.stack([pose, across]), pose_noise=EXACT)
    loop, trajectory = replay_grasp(obj, GRIPPER, pose)  # the per-step loop
    assert fast.held.tolist() == [False, True]
    for r in (fast, loop):
        assert not r.held[0]
        assert r.time_of_loss[0] == 0.0
        assert np.isnan(r.drift[0]) and np.isnan(r.rotation[0])
    np.testing.assert_array_equal(fast.contacts[:1], loop.contacts)
    assert len(trajectory.times) == 1  # nothing simulated after the start


@pytest.mark.slow  # MuJoCo trials
def test_fingers_starting_less_than_the_overlap_limit_inside_are_simulated(top_down):
    # 1 mm into each side of an 8.2 cm box fully open (under START_OVERLAP): a trial as
    # before, the squeeze holds it
    assert START_OVERLAP > 0.001
    box = load_object(trimesh.creation.box(extents=(0.082, 0.06, 0.04)))
    r = simulate_grasps(box, GRIPPER, top_down(z=0.0), pose_noise=EXACT)
    assert r.held.tolist() == [True] and (r.contacts > 0).all()


@pytest.mark.slow  # MuJoCo trials
@pytest.mark.parametrize("friction", [0.1, 0.9])
def test_a_centred_pinch_holds_above_2_mu_f_and_slips_below_under_six_directions(
        cube, top_down, friction):
    # k m g (k = 1) along the pads' plane against 2 mu F: held at 1.25 times the load,
    # lost at 0.8 times it (measured flip: between 1.0 and 1.1 at mu 0.05 to 1.5); at
    # mu < 1, so that the push along the closing axis stays under the fingers' 2 F
    masses = [2 * friction * F / (ratio * G) for ratio in (1.25, 0.8)]
    held = [simulate_grasps(cube, GRIPPER, top_down(z=0.0), protocol="six-directions",
                            friction=friction, mass=m, pose_noise=EXACT).held[0]
            for m in masses]
    assert held == [True, False]


@pytest.mark.slow  # MuJoCo trials
def test_a_heavy_box_on_low_friction_drops_and_a_light_one_on_high_friction_holds(
        cube, top_down):
    for protocol in ("shake", "six-directions"):
        heavy = simulate_grasps(cube, GRIPPER, top_down(z=0.0), protocol=protocol,
                                friction=0.1, mass=50.0, pose_noise=EXACT)
        light = simulate_grasps(cube, GRIPPER, top_down(z=0.0), protocol=protocol,
                                friction=1.0, mass=0.05, pose_noise=EXACT)
        assert heavy.held.tolist() == [False] and light.held.tolist() == [True]


@pytest.mark.slow  # MuJoCo trials
def test_an_offset_grasp_turns_out_once_the_torque_passes_the_pads_friction(top_down):
    # a 30 cm bar of 2 kg, closed across it at x = d, mu 0.5: the pads' friction (4
    # points a pad at 17.5 N, plus MuJoCo's torsion) carries the weight's torque m g d up
    # to d = 5.45 cm by an LP over the elliptic cones; the trial flips at 5.6 to 5.8 cm
    bar = load_object(trimesh.creation.box(extents=(0.3, 0.03, 0.03)))
    poses = np.stack([top_down(x=d, z=0.0, yaw=np.pi / 2) for d in (0.04, 0.08)])
    r = simulate_grasps(bar, GRIPPER, poses, protocol="six-directions", friction=0.5,
                        mass=2.0, pose_noise=EXACT)
    assert r.held.tolist() == [True, False]
    assert r.rotation[1] > np.radians(15)


@pytest.mark.slow  # MuJoCo trials
def test_the_label_is_the_same_wherever_the_object_sits_and_however_it_is_turned(top_down):
    # the bar translated by about 1 m, and turned about the gravity axis, with its poses:
    # the same labels, drift within 0.1 mm (held and lost grasps, fingers swapped)
    bar = trimesh.creation.box(extents=(0.3, 0.03, 0.03))
    poses = np.stack([top_down(x=d, z=0.0, yaw=yaw) for d in (0.0, 0.06, -0.06)
                      for yaw in (np.pi / 2, -np.pi / 2)])
    move = np.eye(4)
    c, s = np.cos(0.6), np.sin(0.6)
    move[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    move[:3, 3] = (1.0, -0.4, 0.3)
    moved = bar.copy()
    moved.apply_transform(move)
    a = simulate_grasps(load_object(bar), GRIPPER, poses, mass=2.0, pose_noise=EXACT)
    b = simulate_grasps(load_object(moved), GRIPPER, move @ poses, mass=2.0,
                        pose_noise=EXACT)
    assert a.held.tolist() == b.held.tolist() == [True, True, False, False, False, False]
    np.testing.assert_allclose(a.drift, b.drift, atol=1e-4)


@pytest.mark.slow  # MuJoCo trials
def test_a_push_along_the_closing_axis_past_2_f_opens_the_jaws_and_is_a_loss(cube, top_down):
    # six-directions at friction 1.5: 2 mu F = 210 N of friction holds a 17 kg box
    # (167 N) along the pads, but its push along -x beats the two fingers' 2 F = 140 N,
    # opens the jaws and leaves the right finger off the box at that segment's end; the
    # trial read held, since each segment restarts closed and the contacts were counted
    # only at the last segment's end. At 10 kg (98 N) both fingers stay on.
    fast = simulate_grasps(cube, GRIPPER, top_down(z=0.0), protocol="six-directions",
                           friction=1.5, mass=17.0, pose_noise=EXACT)
    loop, _ = replay_grasp(cube, GRIPPER, top_down(z=0.0), protocol="six-directions",
                           friction=1.5, mass=17.0)
    for r in (fast, loop):
        assert r.held.tolist() == [False]
        assert 0.5 < r.time_of_loss[0] < 1.0  # the end of the first segment (-x)
        assert r.contacts[0].tolist()[1] == 0
    np.testing.assert_allclose(fast.time_of_loss, loop.time_of_loss, atol=1e-9)
    light = simulate_grasps(cube, GRIPPER, top_down(z=0.0), protocol="six-directions",
                            friction=1.5, mass=10.0, pose_noise=EXACT)
    assert light.held.tolist() == [True]
