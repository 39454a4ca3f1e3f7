"""MuJoCo grasp trials: held and slipping grasps with known outcomes (meshgrasp[physics])."""

from __future__ import annotations

import mujoco  # noqa: F401  (the physics extra; CI installs it)
import numpy as np
import pytest
import trimesh

pytestmark = pytest.mark.slow  # MuJoCo trials

from meshgrasp.gripper.parallel_jaw import ParallelJawGripper  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.physics import simulate as physics  # noqa: E402
from meshgrasp.physics.protocols import PROTOCOLS, make_protocol  # noqa: E402
from meshgrasp.physics.scene import mass_properties  # noqa: E402
from meshgrasp.physics.simulate import (  # noqa: E402
    PhysicsResults,
    SimOptions,
    replay_grasp,
    simulate_grasps,
)

GRIPPER = ParallelJawGripper()
EXACT = (0.0, 0.0)  # no pose noise


def _top_down(x: float = 0.0, y: float = 0.0, z: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """A pose approaching along -z (world), closing along x rotated by ``yaw`` about z,
    with the grasp centre at (x, y, z)."""
    c, s = np.cos(yaw), np.sin(yaw)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    pose = np.eye(4)
    pose[:3, :3] = rz @ np.diag([1.0, -1.0, -1.0])
    pose[:3, 3] = (x, y, z)
    tcp = GRIPPER.tcp_offset  # poses are of the gripper base
    pose[:3, 3] -= pose[:3, 2] * tcp
    return pose


@pytest.fixture(scope="module")
def box():
    """A 4 x 6 x 10 cm box; the jaws close on its 4 cm sides, 3 cm below its top."""
    return load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))


@pytest.fixture(scope="module")
def bar():
    """A 30 cm bar, 3 x 3 cm across, along x."""
    return load_object(trimesh.creation.box(extents=(0.3, 0.03, 0.03)))


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_box_squeezed_at_its_middle_with_friction_1_is_held(box, protocol):
    r = simulate_grasps(box, GRIPPER, _top_down(z=0.03), protocol=protocol, friction=1.0,
                        rng=0)
    assert isinstance(r, PhysicsResults) and r.source == f"mujoco:{protocol}"
    assert r.held.tolist() == [True]
    assert np.isnan(r.time_of_loss[0])
    assert r.drift[0] < 0.005 and r.rotation[0] < np.radians(5)
    assert (r.contacts[0] > 0).all()


@pytest.mark.parametrize("protocol", ["shake", "six-directions"])
def test_same_box_with_friction_001_slips(box, protocol):
    # the weight (shake) or a 1 g push (six-directions) against 0.01 x 70 N x 2 = 1.4 N of
    # friction... and the box's 2 N weight: it slides out
    r = simulate_grasps(box, GRIPPER, _top_down(z=0.03), protocol=protocol, friction=0.01,
                        rng=0)
    assert r.held.tolist() == [False]
    assert 0.0 < r.time_of_loss[0] < 5.0


def test_long_bar_grasped_far_from_its_centre_of_mass_rotates_out_with_a_weak_grip(bar):
    # closing along y (yaw 90 deg), 12 cm from the centre: the weight's torque about the
    # contact normal is 0.2 kg x 9.81 x 0.12 m = 0.24 N m
    pose = _top_down(x=0.12, z=0.005, yaw=np.pi / 2)
    weak = simulate_grasps(bar, GRIPPER, pose, force_limit=3.0, rng=0)
    strong = simulate_grasps(bar, GRIPPER, pose, force_limit=70.0, rng=0)
    assert weak.held.tolist() == [False]
    # it swings about the pads: the centre of mass, 12 cm away, passes the 2 cm drift
    # limit once the bar has turned by about 0.02 / 0.12 rad = 10 deg
    assert weak.rotation[0] > np.radians(8)
    assert weak.drift[0] > 0.02
    assert strong.held.tolist() == [True]
    assert strong.rotation[0] < np.radians(5)


def test_grasp_whose_fingers_miss_the_object_fails(box):
    r = simulate_grasps(box, GRIPPER, _top_down(x=0.3, z=0.03), rng=0)
    assert r.held.tolist() == [False]
    assert r.contacts.tolist() == [[0, 0]]
    assert np.isfinite(r.time_of_loss[0])


def test_same_seed_gives_identical_results(box):
    poses = np.stack([_top_down(z=0.03), _top_down(z=0.02, yaw=0.3), _top_down(x=0.3)])
    a = simulate_grasps(box, GRIPPER, poses, rng=5)
    b = simulate_grasps(box, GRIPPER, poses, rng=5)
    c = simulate_grasps(box, GRIPPER, poses, rng=6)
    for name in ("held", "drift", "rotation", "time_of_loss", "contacts"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    # the seed matters: the pose noise moves the object a little differently
    assert not np.array_equal(a.drift[:2], c.drift[:2])


def test_exact_poses_need_no_generator(box):
    a = simulate_grasps(box, GRIPPER, _top_down(z=0.03), pose_noise=EXACT)
    b = simulate_grasps(box, GRIPPER, _top_down(z=0.03), pose_noise=EXACT)
    np.testing.assert_array_equal(a.drift, b.drift)


def test_finer_time_step_keeps_the_labels(box):
    poses = np.stack([_top_down(z=0.03), _top_down(x=0.3)])
    coarse = simulate_grasps(box, GRIPPER, poses, rng=0)
    fine = simulate_grasps(box, GRIPPER, poses, rng=0, options=SimOptions(timestep=0.002))
    np.testing.assert_array_equal(coarse.held, fine.held)


def test_replay_records_the_object_in_the_hand(box):
    result, trajectory = replay_grasp(box, GRIPPER, _top_down(z=0.03))
    assert result.held.tolist() == [True]
    times = np.asarray(trajectory.times)
    assert len(times) > 50 and (np.diff(times) > 0).all()
    opening = np.asarray(trajectory.opening)
    # the fingers start 2 mm outside the box on each side (SimOptions.start="contact")
    assert opening[0] == pytest.approx(0.04 + 2 * physics.START_CLEARANCE, abs=1e-4)
    assert opening[-1] == pytest.approx(0.04, abs=0.002)  # closed on the 4 cm box
    hand = np.asarray(trajectory.hand_poses)
    assert hand[-1, 2, 3] - hand[0, 2, 3] == pytest.approx(0.05, abs=0.005)  # lifted 5 cm
    obj = np.asarray(trajectory.object_poses)
    assert obj[-1, 2, 3] == pytest.approx(0.05, abs=0.005)  # and the box with it


@pytest.fixture(scope="module")
def far_box():
    """The 4 x 6 x 10 cm box modelled 3 m from its mesh origin (as ACRONYM's table is)."""
    mesh = trimesh.creation.box(extents=(0.04, 0.06, 0.1)).apply_translation(FAR)
    return load_object(mesh)


FAR = np.array([3.0, 1.2, 0.0])


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_object_modelled_far_from_its_origin_is_held_as_at_its_origin(box, far_box,
                                                                      protocol):
    # a body turning about an origin 3 m from its mass threw the box away under shake
    # (drift 1 m, no finger touching at the end) before the body frame sat at the mass
    near = simulate_grasps(box, GRIPPER, _top_down(z=0.03), protocol=protocol, friction=1.0,
                           rng=0)
    far = simulate_grasps(far_box, GRIPPER, _top_down(*(FAR + [0.0, 0.0, 0.03])),
                          protocol=protocol, friction=1.0, rng=0)
    assert far.held.tolist() == near.held.tolist() == [True]
    assert far.drift[0] == pytest.approx(near.drift[0], abs=5e-4)
    assert far.rotation[0] == pytest.approx(near.rotation[0], abs=np.radians(0.5))


def test_replay_of_an_object_far_from_its_origin_records_the_object_frame(far_box):
    _, trajectory = replay_grasp(far_box, GRIPPER, _top_down(*(FAR + [0.0, 0.0, 0.03])))
    obj = np.asarray(trajectory.object_poses)
    np.testing.assert_allclose(obj[0], np.eye(4), atol=1e-9)  # the world is its frame
    assert obj[-1, 2, 3] == pytest.approx(0.05, abs=0.005)  # lifted 5 cm with the hand
    np.testing.assert_allclose(obj[-1, :2, 3], 0.0, atol=0.005)


def test_acronym_protocol_shakes_along_the_approach_then_about_the_closing_axis():
    pr = make_protocol("acronym", 0.004)
    (seg,) = pr.segments
    assert seg.hand_frame and not seg.load.any()  # no gravity, no load
    moving = np.abs(seg.translation).max(axis=0)
    # amplitudes 1 cm and 0.25 rad under a smooth envelope: peaks of 0.87 of them
    assert moving[:2].tolist() == [0.0, 0.0] and moving[2] == pytest.approx(0.0087, rel=0.02)
    turning = np.abs(seg.rotation).max(axis=0)
    assert turning[1:].tolist() == [0.0, 0.0] and turning[0] == pytest.approx(0.217, rel=0.02)
    # the translation ends before the rotation starts, then the hand rests
    last_move = np.flatnonzero(np.abs(seg.translation[:, 2]) > 1e-9).max()
    first_turn = np.flatnonzero(np.abs(seg.rotation[:, 0]) > 1e-9).min()
    assert last_move < first_turn
    assert not seg.rotation[-25:].any() and not seg.translation[-25:].any()
    # held means both fingers still touch: no drift or rotation threshold
    assert pr.max_drift == np.inf and pr.max_rotation == np.inf


def test_acronym_protocol_fails_a_grasp_whose_fingers_miss(box):
    r = simulate_grasps(box, GRIPPER, _top_down(x=0.3, z=0.03), protocol="acronym", rng=0)
    assert r.held.tolist() == [False] and r.contacts.tolist() == [[0, 0]]


def test_mass_properties_of_a_box_match_the_formula(box):
    com, inertia = mass_properties(box, 0.6)
    np.testing.assert_allclose(com, 0.0, atol=1e-12)
    a, b, c = 0.04, 0.06, 0.1
    np.testing.assert_allclose(np.diag(inertia), 0.6 / 12 * np.array(
        [b * b + c * c, a * a + c * c, a * a + b * b]), rtol=1e-9)


def test_protocols_are_sampled_at_the_time_step():
    for name in PROTOCOLS:
        coarse, fine = make_protocol(name, 0.004), make_protocol(name, 0.002)
        assert len(coarse.segments) == len(fine.segments)
        for c, f in zip(coarse.segments, fine.segments, strict=True):
            # the same duration in seconds, within a step per stretch (rounding)
            assert abs(len(c) * 0.004 - len(f) * 0.002) <= 10 * 0.004
    shake = make_protocol("shake", 0.004).segments[0]
    assert np.abs(shake.load).max() == pytest.approx(1.0)  # the weight, along -z
    assert (shake.load[:, 2] == -1.0).all()


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"protocol": "wobble"}, "protocol"), ({"friction": 0.0}, "friction"),
    ({"mass": -1.0}, "mass"), ({"force_limit": 0.0}, "force_limit"),
    ({"pose_noise": (0.001,)}, "pose_noise"), ({"pose_noise": (-1.0, 0.0)}, "pose_noise"),
    ({"options": {"timestep": 0.001}}, "options")])
def test_bad_parameters_are_named(box, kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate_grasps(box, GRIPPER, _top_down(z=0.03), **kwargs)


def test_bad_poses_and_options_are_named(box):
    with pytest.raises(ValueError, match="grasps"):
        simulate_grasps(box, GRIPPER, np.zeros((2, 3, 3)))
    with pytest.raises(ValueError, match="solver"):
        SimOptions(solver="Euler")
    with pytest.raises(ValueError, match="timestep"):
        SimOptions(timestep=0.0)
    with pytest.raises(ValueError, match="start must be 'contact' or 'open'"):
        SimOptions(start="closed")


def test_flat_object_is_refused():
    flat = load_object(trimesh.Trimesh([[0, 0, 0], [0.05, 0, 0], [0, 0.05, 0]], [[0, 1, 2]]))
    with pytest.raises(ValueError, match="convex parts"):
        simulate_grasps(flat, GRIPPER, _top_down())


def test_non_convex_object_simulated_as_its_hull_gets_a_warning_with_the_fill(caplog):
    ring = load_object(trimesh.creation.annulus(r_min=0.02, r_max=0.03, height=0.02))
    with caplog.at_level("WARNING", logger="meshgrasp.physics.simulate"):
        simulate_grasps(ring, GRIPPER, _top_down(x=0.3), decompose=False)
    assert "fills 56% of its convex hull" in caplog.text  # (3^2 - 2^2) / 3^2
    assert "decompose=False" in caplog.text


def test_scene_numbers_are_each_values_nine_digit_text():
    from meshgrasp.physics.scene import _fmt

    values = np.array([[0.1, -2.5e-7, 123456789.123], [1e-300, -0.0, 3.0]])
    assert _fmt(values) == " ".join(f"{float(v):.9g}" for v in values.ravel())
    assert _fmt((0.008, 1)) == "0.008 1"
    assert _fmt(np.float32(0.1)) == f"{float(np.float32(0.1)):.9g}"
