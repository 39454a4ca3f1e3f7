"""The physics check takes a URDF object's mass (and its inertia, where the file's is
possible) instead of the default mass at the mesh's density."""

from __future__ import annotations

import numpy as np
import pytest

from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object


@pytest.fixture
def scenes(monkeypatch):
    """The scenes the physics check compiles, as it compiles them."""
    from meshgrasp.physics import simulate
    from meshgrasp.physics.scene import build_scene

    built = []

    def keep(*args, **kwargs):
        built.append(build_scene(*args, **kwargs))
        return built[-1]

    monkeypatch.setattr(simulate, "build_scene", keep)
    return built


def test_the_urdf_mass_reaches_mujoco(pybullet_urdfs, scenes):
    from meshgrasp.physics.simulate import simulate_grasps

    obj = load_object(pybullet_urdfs / "000" / "000.urdf")
    simulate_grasps(obj, ParallelJawGripper(), np.zeros((0, 4, 4)), decompose=False)
    (scene,) = scenes
    assert scene.model.body_mass[scene.object_body] == pytest.approx(0.1)
    # the file's inertia is impossible: the mesh's (a box's) at 0.1 kg
    expected = obj.mesh.moment_inertia * 0.1 / obj.mesh.volume
    np.testing.assert_allclose(np.sort(scene.model.body_inertia[scene.object_body]),
                               np.sort(np.linalg.eigvalsh(expected)), rtol=1e-6)


def test_a_possible_urdf_inertia_reaches_mujoco_and_a_given_mass_scales_it(pybullet_urdfs,
                                                                            scenes):
    from meshgrasp.physics.simulate import simulate_grasps

    obj = load_object(pybullet_urdfs / "001" / "001.urdf")
    gripper = ParallelJawGripper()
    simulate_grasps(obj, gripper, np.zeros((0, 4, 4)), decompose=False)
    simulate_grasps(obj, gripper, np.zeros((0, 4, 4)), decompose=False, mass=0.6)
    stated, heavier = scenes
    moments = np.linalg.eigvalsh(obj.inertia)
    assert stated.model.body_mass[stated.object_body] == pytest.approx(0.3)
    np.testing.assert_allclose(np.sort(stated.model.body_inertia[stated.object_body]),
                               moments, rtol=1e-6)
    np.testing.assert_allclose(stated.center_of_mass, obj.center_of_mass)
    assert heavier.model.body_mass[heavier.object_body] == pytest.approx(0.6)
    np.testing.assert_allclose(np.sort(heavier.model.body_inertia[heavier.object_body]),
                               2 * moments, rtol=1e-6)


def test_a_mesh_object_keeps_the_default_mass():
    import trimesh

    from meshgrasp.physics.simulate import MASS, object_mass

    box = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    assert box.mass is None and object_mass(box) == MASS and object_mass(box, 0.5) == 0.5
