"""Each preset's own MuJoCo model holds a centred box with friction and drops it without."""

from __future__ import annotations

import mujoco  # noqa: F401  (the physics extra; CI installs it)
import numpy as np
import pytest
import trimesh

pytestmark = pytest.mark.slow  # MuJoCo trials

from meshgrasp.gripper.description import PRESET_FILES  # noqa: E402
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper, base_poses, preset  # noqa: E402
from meshgrasp.mesh.objects import load_object  # noqa: E402
from meshgrasp.physics.scene import build_scene, scene_xml  # noqa: E402
from meshgrasp.physics.simulate import SimOptions, simulate_grasps  # noqa: E402


@pytest.fixture(scope="module")
def box():
    """A 4 x 5 x 4 cm box: the jaws close on its 4 cm sides."""
    return load_object(trimesh.creation.box(extents=(0.04, 0.05, 0.04)))


def _centred(gripper):
    """Approaching along -z (world), closing along x, the TCP at the box's centre."""
    tcp = np.eye(4)
    tcp[:3, :3] = np.diag([1.0, -1.0, -1.0])
    return base_poses(tcp, gripper.tcp_offset)


@pytest.mark.parametrize("name", list(PRESET_FILES))
def test_a_centred_box_grasp_holds_at_friction_1_and_drops_at_0001(box, name):
    g = preset(name)
    scene = build_scene(box, g, friction=1.0, mass=0.2, force_limit=g.force_limit,
                        options=SimOptions())
    assert scene.model.ngeom == len(scene.object_geoms) + 3 + 2 * len(g.links)
    held = simulate_grasps(box, g, _centred(g), friction=1.0, rng=0)
    dropped = simulate_grasps(box, g, _centred(g), friction=0.001, rng=0)
    assert held.held.tolist() == [True] and (held.contacts[0] > 0).all()
    assert dropped.held.tolist() == [False]


def test_a_gripper_squeezes_with_its_own_force_limit_unless_told(box):
    g = preset("robotiq-2f140")  # 125 N
    pose = _centred(g)
    own = simulate_grasps(box, g, pose, friction=0.05, rng=0)
    told = simulate_grasps(box, g, pose, friction=0.05, force_limit=125.0, rng=0)
    weak = simulate_grasps(box, g, pose, friction=0.05, force_limit=5.0, rng=0)
    assert own.held.tolist() == told.held.tolist() == [True]
    assert weak.held.tolist() == [False]


def test_the_panda_preset_model_is_the_scene_of_the_default_hand(box):
    kw = dict(friction=0.5, mass=0.2, force_limit=70.0, options=SimOptions())
    assert scene_xml(box, preset("panda"), **kw) == scene_xml(box, ParallelJawGripper(), **kw)
